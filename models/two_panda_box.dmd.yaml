# Experiment 2's simulated scene: two Pandas with palm pads, the table, and the
# free box of models/box.sdf resting on the table (its centre 0.10 m above the
# top, plus the feet's 5 mm radius margin settles within a few steps).
directives:
- add_directives:
    file: package://impact_drake_models/two_panda_table.dmd.yaml
- add_model:
    name: box
    file: package://impact_drake_models/box.sdf
    default_free_body_pose:
      box:
        translation: [0.0, 0.0, 0.68]
