"""Tests for impact_drake.impact.polyhedron (QP paper Sec. 4.1-4.5)."""

import numpy as np
import pytest
from scipy.optimize import linprog

from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.impulses import SeparatingVelocityError
from impact_drake.impact.linalg import tangent_basis
from impact_drake.impact.polyhedron import ImpulsePolyhedron, friction_cone_generators
from impact_drake.impact.projections import (
    PolyhedronProjections, bounds, impulse_to_joint_velocity, project_polyhedron)

# A realistic, non-isotropic W_crb with off-diagonal coupling, and a tilted wall.
W_COUPLED = np.array([[0.6, 0.1, 0.05],
                      [0.1, 0.4, -0.08],
                      [0.05, -0.08, 0.9]])
NORMAL_TILTED = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
V_MINUS = np.array([0.04, 0.05, -0.4])  # n . v = -0.38..., approaching
MU = 0.279                             # QP paper Sec. 6.1.1, configuration one
RESTITUTION = (0.0, 0.3)
N_GEN = 8

J_PANDA_LIKE = np.array([[0.1, -0.5, 0.2, 0.3, -0.1, 0.05, 0.0],
                         [0.6, 0.1, -0.3, 0.1, 0.2, -0.05, 0.01],
                         [0.0, 0.4, 0.1, -0.5, 0.1, 0.1, 0.0]])
MASS = 17.5
COM_W = np.array([0.05, -0.02, 0.45])
CONTACT_W = np.array([0.55, 0.1, 0.3])


def make(approximation="outer", W=W_COUPLED, normal=NORMAL_TILTED,
         v_minus=V_MINUS, mu=MU, restitution=RESTITUTION, num_generators=N_GEN):
    return ImpulsePolyhedron.build(W, normal, v_minus, mu, restitution=restitution,
                                   num_generators=num_generators,
                                   approximation=approximation)


def coulomb_parts(poly, x):
    """(||tangential||, normal) parts of the rows of x."""
    x = np.atleast_2d(x)
    x_n = x @ poly.normal
    x_t = x - np.outer(x_n, poly.normal)
    return np.linalg.norm(x_t, axis=1), x_n


def in_cone_and_slab(poly, x, tol=1e-12):
    """V-representation membership, independent of A and b: between the two
    restitution planes, and a non-negative combination of n, k_i, k_{i+1} for
    some sector i (the polygonal cone is the union of those simplicial cones)."""
    c_lo, c_hi = poly.restitution
    normal_jump = (poly.W.T @ poly.normal) @ x
    if not (-(1 + c_lo) * poly.v_n <= normal_jump <= -(1 + c_hi) * poly.v_n):
        return False
    K = poly.generators
    for i in range(K.shape[1]):
        B = np.column_stack([poly.normal, K[:, i], K[:, (i + 1) % K.shape[1]]])
        if np.all(np.linalg.solve(B, x) >= -tol):
            return True
    return False


@pytest.fixture(params=["outer", "inner"])
def poly(request):
    return make(request.param)


# -- generators ---------------------------------------------------------------

@pytest.mark.parametrize("approximation, factor", [("outer", 1.0 / np.cos(np.pi / N_GEN)),
                                                   ("inner", 1.0)])
def test_generators_follow_eq_7(approximation, factor):
    t1, t2 = tangent_basis(NORMAL_TILTED)
    K = friction_cone_generators(NORMAL_TILTED, (t1, t2), MU, N_GEN, approximation)
    assert K.shape == (3, N_GEN)
    for i in range(N_GEN):
        th = 2 * np.pi * i / N_GEN
        expected = NORMAL_TILTED + MU * factor * (np.cos(th) * t1 + np.sin(th) * t2)
        np.testing.assert_allclose(K[:, i], expected, rtol=0, atol=1e-15)


