"""Predictions of the impact-induced joint velocity jump, jump paper Sec. III-A and IV.

* classical:   dq_c   = M^-1 J^T iota_c                      (eq. 6 / eq. 3)
* task space:  dq     = J^T (J J^T)^-1 W iota                 (eq. 17)
  with W = W_crb, iota = iota_crb  (eq. 21) or W = W_gm, iota = iota_gm (eq. 23).
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np

from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.impulses import (
    check_restitution, classical_impulse_unchecked, normal_impulse_unchecked)
from impact_drake.impact.inverse_inertia import (
    as_matrix, as_vector, check_finite_result, cholesky_solve, inverse_inertia_gm_factored)
from impact_drake.impact.linalg import symmetric_3x3_inverse, unit_vector


class SingularConfigurationError(ImpactValueError):
    """The contact Jacobian is (near) singular: J J^T cannot be solved reliably."""


def _raise_if_singular(JJt, max_condition):
    """cond(J J^T) from its eigenvalues (it is symmetric); raises
    SingularConfigurationError above max_condition, returns it otherwise."""
    eigenvalues = np.linalg.eigvalsh(JJt)
    condition = (float(eigenvalues[-1] / eigenvalues[0]) if eigenvalues[0] > 0
                 else float("inf"))
    if not condition <= max_condition:  # also catches inf / nan
        raise SingularConfigurationError(
            f"J is singular or near singular: cond(J J^T) = {condition:.3e} "
            f"> max_condition = {max_condition:.3e}")
    return condition


def contact_gram_inverse(J: np.ndarray, max_condition: float = 1e8) -> list:
    """(J J^T)^-1 (3x3, nested lists) of a 3-row contact Jacobian J, from its
    adjugate in plain floats. No input validation, for values a plant computed
    at every control tick; raises SingularConfigurationError when
    cond(J J^T) > max_condition. The bound cond(J J^T) <= tr^3 / (4 det)
    (lambda_max <= tr, lambda_min >= 4 det / tr^2) spares the eigenvalues
    unless it exceeds max_condition."""
    JJt = J @ J.T
    inverse, det = symmetric_3x3_inverse(JJt)
    trace = float(JJt[0, 0] + JJt[1, 1] + JJt[2, 2])
    if not (det > 0.0 and trace**3 <= 4.0 * det * max_condition):
        _raise_if_singular(JJt, max_condition)
    return inverse


def task_space_jump_map(J: np.ndarray, W: np.ndarray, max_condition: float = 1e8) -> np.ndarray:
    """J^T (J J^T)^-1 W, the impulse-to-joint-velocity map of eq. 17 (the QP
    paper's eq. 15). No input validation, for values a plant computed at every
    control tick; raises SingularConfigurationError when cond(J J^T) >
    max_condition. For the 3-row J of a contact point, (J J^T)^-1 is
    `contact_gram_inverse`."""
    if J.shape[0] != 3:
        JJt = J @ J.T
        _raise_if_singular(JJt, max_condition)
        return J.T @ np.linalg.solve(JJt, W)
    return J.T @ (np.array(contact_gram_inverse(J, max_condition)) @ W)


def predict_classical(M: np.ndarray, J: np.ndarray, impulse: np.ndarray) -> np.ndarray:
    """Classical joint velocity jump dq_c = M^-1 J^T iota (eq. 6 / eq. 3), by Cholesky."""
    M = as_matrix(M, (None, None), "M")
    J = as_matrix(J, (3, M.shape[0]), "J")
    impulse = as_vector(impulse, 3, "impulse")
    return cholesky_solve(M, J.T @ impulse, "M")


def predict_task_space(J: np.ndarray, W: np.ndarray, impulse: np.ndarray) -> np.ndarray:
    """Task-space joint velocity jump dq = J^T (J J^T)^-1 W iota (eq. 17).

    With W = W_crb this is eq. 21, with W = W_gm eq. 23. Raises
    SingularConfigurationError when J J^T is ill-conditioned.
    """
    J = as_matrix(J, (3, None), "J")
    W = as_matrix(W, (3, 3), "W")
    impulse = as_vector(impulse, 3, "impulse")
    return predict_task_space_unchecked(J, W, impulse)


def predict_task_space_unchecked(J: np.ndarray, W: np.ndarray, impulse: np.ndarray) -> np.ndarray:
    """predict_task_space without input validation (J 3 x n, W 3x3, impulse
    (3,), finite arrays a plant and the impulse computed), the 3x3 products in
    plain floats; SingularConfigurationError when J J^T is ill-conditioned."""
    return _task_space_jump(J, contact_gram_inverse(J), W, impulse)


def _read_only(array):
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class JumpPredictions:
    """The three joint-velocity-jump predictions of the jump paper, with their inputs.

    Arrays are read-only copies. impulse_classical is iota_c (eq. 5),
    impulse_gm / impulse_crb are eq. 12 with W_gm / W_crb; dq_classical is
    eq. 6, dq_gm eq. 23, dq_crb eq. 21.
    """

    W_gm: np.ndarray
    W_crb: np.ndarray
    impulse_classical: np.ndarray
    impulse_gm: np.ndarray
    impulse_crb: np.ndarray
    dq_classical: np.ndarray
    dq_gm: np.ndarray
    dq_crb: np.ndarray

    def __post_init__(self):
        for name in ("W_gm", "W_crb", "impulse_classical", "impulse_gm", "impulse_crb",
                     "dq_classical", "dq_gm", "dq_crb"):
            object.__setattr__(self, name, _read_only(getattr(self, name)))


def predict_jumps(M: np.ndarray, J: np.ndarray, W_crb: np.ndarray, normal: np.ndarray,
                  v_minus: np.ndarray, restitution: float,
                  measured_impulse: Optional[np.ndarray] = None) -> JumpPredictions:
    """All three joint-velocity-jump predictions of the jump paper (eqs. 6, 21, 23).

    M: nv x nv joint-space inertia; J: 3 x nv translational contact Jacobian;
    W_crb: the CRB inverse inertia (eq. 20); normal, v_minus: contact normal
    and pre-impact contact velocity, in the same coordinates as J's rows
    (that v_minus equals J qdot^- is the caller's job); restitution in [0, 1].

    Impulses: iota_gm and iota_crb are eq. 12 with W_gm (eq. 22) and W_crb.
    The classical prediction uses the full classical impulse iota_c of eq. 5,
    tangential part included, as the CLI's JSON reports it; the jump paper's
    Sec. VI ignores that tangential part, which a caller can reproduce with
    ``predict_classical(M, J, normal_component(p.impulse_classical, normal))``.

    With `measured_impulse` (Sec. VI-A), all three predictions use it instead
    of the calculated impulses, and every impulse_* field equals it; v_minus
    is then only validated, and a separating v_minus is not an error.

    Raises ImpactValueError for bad values, SingularConfigurationError for a
    singular J, SeparatingVelocityError when n . v_minus >= 0 and no
    measured impulse is given.
    """
    W_gm, L_inverse, X = inverse_inertia_gm_factored(M, J)  # M^-1 = L^-T L^-1, X = L^-1 J^T
    J = np.asarray(J, dtype=float)
    gram_inverse = contact_gram_inverse(J)  # SingularConfigurationError
    W_crb = as_matrix(W_crb, (3, 3), "W_crb")
    n = unit_vector(normal, "normal")
    v_minus = as_vector(v_minus, 3, "v_minus")
    c_r = check_restitution(restitution)
    if measured_impulse is None:
        impulse_classical = classical_impulse_unchecked(W_gm, v_minus, c_r)
        impulse_gm = normal_impulse_unchecked(W_gm, n, v_minus, c_r)
        impulse_crb = normal_impulse_unchecked(W_crb, n, v_minus, c_r)
    else:
        measured = as_vector(measured_impulse, 3, "measured_impulse")
        impulse_classical = impulse_gm = impulse_crb = measured
    predictions = JumpPredictions(
        W_gm=W_gm,
        W_crb=W_crb,
        impulse_classical=impulse_classical,
        impulse_gm=impulse_gm,
        impulse_crb=impulse_crb,
        dq_classical=L_inverse.T @ (X @ impulse_classical),  # M^-1 J^T iota, eq. 6
        dq_gm=_task_space_jump(J, gram_inverse, W_gm, impulse_gm),
        dq_crb=_task_space_jump(J, gram_inverse, W_crb, impulse_crb),
    )
    jumps = {"dq_classical": predictions.dq_classical, "dq_gm": predictions.dq_gm,
             "dq_crb": predictions.dq_crb}
    if not np.isfinite(np.concatenate(tuple(jumps.values()))).all():
        cause = ("measured_impulse" if measured_impulse is not None
                 else f"v_minus {v_minus.tolist()}")
        for name, dq in jumps.items():
            check_finite_result(dq, name, cause)
    return predictions


def _task_space_jump(J, gram_inverse, W, impulse):
    """J^T (J J^T)^-1 W iota (eq. 17) with (J J^T)^-1 = `gram_inverse` given,
    the 3x3 products in plain floats."""
    (w_00, w_01, w_02), (w_10, w_11, w_12), (w_20, w_21, w_22) = W.tolist()
    i_0, i_1, i_2 = impulse.tolist()
    u_0 = w_00 * i_0 + w_01 * i_1 + w_02 * i_2  # u = W iota, the contact velocity jump
    u_1 = w_10 * i_0 + w_11 * i_1 + w_12 * i_2
    u_2 = w_20 * i_0 + w_21 * i_1 + w_22 * i_2
    (g_00, g_01, g_02), (g_10, g_11, g_12), (g_20, g_21, g_22) = gram_inverse
    return J.T @ np.array((g_00 * u_0 + g_01 * u_1 + g_02 * u_2,
                           g_10 * u_0 + g_11 * u_1 + g_12 * u_2,
                           g_20 * u_0 + g_21 * u_1 + g_22 * u_2))
