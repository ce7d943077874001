"""The QP paper's Experiment 2 (Sec. 6.2) in simulation: two fixed-base
Pandas, standing in for the HRP-4's arms, grab a free box with synchronised
impacts at 0.25 m/s, then squeeze and lift it."""
