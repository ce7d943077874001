"""Compiled (numba) kinematics and dynamics of a fixed-base tree of revolute
and weld joints: everything the QP tick asks of its controller-model plant,
in one call from (q, v). impact_drake.compiled_kinematics reads the tree and
its parameters from a MultibodyPlant and calls `tree_quantities`;
tests/test_compiled_kinematics.py holds it to Drake's own calls.

The algorithms are those of Featherstone, "Rigid Body Dynamics Algorithms"
(Springer, 2008), in Plucker coordinates of the world frame at its origin Wo
(ch. 2): a motion vector is [w; v_Wo] (v_Wo the velocity of the body point at
Wo), a force vector [n_Wo; f], a spatial inertia the 6 x 6 matrix at Wo.
Poses are 3 x 4 matrices [R | p]; the bodies are numbered parents first.

As in compiled.py the kernels have explicit signatures and are compiled (or
loaded from numba's cache) when this module is first imported; the tree's
model, the workspace and the outputs are small records (TreeModel,
TreeWorkspace, TreeOutputs) built once by the caller, their arrays
preallocated. Importing this module without numba raises ImportError
(impact_drake.impact.COMPILED_KERNELS_AVAILABLE).
"""

import typing

import numba
import numpy as np

from impact_drake.impact import note_first_compile
from impact_drake.impact.compiled import F1, F2, I1, R1, R2

note_first_compile(__file__, 10)

F3 = numba.float64[:, :, :]
R3 = numba.types.Array(numba.float64, 3, "A", readonly=True)
I2 = numba.types.Array(numba.int64, 2, "A", readonly=True)

_Vector3 = numba.types.UniTuple(numba.float64, 3)


# As compiled.py's records: NamedTuples built once by the caller
# (compiled_kinematics.CompiledTreeKinematics) and passed as tuple(record),
# which numba converts element by element to the declared types.
class TreeModel(typing.NamedTuple):
    """The tree and its points, fixed for a plant (bodies parents first)."""
    parent: np.ndarray             # body k's parent (-1: world), nb
    position_index: np.ndarray     # q index of body k's revolute joint (-1: weld)
    velocity_index: np.ndarray     # v index of it (-1: weld)
    X_PF: np.ndarray               # the joint frame F in the parent (a weld: the whole pose)
    axis_F: np.ndarray             # the revolute joint's unit axis in F (nb x 3)
    X_MB: np.ndarray               # the body in the joint's child frame M (a weld: identity)
    mass: np.ndarray               # nb
    com_B: np.ndarray              # nb x 3
    inertia_com_B: np.ndarray      # about the centre of mass, in B (nb x 3 x 3)
    reflected_inertia: np.ndarray  # added to M's diagonal (nv)
    gravity: np.ndarray            # in world (3)
    point_body: np.ndarray         # point i's frame F is on body point_body[i]
    X_BF: np.ndarray               # at pose X_BF[i] in it (npts x 3 x 4)
    crb_bodies: np.ndarray         # 1 when body k is in point i's CRB (npts x nb)


class TreeWorkspace(typing.NamedTuple):
    """Per body (nb rows): the poses of M and B, motion subspace, velocity,
    velocity-product acceleration, force and spatial inertia, all at Wo."""
    X_WM: np.ndarray               # nb x 3 x 4
    X_WB: np.ndarray               # nb x 3 x 4
    S: np.ndarray                  # nb x 6
    V: np.ndarray                  # nb x 6
    A: np.ndarray                  # nb x 6
    f: np.ndarray                  # nb x 6
    I: np.ndarray                  # nb x 6 x 6


class TreeOutputs(typing.NamedTuple):
    """What tree_quantities writes (compiled_kinematics.TreeKinematics)."""
    M: np.ndarray                  # nv x nv
    h: np.ndarray                  # nv
    X_WF: np.ndarray               # npts x 3 x 4
    J_V: np.ndarray                # npts x 6 x nv
    bias_V: np.ndarray             # npts x 6
    crb_mass: np.ndarray           # npts
    crb_com: np.ndarray            # npts x 3
    crb_inertia: np.ndarray        # npts x 3 x 3


