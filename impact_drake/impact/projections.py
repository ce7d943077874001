"""The impulse polyhedron's projections onto the robot quantities the QP
constrains (QP paper eqs. 13-18) through the special Jacobians of eq. 27, and
the bounds a linear map takes over a vertex set. Pure numpy."""

import functools
import math

import numpy as np

from .inverse_inertia import as_matrix, as_positive_scalar, as_vector, check_finite_result
from .linalg import read_only, skew
from .predictions import contact_gram_inverse, task_space_jump_map

#: Peak-force heuristic f <= a iota / dt of eq. 14, with the values the QP
#: paper chose for the Panda (Sec. 6.1.2): a = 3, dt = 18 ms.
DEFAULT_PEAK_FACTOR = 3.0
DEFAULT_IMPACT_DURATION = 0.018


# --------------------------------------------------------------------------
# The special Jacobians of eq. 27: Delta d = J_Delta_d iota, in world frame.


def impulse_to_force(peak_factor: float = DEFAULT_PEAK_FACTOR,
                     impact_duration: float = DEFAULT_IMPACT_DURATION) -> np.ndarray:
    """a / dt * I (3x3): impulse to peak contact force (eq. 14)."""
    a = as_positive_scalar(peak_factor, "peak_factor")
    dt = as_positive_scalar(impact_duration, "impact_duration")
    return (a / dt) * np.eye(3)


def impulse_to_joint_velocity(J: np.ndarray, W: np.ndarray) -> np.ndarray:
    """J^T (J J^T)^-1 W (n x 3): impulse to joint-velocity jump (eq. 15).

    J (3 x n) is the translational contact Jacobian in world coordinates; it
    must have full row rank (assumption A.7: no singular configuration).
    """
    J = as_matrix(J, (3, None), "J")
    W = as_matrix(W, (3, 3), "W")
    return task_space_jump_map(J, W)  # SingularConfigurationError, an ImpactValueError


def impulse_to_torque(J: np.ndarray, peak_factor: float = DEFAULT_PEAK_FACTOR,
                      impact_duration: float = DEFAULT_IMPACT_DURATION) -> np.ndarray:
    """J^T a / dt (n x 3): impulse to impulsive joint torque (eqs. 14, 16)."""
    return as_matrix(J, (3, None), "J").T @ impulse_to_force(peak_factor,
                                                     impact_duration)


def impulse_to_com_velocity(mass: float) -> np.ndarray:
    """I / m (3x3): impulse to COM-velocity jump (eq. 17, R_cp = I in world)."""
    return np.eye(3) / as_positive_scalar(mass, "mass")


def impulse_to_angular_momentum(contact_point_W: np.ndarray, com_W: np.ndarray) -> np.ndarray:
    """(p - c)^ (3x3): impulse to centroidal angular-momentum jump (eq. 18)."""
    p = as_vector(contact_point_W, 3, "contact_point_W")
    c = as_vector(com_W, 3, "com_W")
    return skew(p - c)


