# The controller's own nominal model (never simulated): the Panda with Gaz et
# al.'s identified link inertials (panda_arm.urdf) and the impact tool, no
# wall. scene.py removes the drive inertia of panda_arm.urdf for the
# `gaz` controller model and keeps it for `gaz_reflected`.
directives:
- add_model:
    name: panda
    file: package://impact_drake_models/panda_arm.urdf
- add_weld:
    parent: world
    child: panda::panda_link0
- add_model:
    name: impact_tool
    file: package://impact_drake_models/impact_tool.sdf
- add_weld:
    parent: panda::panda_link8
    child: impact_tool::impact_tool
