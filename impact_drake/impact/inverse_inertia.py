"""Inverse inertia matrices (IIMs) W at the contact point, jump paper Sec. IV-C.

Two variants:

* ``inverse_inertia_gm``: generalized-momentum IIM  W_gm = J M^-1 J^T (eq. 22).
* ``inverse_inertia_crb``: composite-rigid-body IIM
  W_crb = 1/m 1 - R_cp^T p^_cp I^-1 p^_cp R_cp (eq. 20).

The module also holds the small validation and Cholesky helpers shared by
``impulses``, ``predictions`` and ``metrics`` (pure numpy, no Drake).
"""

import math

import numpy as np

from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.linalg import symmetric_3x3_inverse

# Relative tolerance for the symmetry check of matrices that should be
# symmetric (a mass matrix from Drake is symmetric to rounding only).
_SYMMETRY_RTOL = 1e-9


def _all_finite(array: np.ndarray) -> bool:
    """np.isfinite(array).all(). For the small arrays validated here, the sum
    of the entries in plain floats decides in one step when finite (inf and
    nan propagate); only an overflowing sum needs the entry-wise test."""
    if array.size <= 64 and math.isfinite(sum(array.ravel().tolist())):
        return True
    return bool(np.isfinite(array).all())


def as_vector(value: object, size: int, name: str) -> np.ndarray:
    """`value` as a finite float vector of length `size`; ValueError for another
    shape, ImpactValueError for a non-finite entry, each naming it."""
    array = np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise ValueError(f"{name} must be a vector of length {size}, got shape {array.shape}")
    if not _all_finite(array):
        raise ImpactValueError(f"{name} {array.tolist()} is not finite")
    return array


def as_matrix(value: object, shape: tuple, name: str) -> np.ndarray:
    """`value` as a finite 2-D float array; `shape` entries that are None match any size."""
    array = np.asarray(value, dtype=float)
    rows, columns = shape
    if array.ndim != 2 or (rows is not None and array.shape[0] != rows) or (
            columns is not None and array.shape[1] != columns):
        wanted = " x ".join("n" if s is None else str(s) for s in shape)
        raise ValueError(f"{name} must be a {wanted} matrix, got shape {array.shape}")
    if not _all_finite(array):
        raise ImpactValueError(f"{name} has non-finite entries: {array.tolist()}")
    return array


def as_positive_scalar(value: object, name: str) -> float:
    """`value` as a finite float > 0; ImpactValueError naming it otherwise."""
    scalar = float(value)
    if not math.isfinite(scalar) or scalar <= 0.0:
        raise ImpactValueError(f"{name} must be a finite positive number, got {value!r}")
    return scalar


def check_finite_result(value: object, name: str, cause: str) -> object:
    """`value` (an array the math computed from finite inputs) if it is finite;
    ImpactValueError saying that `name` overflows and naming `cause` otherwise."""
    if not np.isfinite(value).all():
        raise ImpactValueError(f"{name}: not finite (overflow); {cause} is too large")
    return value


def check_symmetric(A: np.ndarray, name: str) -> np.ndarray:
    """`A` as a finite, square, symmetric (to rounding) float matrix;
    ValueError naming it otherwise."""
    A = as_matrix(A, (None, None), name)
    if A.shape[0] != A.shape[1]:
        raise ValueError(f"{name} must be square, got shape {A.shape}")
    return _check_symmetric_square(A, name)


def _check_symmetric_square(A, name):
    """check_symmetric for a finite square float array."""
    # A - A^T is antisymmetric, so its largest entry is its largest |entry|.
    scale = max(1.0, float(np.maximum.reduce(A, None)), -float(np.minimum.reduce(A, None)))
    asymmetry = float(np.maximum.reduce(A - A.T, None))
    if asymmetry > _SYMMETRY_RTOL * scale:
        raise ImpactValueError(
            f"{name} is not symmetric: max |{name} - {name}^T| = {asymmetry:.3e}")
    return A


def _not_positive_definite(A: np.ndarray, name: str) -> ImpactValueError:
    eigenvalues = np.linalg.eigvalsh(0.5 * (A + A.T))
    return ImpactValueError(f"{name} is not positive definite: smallest eigenvalue "
                            f"{eigenvalues[0]:.3e}")


def cholesky_factor(A: np.ndarray, name: str) -> np.ndarray:
    """Lower Cholesky factor L (A = L L^T) of a symmetric positive-definite A.

    Raises ValueError naming `A` when it is not square, ImpactValueError when
    it is not symmetric or not positive definite.
    """
    A = check_symmetric(A, name)
    try:
        return np.linalg.cholesky(0.5 * (A + A.T))
    except np.linalg.LinAlgError:
        raise _not_positive_definite(A, name) from None


def cholesky_solve(A: np.ndarray, B: np.ndarray, name: str) -> np.ndarray:
    """X = A^-1 B for symmetric positive-definite A, by Cholesky (no explicit inverse)."""
    L = cholesky_factor(A, name)
    return np.linalg.solve(L.T, np.linalg.solve(L, B))