def project_vertices(vertices: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Rows M v for each row v of `vertices`: the image of a vertex set under
    the linear map M (k x 3). The image of the polyhedron is their hull."""
    return np.asarray(vertices, dtype=float) @ np.asarray(M, dtype=float).T


def bounds(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper): the component-wise min and max over the rows.

    A linear function of the impulse takes its extremes over the polyhedron at
    vertices, so these are the tight per-component bounds of the projected set.
    """
    V = np.asarray(vertices, dtype=float)
    if V.ndim != 2 or V.shape[0] == 0:
        raise ValueError(f"vertices has shape {V.shape}; expected a non-empty "
                         "(k, d) array")
    return V.min(axis=0), V.max(axis=0)


# --------------------------------------------------------------------------
# All six projections, computed when first read


#: The projections of eqs. 13-18: PolyhedronProjections' attributes, and the
#: JSON keys of `PolyhedronProjections.as_dict`.
PROJECTIONS = ("velocity_jump_vertices", "force_vertices", "dq_vertices", "torque_vertices",
               "com_velocity_vertices", "angular_momentum_vertices")

#: No entry of a projection (or of its intermediate products) whose bound is
#: below this can overflow (the largest double is 1.8e308).
_OVERFLOW_FREE = 1e300


class PolyhedronProjections:
    """The vertex sets of eqs. 13-18; rows follow `ImpulsePolyhedron.vertices`.

    Each is computed when first read, as a read-only array (the polyhedron
    builder makes one per evaluation, and most go unread). Made by
    `project_polyhedron`, which has ruled out overflow when it returns.
    """

    def __init__(self, vertices: np.ndarray, W: np.ndarray, J: np.ndarray, gram_inverse: list,
                 mass: float, com_to_contact_W: np.ndarray, force_per_impulse: float):
        self._V, self._W, self._J, self._gram_inverse = vertices, W, J, gram_inverse
        self._mass, self._offset, self._force = mass, com_to_contact_W, force_per_impulse

    @functools.cached_property
    def velocity_jump_vertices(self) -> np.ndarray:
        """W iota (eq. 13), 2N x 3."""
        return read_only(self._V @ self._W.T)

    @functools.cached_property
    def force_vertices(self) -> np.ndarray:
        """a iota / dt (eq. 14), 2N x 3."""
        return read_only(self._V * self._force)

    @functools.cached_property
    def dq_vertices(self) -> np.ndarray:
        """J^T (J J^T)^-1 W iota (eq. 15), 2N x n, as rows (W iota)^T (J J^T)^-1 J."""
        return read_only((self.velocity_jump_vertices @ self._gram_inverse) @ self._J)

    @functools.cached_property
    def torque_vertices(self) -> np.ndarray:
        """J^T a iota / dt (eq. 16), 2N x n."""
        return read_only(self.force_vertices @ self._J)

    @functools.cached_property
    def com_velocity_vertices(self) -> np.ndarray:
        """iota / m (eq. 17), 2N x 3."""
        return read_only(self._V * (1.0 / self._mass))

    @functools.cached_property
    def angular_momentum_vertices(self) -> np.ndarray:
        """(p - c)^ iota (eq. 18), 2N x 3."""
        return read_only(self._V @ skew(self._offset).T)

    def overflow_bound(self) -> float:
        """An upper bound on every |entry| of the six projections and of their
        intermediate products: |(A B)_ij| <= ||A||_F ||B||_F, and ||skew(o)||_F
        = sqrt(2) ||o||. Inf or nan when a factor is not finite."""
        V, W, J, o = (math.hypot(*a.ravel().tolist())
                      for a in (self._V, self._W, self._J, self._offset))
        G = math.hypot(*self._gram_inverse[0], *self._gram_inverse[1], *self._gram_inverse[2])
        f = self._force
        return V * (W + W * G + W * G * J          # eq. 13, its product with (J J^T)^-1, eq. 15
                    + f + f * J                    # eqs. 14, 16
                    + 1.0 / self._mass + math.sqrt(2.0) * o)  # eqs. 17, 18

    def as_dict(self) -> dict:
        """{key: nested lists}, ready for json.dump."""
        return {name: getattr(self, name).tolist() for name in PROJECTIONS}


def project_polyhedron(poly, J: np.ndarray, mass: float, com_W: np.ndarray,
                       contact_point_W: np.ndarray,
                       peak_factor: float = DEFAULT_PEAK_FACTOR,
                       impact_duration: float = DEFAULT_IMPACT_DURATION) -> PolyhedronProjections:
    """All six projections of `poly` (an ImpulsePolyhedron, polyhedron.py;
    eqs. 13-18) as a PolyhedronProjections;
    ImpactValueError for a bad value or if one overflows. The inputs are checked
    once here; the projections are computed when first read."""
    J = as_matrix(J, (3, None), "J")
    mass = as_positive_scalar(mass, "mass")
    offset = (as_vector(contact_point_W, 3, "contact_point_W")
              - as_vector(com_W, 3, "com_W"))
    force_per_impulse = (as_positive_scalar(peak_factor, "peak_factor")
                         / as_positive_scalar(impact_duration, "impact_duration"))
    return project_polyhedron_unchecked(poly, np.array(J), mass, offset, force_per_impulse)


def project_polyhedron_unchecked(poly, J: np.ndarray, mass: float,
                                 com_to_contact_W: np.ndarray,
                                 force_per_impulse: float) -> PolyhedronProjections:
    """project_polyhedron without input validation, for values a plant
    computed (J 3 x n, the CRB's mass and the offset p - c: arrays the
    projections keep, uncopied, until read) and a validated a / dt.

    Raises ImpactValueError if a projection overflows and SingularConfigurationError
    for a singular J, both here, although the projections are computed when
    first read."""
    projections = PolyhedronProjections(poly.vertices, poly.W, J, contact_gram_inverse(J), mass,
                                        com_to_contact_W, force_per_impulse)
    if not projections.overflow_bound() <= _OVERFLOW_FREE:  # also nan: compute and check now
        cause = f"the impulse polyhedron of v_minus {poly.v_minus.tolist()}"
        for name in PROJECTIONS:
            check_finite_result(getattr(projections, name), name, cause)
    return projections