def test_outer_polygon_circumscribes_and_inner_inscribes_the_cone():
    K_out = friction_cone_generators(NORMAL_TILTED, None, MU, N_GEN, "outer")
    K_in = friction_cone_generators(NORMAL_TILTED, None, MU, N_GEN, "inner")
    # Inner rays lie on the Coulomb cone; outer polygon edges touch it at midpoints.
    p_in = make("inner")
    t_in, n_in = coulomb_parts(p_in, K_in.T)
    np.testing.assert_allclose(t_in, MU * n_in, rtol=1e-13)
    mid = 0.5 * (K_out + np.roll(K_out, -1, axis=1))
    t_mid, n_mid = coulomb_parts(p_in, mid.T)
    np.testing.assert_allclose(t_mid, MU * n_mid, rtol=1e-13)


def test_default_approximation_is_outer():
    K_default = friction_cone_generators(NORMAL_TILTED, None, MU, N_GEN)
    K_out = friction_cone_generators(NORMAL_TILTED, None, MU, N_GEN, "outer")
    np.testing.assert_array_equal(K_default, K_out)
    assert ImpulsePolyhedron.build(W_COUPLED, NORMAL_TILTED, V_MINUS, MU).approximation == "outer"


# -- vertices -----------------------------------------------------------------

def test_fields(poly):
    assert poly.W.shape == (3, 3)
    np.testing.assert_allclose(np.linalg.norm(poly.normal), 1.0, rtol=1e-15)
    assert poly.tangents.shape == (2, 3)
    assert poly.v_n == pytest.approx(NORMAL_TILTED @ V_MINUS, rel=1e-15)
    assert poly.v_n < 0
    assert poly.friction == MU
    assert poly.restitution == RESTITUTION
    assert poly.num_generators == N_GEN
    assert poly.generators.shape == (3, N_GEN)
    assert poly.vertices.shape == (2 * N_GEN, 3)
    assert poly.vertex_coefficients.shape == (2 * N_GEN, 3)
    assert poly.A.shape == (N_GEN + 2, 3) and poly.b.shape == (N_GEN + 2,)
    with pytest.raises(ValueError):
        poly.vertices[0, 0] = 1.0  # read-only


def vertices_by_hand(speed, approximation):
    """The QP paper's 2N vertices written out (eqs. 7, 10-12), independent of
    the module: ray i of eq. 7, k_i = n + mu_eff (cos th_i t1 + sin th_i t2),
    meets the plane n.(v^- + W iota) = c |v_n^-| (c = c_lo for rows 0..N-1,
    c_hi for N..2N-1) at the iota of the 3x3 solve
    [n^T W; two vectors normal to k_i] iota = [(1 + c) |v_n^-|, 0, 0]."""
    t1, t2 = tangent_basis(NORMAL_TILTED)
    mu_eff = MU / np.cos(np.pi / N_GEN) if approximation == "outer" else MU
    vertices = []
    for c in RESTITUTION:
        for i in range(N_GEN):
            th = 2 * np.pi * i / N_GEN
            k = NORMAL_TILTED + mu_eff * (np.cos(th) * t1 + np.sin(th) * t2)
            across = np.linalg.svd(k[None, :])[2][1:]  # orthonormal complement of k
            rows = np.vstack([NORMAL_TILTED @ W_COUPLED, across])
            vertices.append(np.linalg.solve(rows, [(1 + c) * speed, 0.0, 0.0]))
    return np.array(vertices)


def test_vertices_are_the_rays_meeting_the_restitution_planes(poly):
    speed = -(NORMAL_TILTED @ V_MINUS)
    np.testing.assert_allclose(poly.vertices, vertices_by_hand(speed, poly.approximation),
                               rtol=1e-12, atol=1e-15)
    # Each impulse leaves the contact at v_n^+ = c |v_n^-| (eqs. 10-11).
    v_n_plus = (V_MINUS + poly.vertices @ W_COUPLED.T) @ NORMAL_TILTED
    np.testing.assert_allclose(v_n_plus, np.repeat(RESTITUTION, N_GEN) * speed, atol=1e-14)


