# Experiment 2 without the impact-aware constraints: both palms hit the box at
# the reference 0.25 m/s (the paper's H-2.1 speed), so the measured impulses
# and post-impact states can be compared with the polyhedra and bounds the
# aware QP would have enforced.
base: experiment2_box.yaml
dual_arm:
  impact_aware: false
duration: 2.2
