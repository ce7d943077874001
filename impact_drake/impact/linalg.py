"""Small linear-algebra helpers shared by the impact mathematics."""

import functools
import math

import numpy as np
from scipy.linalg import lapack

from impact_drake.impact.errors import ImpactValueError


def skew(p: np.ndarray) -> np.ndarray:
    """The skew-symmetric matrix p^ with p^ x = p cross x."""
    p = np.asarray(p, dtype=float).reshape(3)
    return np.array([[0.0, -p[2], p[1]],
                     [p[2], 0.0, -p[0]],
                     [-p[1], p[0], 0.0]])


def symmetric_3x3_inverse(A: np.ndarray) -> tuple[list, float]:
    """(A^-1 as nested lists, det A) of a symmetric 3x3 A, by its adjugate in
    plain floats (A^-1 = adj(A) / det A, symmetric by construction); for the
    3x3 matrices a controller inverts every tick, where numpy's per-call
    overhead exceeds the arithmetic. No check: the caller tests det A."""
    (a, b, c), (_, d, e), (_, _, f) = A.tolist()
    co_a, co_b, co_c = d * f - e * e, c * e - b * f, b * e - c * d
    co_d, co_e, co_f = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * co_a + b * co_b + c * co_c
    return [[co_a / det, co_b / det, co_c / det], [co_b / det, co_d / det, co_e / det],
            [co_c / det, co_e / det, co_f / det]] if det != 0.0 else None, det


def unit_vector(v: np.ndarray, name: str = "vector") -> np.ndarray:
    """v / ||v||; raises ImpactValueError naming `name` if v is zero or not finite.
    ||v|| = scale ||v / scale|| with scale = max |v_i|: no overflow for huge
    entries. 3-vectors (normals, approach directions, at every prediction) in
    plain floats, the same operations as numpy's for the other sizes."""
    v = np.asarray(v, dtype=float).reshape(-1)
    if v.size == 3:
        x, y, z = v.tolist()
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            raise ImpactValueError(f"{name} {[x, y, z]} is not finite")
        scale = max(abs(x), abs(y), abs(z))
        if scale > 0.0:
            x, y, z = x / scale, y / scale, z / scale
            norm = scale * math.sqrt(x * x + y * y + z * z)
            if norm >= 1e-12:
                k = norm / scale
                return np.array([x / k, y / k, z / k])
        raise ImpactValueError(f"{name} {v.tolist()} is zero; it has no direction")
    if not np.isfinite(v).all():
        raise ImpactValueError(f"{name} {v.tolist()} is not finite")
    scale = float(np.max(np.abs(v))) if v.size else 0.0
    norm = scale * float(np.linalg.norm(v / scale)) if scale > 0.0 else 0.0
    if norm < 1e-12:
        raise ImpactValueError(f"{name} {v.tolist()} is zero; it has no direction")
    return (v / scale) / (norm / scale)


def tangent_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (t1, t2) with (t1, t2, n) a right-handed orthonormal frame."""
    n = unit_vector(n, "normal")
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(helper, n)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    return t1, t2


#: damped_least_squares' default damping (a singular value of J well below it
#: is damped, not inverted).
DLS_DAMPING = 1e-4


def damped_least_squares(J: np.ndarray, b: np.ndarray,
                         damping: float = DLS_DAMPING) -> np.ndarray:
    """J^T (J J^T + damping^2 I)^-1 b: the damped pseudo-inverse of J (finite
    near singular configurations) applied to b, by one LU solve (LAPACK
    dgesv, the routine numpy.linalg.solve wraps, without its per-call
    checks: a controller calls this every tick) instead of forming the
    pseudo-inverse."""
    JJt = J @ J.T
    JJt += scaled_identity(JJt.shape[0], damping**2)
    x, info = lapack.dgesv(JJt, b, overwrite_a=True)[2:]
    if info != 0:
        raise np.linalg.LinAlgError(f"J J^T + damping^2 I is singular (LAPACK dgesv info {info})")
    return J.T @ x


@functools.lru_cache(maxsize=8)
def scaled_identity(size: int, scale: float) -> np.ndarray:
    """scale I (size x size), read-only: built once per size and scale."""
    identity = scale * np.eye(size)
    identity.flags.writeable = False
    return identity


def read_only(a: np.ndarray) -> np.ndarray:
    """`a` itself (an array its caller just made), made read-only."""
    a.setflags(write=False)
    return a
