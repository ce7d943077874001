# The foundation scenario: the simple reference controller drives the Panda's
# spherical tool into the compliant wall at 0.15 m/s along the wall normal and
# pulls back once the contact force passes 20 N (the tool-down plate scene).
plant_config:
  time_step: 0.0005
  discrete_contact_approximation: similar
  contact_model: point
directives: package://impact_drake_models/panda_wall.dmd.yaml
plant_drive_model: fr3_reflected_inertia
controller_model: gaz
initial_q: [0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]
wall:
  friction: 0.279
  stiffness: 8.0e4
  dissipation: 20.0
controller: !ReferenceControllerConfig
  approach_speed: 0.15
  ramp_time: 0.1
  retract_speed: 0.1
  retract_duration: 0.2
impact_detector:
  rules: [force]
  force_threshold: 20.0
duration: 1.0
visualization:
  publish_period: 0.015625
  show_contact_forces: true
  camera_position: [1.1, -1.1, 0.8]
  camera_target: [0.35, 0.0, 0.35]
