"""Task-space impact impulses, jump paper Sec. III-A and IV-A.

Sign convention: the contact normal n points out of the wall toward the
robot. An approaching tool has n . v^- < 0, and the impulse the wall applies
to the robot points along +n (iota_n > 0).
"""

import math

import numpy as np

from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.inverse_inertia import (
    as_matrix, as_vector, check_finite_result, check_symmetric, cholesky_solve_3x3)
from impact_drake.impact.linalg import unit_vector


class SeparatingVelocityError(ImpactValueError):
    """The pre-impact contact velocity does not approach the wall: no impact."""


class ImpactSetError(ImpactValueError):
    """A state that admits no bounded impulse set or no safe approach speed:
    the impact-aware rows of that tick cannot be written (a controller falls
    back to its safe command), unlike a bad input."""


def check_restitution(restitution: float) -> float:
    """`restitution` as a float in [0, 1]; ImpactValueError naming the bad value otherwise."""
    c_r = float(restitution)
    if not (0.0 <= c_r <= 1.0):
        raise ImpactValueError(f"restitution must be in [0, 1], got {float(restitution):g}")
    return c_r


def normal_impulse(W: np.ndarray, normal: np.ndarray, v_minus: np.ndarray,
                   restitution: float) -> np.ndarray:
    """Normal impulse iota = iota_n n, iota_n = -(1 + c_r) v_n^- / (n^T W n) (eq. 12).

    W is a 3 x 3 inverse inertia matrix (W_gm or W_crb), `normal` the contact
    normal (normalised here; a zero normal raises ImpactValueError), v_minus the
    pre-impact contact-point velocity, all in the same coordinates.
    Raises SeparatingVelocityError when n . v_minus >= 0.
    """
    W = as_matrix(W, (3, 3), "W")
    n = unit_vector(normal, "normal")
    v_minus = as_vector(v_minus, 3, "v_minus")
    return normal_impulse_unchecked(W, n, v_minus, check_restitution(restitution))


def normal_impulse_unchecked(W: np.ndarray, n: np.ndarray, v_minus: np.ndarray,
                             restitution: float) -> np.ndarray:
    """normal_impulse (eq. 12) in plain floats, without input validation: W
    (3x3) and v_minus (3,) finite arrays, n a unit (3,) array, restitution in
    [0, 1]. Raises SeparatingVelocityError when n . v_minus >= 0, ImpactValueError
    when n^T W n <= 0 or the impulse overflows."""
    n_x, n_y, n_z = n.tolist()
    v_x, v_y, v_z = v_minus.tolist()
    v_n = n_x * v_x + n_y * v_y + n_z * v_z
    if v_n >= 0.0:
        raise SeparatingVelocityError(
            f"the tool is separating from the wall (n . v_minus = {v_n:.6g} >= 0): "
            "there is no impact")
    (w_xx, w_xy, w_xz), (w_yx, w_yy, w_yz), (w_zx, w_zy, w_zz) = W.tolist()
    n_W_n = (n_x * (w_xx * n_x + w_xy * n_y + w_xz * n_z)
             + n_y * (w_yx * n_x + w_yy * n_y + w_yz * n_z)
             + n_z * (w_zx * n_x + w_zy * n_y + w_zz * n_z))
    if not n_W_n > 0.0:
        raise ImpactValueError(
            f"W is not positive definite along the normal: n^T W n = {n_W_n:.6g}")
    iota_n = -(1.0 + restitution) * v_n / n_W_n
    if not math.isfinite(iota_n):
        check_finite_result(iota_n, "the normal impulse", f"v_minus {v_minus.tolist()}")
    return iota_n * n


def classical_impulse(W_gm: np.ndarray, v_minus: np.ndarray, restitution: float) -> np.ndarray:
    """Classical impulse iota_c = (J M^-1 J^T)^-1 dv, dv = -(1 + c_r) v^- (eq. 5).

    `W_gm` is J M^-1 J^T (see inverse_inertia_gm). Returns the full 3-vector;
    the jump paper (Sec. VI) ignores its tangential part, for which see
    `normal_component`.
    """
    v_minus = as_vector(v_minus, 3, "v_minus")
    restitution = check_restitution(restitution)
    W_gm = check_symmetric(W_gm, "W_gm")
    if W_gm.shape != (3, 3):
        raise ValueError(f"W_gm must be a 3 x 3 matrix, got shape {W_gm.shape}")
    return classical_impulse_unchecked(W_gm, v_minus, restitution)


def classical_impulse_unchecked(W_gm: np.ndarray, v_minus: np.ndarray,
                                restitution: float) -> np.ndarray:
    """classical_impulse without input validation (W_gm symmetric 3x3,
    v_minus (3,) finite, restitution in [0, 1]), by a plain-float Cholesky
    solve; ImpactValueError when W_gm is not positive definite or iota_c overflows."""
    impulse = cholesky_solve_3x3(W_gm, -(1.0 + restitution) * v_minus, "W_gm")
    if not np.isfinite(impulse).all():
        check_finite_result(impulse, "the classical impulse", f"v_minus {v_minus.tolist()}")
    return impulse


def normal_component(iota: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The normal part (n . iota) n of an impulse, n normalised (jump paper Sec. VI)."""
    iota = as_vector(iota, 3, "iota")
    n = unit_vector(normal, "normal")
    return float(n @ iota) * n
