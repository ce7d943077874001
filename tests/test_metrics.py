"""Metrics of the jump paper: prediction errors (eqs. 25, 26), condition number (eq. 9)
and the stick coefficient (eq. 27, Stronge eq. 4.12)."""

import numpy as np
import pytest

from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.inverse_inertia import inverse_inertia_crb
from impact_drake.impact.linalg import skew
from impact_drake.impact.metrics import (
    absolute_prediction_error, average_prediction_error, condition_number, stick_coefficient)


def rotation_about(axis, angle):
    """Rodrigues rotation matrix."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = skew(k)
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * K @ K


def crb_w():
    inertia = np.array([[0.3, 0.05, -0.02], [0.05, 0.2, 0.04], [-0.02, 0.04, 0.25]])
    return inverse_inertia_crb(5.0, [0.0, 0.0, 0.4], inertia, [0.3, 0.2, 0.9])


def test_prediction_errors_hand_values():
    predicted = np.array([0.1, -0.2, 0.3, 0.0])
    measured = np.array([0.0, 0.1, 0.3, -0.4])
    np.testing.assert_allclose(absolute_prediction_error(predicted, measured),
                               [0.1, -0.3, 0.0, 0.4], atol=1e-15)
    assert average_prediction_error(predicted, measured) == pytest.approx(0.8 / 4)
    assert average_prediction_error(measured, measured) == 0.0


def test_prediction_errors_reject_bad_shapes_and_values():
    with pytest.raises(ValueError, match="dq_measured"):
        absolute_prediction_error(np.zeros(7), np.zeros(6))
    with pytest.raises(ValueError, match="dq_predicted"):
        average_prediction_error(np.zeros((7, 1)), np.zeros(7))
    with pytest.raises(ImpactValueError, match="dq_predicted"):
        average_prediction_error([np.nan, 0.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="dq_predicted"):
        average_prediction_error([], [])


def test_condition_number():
    assert condition_number(np.diag([1.0, 10.0, 100.0])) == pytest.approx(100.0)
    Q = rotation_about([1.0, 2.0, 3.0], 0.7)
    assert condition_number(Q @ np.diag([2.0, 5.0, 40.0]) @ Q.T) == pytest.approx(20.0)
    with pytest.raises(ValueError, match="square"):
        condition_number(np.ones((3, 4)))


def test_stick_coefficient_hand_values():
    # n = z: W_tt = [[2, 1], [1, 3]], W_tn = [1, 2]; W_tt^-1 W_tn = [0.2, 0.6].
    W = np.array([[2.0, 1.0, 1.0], [1.0, 3.0, 2.0], [1.0, 2.0, 6.0]])
    assert stick_coefficient(W, [0.0, 0.0, 1.0]) == pytest.approx(np.sqrt(0.4), rel=1e-12)
    # Coupling along one tangent only: mu_bar = |b| / a.
    a, b = 4.0, -0.6
    W = np.array([[a, 0.0, b], [0.0, 1.0, 0.0], [b, 0.0, 2.0]])
    assert stick_coefficient(W, [0.0, 0.0, 1.0]) == pytest.approx(abs(b) / a, rel=1e-12)
    # Normal along x: the tangent block is rows/columns (y, z).
    assert stick_coefficient(W, [1.0, 0.0, 0.0]) == pytest.approx(abs(b) / 2.0, rel=1e-12)


def test_stick_coefficient_is_zero_without_normal_tangent_coupling():
    assert stick_coefficient(np.diag([1.0, 2.0, 3.0]), [0.0, 0.0, 1.0]) == 0.0
    # Normal along an eigenvector of W: W_tn = 0 in any tangent basis.
    Q = rotation_about([0.3, -1.0, 0.5], 1.1)
    W = Q @ np.diag([0.5, 2.0, 7.0]) @ Q.T
    assert stick_coefficient(W, Q[:, 1]) == pytest.approx(0.0, abs=1e-14)
    assert stick_coefficient(crb_w(), [0.3, 0.2, 0.5]) == pytest.approx(0.0, abs=1e-14)


@pytest.mark.parametrize("angle", [0.3, 1.2, 2.5, -2.0])
def test_stick_coefficient_does_not_depend_on_tangent_basis(angle):
    W, n = crb_w(), np.array([0.2, -0.3, 0.9])
    n /= np.linalg.norm(n)
    reference = stick_coefficient(W, n)
    assert reference > 1e-3
    # Turning W about n is the same as turning the tangent basis in the plane.
    Rn = rotation_about(n, angle)
    assert stick_coefficient(Rn @ W @ Rn.T, n) == pytest.approx(reference, rel=1e-12)
    # Mirroring in a plane containing n flips the basis handedness.
    t = np.cross(n, [1.0, 0.0, 0.0])
    t /= np.linalg.norm(t)
    P = np.eye(3) - 2.0 * np.outer(t, t)
    assert stick_coefficient(P @ W @ P, n) == pytest.approx(reference, rel=1e-12)
    # Rotating the whole problem changes tangent_basis(n) relative to W.
    Q = rotation_about([1.0, 0.5, -0.2], angle)
    assert stick_coefficient(Q @ W @ Q.T, Q @ n) == pytest.approx(reference, rel=1e-12)


def test_stick_coefficient_normalises_normal_and_rejects_bad_input():
    W, n = crb_w(), np.array([0.0, 0.6, 0.8])
    assert stick_coefficient(W, 5.0 * n) == pytest.approx(stick_coefficient(W, n), rel=1e-14)
    with pytest.raises(ImpactValueError, match="zero"):
        stick_coefficient(W, np.zeros(3))
    with pytest.raises(ImpactValueError, match="W_tt is not positive definite"):
        stick_coefficient(np.diag([0.0, 1.0, 1.0]), [0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="W must be a 3 x 3"):
        stick_coefficient(np.eye(4), [0.0, 0.0, 1.0])
