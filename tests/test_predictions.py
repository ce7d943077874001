"""Joint velocity jump predictions: classical (eq. 6) and task space (eqs. 17, 21, 23)."""

import dataclasses

import numpy as np
import pytest

from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.impulses import SeparatingVelocityError
from impact_drake.impact.inverse_inertia import inverse_inertia_crb, inverse_inertia_gm
from impact_drake.impact.linalg import skew
from impact_drake.impact.predictions import (
    JumpPredictions, SingularConfigurationError, predict_classical, predict_jumps,
    predict_task_space, task_space_jump_map)

NORMAL = np.array([0.0, 0.0, 1.0])
V_MINUS = np.array([0.02, -0.05, -0.18])


def manipulator(seed, nv=7):
    """A random SPD mass matrix, full-rank 3 x nv Jacobian and SPD CRB inverse inertia."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((nv, nv))
    M = A @ A.T + 0.1 * np.eye(nv)
    J = rng.standard_normal((3, nv))
    B = rng.standard_normal((3, 3))
    W_crb = inverse_inertia_crb(rng.uniform(2.0, 10.0), rng.standard_normal(3),
                                B @ B.T + 0.05 * np.eye(3), rng.standard_normal(3))
    return M, J, W_crb


@pytest.mark.parametrize("seed", range(3))
def test_classical_prediction_meets_velocity_jump_and_momentum(seed):
    M, J, _ = manipulator(seed)
    c_r = 0.3
    p = predict_jumps(M, J, np.eye(3), NORMAL, V_MINUS, c_r)
    dv = -(1.0 + c_r) * V_MINUS
    np.testing.assert_allclose(J @ p.dq_classical, dv, rtol=1e-10, atol=1e-12)  # eq. 10
    np.testing.assert_allclose(M @ p.dq_classical, J.T @ p.impulse_classical,
                               rtol=1e-10, atol=1e-12)  # eq. 2


@pytest.mark.parametrize("seed", range(3))
def test_task_space_predictions_meet_eq_16(seed):
    M, J, W_crb = manipulator(seed)
    c_r = 0.1
    p = predict_jumps(M, J, W_crb, NORMAL, V_MINUS, c_r)
    np.testing.assert_allclose(J @ p.dq_gm, p.W_gm @ p.impulse_gm, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(J @ p.dq_crb, W_crb @ p.impulse_crb, rtol=1e-10, atol=1e-13)
    # The normal contact velocity obeys restitution: n . (v^- + J dq) = -c_r n . v^-.
    for dq in (p.dq_gm, p.dq_crb):
        assert NORMAL @ (V_MINUS + J @ dq) == pytest.approx(-c_r * (NORMAL @ V_MINUS), rel=1e-10)
    # Least squares (eq. 17) picks the minimum-norm solution: dq lies in the row space of J.
    null_space = np.linalg.svd(J)[2][3:]
    np.testing.assert_allclose(null_space @ p.dq_crb, 0.0, atol=1e-12)


def test_predict_task_space_and_classical_match_formulas():
    M, J, W_crb = manipulator(3)
    iota = np.array([0.1, -0.2, 1.1])
    np.testing.assert_allclose(predict_task_space(J, W_crb, iota),
                               J.T @ np.linalg.inv(J @ J.T) @ W_crb @ iota, rtol=1e-10)
    np.testing.assert_allclose(predict_classical(M, J, iota),
                               np.linalg.inv(M) @ J.T @ iota, rtol=1e-9)


def test_predictions_are_linear_in_normal_velocity_and_one_plus_restitution():
    M, J, W_crb = manipulator(4)
    base = predict_jumps(M, J, W_crb, NORMAL, V_MINUS, 0.0)
    doubled_v = predict_jumps(M, J, W_crb, NORMAL, 2.0 * V_MINUS, 0.0)
    elastic = predict_jumps(M, J, W_crb, NORMAL, V_MINUS, 1.0)
    for name in ("dq_classical", "dq_gm", "dq_crb", "impulse_classical", "impulse_gm",
                 "impulse_crb"):
        np.testing.assert_allclose(getattr(doubled_v, name), 2.0 * getattr(base, name),
                                   rtol=1e-12, err_msg=name)
        np.testing.assert_allclose(getattr(elastic, name), 2.0 * getattr(base, name),
                                   rtol=1e-12, err_msg=name)


def test_single_rigid_body_gm_and_crb_predictions_coincide():
    # A free body with generalized velocity [v_com; omega]: W_gm = W_crb exactly in theory.
    m, I = 2.0, np.array([[0.3, 0.02, 0.0], [0.02, 0.2, 0.01], [0.0, 0.01, 0.25]])
    com, r = np.array([0.1, 0.2, 0.3]), np.array([0.2, -0.1, 0.4])
    M = np.block([[m * np.eye(3), np.zeros((3, 3))], [np.zeros((3, 3)), I]])
    J = np.hstack([np.eye(3), -skew(r)])
    p = predict_jumps(M, J, inverse_inertia_crb(m, com, I, com + r), NORMAL, V_MINUS, 0.5)
    np.testing.assert_allclose(p.impulse_gm, p.impulse_crb, rtol=1e-12)
    np.testing.assert_allclose(p.dq_gm, p.dq_crb, rtol=1e-11, atol=1e-14)


def test_measured_impulse_replaces_calculated_impulses():
    M, J, W_crb = manipulator(5)
    measured = np.array([0.05, -0.02, 1.3])
    p = predict_jumps(M, J, W_crb, NORMAL, V_MINUS, 0.2, measured_impulse=measured)
    for impulse in (p.impulse_classical, p.impulse_gm, p.impulse_crb):
        np.testing.assert_array_equal(impulse, measured)
    np.testing.assert_allclose(p.dq_classical, predict_classical(M, J, measured), rtol=1e-14)
    np.testing.assert_allclose(p.dq_gm, predict_task_space(J, inverse_inertia_gm(M, J), measured),
                               rtol=1e-14)
    np.testing.assert_allclose(p.dq_crb, predict_task_space(J, W_crb, measured), rtol=1e-14)
    calculated = predict_jumps(M, J, W_crb, NORMAL, V_MINUS, 0.2)
    assert not np.allclose(calculated.dq_crb, p.dq_crb)
    # With a measured impulse the pre-impact velocity is not used to compute an impulse.
    separating = predict_jumps(M, J, W_crb, NORMAL, -V_MINUS, 0.2, measured_impulse=measured)
    np.testing.assert_allclose(separating.dq_crb, p.dq_crb, rtol=1e-14)
    with pytest.raises(ValueError, match="measured_impulse"):
        predict_jumps(M, J, W_crb, NORMAL, V_MINUS, 0.2, measured_impulse=[1.0, 2.0])


def test_predict_jumps_rejects_separating_velocity_and_bad_inputs():
    M, J, W_crb = manipulator(6)
    with pytest.raises(SeparatingVelocityError):
        predict_jumps(M, J, W_crb, NORMAL, -V_MINUS, 0.2)
    with pytest.raises(ImpactValueError, match="zero"):
        predict_jumps(M, J, W_crb, np.zeros(3), V_MINUS, 0.2)
    with pytest.raises(ImpactValueError, match="restitution"):
        predict_jumps(M, J, W_crb, NORMAL, V_MINUS, 2.0)
    with pytest.raises(ValueError, match="W_crb"):
        predict_jumps(M, J, np.eye(2), NORMAL, V_MINUS, 0.2)


def test_jump_predictions_is_frozen_and_read_only():
    M, J, W_crb = manipulator(7)
    p = predict_jumps(M, J, W_crb, NORMAL, V_MINUS, 0.0)
    assert isinstance(p, JumpPredictions)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.dq_crb = np.zeros(7)
    with pytest.raises(ValueError):
        p.dq_crb[0] = 1.0


def test_parallel_jacobian_rows_are_singular():
    M, J, W_crb = manipulator(8)
    J_singular = J.copy()
    J_singular[2] = -2.0 * J_singular[0]
    with pytest.raises(SingularConfigurationError, match="singular") as info:
        predict_task_space(J_singular, W_crb, [0.0, 0.0, 1.0])
    assert "cond(J J^T)" in str(info.value)
    with pytest.raises(SingularConfigurationError, match="singular"):
        predict_jumps(M, J_singular, W_crb, NORMAL, V_MINUS, 0.0)
    assert issubclass(SingularConfigurationError, ImpactValueError)
    assert not issubclass(SingularConfigurationError, ValueError)


def test_the_jump_map_honours_its_condition_threshold():
    """cond(J J^T) = 100 here: refused above max_condition 50, accepted at 1e8."""
    J = np.diag([1.0, 2.0, 10.0]) @ np.eye(3, 7)
    np.testing.assert_allclose(task_space_jump_map(J, np.eye(3)), np.linalg.pinv(J),
                               rtol=1e-12, atol=1e-15)
    with pytest.raises(SingularConfigurationError, match="1.000e\\+02"):
        task_space_jump_map(J, np.eye(3), max_condition=50.0)


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning")
def test_overflowing_predictions_raise_instead_of_returning_nan():
    M, J, W_crb = manipulator(9)
    with pytest.raises(ImpactValueError, match="not finite.*v_minus"):
        predict_jumps(M, J, W_crb, NORMAL, [0.0, 0.0, -1e308], 0.5)
    with pytest.raises(ImpactValueError, match="dq_.*: not finite.*measured_impulse"):
        predict_jumps(M, 1e-3 * J, W_crb, NORMAL, V_MINUS, 0.5,
                      measured_impulse=[0.0, 0.0, 1e308])
