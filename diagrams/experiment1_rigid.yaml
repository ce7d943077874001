# Panda Experiment 1 on the old testbed: a simulated Panda without drive
# inertia (links only), for comparison with the FR3 reflected inertia.
base: experiment1.yaml
plant_drive_model: rigid
