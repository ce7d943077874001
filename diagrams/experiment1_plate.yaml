# The impact-aware QP in the tool-down plate scene (models/panda_wall.dmd.yaml,
# the jump paper's setting): the tool points down at a horizontal plate 8 cm
# below it. The aware zone covers the whole approach.
base: experiment1.yaml
directives: package://impact_drake_models/panda_wall.dmd.yaml
initial_q: [0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]
controller: !ImpactAwareQpConfig
  aware_distance: 0.15
duration: 1.8
visualization:
  camera_position: [1.1, -1.1, 0.8]
  camera_target: [0.35, 0.0, 0.35]