TREE_MODEL = numba.types.Tuple((I1, I1, I1, R3, R2, R3, R1, R2, R3, R1, R1, I1, R3, I2))
TREE_WORKSPACE = numba.types.Tuple((F3, F3, F2, F2, F2, F2, F3))
TREE_OUTPUTS = numba.types.Tuple((F2, F1, F3, F3, F2, F1, F2, F3))


@numba.njit(_Vector3(numba.float64, numba.float64, numba.float64,
                     numba.float64, numba.float64, numba.float64), cache=True)
def _cross(a0, a1, a2, b0, b1, b2):
    """a x b."""
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@numba.njit(numba.void(R2, R2, F2), cache=True)
def _compose(X_AB, X_BC, X_AC):
    """X_AC = X_AB X_BC for poses [R | p]; X_AC may be X_AB (row by row)."""
    for r in range(3):
        a0, a1, a2, a3 = X_AB[r, 0], X_AB[r, 1], X_AB[r, 2], X_AB[r, 3]
        for c in range(4):
            X_AC[r, c] = a0 * X_BC[0, c] + a1 * X_BC[1, c] + a2 * X_BC[2, c]
        X_AC[r, 3] += a3


@numba.njit(numba.void(F2, R1, numba.float64), cache=True)
def _rotate_about_axis(X, axis, angle):
    """R <- R R(axis, angle) in place, R(axis, angle) by Rodrigues' formula
    (the revolute joint's X_FM)."""
    x, y, z = axis[0], axis[1], axis[2]
    s, c = np.sin(angle), np.cos(angle)
    t = 1.0 - c
    r00, r01, r02 = c + t * x * x, t * x * y - s * z, t * x * z + s * y
    r10, r11, r12 = t * x * y + s * z, c + t * y * y, t * y * z - s * x
    r20, r21, r22 = t * x * z - s * y, t * y * z + s * x, c + t * z * z
    for r in range(3):
        a0, a1, a2 = X[r, 0], X[r, 1], X[r, 2]
        X[r, 0] = a0 * r00 + a1 * r10 + a2 * r20
        X[r, 1] = a0 * r01 + a1 * r11 + a2 * r21
        X[r, 2] = a0 * r02 + a1 * r12 + a2 * r22


@numba.njit(numba.void(R2, numba.float64, R1, R2, F2), cache=True)
def _spatial_inertia_at_origin(X_WB, mass, com_B, inertia_com_B, I):
    """I: the body's spatial inertia at Wo in world coordinates, from its mass,
    centre of mass and rotational inertia about it in its frame B
    (Featherstone ch. 2): [[I_cm + m [c][c]^T, m [c]], [m [c]^T, m 1]]."""
    for r in range(3):  # R I_cm R^T
        t0 = X_WB[r, 0] * inertia_com_B[0, 0] + X_WB[r, 1] * inertia_com_B[1, 0] \
            + X_WB[r, 2] * inertia_com_B[2, 0]
        t1 = X_WB[r, 0] * inertia_com_B[0, 1] + X_WB[r, 1] * inertia_com_B[1, 1] \
            + X_WB[r, 2] * inertia_com_B[2, 1]
        t2 = X_WB[r, 0] * inertia_com_B[0, 2] + X_WB[r, 1] * inertia_com_B[1, 2] \
            + X_WB[r, 2] * inertia_com_B[2, 2]
        for k in range(3):
            I[r, k] = t0 * X_WB[k, 0] + t1 * X_WB[k, 1] + t2 * X_WB[k, 2]
    c0 = X_WB[0, 3] + X_WB[0, 0] * com_B[0] + X_WB[0, 1] * com_B[1] + X_WB[0, 2] * com_B[2]
    c1 = X_WB[1, 3] + X_WB[1, 0] * com_B[0] + X_WB[1, 1] * com_B[1] + X_WB[1, 2] * com_B[2]
    c2 = X_WB[2, 3] + X_WB[2, 0] * com_B[0] + X_WB[2, 1] * com_B[1] + X_WB[2, 2] * com_B[2]
    m0, m1, m2 = mass * c0, mass * c1, mass * c2
    I[0, 0] += m1 * c1 + m2 * c2
    I[1, 1] += m0 * c0 + m2 * c2
    I[2, 2] += m0 * c0 + m1 * c1
    I[0, 1] -= m0 * c1
    I[1, 0] -= m0 * c1
    I[0, 2] -= m0 * c2
    I[2, 0] -= m0 * c2
    I[1, 2] -= m1 * c2
    I[2, 1] -= m1 * c2
    for r in range(3):
        for k in range(3):
            I[3 + r, 3 + k] = mass if r == k else 0.0
        I[r, 3 + r] = I[3 + r, r] = 0.0
    I[0, 4], I[0, 5], I[1, 5] = -m2, m1, -m0
    I[1, 3], I[2, 3], I[2, 4] = m2, -m1, m0
    I[4, 0], I[5, 0], I[5, 1] = -m2, m1, -m0
    I[3, 1], I[3, 2], I[4, 2] = m2, -m1, m0


