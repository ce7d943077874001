# The QP paper's second box of Experiment 2 (Sec. 6.2: 0.38 kg), grabbed,
# lifted and tossed as the first (experiment2_humanoid.yaml) in a run of its
# own: the same size (the paper gives neither), its inertia scaled with its
# mass.
base: experiment2_humanoid.yaml
box_mass: 0.38
