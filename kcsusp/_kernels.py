"""Compiled kernels (numba) for the batched assembly of ball joints and chassis bushings.

The same formulas as :mod:`kcsusp.batched` (which stays the reference and the fallback when
numba is absent), written as loops that numba compiles: the assembly of the tangent is the
solver's hot path and its cost in pure numpy is interpreter overhead on 3x33 arrays.
Imported lazily by :mod:`kcsusp.batched`; compiled on first use and cached on disk.
"""

from __future__ import annotations

import numpy as np
from numba import njit

SERIES_BELOW = 0.15  # [rad], as kinematics.C_SERIES_BELOW


@njit(cache=True)
def _skew(v):
    S = np.zeros((3, 3))
    S[0, 1], S[0, 2] = -v[2], v[1]
    S[1, 0], S[1, 2] = v[2], -v[0]
    S[2, 0], S[2, 1] = -v[1], v[0]
    return S


@njit(cache=True)
def _c_coeff(t):
    """kinematics._c_coeff, compiled (numba cannot call the Python one); the kernel tests
    compare the two paths."""
    if t < SERIES_BELOW:
        t2 = t * t
        return (1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2 ** 3 / 1209600.0 + t2 ** 4 / 47900160.0,
                1.0 / 360.0 + t2 / 7560.0 + t2 * t2 / 201600.0 + t2 ** 3 / 5987520.0)
    half = 0.5 * t
    cot = np.cos(half) / np.sin(half)
    csc2 = 1.0 / np.sin(half) ** 2
    c = 1.0 / (t * t) - cot / (2.0 * t)
    dc = -2.0 / t ** 3 + csc2 / (4.0 * t) + cot / (2.0 * t * t)
    return c, dc / t


@njit(cache=True)
def ball_residual(p1, p2, Ua, Wa, Ub, Wb):
    """phi [3k] and J [3k, nv] of k ball joints (phi = p2 - p1, world axes)."""
    k = p1.shape[0]
    n = Ub.shape[2]
    phi = np.empty(3 * k)
    J = np.empty((3 * k, n))
    for i in range(k):
        Jpb = Ub[i] - _skew(p2[i]) @ Wb[i]
        Jpa = Ua[i] - _skew(p1[i]) @ Wa[i]
        for r in range(3):
            phi[3 * i + r] = p2[i, r] - p1[i, r]
        J[3 * i:3 * i + 3] = Jpb - Jpa
    return phi, J


@njit(cache=True)
def ball_hessian(p1, p2, Ua, Wa, Ub, Wb, lam, O):
    """sum_i lambda_i . d2 phi_i [nv, nv] (symmetric)."""
    k = p1.shape[0]
    n = Ub.shape[2]
    A = np.zeros((n, n))
    for i in range(k):
        Sf = _skew(lam[i])
        Jpb = Ub[i] - _skew(p2[i]) @ Wb[i]
        Jpa = Ua[i] - _skew(p1[i]) @ Wa[i]
        A += (Sf @ Wb[i]).T @ Jpb - (Sf @ Wa[i]).T @ Jpa
    OA = O * A
    return OA + OA.T


@njit(cache=True)
def chassis_bushings(Ri, Rj, pi, pj, theta, kt, kr, Ub, Wb, O, hessian):
    """Energy, gradient [nv] and Hessian [nv, nv] of k bushings whose frame I is on the
    chassis (see kcsusp.elements.Bushing for the formulas)."""
    k = Ri.shape[0]
    n = Ub.shape[2]
    V = 0.0
    g = np.zeros(n)
    B1 = np.zeros((n, n))
    Wm = np.zeros((n, n))
    Hk = np.zeros((n, n))
    eye = np.eye(3)
    for i in range(k):
        th = theta[i]
        d = Ri[i].T @ (pj[i] - pi[i])
        t = np.sqrt(th @ th)
        c, dct = _c_coeff(t)
        S = _skew(th)
        Jl = eye + 0.5 * S + c * (S @ S)
        tau = kr[i] * th
        f = -(Ri[i] @ (kt[i] * d))
        m = -(Rj[i] @ (Jl.T @ tau))
        Gw = Wb[i]
        Gp = Ub[i] - _skew(pj[i]) @ Gw
        V += 0.5 * (d @ (kt[i] * d)) + 0.5 * (th @ tau)
        g -= Gp.T @ f + Gw.T @ m
        if hessian:
            B1 += Gp.T @ (_skew(f) @ Gw)
            Wm += Gw.T @ (_skew(m) @ Gw)
            RtGp = Ri[i].T @ Gp
            KRtGp = RtGp.copy()
            for r in range(3):
                KRtGp[r] *= kt[i, r]
            Hk += RtGp.T @ KRtGp
            td = th @ tau
            tt = th @ th
            w = th * td - tau * tt
            dJ = 0.5 * _skew(tau) + dct * np.outer(w, th) + c * (td * eye + np.outer(th, tau)
                                                                  - 2.0 * np.outer(tau, th))
            N = Jl.T.copy()
            for col in range(3):
                N[:, col] *= kr[i, col]
            N += dJ
            RtW = Rj[i].T @ Gw
            Hk += RtW.T @ ((N @ Jl) @ RtW)
    H = np.zeros((n, n))
    if hessian:
        H = -(O.T * (B1 - B1.T) + B1.T + O.T * Wm) + Hk + Wm
    return V, g, H


