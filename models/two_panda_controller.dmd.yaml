# The dual-arm controller's own nominal model (never simulated): the two
# Pandas of two_pandas.dmd.yaml with their palm pads, Gaz et al.'s link
# inertials, no drive inertia (dual_arm/scene.py removes it), no table, no box.
directives:
- add_directives:
    file: package://impact_drake_models/two_pandas.dmd.yaml
