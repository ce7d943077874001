# Panda Experiment 1, configuration two (QP paper Fig. 6): experiment1.yaml
# with the lower-friction contact surface, mu = 0.114. The narrower friction
# cone gives a narrower impulse polyhedron (Fig. 4) and so a higher feasible
# contact velocity.
plant_config:
  time_step: 0.0005
  discrete_contact_approximation: similar
  contact_model: point
directives: package://impact_drake_models/panda_wall.dmd.yaml
initial_q: [0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]
wall:
  translation: [0.6, 0.0, 0.15]
  rpy_deg: [0.0, 0.0, 0.0]
  friction: 0.114
  stiffness: 8.0e4
  dissipation: 20.0
controller: !ImpactAwareQpConfig
  impact_aware: true
  reference_velocity: 0.5
  restitution: [0.0, 0.3]
  num_generators: 8
  approximation: outer
  inverse_inertia: crb
  peak_factor: 3.0
  impact_duration: 0.018
  impulsive_torque_bounds: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
  # Covers the whole approach (the tip starts 8 cm above the plate), so the
  # constraints are on before the tool is fast: switching them on at a speed
  # above the feasible one is infeasible (Remark 5.1).
  aware_distance: 0.15
  expected_wall_offset: 0.0
  robust: true
  solver: osqp
  retract_speed: 0.1
  retract_duration: 0.2
impact_detector:
  # The force rule: at the contact speeds the constraints allow here
  # (0.05-0.15 m/s) the joint-5/6 torque error stays below 2.5 N m.
  rules: [force]
  force_threshold: 20.0
duration: 1.8