@njit(cache=True)
def wheel_load(U, W, wc, c, a, F, M, ft, radius, moving, O, hessian):
    """Generalised force Q [n] of a wheel load and dQ/dv [n, n] (see kcsusp.loads):
    force F at the point c, moment M, traction ft at the wheel centre wc; for a moving load
    point c follows the contact point as the spin axis a turns."""
    n = U.shape[1]
    Jc = U - _skew(c) @ W
    Jwc = U - _skew(wc) @ W
    Q = Jc.T @ F + W.T @ M + Jwc.T @ ft
    dQ = np.zeros((n, n))
    if not hessian:
        return Q, dQ
    eye = np.eye(3)
    if moving:
        z = np.array([0.0, 0.0, 1.0])
        g = z - a[2] * a
        ng = np.sqrt(g @ g)
        nn = g / ng
        dg_da = -(np.outer(a, z) + a[2] * eye)
        dn_dg = (eye - np.outer(nn, nn)) / ng
        Jcp = -radius * (dn_dg @ dg_da)
        Vc = Jwc + Jcp @ (-(_skew(a) @ W))
    else:
        Vc = Jc
    S = _skew(F) @ W
    B1 = Jc.T @ S
    dQ = O.T * (B1 - B1.T) + S.T @ Vc + O.T * (W.T @ (_skew(M) @ W))
    if ft[0] != 0.0 or ft[1] != 0.0 or ft[2] != 0.0:
        A = (_skew(ft) @ W).T @ Jwc
        OA = O * A
        dQ += OA + OA.T
    return Q, dQ


@njit(cache=True)
def coil_spring(Ua, Wa, Ub, Wb, p1, p2, rate, free_length, O, hessian):
    """Energy, gradient [n] and Hessian [n, n] of a linear spring between material points
    p1 (body A) and p2 (body B), as kcsusp.elements.CoilSpring."""
    n = Ub.shape[1]
    r = p2 - p1
    L = np.sqrt(r @ r)
    e = r / L
    S = rate * (L - free_length)
    G = (Ub - _skew(p2) @ Wb) - (Ua - _skew(p1) @ Wa)
    t = S * e
    g = G.T @ t
    V = 0.5 * rate * (L - free_length) ** 2
    H = np.zeros((n, n))
    if not hessian:
        return V, g, H
    Ge = e @ G
    Gperp = G - np.outer(e, Ge)
    H = rate * np.outer(Ge, Ge) + (S / L) * (Gperp.T @ Gperp)
    Jb = Ub - _skew(p2) @ Wb
    Ab = (_skew(t) @ Wb).T @ Jb
    Ja = Ua - _skew(p1) @ Wa
    Aa = (_skew(t) @ Wa).T @ Ja
    OA = O * (Ab - Aa)
    H += OA + OA.T
    return V, g, H


@njit(cache=True)
def assembly_bushing_rows(A, row, J, R, t, parent, local_R, local_t, fi, fj, ja, jb, S, nsel):
    """Fill ``A[row:]`` with the rigid-in-kinematic-mode rows of the bushings (as
    kcsusp.stability._AssemblyPlan.matrix): for bushing k, the first ``nsel[k]`` rows of
    ``S[k]`` applied to (R_i^T (dU - p x dW), R_i^T dW), the relative velocity of the
    material points at the J frame's origin p and the relative angular velocity, in frame I."""
    nv = J.shape[2]
    x = np.empty(6)
    Ri = np.empty((3, 3))
    p = np.empty(3)
    for k in range(fi.shape[0]):
        a, b = ja[k], jb[k]
        ji, jj, li, lj = parent[fi[k]], parent[fj[k]], fi[k], fj[k]
        for r in range(3):  # frame I's rotation, frame J's origin (joint placement times local placement)
            p[r] = t[jj, r] + R[jj, r, 0] * local_t[lj, 0] + R[jj, r, 1] * local_t[lj, 1] + R[jj, r, 2] * local_t[lj, 2]
            for c in range(3):
                Ri[r, c] = (R[ji, r, 0] * local_R[li, 0, c] + R[ji, r, 1] * local_R[li, 1, c]
                            + R[ji, r, 2] * local_R[li, 2, c])
        for c in range(nv):
            du0 = J[b, 0, c] - J[a, 0, c]
            du1 = J[b, 1, c] - J[a, 1, c]
            du2 = J[b, 2, c] - J[a, 2, c]
            dw0 = J[b, 3, c] - J[a, 3, c]
            dw1 = J[b, 4, c] - J[a, 4, c]
            dw2 = J[b, 5, c] - J[a, 5, c]
            v0 = du0 - (p[1] * dw2 - p[2] * dw1)
            v1 = du1 - (p[2] * dw0 - p[0] * dw2)
            v2 = du2 - (p[0] * dw1 - p[1] * dw0)
            for r in range(3):  # R_i^T v, R_i^T dw
                x[r] = Ri[0, r] * v0 + Ri[1, r] * v1 + Ri[2, r] * v2
                x[3 + r] = Ri[0, r] * dw0 + Ri[1, r] * dw1 + Ri[2, r] * dw2
            for s in range(nsel[k]):
                acc = 0.0
                for r in range(6):
                    acc += S[k, s, r] * x[r]
                A[row + s, c] = acc
        row += nsel[k]
    return row


