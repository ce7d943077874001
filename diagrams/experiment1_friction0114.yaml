# Panda Experiment 1, configuration two (the QP paper Fig. 6): a contact
# surface with friction 0.114; everything else as experiment1.yaml.
base: experiment1.yaml
wall:
  friction: 0.114
