# Panda Experiment 1 of the QP paper (Sec. 6.1), configuration one (mu = 0.279):
# the impact-aware task-space QP drives the tool tip toward the plate with an
# unrealistically high reference of 0.5 m/s along -n; the impact-aware
# constraints (eqs. 29, 30 with the polyhedron eq. 33) slow it down to the
# highest contact velocity whose impact keeps every post-impact joint
# velocity (eq. 37) and impulsive joint torque (+-[87 x4, 12 x3] N m, a = 3,
# dt = 18 ms) within bounds; on detection (contact force > 20 N) it switches
# to the impact-unaware QP and pulls back.
#
# robust: true enforces eqs. 29-30 at every vertex of the polyhedron. The
# paper's lambda form (experiment1_lambda.yaml) only needs one impulse of the
# polyhedron to satisfy them: it lets the QP pick the most favourable one and,
# in this scene, the simulated impulse then exceeds joint 2's bound.
plant_config:
  time_step: 0.0005
  discrete_contact_approximation: similar
  contact_model: point
directives: package://impact_drake_models/panda_wall.dmd.yaml
initial_q: [0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785]
wall:
  translation: [0.6, 0.0, 0.15]
  rpy_deg: [0.0, 0.0, 0.0]
  friction: 0.279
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
