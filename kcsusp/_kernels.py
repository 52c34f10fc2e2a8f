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
