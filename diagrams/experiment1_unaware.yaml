# Panda Experiment 1 without the impact-aware constraints: the impact-unaware
# QP tracks the 0.5 m/s reference into the wall.
base: experiment1.yaml
controller: !ImpactAwareQpConfig
  impact_aware: false