@njit(cache=True)
def rate_limits(J, tv, idx, p):
    """(largest speed of the points ``p`` [k, 3, m] on joints ``idx + 1`` [m per unit of the
    path parameter], largest angular speed of any body [rad per unit]) along the tangent
    ``tv`` [nv] (as kcsusp.path._rate_limits): J [njoints, 6, nv] WORLD joint Jacobians,
    joint 0 the chassis."""
    nj, nv = J.shape[0], J.shape[2]
    tw = np.zeros((nj, 6))
    wmax = 0.0
    for j in range(1, nj):
        for r in range(6):
            acc = 0.0
            for c in range(nv):
                acc += J[j, r, c] * tv[c]
            tw[j, r] = acc
        w2 = tw[j, 3] ** 2 + tw[j, 4] ** 2 + tw[j, 5] ** 2
        if w2 > wmax:
            wmax = w2
    vmax = 0.0
    for k in range(idx.shape[0]):
        j = idx[k] + 1
        v0 = tw[j, 0] + tw[j, 4] * p[k, 2] - tw[j, 5] * p[k, 1]
        v1 = tw[j, 1] + tw[j, 5] * p[k, 0] - tw[j, 3] * p[k, 2]
        v2 = tw[j, 2] + tw[j, 3] * p[k, 1] - tw[j, 4] * p[k, 0]
        v = v0 * v0 + v1 * v1 + v2 * v2
        if v > vmax:
            vmax = v
    return np.sqrt(vmax), np.sqrt(wmax)


# ---------------------------------------------------------------------------------------------
# The fused assembly (kcsusp.fused): every chassis bushing, ball joint, coil spring and wheel
# load of a problem in one call, each on the tangent columns of its own bodies, read from the
# joint placements and the stacked WORLD joint Jacobians and written into the full arrays.

LOG3_PREC = np.finfo(np.float64).eps ** (1.0 / 3.0)  # pinocchio's TaylorSeriesExpansion precision<2>


@njit(cache=True)
def _frame_placement(R, t, parent, local_R, local_t, f, Rf, pf):
    """World rotation ``Rf`` and origin ``pf`` of frame ``f``: its joint's placement times
    the frame's fixed placement on the joint."""
    j = parent[f]
    for r in range(3):
        pf[r] = t[j, r] + R[j, r, 0] * local_t[f, 0] + R[j, r, 1] * local_t[f, 1] + R[j, r, 2] * local_t[f, 2]
        for c in range(3):
            Rf[r, c] = R[j, r, 0] * local_R[f, 0, c] + R[j, r, 1] * local_R[f, 1, c] + R[j, r, 2] * local_R[f, 2, c]


@njit(cache=True)
def _log3(R, out):
    """pinocchio's log3 of the rotation ``R`` into ``out`` [3] (the same steps: renormalised
    columns, the angle from the trace, ``theta / sin(theta)`` times the skew part, its series
    below the same precision). False near a half turn, where pinocchio switches to another
    formula (the caller then takes the reference path)."""
    c0 = R[:, 0] / np.sqrt(R[0, 0] ** 2 + R[1, 0] ** 2 + R[2, 0] ** 2)
    c1 = R[:, 1] / np.sqrt(R[0, 1] ** 2 + R[1, 1] ** 2 + R[2, 1] ** 2)
    c2 = np.empty(3)
    c2[0] = c0[1] * c1[2] - c0[2] * c1[1]
    c2[1] = c0[2] * c1[0] - c0[0] * c1[2]
    c2[2] = c0[0] * c1[1] - c0[1] * c1[0]
    n0 = np.empty(3)
    n0[0] = c1[1] * c2[2] - c1[2] * c2[1]
    n0[1] = c1[2] * c2[0] - c1[0] * c2[2]
    n0[2] = c1[0] * c2[1] - c1[1] * c2[0]
    # Rn = [n0 c1 c2]
    tr = n0[0] + c1[1] + c2[2]
    cos_value = (tr - 1.0) / 2.0
    if not cos_value >= -1.0 + LOG3_PREC:
        return False
    eps = np.finfo(np.float64).eps
    a0 = 0.5 * (c1[2] - c2[1])  # unSkew(Rn): 0.5 (Rn(2,1) - Rn(1,2)), ...
    a1 = 0.5 * (c2[0] - n0[2])
    a2 = 0.5 * (n0[1] - c1[0])
    if tr <= 3.0 - LOG3_PREC:
        theta = np.arccos(cos_value)
    else:
        theta = np.sqrt(2.0 * (1.0 - cos_value) + eps * eps)
    if theta >= LOG3_PREC:
        k = theta / np.sin(theta)
    else:
        n2 = a0 * a0 + a1 * a1 + a2 * a2
        k = 1.0 + n2 / 6.0 + n2 * n2 * 3.0 / 40.0
    out[0], out[1], out[2] = k * a0, k * a1, k * a2
    return True


@njit(cache=True)
def _gather(J, joint, cols, w, U, W):
    """The WORLD twist columns ``U, W`` [3, w] of the body on ``joint`` at the tangent
    columns ``cols[:w]`` (zero for the chassis, joint 0)."""
    for c in range(w):
        col = cols[c]
        for r in range(3):
            U[r, c] = J[joint, r, col]
            W[r, c] = J[joint, 3 + r, col]


@njit(cache=True)
def _gather_pair(J, ja, jb, cols, w, Ua, Wa, Ub, Wb):
    """The twist columns of bodies A and B (joints ``ja``, ``jb``) at ``cols[:w]``, zero for
    the chassis (joint 0)."""
    for r in range(3):
        for c in range(w):
            Ua[r, c] = 0.0
            Wa[r, c] = 0.0
            Ub[r, c] = 0.0
            Wb[r, c] = 0.0
    if ja != 0:
        _gather(J, ja, cols, w, Ua, Wa)
    if jb != 0:
        _gather(J, jb, cols, w, Ub, Wb)


@njit(cache=True)
def _skew_mul(v, W, w, out):
    """``out[:, :w] = skew(v) @ W[:, :w]``."""
    for c in range(w):
        out[0, c] = v[1] * W[2, c] - v[2] * W[1, c]
        out[1, c] = v[2] * W[0, c] - v[0] * W[2, c]
        out[2, c] = v[0] * W[1, c] - v[1] * W[0, c]