@numba.njit(numba.void(R1, R1, TREE_MODEL, TREE_WORKSPACE), cache=True)
def _forward_pass(q, v, tree, work):
    """Recursive Newton-Euler's forward pass (Featherstone Table 5.1), parents
    first: each body's poses X_WM, X_WB (forward kinematics), motion subspace
    S, velocity V, velocity-product acceleration A (vdot = 0, no gravity),
    spatial inertia I at Wo and its own force f = I (A - [0; g]) + V x* (I V),
    the base accelerating at -gravity."""
    (parent, position_index, velocity_index, X_PF, axis_F, X_MB, mass, com_B, inertia_com_B,
     _, gravity, _, _, _) = tree
    X_WM, X_WB, S, V, A, f, I = work
    for k in range(len(parent)):
        p, d = parent[k], velocity_index[k]
        if p < 0:
            X_WM[k, :, :] = X_PF[k]
        else:
            _compose(X_WB[p], X_PF[k], X_WM[k])
        for r in range(6):
            S[k, r] = 0.0
            V[k, r] = 0.0 if p < 0 else V[p, r]
            A[k, r] = 0.0 if p < 0 else A[p, r]
        if d >= 0:
            _rotate_about_axis(X_WM[k], axis_F[k], q[position_index[k]])
            for r in range(3):
                S[k, r] = (X_WM[k, r, 0] * axis_F[k, 0] + X_WM[k, r, 1] * axis_F[k, 1]
                           + X_WM[k, r, 2] * axis_F[k, 2])
            S[k, 3], S[k, 4], S[k, 5] = _cross(X_WM[k, 0, 3], X_WM[k, 1, 3], X_WM[k, 2, 3],
                                               S[k, 0], S[k, 1], S[k, 2])
            rate = v[d]
            for r in range(6):
                V[k, r] += S[k, r] * rate
            # A += V x S qdot (Table 5.1's c_k, as V_parent x S = V x S).
            w0, w1, w2 = _cross(V[k, 0], V[k, 1], V[k, 2], S[k, 0], S[k, 1], S[k, 2])
            u0, u1, u2 = _cross(V[k, 0], V[k, 1], V[k, 2], S[k, 3], S[k, 4], S[k, 5])
            t0, t1, t2 = _cross(V[k, 3], V[k, 4], V[k, 5], S[k, 0], S[k, 1], S[k, 2])
            A[k, 0] += w0 * rate
            A[k, 1] += w1 * rate
            A[k, 2] += w2 * rate
            A[k, 3] += (u0 + t0) * rate
            A[k, 4] += (u1 + t1) * rate
            A[k, 5] += (u2 + t2) * rate
        _compose(X_WM[k], X_MB[k], X_WB[k])
        _spatial_inertia_at_origin(X_WB[k], mass[k], com_B[k], inertia_com_B[k], I[k])
        # f = I (A - [0; g]) + V x* (I V), the momentum I V first held in f.
        for r in range(6):
            value = 0.0
            for c in range(6):
                value += I[k, r, c] * V[k, c]
            f[k, r] = value
        n0, n1, n2 = _cross(V[k, 0], V[k, 1], V[k, 2], f[k, 0], f[k, 1], f[k, 2])
        m0, m1, m2 = _cross(V[k, 3], V[k, 4], V[k, 5], f[k, 3], f[k, 4], f[k, 5])
        l0, l1, l2 = _cross(V[k, 0], V[k, 1], V[k, 2], f[k, 3], f[k, 4], f[k, 5])
        gyroscopic = (n0 + m0, n1 + m1, n2 + m2, l0, l1, l2)
        for r in range(6):
            value = gyroscopic[r]
            for c in range(3):
                value += I[k, r, c] * A[k, c] + I[k, r, 3 + c] * (A[k, 3 + c] - gravity[c])
            f[k, r] = value


