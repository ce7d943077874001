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
loaded from numba's cache) when this module is first imported; outputs and
workspace are preallocated by the caller. Importing this module without
numba raises ImportError (impact_drake.impact.COMPILED_KERNELS_AVAILABLE).
"""

import numba
import numpy as np

from impact_drake.impact import note_first_compile
from impact_drake.impact.compiled import F1, F2, I1, R1, R2

note_first_compile(__file__, 10)

F3 = numba.float64[:, :, :]
R3 = numba.types.Array(numba.float64, 3, "A", readonly=True)
I2 = numba.types.Array(numba.int64, 2, "A", readonly=True)

_Vector3 = numba.types.UniTuple(numba.float64, 3)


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


@numba.njit(numba.void(
    R1, R1, I1, I1, I1, R3, R2, R3, R1, R2, R3, R1, R1, I1, R3, I2,
    F3, F3, F2, F2, F2, F2, F3,
    F2, F1, F3, F3, F2, F1, F2, F3), cache=True)
def tree_quantities(q, v, parent, position_index, velocity_index, X_PF, axis_F, X_MB,
                    mass, com_B, inertia_com_B, reflected_inertia, gravity,
                    point_body, X_BF, crb_bodies,
                    X_WM, X_WB, S, V, A, f, I,
                    M, h, X_WF, J_V, bias_V, crb_mass, crb_com, crb_inertia):
    """The tree's M, h = C(q, v) v - tau_g and, for each point frame F, its pose,
    spatial Jacobian, bias acceleration and its composite rigid body's inertia.

    The tree: body k's parent (-1: world) and joint, a revolute joint about
    axis_F[k] (unit, in its frame F) with angle q[position_index[k]] and rate
    v[velocity_index[k]], or a weld (both indices -1); X_PF[k] the joint frame
    F in the parent (for a weld, the whole parent-to-body pose), X_MB[k] the
    body in the joint's child frame M (the identity for a weld); mass, com_B,
    inertia_com_B (about the centre of mass, in B) the body's inertia;
    reflected_inertia (nv) added to M's diagonal; gravity (3) in world.
    The points: F's body point_body[i] and pose X_BF[i] in it; crb_bodies[i, k]
    is 1 when body k belongs to point i's composite rigid body, else 0.

    Workspace (nb rows): X_WM, X_WB (nb x 3 x 4), S, V, A, f (nb x 6),
    I (nb x 6 x 6). Writes, in world coordinates:
      M (nv x nv): the mass matrix, composite-rigid-body algorithm (Table 6.2);
      h (nv): C(q, v) v - tau_g, recursive Newton-Euler (Table 5.1) with vdot = 0
        and the base accelerating at -gravity (no joint damping: Drake's
        CalcBiasTerm has none);
      X_WF (npts x 3 x 4): F's pose [R_WF | p_WF], forward kinematics;
      J_V (npts x 6 x nv): rows [angular; translational] of F's spatial velocity
        at Fo, V_WF = J_V v;
      bias_V (npts x 6): [alpha; a_Fo] at vdot = 0, A_WF = J_V vdot + bias_V;
      crb_mass, crb_com (npts x 3), crb_inertia (npts x 3 x 3, about the CRB's
        centre of mass): the CRB's inertia, its bodies' spatial inertias summed.
    One kernel of about 160 lines on purpose: its four passes share the
    workspace, and one compiled call a tick (CompiledTreeKinematics.Calc) runs them.
    """
    nb, nv, npts = len(parent), M.shape[0], len(point_body)
    if len(q) != nv or len(v) != nv:
        raise ValueError("q and v must each have nv entries")
    M[:, :] = 0.0
    crb_mass[:] = 0.0
    crb_com[:, :] = 0.0
    crb_inertia[:, :, :] = 0.0
    # Forward pass: poses, motion subspaces S, velocities V, velocity-product
    # accelerations A (vdot = 0, no gravity), each body's own force f (Table 5.1).
    for k in range(nb):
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
        for i in range(npts):
            if crb_bodies[i, k]:
                crb_mass[i] += mass[k]
                crb_com[i, 0] += I[k, 2, 4]  # m c
                crb_com[i, 1] += I[k, 0, 5]
                crb_com[i, 2] += I[k, 1, 3]
                for r in range(3):
                    for c in range(3):
                        crb_inertia[i, r, c] += I[k, r, c]  # about Wo
    # Backward pass: h = S^T f (Table 5.1) and M from the composite inertias
    # (Table 6.2), children before parents.
    for k in range(nb - 1, -1, -1):
        p, d = parent[k], velocity_index[k]
        if d >= 0:
            value = 0.0
            for r in range(6):
                value += S[k, r] * f[k, r]
            h[d] = value
        if p >= 0:
            for r in range(6):
                f[p, r] += f[k, r]
        if d >= 0:
            for r in range(6):  # f[k] is free: F = I^c S
                value = 0.0
                for c in range(6):
                    value += I[k, r, c] * S[k, c]
                f[k, r] = value
            j = k
            while j >= 0:
                dj = velocity_index[j]
                if dj >= 0:
                    value = 0.0
                    for r in range(6):
                        value += S[j, r] * f[k, r]
                    M[d, dj] = M[dj, d] = value
                j = parent[j]
            M[d, d] += reflected_inertia[d]
        if p >= 0:
            for r in range(6):
                for c in range(6):
                    I[p, r, c] += I[k, r, c]
    # The points: F's pose, Jacobian columns [s; s x (p_WF - p_joint)] and bias
    # [alpha; a_Wo + alpha x p_WF + w x v_WF] (Fo's classical acceleration, ch. 2).
    for i in range(npts):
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
        # The CRB: centre of mass, then its inertia shifted from Wo to it.
        m = crb_mass[i]
        for r in range(3):
            crb_com[i, r] /= m
        c_squared = crb_com[i, 0] ** 2 + crb_com[i, 1] ** 2 + crb_com[i, 2] ** 2
        for r in range(3):
            for c in range(3):
                crb_inertia[i, r, c] -= m * ((c_squared if r == c else 0.0)
                                             - crb_com[i, r] * crb_com[i, c])
