# Experiment 1 (robust form) from the impact posture that `impact-drake
# feasible-speed diagrams/experiment1.yaml --optimize-posture` found
# (docs/posture_optimization.md): at the same contact point, normal and tool
# orientation, the feasible posture along the arm's self-motion with the
# highest predicted limit, 0.0691 m/s against 0.0470 at experiment1.yaml's
# posture (robust 0.0472 against 0.0306). The arm starts 19 cm from the wall,
# as experiment1.yaml's does, in that posture's branch (the shoulder turned
# back, q1 about -2.3 rad); the QP's posture task holds it near there while the
# tool approaches along the normal. Run here: 0.047 m/s at contact, every bound
# held (joint 3 at 0.34), the pre-impact posture's predicted limit 0.0687. With
# --set controller.form=predicted: 0.0687 m/s, every bound held (joint 3 at
# 0.55), where experiment1_predicted.yaml breaks joint 6 at 1.49x.
base: experiment1.yaml
initial_q: [-1.850672, -1.704985, 0.743400, -2.332732, 2.343216, 1.876350, -0.077472]