def test_vertex_coefficients_are_the_vertices_at_unit_approach_speed(poly):
    np.testing.assert_allclose(poly.vertex_coefficients,
                               vertices_by_hand(1.0, poly.approximation),
                               rtol=1e-12, atol=1e-15)


def test_vertices_scale_with_approach_speed(poly):
    faster = make(poly.approximation, v_minus=2.5 * V_MINUS)
    np.testing.assert_allclose(faster.vertices,
                               vertices_by_hand(-2.5 * (NORMAL_TILTED @ V_MINUS),
                                                poly.approximation),
                               rtol=1e-12, atol=1e-15)
    # Only the normal component of v_minus matters.
    t1 = poly.tangents[0]
    sliding = make(poly.approximation, v_minus=V_MINUS + 0.7 * t1)
    np.testing.assert_allclose(sliding.vertices, poly.vertices, rtol=1e-12)


def test_impulses_push_the_robot_out_of_the_wall(poly):
    assert np.all(poly.vertices @ poly.normal > 0)


# -- H-representation ---------------------------------------------------------

def test_rows_of_A_are_unit_and_vertices_satisfy_them(poly):
    np.testing.assert_allclose(np.linalg.norm(poly.A, axis=1), 1.0, rtol=1e-15)
    slack = poly.A @ poly.vertices.T - poly.b[:, None]
    assert slack.max() <= 1e-14
    for v in poly.vertices:
        assert poly.contains(v)


def test_each_face_is_tight_on_its_vertices(poly):
    """Cone face i holds the four vertices of rays i and i+1; plane rows their ring."""
    slack = poly.A @ poly.vertices.T - poly.b[:, None]  # (N+2) x 2N
    for i in range(N_GEN):
        j = (i + 1) % N_GEN
        tight = [i, j, N_GEN + i, N_GEN + j]
        np.testing.assert_allclose(slack[i, tight], 0.0, atol=1e-14)
        others = np.setdiff1d(np.arange(2 * N_GEN), tight)
        assert np.all(slack[i, others] < -1e-6)
    np.testing.assert_allclose(slack[N_GEN, :N_GEN], 0.0, atol=1e-14)
    np.testing.assert_allclose(slack[N_GEN + 1, N_GEN:], 0.0, atol=1e-14)
    assert np.all(slack[N_GEN, N_GEN:] < -1e-6)
    assert np.all(slack[N_GEN + 1, :N_GEN] < -1e-6)


def test_random_convex_combinations_are_contained(poly):
    rng = np.random.default_rng(1)
    weights = rng.dirichlet(np.full(2 * N_GEN, 0.3), size=2000)
    for iota in weights @ poly.vertices:
        assert poly.contains(iota)
        assert np.all(poly.A @ iota <= poly.b + 1e-14)


def test_points_outside_are_not_contained(poly):
    rng = np.random.default_rng(2)
    centre = poly.vertices.mean(axis=0)
    assert poly.contains(centre)
    assert not poly.contains(np.zeros(3))  # the apex is before compression ends
    assert not poly.contains(-centre)
    # Scaled past the c_hi plane or short of the c_lo plane.
    for v in poly.vertices[N_GEN:]:
        assert not poly.contains(1.001 * v)
    for v in poly.vertices[:N_GEN]:
        assert not poly.contains(0.999 * v)
    # Rotated out of the cone: push a mid-slab point past each cone edge.
    mid_ring = 0.5 * (poly.vertices[:N_GEN] + poly.vertices[N_GEN:])
    for v in mid_ring:
        v_t = v - (v @ poly.normal) * poly.normal
        assert poly.contains(v - 1e-3 * v_t)
        assert not poly.contains(v + 1e-3 * v_t)
    # Random points: the H-representation agrees with a V-representation test.
    agree_inside = 0
    for _ in range(2000):
        x = centre + rng.normal(scale=0.2 * np.linalg.norm(centre), size=3)
        expected = in_cone_and_slab(poly, x)
        assert poly.contains(x) == expected
        agree_inside += expected
    assert 100 < agree_inside < 1900  # both cases exercised