@njit(cache=True)
def _point_cols(U, W, p, w, out):
    """``out[:, :w] = U - skew(p) @ W``: the columns of a material point at ``p``."""
    for c in range(w):
        out[0, c] = U[0, c] - (p[1] * W[2, c] - p[2] * W[1, c])
        out[1, c] = U[1, c] - (p[2] * W[0, c] - p[0] * W[2, c])
        out[2, c] = U[2, c] - (p[0] * W[1, c] - p[1] * W[0, c])


@njit(cache=True)
def _add_AtB(A, B, w, scale, out):
    """``out[:w, :w] += scale * A[:, :w]^T B[:, :w]``."""
    for a in range(w):
        a0, a1, a2 = A[0, a] * scale, A[1, a] * scale, A[2, a] * scale
        for b in range(w):
            out[a, b] += a0 * B[0, b] + a1 * B[1, b] + a2 * B[2, b]


@njit(cache=True)
def _rot_T_cols(Rm, A, w, out):
    """``out[:, :w] = Rm^T @ A[:, :w]``."""
    for c in range(w):
        x0, x1, x2 = A[0, c], A[1, c], A[2, c]
        for r in range(3):
            out[r, c] = Rm[0, r] * x0 + Rm[1, r] * x1 + Rm[2, r] * x2


@njit(cache=True)
def _sym_order(A, Osub, w, out):
    """``out[:w, :w] += O*A + (O*A)^T`` (elementwise with the order matrix)."""
    for a in range(w):
        for b in range(w):
            out[a, b] += Osub[a, b] * A[a, b] + Osub[b, a] * A[b, a]


