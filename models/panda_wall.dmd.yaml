# The tool-down plate scene (the jump paper's setting): a Panda welded to the world, the impact tool welded to its
# flange, and a compliant wall welded in front of it. Loads with plain pydrake:
#   parser.package_map().AddPackageXml("models/package.xml")
#   ProcessModelDirectives(LoadModelDirectives("models/panda_wall.dmd.yaml"), plant, parser)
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
      translation: [0.6, 0.0, 0.15]
      rotation: !Rpy { deg: [0.0, 0.0, 0.0] }