def test_contains_tolerance_is_relative():
    poly = make()
    v = poly.vertices[N_GEN]  # on the c_hi plane
    w_unit = poly.A[N_GEN + 1]
    scale = max(np.linalg.norm(v), np.abs(poly.b).max())
    assert poly.contains(v + 0.5e-6 * scale * w_unit, tol=1e-6)
    assert not poly.contains(v + 2e-6 * scale * w_unit, tol=1e-6)
    # Same answers for a polyhedron a thousand times smaller.
    small = make(v_minus=V_MINUS * 1e-3)
    vs = small.vertices[N_GEN]
    scale_s = max(np.linalg.norm(vs), np.abs(small.b).max())
    assert small.contains(vs + 0.5e-6 * scale_s * w_unit, tol=1e-6)
    assert not small.contains(vs + 2e-6 * scale_s * w_unit, tol=1e-6)


def test_outer_contains_coulomb_feasible_impulses():
    poly = make("outer")
    rng = np.random.default_rng(3)
    t1, t2 = poly.tangents
    w = poly.W.T @ poly.normal
    c_lo, c_hi = poly.restitution
    lo, hi = -(1 + c_lo) * poly.v_n, -(1 + c_hi) * poly.v_n
    closest = -np.inf  # the largest signed distance A iota - b met, relative
    for _ in range(3000):
        # Direction inside the Coulomb cone, including its boundary.
        r = MU * np.sqrt(rng.uniform()) if rng.uniform() < 0.7 else MU
        th = rng.uniform(0, 2 * np.pi)
        d = poly.normal + r * (np.cos(th) * t1 + np.sin(th) * t2)
        target = rng.uniform(lo, hi) if rng.uniform() < 0.8 else rng.choice([lo, hi])
        iota = target / (w @ d) * d
        t_norm, n_part = coulomb_parts(poly, iota)
        assert t_norm[0] <= MU * n_part[0] * (1 + 1e-12)
        assert poly.contains(iota)
        closest = max(closest, np.max(poly.A @ iota - poly.b) / np.linalg.norm(iota))
    # The samples reach the boundary (the cone's edge touches the outer
    # polygon's faces, the restitution planes are sampled on), so the test
    # would see a polyhedron that is too small.
    assert -1e-3 < closest <= 1e-12


def test_inner_may_miss_coulomb_feasible_impulses_outer_does_not():
    inner, outer = make("inner"), make("outer")
    # A point on the Coulomb cone half-way between two inner rays.
    t1, t2 = inner.tangents
    th = np.pi / N_GEN
    d = inner.normal + MU * (np.cos(th) * t1 + np.sin(th) * t2)
    w = inner.W.T @ inner.normal
    iota = -(1 + 0.15) * inner.v_n / (w @ d) * d
    assert outer.contains(iota)
    assert not inner.contains(iota)


def test_inner_generators_and_vertices_are_in_the_coulomb_cone():
    poly = make("inner")
    for x in (poly.generators.T, poly.vertices):
        t_norm, n_part = coulomb_parts(poly, x)
        assert np.all(n_part > 0)
        assert np.all(t_norm <= MU * n_part * (1 + 1e-12))


def test_flat_polyhedron_when_restitution_bounds_coincide():
    poly = make(restitution=(0.2, 0.2))
    np.testing.assert_allclose(poly.vertices[:N_GEN], poly.vertices[N_GEN:], rtol=1e-15)
    assert poly.contains(poly.vertices.mean(axis=0))


