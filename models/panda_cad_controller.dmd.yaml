# The `cad` controller model (never simulated): the Panda with the CAD-like
# inertials of the pre-2022 mc_panda model the papers used
# (panda_arm_cad.urdf) and the impact tool, no wall, no drive inertia.
directives:
- add_model:
    name: panda
    file: package://impact_drake_models/panda_arm_cad.urdf
- add_weld:
    parent: world
    child: panda::panda_link0
- add_model:
    name: impact_tool
    file: package://impact_drake_models/impact_tool.sdf
- add_weld:
    parent: panda::panda_link8
    child: impact_tool::impact_tool
