# The QP paper's Experiment 2 (Sec. 6.2, Figs. 9-13) with two fixed-base
# Pandas standing in for the HRP-4's arms (no HRP-4 model is available):
# both palms approach a free 1.08 kg box on a table at the reference contact
# velocity 0.25 m/s along their normals, under one impact-aware QP over the 14
# joints (impact-aware constraints eqs. 29-30 for each arm at every vertex of
# its impulse polyhedron, mu = 0.79, restitution [0, 0.3]) with a
# synchronisation task; on each palm's 20 N detection (Sec. 6.2.1) the arm
# switches (Remark 5.1) to an admittance squeeze (25 N), and 0.1 s after the
# second detection both palms lift the box by 0.15 m.
# The impulsive-torque bounds are the Panda's (eq. 37 and Sec. 6.1.2), not
# the HRP-4's (unpublished).
dual_arm:
  impact_aware: true
  reference_velocity: 0.25
  arrival_offset: 0.0
directives: package://impact_drake_models/two_panda_box.dmd.yaml
duration: 4.5
