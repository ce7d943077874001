# A small fault campaign for a first look (`impact-drake faults
# diagrams/faults_small.yaml --jobs 2`): four forms of faults.yaml, each
# fault-free and under two of its faults at one value each:
# 4 x (1 + 2) = 12 impacts, under a minute on two cores. The full campaign,
# with the faults' ranges explained, is faults.yaml (175 impacts).
forms:
- {name: robust, scenario: experiment1.yaml, duration: 1.7}
- {name: lambda, scenario: experiment1_lambda.yaml, duration: 0.75}
- {name: calibrated, scenario: experiment1_calibrated.yaml, duration: 1.3}
- {name: unaware, scenario: experiment1_unaware.yaml, duration: 0.65}
faults:
# The simulated wall 2 cm nearer than the controller believes (inside the
# robust form's 5 cm aware zone).
- name: wall_position
  key: faults.wall_shift
  values: [0.02]
  unit: m
  durations: {robust: 2.5, lambda: 0.9, calibrated: 2.3, unaware: 0.75}
# The detection signal 3 ms late.
- name: detection_delay
  key: faults.detection_delay
  values: [0.003]
  unit: s