@numba.njit(numba.void(R1, I2, R3, F1, F2, F3), cache=True)
def _composite_body_inertias(mass, crb_bodies, I, crb_mass, crb_com, crb_inertia):
    """Each point's composite rigid body: its bodies' spatial inertias at Wo
    (I, each body's own, as _forward_pass leaves them) summed (Featherstone
    ch. 2), as crb_mass, crb_com and crb_inertia, the rotational inertia
    shifted from Wo to the centre of mass."""
    for i in range(len(crb_mass)):
        crb_mass[i] = 0.0
        crb_com[i, :] = 0.0
        crb_inertia[i, :, :] = 0.0
        for k in range(len(mass)):
            if crb_bodies[i, k]:
                crb_mass[i] += mass[k]
                crb_com[i, 0] += I[k, 2, 4]  # m c
                crb_com[i, 1] += I[k, 0, 5]
                crb_com[i, 2] += I[k, 1, 3]
                for r in range(3):
                    for c in range(3):
                        crb_inertia[i, r, c] += I[k, r, c]  # about Wo
        m = crb_mass[i]
        for r in range(3):
            crb_com[i, r] /= m
        c_squared = crb_com[i, 0] ** 2 + crb_com[i, 1] ** 2 + crb_com[i, 2] ** 2
        for r in range(3):
            for c in range(3):
                crb_inertia[i, r, c] -= m * ((c_squared if r == c else 0.0)
                                             - crb_com[i, r] * crb_com[i, c])


@numba.njit(numba.void(I1, I1, R2, F2, F1), cache=True)
def _bias_forces(parent, velocity_index, S, f, h):
    """Recursive Newton-Euler's backward pass (Featherstone Table 5.1),
    children first: h = S^T f, each body's force then summed into its
    parent's; with _forward_pass's f (vdot = 0, the base at -gravity),
    h = C(q, v) v - tau_g (no joint damping: Drake's CalcBiasTerm has none)."""
    for k in range(len(parent) - 1, -1, -1):
        p, d = parent[k], velocity_index[k]
        if d >= 0:
            value = 0.0
            for r in range(6):
                value += S[k, r] * f[k, r]
            h[d] = value
        if p >= 0:
            for r in range(6):
                f[p, r] += f[k, r]


@numba.njit(numba.void(I1, I1, R1, R2, F2, F3, F2), cache=True)
def _mass_matrix(parent, velocity_index, reflected_inertia, S, F, I, M):
    """The composite-rigid-body algorithm (Featherstone Table 6.2), children
    first: I[k] becomes body k's composite inertia, F[k] = I^c S (F a free
    nb x 6 workspace), M[d, d_j] = S_j^T F[k] for each ancestor joint j, and
    reflected_inertia on M's diagonal."""
    M[:, :] = 0.0
    for k in range(len(parent) - 1, -1, -1):
        p, d = parent[k], velocity_index[k]
        if d >= 0:
            for r in range(6):
                value = 0.0
                for c in range(6):
                    value += I[k, r, c] * S[k, c]
                F[k, r] = value
            j = k
            while j >= 0:
                dj = velocity_index[j]
                if dj >= 0:
                    value = 0.0
                    for r in range(6):
                        value += S[j, r] * F[k, r]
                    M[d, dj] = M[dj, d] = value
                j = parent[j]
            M[d, d] += reflected_inertia[d]
        if p >= 0:
            for r in range(6):
                for c in range(6):
                    I[p, r, c] += I[k, r, c]