def test_user_tangent_basis_rotates_generators():
    t1, t2 = tangent_basis(NORMAL_TILTED)
    c, s = np.cos(0.3), np.sin(0.3)
    rotated = (c * t1 + s * t2, -s * t1 + c * t2)
    poly = ImpulsePolyhedron.build(W_COUPLED, NORMAL_TILTED, V_MINUS, MU,
                                   tangent_basis=rotated)
    np.testing.assert_allclose(poly.tangents, np.vstack(rotated), rtol=0, atol=1e-15)
    for v in poly.vertices:
        assert poly.contains(v)
    with pytest.raises(ValueError, match="tangent_basis"):
        ImpulsePolyhedron.build(W_COUPLED, NORMAL_TILTED, V_MINUS, MU,
                                tangent_basis=(t1, t1))


def test_isotropic_wall_normal_along_z():
    """W = I/m, n = z: the vertices are known by hand."""
    m = 2.0
    poly = ImpulsePolyhedron.build(np.eye(3) / m, [0, 0, 3.0], [0.3, 0, -0.5], 0.5,
                                   restitution=(0.1, 0.4), num_generators=4,
                                   approximation="inner")
    # iota_n = m (1 + c) |v_n| on each ring; tangential radius mu iota_n.
    np.testing.assert_allclose(poly.vertices[:4, 2], m * 1.1 * 0.5, rtol=1e-15)
    np.testing.assert_allclose(poly.vertices[4:, 2], m * 1.4 * 0.5, rtol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(poly.vertices[:, :2], axis=1),
                               0.5 * poly.vertices[:, 2], rtol=1e-15)


# -- projections --------------------------------------------------------------

