# The fault campaign of `impact-drake faults` (issue 12): Panda Experiment 1
# (experiment1.yaml) under injected faults, for each controller form. Every
# fault value runs once per form, plus one fault-free run per form:
# 5 x (1 + 34) = 175 impacts. A run simulates only as long as it takes to
# contain the impact and its post-impact window (detection + 20 ms; the
# robust form hits at about 1.30 s, predicted at 1.00 s, calibrated at
# 0.88 s, lambda at 0.54 s, unaware at 0.45 s). The calibrated form's set
# (experiment1_calibrated.yaml) was taken by `impact-drake calibrate` in
# experiment1_predicted.yaml's loop on this campaign's nominal wall (the
# campaign refuses a set taken on another wall or drives); its runs under a
# fault use that set unchanged.
forms:
- {name: robust, scenario: experiment1.yaml, duration: 1.7}
- {name: lambda, scenario: experiment1_lambda.yaml, duration: 0.75}
- {name: predicted, scenario: experiment1_predicted.yaml, duration: 1.4}
- {name: calibrated, scenario: experiment1_calibrated.yaml, duration: 1.3}
- {name: unaware, scenario: experiment1_unaware.yaml, duration: 0.65}
faults:
# The simulated wall moved along its normal (+: toward the robot, nearer than
# the controller believes), the controller's belief unchanged. The aware
# zone is 5 cm: +0.06 is outside the robust form's precondition. A farther
# wall is reached later (the robust form approaches at about 3 cm/s, the
# calibrated at about 2.4 cm/s).
- name: wall_position
  key: faults.wall_shift
  values: [-0.02, -0.01, 0.01, 0.02, 0.04, 0.06]
  unit: m
  durations: {robust: 2.5, lambda: 0.9, predicted: 2.0, calibrated: 2.3, unaware: 0.75}
# The wall's true friction against the controller's mu = 0.279 (-50 % to +50 %).
- name: friction
  key: wall.friction
  set: [controller.friction=0.279]
  values: [0.14, 0.21, 0.35, 0.42]
# A more elastic wall: less Hunt-Crossley dissipation than the nominal 20 s/m
# (the polyhedron assumes restitution in [0, 0.3]).
- name: wall_dissipation
  key: wall.dissipation
  values: [0.0, 2.0, 5.0, 10.0]
  unit: s/m
# Detection delayed by a higher force threshold (nominal 20 N) ...
- name: detection_threshold
  key: impact_detector.force_threshold
  values: [40.0, 60.0, 100.0]
  unit: N
# ... and by a pure delay of the detection signal to the controller.
- name: detection_delay
  key: faults.detection_delay
  values: [0.001, 0.002, 0.003, 0.005]
  unit: s
# White Gaussian noise (seeded) on the joint velocities the controller reads
# and on the force the detector reads.
- name: joint_velocity_noise
  key: faults.joint_velocity_noise_std
  values: [0.005, 0.02, 0.05]
  unit: rad/s
- name: force_noise
  key: faults.force_noise_std
  values: [1.0, 2.0, 4.0]
  unit: N
# The controller model's link masses and inertias off by -10 % to +10 %.
- name: controller_mass
  key: faults.controller_mass_scale
  values: [0.9, 0.95, 1.05, 1.1]
# A faster approach: the reference contact velocity (nominal 0.5 m/s).
- name: reference_velocity
  key: controller.reference_velocity
  values: [0.75, 1.0, 1.5]
  unit: m/s
nominal: true
repetitions: 1
seed: 0
