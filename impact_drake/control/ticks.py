"""What one tick of the impact-aware programs takes and returns, as typed
records: the single-arm QpTick with its AwarePredictions (single_arm.py), and
the dual-arm DualArmTick, its per-arm ArmTickState and ArmPlan, and the
grasp phase's GraspInputs (dual_arm.py). The per-tick records are slotted,
not frozen, dataclasses: they are built every tick, and a frozen dataclass's
__init__ takes about 5 times as long."""

import dataclasses

import numpy as np


@dataclasses.dataclass(eq=False, slots=True)
class AwarePredictions:
    """What a solved aware tick predicts at the commanded v_n^-: the approach
    speed -v_n^-, max over the polyhedron of |J^T a iota / dt| (eq. 30) and of
    the post-impact |q_dot| (eq. 29) per joint, the eq. 21 jump for eq. 12's
    iota_n with c_lo, the lambda form's chosen impulse K lambda (zeros in the
    robust form) and the normal-velocity slack sigma (m/s)."""
    approach_speed: float
    impulsive_torque_bound: np.ndarray
    post_impact_velocity_bound: np.ndarray
    joint_velocity_jump: np.ndarray
    chosen_impulse: np.ndarray
    normal_velocity_slack: float


@dataclasses.dataclass(eq=False, slots=True)
class QpTick:
    """What one tick returns. `x` = [q_ddot; lambda; slack] (the safe
    fallback's when not `solved`); `q_next`, `v_next`: the integrated
    reference; `normal_velocity` (v_n^- at t_k+1) and `expected_torque`
    (M q_ddot + h) are zero when the tick could not be planned;
    `predictions` only on solved aware ticks, else None."""
    x: np.ndarray
    solved: bool
    aware: bool
    q_next: np.ndarray
    v_next: np.ndarray
    normal_velocity: float
    expected_torque: np.ndarray
    predictions: AwarePredictions = None


@dataclasses.dataclass(eq=False, slots=True)
class ArmTickState:
    """What one arm did in one tick: aware rows on, its phase (0 approach,
    1 grasp), its commanded normal velocity v_n^-(t_k+1) (m/s, < 0 toward the
    box), its distance s to the expected face, the slack sigma (m/s) and, on
    aware ticks, max over its polyhedron of the impulsive torque (eq. 30) and
    of the post-impact |q_dot| (eq. 29) per joint (zeros otherwise)."""
    aware: bool
    grasping: bool
    normal_velocity: float
    distance: float
    slack: float
    impulsive_torque_bound: np.ndarray
    post_impact_velocity_bound: np.ndarray


@dataclasses.dataclass(eq=False, slots=True)
class DualArmTick:
    """One tick: x (or the fallback's), the integrated reference and per arm state."""
    x: np.ndarray
    solved: bool
    q_next: np.ndarray
    v_next: np.ndarray
    arms: tuple


class TickPlan:
    """One single-arm tick's kinematics and program coefficients (ImpactAwareQp):
    M and h = C v - tau_g; `point`, the ImpactPointKinematics, where the
    aware rows need it (every tick on the plant's kinematics, aware ticks on
    the compiled ones)."""

    def __init__(self, M, h, point=None):
        self.M, self.h, self.point = M, h, point
        self.compiled = False  # the aware block came from the compiled kernel


@dataclasses.dataclass(eq=False, slots=True)
class ArmPlan:
    """One arm's part of a planned tick: v_n^-(t_k+1) = c0 + g . q_ddot_arm,
    its distance to the expected face, whether its aware rows are on and then
    their vertex jumps E = [J_dq; J^T a / dt] C (14 x vertices)."""
    c0: float
    g: np.ndarray
    distance: float
    aware: bool = False
    E: np.ndarray = None
    compiled: bool = False  # E came from compiled.robust_aware_block


@dataclasses.dataclass(frozen=True)
class GraspInputs:
    """The grasp phase's inputs at one tick: per arm, whether it detected its
    impact and the measured contact force on its palm (world, N); the time the
    lift started (< 0: not yet)."""
    detected: tuple
    contact_force_W: tuple
    lift_start: float