@njit(cache=True)
def fused_assembly(R, t, J, O, parent, local_R, local_t, sup_cols, sup_w, ib, fb, ic, ipl, lam, isp, fsp, iw, fw,
                   g, H, phi, Jc, hessian):
    """Energy of the fused elements, added into ``g`` [nv] and ``H`` [nv, nv], and the ball
    joints' rows written into ``phi`` [m] and ``Jc`` [m, nv]; returns (V, ok). ``R, t``: joint
    placements [njoints, 3, 3], [njoints, 3]; ``J``: [njoints, 6, nv] WORLD joint Jacobians
    (row 0 the chassis, zero); ``O``: the order matrix [nv, nv]; frames by ``parent``,
    ``local_R``, ``local_t``. Each element works on the columns ``sup_cols[s, :sup_w[s]]`` of
    its support set ``s``, with the formulas of :class:`kcsusp.elements.Bushing`,
    :func:`ball_residual`, :func:`ball_hessian`, :func:`coil_spring` and :func:`wheel_load`
    written out as loops on those columns:

    - bushings ``ib[k] = (frame_i, frame_j, joint_a, joint_b, s)``, ``fb[k] = (k_trans, k_rot)``
      (as :class:`kcsusp.elements.Bushing`; body A may be the chassis, joint 0);
    - ball joints ``ic[k] = (frame1, frame2, joint_a, joint_b, s, first row)``, multipliers
      ``lam`` [m];
    - point-on-line rows ``ipl[k] = (point frame, line frame, joint_a, joint_b, s, first row)``
      (as :class:`kcsusp.constraints.PointOnLine`);
    - coil springs ``isp[k] = (frame1, frame2, joint_a, joint_b, s)``, ``fsp[k] = (rate,
      free_length)``;
    - wheel loads ``iw[k] = (knuckle joint, centre frame, s, moving)``, ``fw[k] = (spin axis
      [3], design contact point [3] in the knuckle frame, radius, F [3], M [3], wheel-centre
      force [3])``.

    ``ok`` is False when a bushing is turned near a half turn (the caller then uses the
    reference path)."""
    maxw = sup_cols.shape[1]
    V = 0.0
    Ua = np.zeros((3, maxw))
    Wa = np.zeros((3, maxw))
    Ub = np.zeros((3, maxw))
    Wb = np.zeros((3, maxw))
    Pa = np.zeros((3, maxw))
    Pb = np.zeros((3, maxw))
    Gp = np.zeros((3, maxw))
    Gw = np.zeros((3, maxw))
    Z = np.zeros((3, maxw))
    X = np.zeros((3, maxw))
    Y = np.zeros((3, maxw))
    A = np.zeros((maxw, maxw))
    He = np.zeros((maxw, maxw))
    ge = np.zeros(maxw)
    Osub = np.zeros((maxw, maxw))
    Ri = np.empty((3, 3))
    Rj = np.empty((3, 3))
    Rrel = np.empty((3, 3))
    pi = np.empty(3)
    pj = np.empty(3)
    th = np.empty(3)
    d = np.empty(3)
    f = np.empty(3)
    mm = np.empty(3)
    tau = np.empty(3)
    Jl = np.empty((3, 3))
    Nm = np.empty((3, 3))
    NJ = np.empty((3, 3))
    eye = np.eye(3)
    for k in range(ib.shape[0]):  # bushings
        ja, jb, s = ib[k, 2], ib[k, 3], ib[k, 4]
        w = sup_w[s]
        cols = sup_cols[s]
        _frame_placement(R, t, parent, local_R, local_t, ib[k, 0], Ri, pi)
        _frame_placement(R, t, parent, local_R, local_t, ib[k, 1], Rj, pj)
        for r in range(3):
            for c in range(3):
                Rrel[r, c] = Ri[0, r] * Rj[0, c] + Ri[1, r] * Rj[1, c] + Ri[2, r] * Rj[2, c]
        if not _log3(Rrel, th):
            return V, False
        kt = fb[k, 0:3]
        kr = fb[k, 3:6]
        for r in range(3):
            d[r] = Ri[0, r] * (pj[0] - pi[0]) + Ri[1, r] * (pj[1] - pi[1]) + Ri[2, r] * (pj[2] - pi[2])
        tn = np.sqrt(th[0] ** 2 + th[1] ** 2 + th[2] ** 2)
        cc, dct = _c_coeff(tn)
        S = _skew(th)
        SS = S @ S
        for r in range(3):
            for c in range(3):
                Jl[r, c] = eye[r, c] + 0.5 * S[r, c] + cc * SS[r, c]
            tau[r] = kr[r] * th[r]
        for r in range(3):
            f[r] = -(Ri[r, 0] * kt[0] * d[0] + Ri[r, 1] * kt[1] * d[1] + Ri[r, 2] * kt[2] * d[2])
        for r in range(3):  # m = -Rj Jl^T tau
            acc = 0.0
            for a in range(3):
                acc += Rj[r, a] * (Jl[0, a] * tau[0] + Jl[1, a] * tau[1] + Jl[2, a] * tau[2])
            mm[r] = -acc
        V += 0.5 * (d[0] * kt[0] * d[0] + d[1] * kt[1] * d[1] + d[2] * kt[2] * d[2]) \
            + 0.5 * (th[0] * tau[0] + th[1] * tau[1] + th[2] * tau[2])
        _gather(J, jb, cols, w, Ub, Wb)
        _point_cols(Ub, Wb, pj, w, Pb)  # JpB: body B's point at p_J
        if ja != 0:  # body A's material point at p_J; relative columns Gp, Gw
            _gather(J, ja, cols, w, Ua, Wa)
            _point_cols(Ua, Wa, pj, w, Pa)
            for r in range(3):
                for c in range(w):
                    Gp[r, c] = Pb[r, c] - Pa[r, c]
                    Gw[r, c] = Wb[r, c] - Wa[r, c]
        else:
            for r in range(3):
                for c in range(w):
                    Gp[r, c] = Pb[r, c]
                    Gw[r, c] = Wb[r, c]
        for c in range(w):
            ge[c] = -((Gp[0, c] * f[0] + Gp[1, c] * f[1] + Gp[2, c] * f[2])
                      + (Gw[0, c] * mm[0] + Gw[1, c] * mm[1] + Gw[2, c] * mm[2]))
            g[cols[c]] += ge[c]
        if not hessian:
            continue
        for a in range(w):
            for b in range(w):
                Osub[a, b] = O[cols[a], cols[b]]
                A[a, b] = 0.0
        # -(column_derivative(Ub, Wb, pj, JpB, f) + angular_column_derivative(Wb, m))
        _skew_mul(f, Wb, w, X)  # Sb
        _add_AtB(Pb, X, w, 1.0, A)  # B1b = JpB^T Sb (and Sb^T JpB = B1b^T)
        for a in range(w):
            for b in range(w):
                He[a, b] = -(Osub[b, a] * (A[a, b] - A[b, a]) + A[b, a])
        for a in range(w):
            for b in range(w):
                A[a, b] = 0.0
        _skew_mul(mm, Wb, w, Z)  # skew(m) Wb
        _add_AtB(Wb, Z, w, 1.0, A)
        for a in range(w):
            for b in range(w):
                He[a, b] -= Osub[b, a] * A[a, b]
        if ja != 0:  # + column_derivative(Ua, Wa, pj, JpB, f) + angular_column_derivative(Wa, m) + Gp^T Sa
            for a in range(w):
                for b in range(w):
                    A[a, b] = 0.0
            _skew_mul(f, Wa, w, Y)  # Sa
            _add_AtB(Pa, Y, w, 1.0, A)  # B1a
            for a in range(w):
                for b in range(w):
                    He[a, b] += Osub[b, a] * (A[a, b] - A[b, a])
            _add_AtB(Y, Pb, w, 1.0, He)  # Sa^T JpB
            _add_AtB(Gp, Y, w, 1.0, He)  # Gp^T Sa
            for a in range(w):
                for b in range(w):
                    A[a, b] = 0.0
            _skew_mul(mm, Wa, w, Y)
            _add_AtB(Wa, Y, w, 1.0, A)
            for a in range(w):
                for b in range(w):
                    He[a, b] += Osub[b, a] * A[a, b]
        _add_AtB(Gw, Z, w, 1.0, He)  # Gw^T skew(m) Wb
        _rot_T_cols(Ri, Gp, w, X)  # R_I^T Gp
        for r in range(3):
            for c in range(w):
                Y[r, c] = kt[r] * X[r, c]
        _add_AtB(X, Y, w, 1.0, He)
        td = th[0] * tau[0] + th[1] * tau[1] + th[2] * tau[2]
        tt = th[0] * th[0] + th[1] * th[1] + th[2] * th[2]
        St = _skew(tau)
        for r in range(3):
            wr = th[r] * td - tau[r] * tt
            for c in range(3):
                Nm[r, c] = Jl[c, r] * kr[c] + (0.5 * St[r, c] + dct * wr * th[c]
                                               + cc * (td * eye[r, c] + th[r] * tau[c] - 2.0 * tau[r] * th[c]))
        for r in range(3):
            for c in range(3):
                NJ[r, c] = Nm[r, 0] * Jl[0, c] + Nm[r, 1] * Jl[1, c] + Nm[r, 2] * Jl[2, c]
        _rot_T_cols(Rj, Gw, w, X)  # R_J^T Gw
        for c in range(w):
            for r in range(3):
                Y[r, c] = NJ[r, 0] * X[0, c] + NJ[r, 1] * X[1, c] + NJ[r, 2] * X[2, c]
        _add_AtB(X, Y, w, 1.0, He)  # RtW^T (N Jl) RtW
        for a in range(w):
            for b in range(w):
                H[cols[a], cols[b]] += He[a, b]
    for k in range(ic.shape[0]):  # ball joints
        s = ic[k, 4]
        w = sup_w[s]
        cols = sup_cols[s]
        row = ic[k, 5]
        _frame_placement(R, t, parent, local_R, local_t, ic[k, 0], Ri, pi)
        _frame_placement(R, t, parent, local_R, local_t, ic[k, 1], Rj, pj)
        _gather_pair(J, ic[k, 2], ic[k, 3], cols, w, Ua, Wa, Ub, Wb)
        _point_cols(Ua, Wa, pi, w, Pa)
        _point_cols(Ub, Wb, pj, w, Pb)
        for r in range(3):
            phi[row + r] = pj[r] - pi[r]
            for c in range(w):
                Jc[row + r, cols[c]] = Pb[r, c] - Pa[r, c]
        if not hessian:
            continue
        for r in range(3):
            f[r] = lam[row + r]
        for a in range(w):
            for b in range(w):
                Osub[a, b] = O[cols[a], cols[b]]
                A[a, b] = 0.0
        _skew_mul(f, Wb, w, X)
        _add_AtB(X, Pb, w, 1.0, A)
        _skew_mul(f, Wa, w, Y)
        _add_AtB(Y, Pa, w, -1.0, A)
        for a in range(w):
            for b in range(w):
                H[cols[a], cols[b]] += Osub[a, b] * A[a, b] + Osub[b, a] * A[b, a]
    for k in range(ipl.shape[0]):  # point on line: phi_i = n_i . (p - c)
        ja, jb, s = ipl[k, 2], ipl[k, 3], ipl[k, 4]
        w = sup_w[s]
        cols = sup_cols[s]
        row = ipl[k, 5]
        _frame_placement(R, t, parent, local_R, local_t, ipl[k, 0], Ri, pi)  # pi: the point p
        _frame_placement(R, t, parent, local_R, local_t, ipl[k, 1], Rj, pj)  # pj: the line origin c
        for r in range(3):
            d[r] = pi[r] - pj[r]  # r = p - c
        _gather_pair(J, ja, jb, cols, w, Ua, Wa, Ub, Wb)
        _point_cols(Ua, Wa, pi, w, Pa)  # Jp_A(p)
        _point_cols(Ub, Wb, pj, w, Pb)  # Jp_B(c)
        for r in range(3):
            for c in range(w):
                Gp[r, c] = Pa[r, c] - Pb[r, c]  # Dr
        for i in range(2):
            n0, n1, n2 = Rj[0, i], Rj[1, i], Rj[2, i]
            phi[row + i] = n0 * d[0] + n1 * d[1] + n2 * d[2]
            x0 = n1 * d[2] - n2 * d[1]  # n x r
            x1 = n2 * d[0] - n0 * d[2]
            x2 = n0 * d[1] - n1 * d[0]
            for c in range(w):
                Jc[row + i, cols[c]] = (n0 * Gp[0, c] + n1 * Gp[1, c] + n2 * Gp[2, c]
                                        + x0 * Wb[0, c] + x1 * Wb[1, c] + x2 * Wb[2, c])
        if not hessian:
            continue
        for r in range(3):
            f[r] = lam[row] * Rj[r, 0] + lam[row + 1] * Rj[r, 1]
        for a in range(w):
            for b in range(w):
                Osub[a, b] = O[cols[a], cols[b]]
                He[a, b] = 0.0
                A[a, b] = 0.0
        _skew_mul(f, Gp, w, X)
        _add_AtB(Wb, X, w, 1.0, A)  # X[a, b] = (w_a x f) . dr_b
        for a in range(w):
            for b in range(w):
                He[a, b] = A[a, b] + A[b, a]
        for a in range(w):  # - point_hessian(Ub, Wb, c, f)
            for b in range(w):
                A[a, b] = 0.0
        _skew_mul(f, Wb, w, X)
        _add_AtB(X, Pb, w, -1.0, A)
        _sym_order(A, Osub, w, He)
        for a in range(w):  # + point_hessian(0, Wb, f, r): Jp = -skew(f) Wb, A = (skew(r) Wb)^T Jp
            for b in range(w):
                A[a, b] = 0.0
        _skew_mul(d, Wb, w, Y)
        _add_AtB(Y, X, w, -1.0, A)
        _sym_order(A, Osub, w, He)
        if ja != 0:  # + point_hessian(Ua, Wa, p, f)
            for a in range(w):
                for b in range(w):
                    A[a, b] = 0.0
            _skew_mul(f, Wa, w, X)
            _add_AtB(X, Pa, w, 1.0, A)
            _sym_order(A, Osub, w, He)
        for a in range(w):
            for b in range(w):
                H[cols[a], cols[b]] += He[a, b]
    for k in range(isp.shape[0]):  # coil springs
        s = isp[k, 4]
        w = sup_w[s]
        cols = sup_cols[s]
        rate, L0 = fsp[k, 0], fsp[k, 1]
        _frame_placement(R, t, parent, local_R, local_t, isp[k, 0], Ri, pi)
        _frame_placement(R, t, parent, local_R, local_t, isp[k, 1], Rj, pj)
        _gather_pair(J, isp[k, 2], isp[k, 3], cols, w, Ua, Wa, Ub, Wb)
        for r in range(3):
            d[r] = pj[r] - pi[r]
        L = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        for r in range(3):
            d[r] = d[r] / L  # e
        Sten = rate * (L - L0)
        for r in range(3):
            f[r] = Sten * d[r]  # t
        _point_cols(Ua, Wa, pi, w, Pa)
        _point_cols(Ub, Wb, pj, w, Pb)
        for r in range(3):
            for c in range(w):
                X[r, c] = Pb[r, c] - Pa[r, c]  # G
        for c in range(w):
            g[cols[c]] += X[0, c] * f[0] + X[1, c] * f[1] + X[2, c] * f[2]
        V += 0.5 * rate * (L - L0) ** 2
        if not hessian:
            continue
        for c in range(w):
            ge[c] = d[0] * X[0, c] + d[1] * X[1, c] + d[2] * X[2, c]  # Ge
        for r in range(3):
            for c in range(w):
                Y[r, c] = X[r, c] - d[r] * ge[c]  # Gperp
        for a in range(w):
            for b in range(w):
                Osub[a, b] = O[cols[a], cols[b]]
                He[a, b] = rate * ge[a] * ge[b]
                A[a, b] = 0.0
        _add_AtB(Y, Y, w, Sten / L, He)
        _skew_mul(f, Wb, w, X)
        _add_AtB(X, Pb, w, 1.0, A)
        _skew_mul(f, Wa, w, Y)
        _add_AtB(Y, Pa, w, -1.0, A)
        _sym_order(A, Osub, w, He)
        for a in range(w):
            for b in range(w):
                H[cols[a], cols[b]] += He[a, b]
    for k in range(iw.shape[0]):  # wheel loads
        s = iw[k, 2]
        w = sup_w[s]
        cols = sup_cols[s]
        jk = iw[k, 0]
        moving = iw[k, 3] != 0
        radius = fw[k, 6]
        F = fw[k, 7:10]
        Mo = fw[k, 10:13]
        ft = fw[k, 13:16]
        _frame_placement(R, t, parent, local_R, local_t, iw[k, 1], Ri, pi)  # pi: the wheel centre
        ax = np.empty(3)
        cpt = np.empty(3)
        for r in range(3):
            ax[r] = R[jk, r, 0] * fw[k, 0] + R[jk, r, 1] * fw[k, 1] + R[jk, r, 2] * fw[k, 2]
        gz = np.empty(3)
        for r in range(3):
            gz[r] = -ax[2] * ax[r]
        gz[2] += 1.0
        ng = np.sqrt(gz[0] * gz[0] + gz[1] * gz[1] + gz[2] * gz[2])
        if moving:  # the lowest point of the wheel circle
            for r in range(3):
                cpt[r] = pi[r] - radius * (gz[r] / ng)
        else:
            for r in range(3):
                cpt[r] = (R[jk, r, 0] * fw[k, 3] + R[jk, r, 1] * fw[k, 4] + R[jk, r, 2] * fw[k, 5]) + t[jk, r]
        _gather(J, jk, cols, w, Ub, Wb)
        _point_cols(Ub, Wb, cpt, w, Pa)  # Jc
        _point_cols(Ub, Wb, pi, w, Pb)  # Jwc
        for c in range(w):
            g[cols[c]] -= ((Pa[0, c] * F[0] + Pa[1, c] * F[1] + Pa[2, c] * F[2])
                           + (Wb[0, c] * Mo[0] + Wb[1, c] * Mo[1] + Wb[2, c] * Mo[2])
                           + (Pb[0, c] * ft[0] + Pb[1, c] * ft[1] + Pb[2, c] * ft[2]))
        if not hessian:
            continue
        if moving:  # Vc = Jwc + Jcp (-(skew(a) W)), Jcp = -radius dn/dg dg/da
            nn = gz / ng
            Jcp = np.empty((3, 3))
            for r in range(3):
                for c in range(3):
                    acc = 0.0
                    for q in range(3):
                        dn = (eye[r, q] - nn[r] * nn[q]) / ng
                        dga = -(ax[q] * (1.0 if c == 2 else 0.0) + ax[2] * eye[q, c])
                        acc += dn * dga
                    Jcp[r, c] = -radius * acc
            _skew_mul(ax, Wb, w, X)
            for c in range(w):
                for r in range(3):
                    Y[r, c] = Pb[r, c] - (Jcp[r, 0] * X[0, c] + Jcp[r, 1] * X[1, c] + Jcp[r, 2] * X[2, c])
        else:
            for r in range(3):
                for c in range(w):
                    Y[r, c] = Pa[r, c]
        for a in range(w):
            for b in range(w):
                Osub[a, b] = O[cols[a], cols[b]]
                A[a, b] = 0.0
                He[a, b] = 0.0
        _skew_mul(F, Wb, w, X)  # Sm
        _add_AtB(Pa, X, w, 1.0, A)  # B1 = Jc^T Sm
        for a in range(w):
            for b in range(w):
                He[a, b] = Osub[b, a] * (A[a, b] - A[b, a])
        _add_AtB(X, Y, w, 1.0, He)  # Sm^T Vc
        for a in range(w):
            for b in range(w):
                A[a, b] = 0.0
        _skew_mul(Mo, Wb, w, X)
        _add_AtB(Wb, X, w, 1.0, A)  # W^T skew(M) W
        for a in range(w):
            for b in range(w):
                He[a, b] += Osub[b, a] * A[a, b]
        if ft[0] != 0.0 or ft[1] != 0.0 or ft[2] != 0.0:
            for a in range(w):
                for b in range(w):
                    A[a, b] = 0.0
            _skew_mul(ft, Wb, w, X)
            _add_AtB(X, Pb, w, 1.0, A)
            _sym_order(A, Osub, w, He)
        for a in range(w):
            for b in range(w):
                H[cols[a], cols[b]] -= He[a, b]
    return V, True