def test_projections_are_the_linear_maps_applied_to_the_vertices(poly):
    V = poly.vertices
    J = J_PANDA_LIKE
    a, dt = 3.0, 0.018
    np.testing.assert_allclose(poly.velocity_jump_vertices(), (W_COUPLED @ V.T).T, rtol=1e-14)
    np.testing.assert_allclose(poly.force_vertices(), a / dt * V, rtol=1e-14)
    np.testing.assert_allclose(poly.force_vertices(2.0, 0.01), 200.0 * V, rtol=1e-14)
    dq_map = J.T @ np.linalg.inv(J @ J.T) @ W_COUPLED
    np.testing.assert_allclose(poly.joint_velocity_jump_vertices(J), (dq_map @ V.T).T,
                               rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(poly.torque_vertices(J), (J.T @ (a / dt * V.T)).T,
                               rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(poly.com_velocity_vertices(MASS), V / MASS, rtol=1e-15)
    p_cp = CONTACT_W - COM_W
    np.testing.assert_allclose(poly.angular_momentum_vertices(CONTACT_W, COM_W),
                               np.cross(p_cp, V), rtol=1e-13, atol=1e-16)


def test_joint_velocity_jump_reproduces_the_contact_velocity_jump():
    """J dq = W iota: eq. 15 is the minimum-norm solution of J dq = W iota."""
    poly = make()
    dq = poly.joint_velocity_jump_vertices(J_PANDA_LIKE)
    np.testing.assert_allclose(dq @ J_PANDA_LIKE.T, poly.velocity_jump_vertices(),
                               rtol=1e-11, atol=1e-14)
    M = impulse_to_joint_velocity(J_PANDA_LIKE, W_COUPLED)
    assert M.shape == (7, 3)


def test_project_polyhedron_collects_all_six(poly):
    """Each field against its equation written out (eqs. 13-18), with a peak
    factor and duration other than the defaults so a swapped argument shows."""
    V, J, a, dt = poly.vertices, J_PANDA_LIKE, 2.5, 0.02
    proj = project_polyhedron(poly, J, MASS, COM_W, CONTACT_W,
                              peak_factor=a, impact_duration=dt)
    assert isinstance(proj, PolyhedronProjections)
    expected = {
        "velocity_jump_vertices": V @ W_COUPLED.T,
        "force_vertices": a / dt * V,
        "dq_vertices": V @ (J.T @ np.linalg.inv(J @ J.T) @ W_COUPLED).T,
        "torque_vertices": a / dt * V @ J,
        "com_velocity_vertices": V / MASS,
        "angular_momentum_vertices": np.cross(CONTACT_W - COM_W, V),
    }
    for name, value in expected.items():
        np.testing.assert_allclose(getattr(proj, name), value, rtol=1e-10, atol=1e-13,
                                   err_msg=name)
    d = proj.as_dict()
    assert set(d) == set(expected)
    assert np.shape(d["dq_vertices"]) == (2 * N_GEN, 7)
    assert isinstance(d["torque_vertices"][0][0], float)


def test_bounds_are_the_linear_programs_over_the_polyhedron():
    """A linear map's extremes over {A iota <= b} (solved here by an LP on
    the H-representation) are the per-component bounds of its vertex images."""
    poly = make()
    J_tau = J_PANDA_LIKE.T * 3.0 / 0.018
    lo, hi = bounds(poly.torque_vertices(J_PANDA_LIKE))
    scale = np.abs(J_tau).sum(axis=1) * np.abs(poly.vertices).max()
    for j, row in enumerate(J_tau):
        for sign, bound in ((1.0, lo[j]), (-1.0, hi[j])):
            lp = linprog(sign * row, A_ub=poly.A, b_ub=poly.b, bounds=[(None, None)] * 3,
                         method="highs")
            assert lp.status == 0
            assert sign * lp.fun == pytest.approx(bound, abs=1e-9 * scale[j])
    with pytest.raises(ValueError, match="vertices"):
        bounds(np.zeros((0, 3)))


# -- bad input ----------------------------------------------------------------

@pytest.mark.parametrize("mu", [0.0, -0.2, np.inf, np.nan])
def test_bad_friction(mu):
    with pytest.raises(ImpactValueError, match="mu"):
        make(mu=mu)
    with pytest.raises(ImpactValueError, match="mu"):
        friction_cone_generators(NORMAL_TILTED, None, mu, N_GEN)


@pytest.mark.parametrize("restitution, named", [((-0.1, 0.3), "-0.1"), ((0.0, 1.2), "1.2"),
                                                ((0.5, 0.2), "0.5"), ((0.3,), "0.3")])
def test_bad_restitution(restitution, named):
    with pytest.raises(ImpactValueError, match="restitution") as info:
        make(restitution=restitution)
    assert named in str(info.value)


@pytest.mark.parametrize("num_generators", [2, 0, -4, 8.0, True])
def test_bad_num_generators(num_generators):
    with pytest.raises(ImpactValueError, match=f"num_generators={num_generators!r}"):
        make(num_generators=num_generators)


def test_bad_approximation():
    with pytest.raises(ImpactValueError, match="'middle'"):
        make(approximation="middle")


@pytest.mark.parametrize("normal, v_minus", [(NORMAL_TILTED, -V_MINUS),  # separating
                                              ([0, 0, 1], [0.2, -0.1, 0.0]),  # grazing
                                              ([0, 0, 1], [0.0, 0.0, 0.0])])  # at rest
def test_separating_or_grazing_velocity(normal, v_minus):
    with pytest.raises(SeparatingVelocityError, match="v_n") as info:
        make(normal=normal, v_minus=v_minus)
    assert isinstance(info.value, ImpactValueError)


def test_zero_normal():
    with pytest.raises(ImpactValueError, match="normal"):
        make(normal=[0.0, 0.0, 0.0])
    with pytest.raises(ImpactValueError, match="normal"):
        friction_cone_generators([0.0, 0.0, 0.0], None, MU, N_GEN)


@pytest.mark.parametrize("W, error", [(np.eye(2), ValueError),  # a shape: a caller's bug
                                      (np.diag([1.0, 1.0, -0.1]), ImpactValueError),
                                      (np.array([[1.0, 0.5, 0], [0, 1, 0], [0, 0, 1]]),
                                       ImpactValueError),
                                      (np.diag([1.0, np.nan, 1.0]), ImpactValueError)])
def test_bad_W(W, error):
    with pytest.raises(error, match="W"):
        make(W=W)


def test_bad_v_minus_shape():
    with pytest.raises(ValueError, match="v_minus"):
        make(v_minus=[0.0, -1.0])


def test_unbounded_when_friction_beats_the_coupling():
    # Strong coupling between tangential impulse and normal velocity: for a
    # wide cone some ray k has n^T W k <= 0 and never reaches the planes.
    W = np.array([[1.0, 0.0, 0.9], [0.0, 1.0, 0.0], [0.9, 0.0, 1.0]])
    assert np.all(np.linalg.eigvalsh(W) > 0)
    make(W=W, normal=[0, 0, 1], v_minus=[0, 0, -1], mu=0.5)  # fine
    with pytest.raises(ImpactValueError, match="unbounded"):
        make(W=W, normal=[0, 0, 1], v_minus=[0, 0, -1], mu=1.5)


def test_projection_bad_inputs():
    poly = make()
    with pytest.raises(ImpactValueError, match="mass"):
        poly.com_velocity_vertices(0.0)
    with pytest.raises(ImpactValueError, match="impact_duration"):
        poly.force_vertices(3.0, 0.0)
    with pytest.raises(ImpactValueError, match="peak_factor"):
        poly.torque_vertices(J_PANDA_LIKE, -1.0)
    with pytest.raises(ValueError, match="J"):
        poly.joint_velocity_jump_vertices(J_PANDA_LIKE.T)
    singular = J_PANDA_LIKE.copy()
    singular[2] = singular[0]
    with pytest.raises(ImpactValueError, match="singular"):
        poly.joint_velocity_jump_vertices(singular)
    with pytest.raises(ValueError, match="com_W"):
        poly.angular_momentum_vertices(CONTACT_W, [0.0, 0.0])


def test_angular_momentum_map_is_the_cross_product_written_out():
    """Eq. 18: Delta L = (p - c) x iota, component by component."""
    poly = make()
    r = CONTACT_W - COM_W
    V = poly.vertices
    by_hand = np.column_stack([r[1] * V[:, 2] - r[2] * V[:, 1],
                               r[2] * V[:, 0] - r[0] * V[:, 2],
                               r[0] * V[:, 1] - r[1] * V[:, 0]])
    np.testing.assert_allclose(poly.angular_momentum_vertices(CONTACT_W, COM_W), by_hand,
                               rtol=1e-13, atol=1e-16)


@pytest.mark.parametrize("approximation", ["outer", "inner"])
def test_max_bounded_friction_is_where_the_polyhedron_stops_being_bounded(approximation):
    """Just below max_bounded_friction the polyhedron builds; just above, a ray
    misses the planes and ImpulsePolyhedron.build refuses (ImpactSetError), on
    a W whose off-diagonal coupling turns rays away from the normal."""
    from impact_drake.impact.impulses import ImpactSetError
    from impact_drake.impact.polyhedron import max_bounded_friction
    rng = np.random.default_rng(5)
    for _ in range(5):
        A = rng.normal(size=(3, 3))
        W = A @ A.T + 0.05 * np.eye(3)
        n = np.array([0.0, 0.0, 1.0])
        limit = max_bounded_friction(W, n, 8, approximation)
        assert np.isfinite(limit) and limit > 0
        ImpulsePolyhedron.build(W, n, -0.1 * n, limit * 0.999, (0.0, 0.3), 8, approximation)
        with pytest.raises(ImpactSetError, match="unbounded"):
            ImpulsePolyhedron.build(W, n, -0.1 * n, limit * 1.001, (0.0, 0.3), 8,
                                    approximation)
