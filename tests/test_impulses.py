"""Impulses of the jump paper: normal impulse (eq. 12) and classical impulse (eq. 5)."""

import numpy as np
import pytest

from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.impulses import (
    SeparatingVelocityError, classical_impulse, normal_component, normal_impulse)


def spd_matrix(seed):
    A = np.random.default_rng(seed).standard_normal((3, 3))
    return A @ A.T + 0.1 * np.eye(3)


def test_normal_impulse_hand_value():
    W = np.diag([1.0, 2.0, 4.0])
    iota = normal_impulse(W, [0.0, 0.0, 1.0], [0.3, -0.1, -0.5], 0.2)
    # iota_n = -(1 + 0.2) (-0.5) / 4 = 0.15, along +z.
    np.testing.assert_allclose(iota, [0.0, 0.0, 0.15], atol=1e-15)


@pytest.mark.parametrize("seed", range(4))
def test_normal_impulse_points_along_normal_and_obeys_restitution(seed):
    rng = np.random.default_rng(seed)
    W = spd_matrix(seed)
    n = rng.standard_normal(3)
    n /= np.linalg.norm(n)
    v_minus = rng.standard_normal(3)
    v_minus -= (n @ v_minus + 0.3) * n  # n . v_minus = -0.3: approaching
    c_r = 0.4
    iota = normal_impulse(W, n, v_minus, c_r)
    assert n @ iota > 0.0
    np.testing.assert_allclose(np.cross(iota, n), 0.0, atol=1e-14)
    # Newton's restitution law along n: v_n^+ = v_n^- + n^T W iota = -c_r v_n^-.
    assert n @ (v_minus + W @ iota) == pytest.approx(-c_r * (n @ v_minus), rel=1e-12)


def test_normal_impulse_is_linear_in_normal_velocity_and_one_plus_restitution():
    W, n, v = spd_matrix(10), np.array([0.0, 0.0, 1.0]), np.array([0.1, 0.2, -0.3])
    base = normal_impulse(W, n, v, 0.0)
    np.testing.assert_allclose(normal_impulse(W, n, 2.0 * v, 0.0), 2.0 * base, rtol=1e-14)
    np.testing.assert_allclose(normal_impulse(W, n, v, 1.0), 2.0 * base, rtol=1e-14)


@pytest.mark.parametrize("v_minus", [[0.0, 0.0, 0.2], [0.5, 0.0, 0.0], [0.0, 0.0, 0.0]])
def test_separating_or_grazing_velocity_raises(v_minus):
    with pytest.raises(SeparatingVelocityError, match="separating.*no impact"):
        normal_impulse(np.eye(3), [0.0, 0.0, 1.0], v_minus, 0.5)
    assert issubclass(SeparatingVelocityError, ImpactValueError)  # reported, and
    assert not issubclass(SeparatingVelocityError, ValueError)  # no code bug's class


def test_zero_normal_raises():
    with pytest.raises(ImpactValueError, match="zero"):
        normal_impulse(np.eye(3), [0.0, 0.0, 0.0], [0.0, 0.0, -1.0], 0.5)


def test_non_unit_normal_is_normalised():
    W, v = spd_matrix(11), np.array([0.2, -0.1, -0.4])
    n = np.array([0.1, 0.2, 0.9])
    np.testing.assert_allclose(normal_impulse(W, 7.5 * n, v, 0.3),
                               normal_impulse(W, n / np.linalg.norm(n), v, 0.3), rtol=1e-14)


@pytest.mark.parametrize("restitution", [-0.1, 1.01, np.nan])
def test_restitution_outside_unit_interval_raises(restitution):
    with pytest.raises(ImpactValueError, match="restitution"):
        normal_impulse(np.eye(3), [0.0, 0.0, 1.0], [0.0, 0.0, -1.0], restitution)
    with pytest.raises(ImpactValueError, match="restitution"):
        classical_impulse(np.eye(3), [0.0, 0.0, -1.0], restitution)


def test_normal_impulse_rejects_w_without_positive_normal_inertia():
    W = np.diag([1.0, 1.0, 0.0])
    with pytest.raises(ImpactValueError, match="n\\^T W n"):
        normal_impulse(W, [0.0, 0.0, 1.0], [0.0, 0.0, -1.0], 0.0)
    with pytest.raises(ValueError, match="W must be a 3 x 3"):
        normal_impulse(np.eye(2), [0.0, 0.0, 1.0], [0.0, 0.0, -1.0], 0.0)


@pytest.mark.parametrize("seed", range(3))
def test_classical_impulse_produces_the_velocity_jump(seed):
    W_gm = spd_matrix(20 + seed)
    v_minus = np.random.default_rng(seed).standard_normal(3)
    c_r = 0.25
    iota_c = classical_impulse(W_gm, v_minus, c_r)
    np.testing.assert_allclose(W_gm @ iota_c, -(1.0 + c_r) * v_minus, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(classical_impulse(W_gm, v_minus, 1.0),
                               2.0 * classical_impulse(W_gm, v_minus, 0.0), rtol=1e-14)


def test_classical_impulse_has_tangential_part_that_normal_component_drops():
    W_gm = spd_matrix(30)
    n = np.array([0.0, 0.6, 0.8])
    iota_c = classical_impulse(W_gm, -0.18 * n, 0.0)
    assert np.linalg.norm(iota_c - (n @ iota_c) * n) > 1e-3  # eq. 8: tangential part
    iota_n = normal_component(iota_c, 10.0 * n)
    np.testing.assert_allclose(iota_n, (n @ iota_c) * n, rtol=1e-14)
    np.testing.assert_allclose(np.cross(iota_n, n), 0.0, atol=1e-15)
    assert (iota_c - iota_n) @ n == pytest.approx(0.0, abs=1e-14)
    with pytest.raises(ImpactValueError, match="zero"):
        normal_component(iota_c, np.zeros(3))


def test_huge_normal_is_normalised_without_overflow():
    W, v = spd_matrix(12), np.array([0.2, -0.1, -0.4])
    n = np.array([0.1, 0.2, 0.9])
    np.testing.assert_allclose(normal_impulse(W, 1e300 * n, v, 0.3),
                               normal_impulse(W, n, v, 0.3), rtol=1e-14)


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning")
def test_overflowing_impulses_raise_naming_v_minus():
    v_minus = [0.0, 0.0, -1e308]
    with pytest.raises(ImpactValueError, match=r"normal impulse: not finite.*v_minus"):
        normal_impulse(0.5 * np.eye(3), [0.0, 0.0, 1.0], v_minus, 0.9)
    with pytest.raises(ImpactValueError, match=r"classical impulse: not finite.*v_minus"):
        classical_impulse(0.5 * np.eye(3), v_minus, 0.9)
