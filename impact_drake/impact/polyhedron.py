"""The impulse polyhedron of the QP paper (Sec. 4.1, eqs. 6-12); its
projections onto the robot quantities the QP constrains (eqs. 13-18, 27) are
in projections.py.

Pure numpy. Everything is in world coordinates: `normal` points out of the
wall toward the robot, an approaching contact point has v_n^- = n.v^- < 0 and
the impulse on the robot has n.iota > 0 (the paper's contact frame F_p with
its z axis along n).

The polyhedron is the discretised friction cone {K_mu lambda, lambda >= 0}
(eq. 7) cut by the two planes of restitution (eqs. 10-11)

    c_lo |v_n^-| <= v_n^+ = v_n^- + n^T W iota <= c_hi |v_n^-|.

Its 2N vertices are where the N generator rays meet the two planes, so they
are found in closed form and are linear in the approach speed -v_n^- (the
property the QP uses to write the constraints linear in q_ddot, Sec. 5.3).
"""

import functools
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .errors import ImpactValueError
from .impulses import ImpactSetError, SeparatingVelocityError, check_restitution
from .inverse_inertia import (
    as_matrix, as_positive_scalar, as_vector, check_finite_result, cholesky_factor)
from .linalg import read_only, tangent_basis as _default_tangent_basis, unit_vector
from .projections import (
    DEFAULT_IMPACT_DURATION, DEFAULT_PEAK_FACTOR, impulse_to_angular_momentum,
    impulse_to_com_velocity, impulse_to_force, impulse_to_joint_velocity, impulse_to_torque,
    project_vertices)


#: Bounds on the coefficient of restitution used in the QP paper (Sec. 6.1.2).
DEFAULT_RESTITUTION = (0.0, 0.3)

APPROXIMATIONS = ("outer", "inner")


# --------------------------------------------------------------------------
# Validation helpers (the shared ones live in inverse_inertia and impulses)


