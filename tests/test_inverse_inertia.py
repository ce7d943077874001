"""Inverse inertia matrices W_gm (eq. 22) and W_crb (eq. 20) of the jump paper."""

import numpy as np
import pytest

from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.inverse_inertia import (
    inverse_inertia_crb, inverse_inertia_gm, rigid_body_inverse_inertia)
from impact_drake.impact.linalg import skew


def random_rotation(rng):
    Q, R = np.linalg.qr(rng.standard_normal((3, 3)))
    Q = Q @ np.diag(np.sign(np.diag(R)))
    return Q if np.linalg.det(Q) > 0 else -Q


def body_inertia():
    """A non-diagonal, physically valid rotational inertia about the COM (kg m^2)."""
    return np.array([[0.30, 0.02, -0.01],
                     [0.02, 0.20, 0.03],
                     [-0.01, 0.03, 0.25]])


def assert_close_rel(actual, expected, rtol=1e-12):
    scale = np.max(np.abs(expected))
    np.testing.assert_allclose(actual, expected, rtol=0, atol=rtol * scale)


def test_rigid_body_inverse_inertia_matches_impulse_response():
    # Independent derivation: impulse iota at r from the COM gives
    # dv_com = iota / m, domega = I^-1 (r x iota), dv_p = dv_com + domega x r.
    rng = np.random.default_rng(0)
    m, I, r = 2.5, body_inertia(), rng.standard_normal(3)
    W = rigid_body_inverse_inertia(m, I, r)
    for iota in rng.standard_normal((5, 3)):
        domega = np.linalg.solve(I, np.cross(r, iota))
        dv_p = iota / m + np.cross(domega, r)
        assert_close_rel(W @ iota, dv_p)


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("origin_at_com", [True, False])
def test_free_body_gm_equals_crb_equals_rigid_body(seed, origin_at_com):
    # Generalized velocity [v_o; omega] in world coordinates, of a body origin o
    # with the COM at o + s: v_com = v_o - s^ omega, so the kinetic energy gives
    # M = [[m 1, -m s^], [m s^, I_c - m s^ s^]]. With s = 0 (origin at the COM)
    # M = blkdiag(m 1, I_c); otherwise M couples translation and rotation.
    # The contact point o + r_o has velocity v_o + omega x r_o = [1, -r_o^] xi.
    rng = np.random.default_rng(seed)
    R = random_rotation(rng)
    m = 3.7
    I_c = R @ body_inertia() @ R.T
    s = np.zeros(3) if origin_at_com else 0.3 * rng.standard_normal(3)
    r_o = 0.5 * rng.standard_normal(3)
    S = skew(s)
    M = np.block([[m * np.eye(3), -m * S], [m * S, I_c - m * S @ S]])
    J = np.hstack([np.eye(3), -skew(r_o)])
    origin = rng.standard_normal(3)
    reference = rigid_body_inverse_inertia(m, I_c, r_o - s)
    assert_close_rel(inverse_inertia_gm(M, J), reference)
    assert_close_rel(inverse_inertia_crb(m, origin + s, I_c, origin + r_o), reference)


def test_gm_matches_explicit_formula_for_random_manipulator():
    rng = np.random.default_rng(7)
    A = rng.standard_normal((7, 7))
    M = A @ A.T + 0.5 * np.eye(7)
    J = rng.standard_normal((3, 7))
    assert_close_rel(inverse_inertia_gm(M, J), J @ np.linalg.inv(M) @ J.T, rtol=1e-10)


@pytest.mark.parametrize("seed", range(5))
def test_gm_and_crb_are_symmetric_positive_definite(seed):
    rng = np.random.default_rng(100 + seed)
    A = rng.standard_normal((7, 7))
    M = A @ A.T + 1e-2 * np.eye(7)
    J = rng.standard_normal((3, 7))
    B = rng.standard_normal((3, 3))
    inertia = B @ B.T + 1e-3 * np.eye(3)
    W_gm = inverse_inertia_gm(M, J)
    W_crb = inverse_inertia_crb(rng.uniform(0.5, 20.0), rng.standard_normal(3),
                                inertia, rng.standard_normal(3))
    for W in (W_gm, W_crb):
        np.testing.assert_array_equal(W, W.T)
        assert np.linalg.eigvalsh(W)[0] > 0.0


def test_crb_at_com_is_inverse_mass_and_depends_only_on_offset():
    m, I = 4.0, body_inertia()
    com = np.array([0.1, -0.2, 0.5])
    np.testing.assert_allclose(inverse_inertia_crb(m, com, I, com), np.eye(3) / m, atol=1e-15)
    p = np.array([0.4, 0.1, 0.2])
    shift = np.array([3.0, -1.0, 2.0])
    np.testing.assert_allclose(inverse_inertia_crb(m, com, I, p),
                               inverse_inertia_crb(m, com + shift, I, p + shift), atol=1e-14)
    # Off the COM, the rotational term adds inverse inertia except along p_cp.
    W = inverse_inertia_crb(m, com, I, p)
    offset = p - com
    u = offset / np.linalg.norm(offset)
    assert u @ W @ u == pytest.approx(1.0 / m, rel=1e-12)
    assert np.linalg.eigvalsh(W - np.eye(3) / m)[-1] > 1e-3


def test_gm_rejects_bad_mass_matrix_and_jacobian():
    M = np.diag([1.0, 2.0, 3.0, 4.0])
    J = np.ones((3, 4)) + np.eye(3, 4)
    with pytest.raises(ImpactValueError, match="M is not positive definite"):
        inverse_inertia_gm(np.diag([1.0, -2.0, 3.0, 4.0]), J)
    asymmetric = M.copy()
    asymmetric[0, 1] = 0.5
    with pytest.raises(ImpactValueError, match="M is not symmetric"):
        inverse_inertia_gm(asymmetric, J)
    with pytest.raises(ValueError, match="M must be square"):
        inverse_inertia_gm(np.ones((4, 3)), J)
    with pytest.raises(ValueError, match="J must be a 3 x 4 matrix"):
        inverse_inertia_gm(M, np.ones((3, 5)))
    bad = J.copy()
    bad[1, 2] = np.nan
    with pytest.raises(ImpactValueError, match="J has non-finite"):
        inverse_inertia_gm(M, bad)


def test_crb_rejects_bad_mass_inertia_and_points():
    I = body_inertia()
    with pytest.raises(ImpactValueError, match="mass"):
        inverse_inertia_crb(0.0, np.zeros(3), I, np.ones(3))
    with pytest.raises(ImpactValueError, match="mass"):
        inverse_inertia_crb(np.nan, np.zeros(3), I, np.ones(3))
    with pytest.raises(ImpactValueError, match="not positive definite"):
        inverse_inertia_crb(1.0, np.zeros(3), -I, np.ones(3))
    with pytest.raises(ValueError, match="com_W"):
        inverse_inertia_crb(1.0, np.zeros(2), I, np.ones(3))
    with pytest.raises(ImpactValueError, match="contact_point_W"):
        inverse_inertia_crb(1.0, np.zeros(3), I, [1.0, np.inf, 0.0])
