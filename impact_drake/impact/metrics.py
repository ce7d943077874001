"""Error measures and scalar indicators of the jump paper (eqs. 9, 25, 26, 27)."""

import numpy as np

from impact_drake.impact.inverse_inertia import as_matrix, as_vector, cholesky_solve
from impact_drake.impact.linalg import tangent_basis, unit_vector


def absolute_prediction_error(dq_predicted: np.ndarray, dq_measured: np.ndarray) -> np.ndarray:
    """Absolute prediction error e = dq* - dq° (jump paper eq. 25), a D-vector."""
    dq_predicted = np.asarray(dq_predicted, dtype=float)
    if dq_predicted.ndim != 1 or dq_predicted.size == 0:
        raise ValueError(f"dq_predicted must be a non-empty vector, got shape {dq_predicted.shape}")
    size = dq_predicted.shape[0]
    dq_predicted = as_vector(dq_predicted, size, "dq_predicted")
    dq_measured = as_vector(dq_measured, size, "dq_measured")
    return dq_predicted - dq_measured


def average_prediction_error(dq_predicted: np.ndarray, dq_measured: np.ndarray) -> float:
    """Average prediction error 1/D sum_i |dq*_i - dq°_i| (jump paper eq. 26)."""
    return float(np.mean(np.abs(absolute_prediction_error(dq_predicted, dq_measured))))


def condition_number(M: np.ndarray) -> float:
    """2-norm condition number of a square matrix, e.g. the JSIM (jump paper eq. 9)."""
    M = as_matrix(M, (None, None), "M")
    if M.shape[0] != M.shape[1]:
        raise ValueError(f"M must be square, got shape {M.shape}")
    return float(np.linalg.cond(M, 2))


def stick_coefficient(W: np.ndarray, normal: np.ndarray) -> float:
    """Stick coefficient mu_bar = ||W_tt^-1 W_tn|| (jump paper eq. 27, Stronge eq. 4.12).

    W (3 x 3, symmetric positive definite) is rotated into the contact frame
    R = [t1 t2 n] whose third axis is the normal: W_p = R^T W R; W_tt is its
    upper-left 2 x 2 block and W_tn its upper-right 2 x 1 column. The result
    does not depend on the choice of the tangent basis (t1, t2).
    """
    W = as_matrix(W, (3, 3), "W")
    n = unit_vector(normal, "normal")
    t1, t2 = tangent_basis(n)
    R = np.column_stack([t1, t2, n])
    W_p = R.T @ W @ R
    return float(np.linalg.norm(cholesky_solve(W_p[:2, :2], W_p[:2, 2], "W_tt")))