def cholesky_solve_3x3(A: np.ndarray, b: np.ndarray, name: str) -> np.ndarray:
    """A^-1 b for a symmetric 3x3 A and b (3,), by Cholesky A = L L^T in plain
    floats (the lower triangle of A is read), for the 3x3 systems of every
    prediction, where numpy's per-call overhead exceeds the arithmetic. No
    input validation; ImpactValueError naming `A` when it is not positive definite."""
    (a00, _, _), (a10, a11, _), (a20, a21, a22) = A.tolist()
    b0, b1, b2 = b.tolist()
    if not a00 > 0.0:
        raise _not_positive_definite(A, name)
    l00 = math.sqrt(a00)
    l10, l20 = a10 / l00, a20 / l00
    d1 = a11 - l10 * l10
    if not d1 > 0.0:
        raise _not_positive_definite(A, name)
    l11 = math.sqrt(d1)
    l21 = (a21 - l20 * l10) / l11
    d2 = a22 - l20 * l20 - l21 * l21
    if not d2 > 0.0:
        raise _not_positive_definite(A, name)
    l22 = math.sqrt(d2)
    y0 = b0 / l00  # L y = b, then L^T x = y
    y1 = (b1 - l10 * y0) / l11
    y2 = (b2 - l20 * y0 - l21 * y1) / l22
    x2 = y2 / l22
    x1 = (y1 - l21 * x2) / l11
    x0 = (y0 - l10 * x1 - l20 * x2) / l00
    return np.array((x0, x1, x2))


def inverse_inertia_gm(M: np.ndarray, J: np.ndarray) -> np.ndarray:
    """Generalized-momentum IIM W_gm = J M^-1 J^T (jump paper eq. 22).

    M is the nv x nv symmetric positive-definite joint-space inertia matrix,
    J the 3 x nv translational contact-point Jacobian. With M = L L^T and
    X = L^-1 J^T, W_gm = X^T X, which is symmetric by construction.
    """
    return inverse_inertia_gm_factored(M, J)[0]


def inverse_inertia_gm_factored(M: np.ndarray, J: np.ndarray) -> tuple:
    """(W_gm, L^-1, X) of inverse_inertia_gm, M = L L^T and X = L^-1 J^T, for
    callers that reuse the factors (M^-1 J^T iota = L^-T X iota)."""
    L = cholesky_factor(M, "M")
    J = as_matrix(J, (3, L.shape[0]), "J")
    L_inverse = np.linalg.inv(L)
    X = L_inverse @ J.T
    return X.T @ X, L_inverse, X


def rigid_body_inverse_inertia(mass: float, inertia_com: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Point inverse inertia of one rigid body: 1/m 1 - r^ I^-1 r^.

    `inertia_com` is the rotational inertia about the centre of mass and `r`
    the point's offset from the centre of mass, both in the same coordinates.
    This is eq. 20 of the jump paper with R_cp = identity and p_cp = r.
    """
    mass = as_positive_scalar(mass, "mass")
    inertia_com = as_matrix(inertia_com, (3, 3), "inertia_com")
    r = as_vector(r, 3, "r")
    _check_symmetric_square(inertia_com, "inertia_com")
    return rigid_body_inverse_inertia_unchecked(mass, inertia_com, r)  # checks it is PD


def rigid_body_inverse_inertia_unchecked(mass: float, inertia_com: np.ndarray,
                                         r: np.ndarray) -> np.ndarray:
    """rigid_body_inverse_inertia without input validation, for values a
    plant computed at every control tick (eq. 20 / the QP paper's eq. 24), in
    plain floats: 1/m 1 + r^T^ P r^ with P = I^-1 (symmetric, adjugate), the
    upper triangle mirrored so that W is symmetric by construction. The one
    check it keeps, for free: ImpactValueError unless the leading minors of the
    (symmetric) I are > 0 (Sylvester: I positive definite)."""
    P, det = symmetric_3x3_inverse(inertia_com)
    (a, b, _), (_, d, _), _ = inertia_com.tolist()
    if not (a > 0.0 and a * d - b * b > 0.0 and det > 0.0):
        raise ImpactValueError("inertia_com is not positive definite: leading minors "
                         f"{a:.3e}, {a * d - b * b:.3e}, {det:.3e}")
    x, y, z = np.asarray(r, float).tolist()
    # T = P r^ (r^ = skew(r)), then W_ij = delta_ij / m + (r^T^ T)_ij.
    (p00, p01, p02), (_, p11, p12), (_, _, p22) = P
    t01, t02 = p02 * x - p00 * z, p00 * y - p01 * x  # t00 is not needed (W symmetric)
    t10, t11, t12 = p11 * z - p12 * y, p12 * x - p01 * z, p01 * y - p11 * x
    t20, t21, t22 = p12 * z - p22 * y, p22 * x - p02 * z, p02 * y - p12 * x
    inverse_mass = 1.0 / mass
    w00 = inverse_mass + z * t10 - y * t20
    w01 = z * t11 - y * t21
    w02 = z * t12 - y * t22
    w11 = inverse_mass + x * t21 - z * t01
    w12 = x * t22 - z * t02
    w22 = inverse_mass + y * t02 - x * t12
    return np.array([[w00, w01, w02], [w01, w11, w12], [w02, w12, w22]])


def inverse_inertia_crb(mass: float, com_W: np.ndarray, inertia_com_W: np.ndarray,
                        contact_point_W: np.ndarray) -> np.ndarray:
    """Composite-rigid-body IIM W_crb = 1/m 1 - R_cp^T p^_cp I^-1 p^_cp R_cp (eq. 20).

    All inputs are in world coordinates: `mass` and `inertia_com_W` are the
    robot's composite-rigid-body mass and rotational inertia about its centre
    of mass `com_W`; `contact_point_W` is the contact point. The centroidal
    frame then has world orientation, so R_cp = identity, and
    p_cp = contact_point_W - com_W (the QP paper's p_cp = p - c).
    """
    com_W = as_vector(com_W, 3, "com_W")
    contact_point_W = as_vector(contact_point_W, 3, "contact_point_W")
    return rigid_body_inverse_inertia(mass, inertia_com_W, contact_point_W - com_W)
