# The QP paper's Experiment 2 as the paper ran it (Sec. 6.2, Fig. 10): the G1
# grabs the 1.08 kg box, tosses it onto the ramp on its left, returns its
# palms beside the 0.38 kg box (on its own table, diagram.SECOND_BOX_OFFSET
# = 0.17 m ahead of the first; the paper gives no layout), grabs and tosses
# it too, and returns to its initial posture: four impacts at the 0.25 m/s
# reference, under the same whole-body QP as experiment2_humanoid.yaml.
base: experiment2_humanoid.yaml
second_box_mass: 0.38
duration: 10.0
