# Beyond the paper (its conclusion's open problem): the synchronisation task
# aims for the right palm to arrive `arrival_offset` seconds after the left
# one (0-30 ms), so the box, pushed by the first impact, moves toward the
# second palm. Impact-unaware, at the reference 0.25 m/s, so that the offset
# is the only change from experiment2_unaware.yaml.
base: experiment2_unaware.yaml
dual_arm:
  arrival_offset: 0.02
