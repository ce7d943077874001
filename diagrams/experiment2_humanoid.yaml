# The QP paper's Experiment 2 (Sec. 6.2) on a floating-base humanoid: the
# Unitree G1 (example-robot-data's g1_description, 29 DoF; no HRP-4 model is
# public) stands on a compliant floor before a 1.08 kg box on a table; both
# palms (mu 0.79) approach the box's side faces at the 0.25 m/s reference
# contact velocity, synchronised and symmetric, under the 200 Hz whole-body
# impact-aware QP (eqs. 29-32 through eq. 38's floating-base Jacobian and the
# pelvis-to-palm chain's CRB); the 20 N wrist rule detects the impacts and the
# QP switches to its unaware form (Remark 5.1), then squeezes the box with
# 25 N per palm (a known palm force in eq. 1 and an admittance on the palm
# target), lifts it by 0.1 m, swings it 1 rad to its left and releases it
# onto a ramp there (models/humanoid/ramp.sdf), and returns to its initial
# posture. Bounds: the G1's URDF limits (docs/humanoid.md). The second box
# (0.38 kg) is diagrams/experiment2_humanoid_light_box.yaml, a run of its own.
humanoid:
  form: lambda
  reference_velocity: 0.25
  approach_start_time: 0.2
  detection_force: 20.0
  solver: daqp
grasp:
  squeeze_force: 25.0
  admittance_gain: 0.001
  hold_time: 0.2
  lift_speed: 0.1
  lift_height: 0.1
  swing_yaw: 1.0
  swing_time: 1.0
  release_opening: 0.06
  release_speed: 0.2
  return_time: 1.0
box_mass: 1.08
duration: 4.6
