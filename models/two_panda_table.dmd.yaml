# Experiment 2's simulated scene without the box: the two Pandas with palm
# pads (two_pandas.dmd.yaml) and a table whose top is at z = 0.58 m, so that a
# 0.20 m tall box resting on it has its centre at the palms' height, 0.68 m.
directives:
- add_directives:
    file: package://impact_drake_models/two_pandas.dmd.yaml
- add_model:
    name: table
    file: package://impact_drake_models/table.sdf
- add_weld:
    parent: world
    child: table::table
    X_PC:
      translation: [0.0, 0.0, 0.58]
