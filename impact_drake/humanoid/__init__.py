"""The floating-base humanoid of the QP paper's Experiment 2 (Sec. 6.2), on the
Unitree G1 of example-robot-data: its model, the whole-body impact-aware QP
and the two-palm grab, a scenario kind (kind.py) that `impact-drake
simulate diagrams/experiment2_humanoid.yaml` runs (docs/humanoid.md)."""
