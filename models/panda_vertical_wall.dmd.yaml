# The QP paper's Experiment 1 scene (Sec. 6.1, Fig. 2 and 5a): a Panda welded
# to the world pushes its impact tool horizontally, along world +x, into a
# wall-mounted plate. The plate's contact face is the plane x = 0.74 m; its
# outward normal (the wall frame's +z) is world -x, toward the robot. The
# face passes through the tool-tip line of diagrams/experiment1.yaml (height
# z = 0.68 m, tool along the flange axis = world +x).
# Contact body: impact_tool::impact_tool; contact point: frame impact_tool::tool_tip.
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
- add_model:
    name: wall
    file: package://impact_drake_models/wall.sdf
- add_weld:
    parent: world
    child: wall::wall
    X_PC:
      translation: [0.74, 0.0, 0.68]
      rotation: !Rpy { deg: [0.0, -90.0, 0.0] }