def check_num_generators(value):
    """`value` as an int >= 3 (N_mu of eq. 7); ImpactValueError naming the bad value."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ImpactValueError(f"num_generators={value!r} must be an integer >= 3")
    if value < 3:
        raise ImpactValueError(f"num_generators={value!r} must be >= 3 "
                         "(fewer rays do not span a 3D cone)")
    return int(value)


def check_restitution_bounds(value):
    """(c_lo, c_hi) with 0 <= c_lo <= c_hi <= 1; ImpactValueError naming the bad value."""
    try:
        c_lo, c_hi = value
    except (TypeError, ValueError):  # not a pair: unpacking's own errors
        raise ImpactValueError(f"restitution={value!r} must be a pair (c_lo, c_hi)") from None
    c_lo, c_hi = check_restitution(c_lo), check_restitution(c_hi)
    if c_lo > c_hi:
        raise ImpactValueError(f"restitution c_lo={c_lo!r} exceeds c_hi={c_hi!r}")
    return c_lo, c_hi


def _tangents(n, tangents):
    """The (t1, t2) pair as a 2x3 array, checked orthonormal and normal to n."""
    if tangents is None:
        return np.vstack(_default_tangent_basis(n))
    T = as_matrix(np.vstack([np.asarray(t, dtype=float).reshape(-1)
                             for t in tangents]), (2, 3), "tangent_basis")
    frame = np.vstack([T, n])
    if not np.allclose(frame @ frame.T, np.eye(3), atol=1e-9):
        raise ValueError(f"tangent_basis {T.tolist()} is not two orthonormal "
                         f"vectors perpendicular to the normal {n.tolist()}")
    return T


def _frozen(a):
    return read_only(np.array(a, dtype=float))


# --------------------------------------------------------------------------
# Friction cone (eq. 7)


def friction_cone_generators(normal: np.ndarray, tangent_basis: Optional[tuple], mu: float,
                             num_generators: int,
                             approximation: str = "outer") -> np.ndarray:
    """The matrix K_mu (3 x N) of eq. 7: one ray direction per column.

    Column i is k_i = n + mu_eff (cos th_i t1 + sin th_i t2), th_i = 2 pi i / N,
    so every ray has unit normal component. `approximation` chooses mu_eff:

    - "outer" (default): mu / cos(pi / N). The N-gon circumscribes the
      Coulomb cone ||iota_t|| <= mu iota_n (eq. 6), so every Coulomb-feasible
      impulse lies inside: the conservative choice for worst-case bounds.
    - "inner": mu, the N-gon inscribed in the cone (eq. 7 read literally).

    `tangent_basis` is (t1, t2), orthonormal and perpendicular to `normal`, or
    None for `linalg.tangent_basis(normal)`.
    """
    n = unit_vector(normal, "normal")
    T = _tangents(n, tangent_basis)
    mu = as_positive_scalar(mu, "friction coefficient mu")
    N = check_num_generators(num_generators)
    if approximation not in APPROXIMATIONS:
        raise ImpactValueError(f"approximation={approximation!r} must be one of "
                         f"{APPROXIMATIONS}")
    mu_eff = mu / np.cos(np.pi / N) if approximation == "outer" else mu
    theta = 2.0 * np.pi * np.arange(N) / N
    directions = np.column_stack([np.cos(theta), np.sin(theta)]) @ T  # N x 3
    return n[:, None] + mu_eff * directions.T


def max_bounded_friction(W: np.ndarray, normal: np.ndarray, num_generators: int,
                         approximation: str = "outer",
                         tangent_basis: Optional[tuple] = None) -> float:
    """The friction coefficient below which every ray k_i of K_mu (eq. 7)
    reaches the planes of restitution, n^T W k_i > 0, so that the polyhedron
    (eq. 12) is bounded for this W: with k_i = n + mu d_i (d_i the generator's
    tangential part per unit mu), mu < min over n^T W d_i < 0 of
    n^T W n / -(n^T W d_i); inf when no ray turns away."""
    n = unit_vector(normal, "normal")
    W = as_matrix(W, (3, 3), "W")
    tangential = friction_cone_generators(n, tangent_basis, 1.0, num_generators,
                                          approximation) - n[:, None]
    along, normal_reach = n @ W @ tangential, float(n @ W @ n)
    away = along < 0
    return float(np.min(normal_reach / -along[away])) if away.any() else math.inf


# --------------------------------------------------------------------------
# The impulse polyhedron (eq. 12)


def vertex_coefficients(W: np.ndarray, normal: np.ndarray, generators: np.ndarray,
                        restitution: tuple,
                        generator_norms: Optional[np.ndarray] = None) -> np.ndarray:
    """The polyhedron's vertices per unit approach speed (2N x 3): ray k_i
    meets the plane n^T W iota = -(1 + c) v_n at s = (1 + c) / (n^T W k_i)
    per unit of -v_n (eqs. 10-12). Rows 0..N-1 at c_lo, N..2N-1 at c_hi.

    No input validation (the controller calls it every tick, with the
    columns' norms `generator_norms` computed once); raises ImpactSetError when a
    ray never reaches the planes (n^T W k_i <= 0: friction so high for W's
    coupling that the set is unbounded).
    """
    if generator_norms is None:
        generator_norms = np.linalg.norm(generators, axis=0)
    reach = (W.T @ normal) @ generators  # n^T W k_i, the normal velocity jump per unit of ray i
    return _ray_vertices(generators, reach, restitution, math.hypot(*W.ravel().tolist()),
                         generator_norms)


def _ray_vertices(K, reach, restitution, W_norm, generator_norms):
    """vertex_coefficients from reach_i = n^T W k_i and the Frobenius norm of W."""
    if (reach <= (1e-12 * W_norm) * generator_norms).any():
        i = int(np.argmin(reach))
        raise ImpactSetError(
            f"impulse set is unbounded: generator {i} (k = {K[:, i].tolist()}) "
            f"has n^T W k = {reach[i]!r} <= 0, so that ray never reaches the planes "
            "of restitution: the friction is too high for the coupling in W")
    per_speed = (K / reach).T  # N x 3, the ray points with n^T W x = 1
    return (_ring_scales(tuple(restitution)) * per_speed).reshape(2 * len(reach), 3)


@functools.lru_cache(maxsize=16)
def _ring_scales(restitution):
    """[[[1 + c_lo]], [[1 + c_hi]]]: the c_lo ring, then the c_hi ring."""
    c_lo, c_hi = restitution
    return read_only(np.array((((1.0 + c_lo,),), ((1.0 + c_hi,),))))


@dataclass(frozen=True, eq=False)
class ImpulsePolyhedron:
    """The set of impulses X_iota (eq. 12), in both V- and H-representation.

    Build it with `ImpulsePolyhedron.build(...)`; all arrays are read-only.

    Fields:
      W (3x3): inverse inertia matrix at the contact point (Delta v = W iota).
      normal (3,): unit contact normal n, out of the wall.
      tangents (2x3): rows t1, t2 used to place the generators.
      v_minus (3,): pre-impact contact-point velocity v^-.
      v_n (float): n . v^- (< 0, approaching).
      friction (float): Coulomb coefficient mu.
      restitution (c_lo, c_hi): bounds on the coefficient of restitution.
      approximation ("outer" | "inner"): see `friction_cone_generators`.
      generators (3xN): K_mu, column i the ray k_i.
      vertex_coefficients (2N x 3): vertices per unit approach speed, so
        vertices = (-v_n) * vertex_coefficients. Row i < N is on ray k_i at the
        c_lo plane, row N + i on ray k_i at the c_hi plane.
      vertices (2N x 3): same ordering: rows 0..N-1 the c_lo ring (the face
        nearer the apex), rows N..2N-1 the c_hi ring.
      faces (N x 3): the cone's unit outward face normals, face i through the
        apex spanned by k_i and k_{(i+1) mod N}.
      A (N+2 x 3), b (N+2), computed when first read: A iota <= b with unit
        rows. Row i < N is face i (b = 0); row N is the c_lo plane
        (-n^T W iota <= (1 + c_lo) v_n, scaled), row N+1 the c_hi plane
        (n^T W iota <= -(1 + c_hi) v_n, scaled).
    """

    W: np.ndarray
    normal: np.ndarray
    tangents: np.ndarray
    v_minus: np.ndarray
    v_n: float
    friction: float
    restitution: tuple
    approximation: str
    generators: np.ndarray
    vertex_coefficients: np.ndarray
    vertices: np.ndarray
    faces: np.ndarray

    @classmethod
    def build(cls, W: np.ndarray, normal: np.ndarray, v_minus: np.ndarray, mu: float,
              restitution: tuple = DEFAULT_RESTITUTION,
              num_generators: int = 8, approximation: str = "outer",
              tangent_basis: Optional[tuple] = None) -> "ImpulsePolyhedron":
        """Intersects the friction cone (eq. 7) with the restitution planes
        (eqs. 10-11) for the pre-impact contact velocity `v_minus`.

        Raises SeparatingVelocityError if n . v_minus >= 0, ImpactSetError
        when some generator ray never reaches the planes (n^T W k_i <= 0:
        friction so high for this W's coupling that the set is unbounded),
        ImpactValueError for any other bad value.
        """
        cholesky_factor(W, "W")  # symmetric positive definite, or ImpactValueError
        W = as_matrix(W, (3, 3), "W")
        v_minus = as_vector(v_minus, 3, "v_minus")
        template = PolyhedronTemplate.Make(normal, mu, restitution, num_generators,
                                           approximation, tangent_basis)
        return template.Build(W, v_minus)

    @property
    def num_generators(self) -> int:
        return self.generators.shape[1]

    @functools.cached_property
    def A(self) -> np.ndarray:
        """The unit outward normals of the faces, then of the two planes."""
        u, _ = _restitution_planes(self.W.T @ self.normal, self.v_n, self.restitution)
        return read_only(np.concatenate((self.faces, (tuple(-x for x in u), u))))

    @functools.cached_property
    def b(self) -> np.ndarray:
        """A iota <= b: zeros on the faces, then the planes' offsets."""
        _, offsets = _restitution_planes(self.W.T @ self.normal, self.v_n, self.restitution)
        b = np.zeros(self.num_generators + 2)
        b[-2:] = offsets
        return read_only(b)

    @property
    def normal_velocity_map(self) -> np.ndarray:
        """The row n^T W (3,): n^T W iota is the normal velocity jump (eq. 10)."""
        return self.normal @ self.W

    def contains(self, iota: np.ndarray, tol: float = 1e-9) -> bool:
        """Whether A iota <= b + tol * scale, scale = max(||iota||, max |b|).

        The rows of A are unit vectors, so A iota - b are signed distances in
        impulse units (N s); `tol` is relative to the size of the impulse or of
        the polyhedron, whichever is larger, and so is unit-free.
        """
        iota = as_vector(iota, 3, "iota")
        scale = max(np.linalg.norm(iota), np.abs(self.b).max())
        return bool(np.all(self.A @ iota <= self.b + tol * scale))

    # Projections (eqs. 13-18), each the vertex set of the projected polyhedron:
    # rows are the images of `vertices`, in the same order.

    def velocity_jump_vertices(self) -> np.ndarray:
        """Contact-velocity jumps W iota (eq. 13), 2N x 3."""
        return project_vertices(self.vertices, self.W)

    def force_vertices(self, peak_factor: float = DEFAULT_PEAK_FACTOR,
                       impact_duration: float = DEFAULT_IMPACT_DURATION) -> np.ndarray:
        """Peak contact forces a iota / dt (eq. 14), 2N x 3."""
        return project_vertices(
            self.vertices, impulse_to_force(peak_factor, impact_duration))

    def joint_velocity_jump_vertices(self, J: np.ndarray) -> np.ndarray:
        """Joint-velocity jumps J^T (J J^T)^-1 W iota (eq. 15), 2N x n."""
        return project_vertices(self.vertices,
                                impulse_to_joint_velocity(J, self.W))

    def torque_vertices(self, J: np.ndarray, peak_factor: float = DEFAULT_PEAK_FACTOR,
                        impact_duration: float = DEFAULT_IMPACT_DURATION) -> np.ndarray:
        """Impulsive joint torques J^T a iota / dt (eq. 16), 2N x n."""
        return project_vertices(
            self.vertices, impulse_to_torque(J, peak_factor, impact_duration))

    def com_velocity_vertices(self, mass: float) -> np.ndarray:
        """COM-velocity jumps iota / m (eq. 17, R_cp = I in world), 2N x 3."""
        return project_vertices(self.vertices, impulse_to_com_velocity(mass))

    def angular_momentum_vertices(self, contact_point_W: np.ndarray,
                                  com_W: np.ndarray) -> np.ndarray:
        """Centroidal angular-momentum jumps (p - c)^ iota (eq. 18), 2N x 3."""
        return project_vertices(
            self.vertices, impulse_to_angular_momentum(contact_point_W, com_W))


@dataclass(frozen=True, eq=False)
class PolyhedronTemplate:
    """What X_iota (eq. 12) keeps from one state to the next: the normal, the
    tangents, the friction cone K_mu (eq. 7) with its rays' norms and unit
    outward faces, mu, the restitution bounds and the approximation. Made
    (and validated) once by `Make`; `Build(W, v_minus)` adds the state.
    All arrays are read-only."""

    normal: np.ndarray
    tangents: np.ndarray
    friction: float
    restitution: tuple
    approximation: str
    generators: np.ndarray
    generator_norms: np.ndarray
    faces: np.ndarray

    @classmethod
    def Make(cls, normal: np.ndarray, mu: float, restitution: tuple = DEFAULT_RESTITUTION,
             num_generators: int = 8,
             approximation: str = "outer",
             tangent_basis: Optional[tuple] = None) -> "PolyhedronTemplate":
        """Validates the parameters (ImpactValueError naming the bad one) and builds
        the cone's generators and faces."""
        n = unit_vector(normal, "normal")
        c_lo, c_hi = check_restitution_bounds(restitution)
        T = _tangents(n, tangent_basis)
        K = friction_cone_generators(n, T, mu, num_generators, approximation)
        faces = np.cross(K.T, np.roll(K, -1, axis=1).T)  # k_i x k_{i+1}
        faces *= -np.sign(faces @ n)[:, None]  # outward: the axis n is inside
        faces /= np.linalg.norm(faces, axis=1, keepdims=True)
        return cls(normal=_frozen(n), tangents=_frozen(T), friction=float(mu),
                   restitution=(c_lo, c_hi), approximation=approximation,
                   generators=_frozen(K), generator_norms=_frozen(np.linalg.norm(K, axis=0)),
                   faces=_frozen(faces))

    def Build(self, W: np.ndarray, v_minus: np.ndarray) -> "ImpulsePolyhedron":
        """The ImpulsePolyhedron (eq. 12) for inverse inertia W (3x3, symmetric
        positive definite: not checked) and pre-impact velocity v_minus (3,).

        Raises SeparatingVelocityError (an ImpactValueError) if n . v_minus >= 0,
        and ImpactSetError when some generator ray never reaches the planes or the
        planes overflow.
        """
        n, K = self.normal, self.generators
        n_x, n_y, n_z = n.tolist()
        v_x, v_y, v_z = v_minus.tolist()
        v_n = n_x * v_x + n_y * v_y + n_z * v_z
        if not v_n < 0.0:
            raise SeparatingVelocityError(
                f"normal contact velocity v_n = n.v_minus = {v_n!r} is not "
                "negative: the contact point is not approaching the wall")
        w = W.T @ n  # n^T W iota = w . iota: the normal velocity change due to iota
        coefficients = _ray_vertices(K, w @ K, self.restitution,
                                     math.hypot(*W.ravel().tolist()), self.generator_norms)
        vertices = -v_n * coefficients
        _, (b_lo, b_hi) = _restitution_planes(w, v_n, self.restitution)
        if not (math.isfinite(b_lo) and math.isfinite(b_hi) and np.isfinite(vertices).all()):
            cause = f"v_minus {np.asarray(v_minus).tolist()}"
            check_finite_result(np.array((b_lo, b_hi)), "the polyhedron's planes b", cause)
            check_finite_result(vertices, "the polyhedron's vertices", cause)
        return ImpulsePolyhedron(
            W=_frozen(W), normal=self.normal, tangents=self.tangents,
            v_minus=_frozen(v_minus), v_n=v_n, friction=self.friction,
            restitution=self.restitution, approximation=self.approximation,
            generators=K, vertex_coefficients=read_only(coefficients),
            vertices=read_only(vertices), faces=self.faces)


def _restitution_planes(w, v_n, restitution):
    """((u_x, u_y, u_z), (b_lo, b_hi)): the unit normal u = w / ||w|| of the
    planes of restitution (eqs. 10-11) for w = W^T n, and their offsets:
    -u . iota <= (1 + c_lo) v_n / ||w|| and u . iota <= -(1 + c_hi) v_n / ||w||."""
    c_lo, c_hi = restitution
    w_x, w_y, w_z = w.tolist()
    w_norm = math.sqrt(w_x * w_x + w_y * w_y + w_z * w_z)
    return ((w_x / w_norm, w_y / w_norm, w_z / w_norm),
            ((1.0 + c_lo) * v_n / w_norm, -(1.0 + c_hi) * v_n / w_norm))
