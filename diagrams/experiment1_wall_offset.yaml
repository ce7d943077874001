# Panda Experiment 1 with the wall 5 cm nearer than the controller believes
# (expected_wall_offset -0.05 along the normal). The aware zone (10 cm) covers
# the error, the robust form's precondition.
base: experiment1.yaml
controller: !ImpactAwareQpConfig
  expected_wall_offset: -0.05
  aware_distance: 0.10