@numba.njit(numba.void(TREE_MODEL, TREE_WORKSPACE, F3, F3, F2), cache=True)
def _point_kinematics(tree, work, X_WF, J_V, bias_V):
    """Each point frame F: its pose X_WF (forward kinematics), its spatial
    Jacobian J_V, columns [s; s x (p_WF - p_joint)] of its body's ancestor
    joints, and its bias acceleration bias_V = [alpha; a_Wo + alpha x p_WF +
    w x v_WF] at vdot = 0 (Fo's classical acceleration, Featherstone ch. 2)."""
    parent, _, velocity_index, _, _, _, _, _, _, _, _, point_body, X_BF, _ = tree
    _, X_WB, S, V, A, _, _ = work
    for i in range(len(point_body)):
        b = point_body[i]
        _compose(X_WB[b], X_BF[i], X_WF[i])
        x, y, z = X_WF[i, 0, 3], X_WF[i, 1, 3], X_WF[i, 2, 3]
        J_V[i, :, :] = 0.0
        j = b
        while j >= 0:
            dj = velocity_index[j]
            if dj >= 0:
                e = _cross(S[j, 0], S[j, 1], S[j, 2], x, y, z)
                for r in range(3):
                    J_V[i, r, dj], J_V[i, 3 + r, dj] = S[j, r], S[j, 3 + r] + e[r]
            j = parent[j]
        w0, w1, w2 = V[b, 0], V[b, 1], V[b, 2]
        e0, e1, e2 = _cross(w0, w1, w2, x, y, z)
        v0, v1, v2 = V[b, 3] + e0, V[b, 4] + e1, V[b, 5] + e2
        tangential = _cross(A[b, 0], A[b, 1], A[b, 2], x, y, z)
        centripetal = _cross(w0, w1, w2, v0, v1, v2)
        for r in range(3):
            bias_V[i, r] = A[b, r]
            bias_V[i, 3 + r] = A[b, 3 + r] + tangential[r] + centripetal[r]


@numba.njit(numba.void(R1, R1, TREE_MODEL, TREE_WORKSPACE, TREE_OUTPUTS), cache=True)
def tree_quantities(q, v, tree, work, out):
    """The tree's M, h = C(q, v) v - tau_g and, for each point frame F, its pose,
    spatial Jacobian, bias acceleration and its composite rigid body's inertia,
    in world coordinates; `tree` a TreeModel, `work` a TreeWorkspace, `out` the
    TreeOutputs it writes, each as a tuple. The stages, in this order (each
    reads what the ones before leave in `work`):
      _forward_pass: poses, velocities, accelerations, inertias, forces;
      _composite_body_inertias: crb_mass, crb_com, crb_inertia (npts), before
        the mass matrix sums the bodies' inertias into composites;
      _bias_forces: h (nv), recursive Newton-Euler (Table 5.1);
      _mass_matrix: M (nv x nv), composite rigid bodies (Table 6.2), with
        f as its workspace;
      _point_kinematics: X_WF (npts x 3 x 4), J_V (npts x 6 x nv, rows
        [angular; translational], V_WF = J_V v), bias_V (npts x 6,
        A_WF = J_V vdot + bias_V).
    One compiled call a tick (CompiledTreeKinematics.Calc) runs them all.
    """
    parent, _, velocity_index, _, _, _, mass, _, _, reflected_inertia, _, _, _, crb_bodies = tree
    _, _, S, _, _, f, I = work
    M, h, X_WF, J_V, bias_V, crb_mass, crb_com, crb_inertia = out
    if len(q) != M.shape[0] or len(v) != M.shape[0]:
        raise ValueError("q and v must each have nv entries")
    _forward_pass(q, v, tree, work)
    _composite_body_inertias(mass, crb_bodies, I, crb_mass, crb_com, crb_inertia)
    _bias_forces(parent, velocity_index, S, f, h)
    _mass_matrix(parent, velocity_index, reflected_inertia, S, f, I, M)
    _point_kinematics(tree, work, X_WF, J_V, bias_V)