@njit(cache=True)
def _quat_matrix(x, y, z, w, Rm):
    """Eigen's ``Quaternion::toRotationMatrix`` (what pinocchio's free-flyer and spherical
    joints use), into ``Rm``."""
    tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
    twx, twy, twz = tx * w, ty * w, tz * w
    txx, txy, txz = tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    Rm[0, 0], Rm[0, 1], Rm[0, 2] = 1.0 - (tyy + tzz), txy - twz, txz + twy
    Rm[1, 0], Rm[1, 1], Rm[1, 2] = txy + twz, 1.0 - (txx + tzz), tyz - twx
    Rm[2, 0], Rm[2, 1], Rm[2, 2] = txz - twy, tyz + twx, 1.0 - (txx + tyy)


@njit(cache=True)
def joint_placements(q, parents, kinds, idx_q, axes, jR, jt):
    """World placements ``(R [njoints, 3, 3], t [njoints, 3])`` of every joint at ``q``, as
    pinocchio's forward kinematics composes them: ``oMi = oMi[parent] * jointPlacement *
    M_joint(q)``, for the joint kinds of ``kcsusp.model.FK_JOINT_KINDS`` (``axes``: the unit
    axis of an unaligned joint; joint 0 the universe)."""
    nj = parents.shape[0]
    R = np.zeros((nj, 3, 3))
    t = np.zeros((nj, 3))
    R[0, 0, 0] = R[0, 1, 1] = R[0, 2, 2] = 1.0
    Mr = np.empty((3, 3))
    mt = np.empty(3)
    Lr = np.empty((3, 3))
    lt = np.empty(3)
    for i in range(1, nj):
        kind = kinds[i]
        iq = idx_q[i]
        for r in range(3):
            mt[r] = 0.0
            for c in range(3):
                Mr[r, c] = 1.0 if r == c else 0.0
        if kind == 1 or kind == 10:  # free flyer (x y z qx qy qz qw), spherical (qx qy qz qw)
            o = 3 if kind == 1 else 0
            if kind == 1:
                mt[0], mt[1], mt[2] = q[iq], q[iq + 1], q[iq + 2]
            _quat_matrix(q[iq + o], q[iq + o + 1], q[iq + o + 2], q[iq + o + 3], Mr)
        elif kind >= 2 and kind <= 4:  # revolute about x, y or z
            s, c = np.sin(q[iq]), np.cos(q[iq])
            a = kind - 2
            b, d = (a + 1) % 3, (a + 2) % 3
            Mr[b, b], Mr[b, d], Mr[d, b], Mr[d, d] = c, -s, s, c
        elif kind >= 5 and kind <= 7:  # prismatic along x, y or z
            mt[kind - 5] = q[iq]
        elif kind == 8:  # revolute about a unit axis
            s, c = np.sin(q[iq]), np.cos(q[iq])
            x, y, z = axes[i, 0], axes[i, 1], axes[i, 2]
            c1 = 1.0 - c
            Mr[0, 0], Mr[0, 1], Mr[0, 2] = c1 * x * x + c, c1 * x * y - s * z, c1 * x * z + s * y
            Mr[1, 0], Mr[1, 1], Mr[1, 2] = c1 * x * y + s * z, c1 * y * y + c, c1 * y * z - s * x
            Mr[2, 0], Mr[2, 1], Mr[2, 2] = c1 * x * z - s * y, c1 * y * z + s * x, c1 * z * z + c
        elif kind == 9:  # prismatic along a unit axis
            for r in range(3):
                mt[r] = axes[i, r] * q[iq]
        for r in range(3):  # liMi = jointPlacement * M_joint
            lt[r] = jt[i, r] + jR[i, r, 0] * mt[0] + jR[i, r, 1] * mt[1] + jR[i, r, 2] * mt[2]
            for c in range(3):
                Lr[r, c] = jR[i, r, 0] * Mr[0, c] + jR[i, r, 1] * Mr[1, c] + jR[i, r, 2] * Mr[2, c]
        p = parents[i]
        for r in range(3):  # oMi = oMi[parent] * liMi
            t[i, r] = t[p, r] + R[p, r, 0] * lt[0] + R[p, r, 1] * lt[1] + R[p, r, 2] * lt[2]
            for c in range(3):
                R[i, r, c] = R[p, r, 0] * Lr[0, c] + R[p, r, 1] * Lr[1, c] + R[p, r, 2] * Lr[2, c]
    return R, t


@njit(cache=True)
def det_sign(A):
    """The sign of ``det A`` (+1 / -1) from an LU factorisation with partial pivoting (the
    pivots LAPACK's ``dgetrf`` picks: the first largest magnitude in each column); 0 for an
    exact zero pivot or a matrix that is not finite (as kcsusp.stability._det_sign)."""
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            if not np.isfinite(A[i, j]):
                return 0
    M = A.copy()
    sign = 1
    for k in range(n):
        p = k
        big = abs(M[k, k])
        for i in range(k + 1, n):
            v = abs(M[i, k])
            if v > big:
                big, p = v, i
        if big == 0.0:
            return 0
        if p != k:
            for j in range(k, n):
                M[k, j], M[p, j] = M[p, j], M[k, j]
            sign = -sign
        piv = M[k, k]
        if piv < 0.0:
            sign = -sign
        for i in range(k + 1, n):
            f = M[i, k] / piv
            if f != 0.0:
                for j in range(k + 1, n):
                    M[i, j] -= f * M[k, j]
    return sign
