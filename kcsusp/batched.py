"""Vectorised evaluation of many elements of one kind at once (a speed path, same numbers).

A solve spends its time assembling the tangent; with one Python call per element that is
dominated by interpreter overhead on 3x33 arrays. An element class may offer
``batch(items)``: one object that evaluates all ``items`` with stacked numpy arrays on the
full tangent and returns exactly what their individual ``evaluate``/``hessian`` would add up
to. The assembler asks every class for it and falls back to single elements; tests check
the batched assembly against the element-by-element one at random states. Global axes, SI;
formulas as in :mod:`kcsusp.kinematics`, :class:`kcsusp.elements.Bushing` and
:class:`kcsusp.constraints.BallJoint`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .kinematics import C_SERIES_BELOW

#: set False to force the numpy path (tests compare the two; a one-shot solve uses it, see
#: :func:`numpy_path`)
USE_KERNELS = True

_LOADED = None  # the compiled kernels module, False without numba, None before the first use


def kernels():
    """The compiled kernels (numba) when they are there and switched on, else None. numba
    and the cached kernels are loaded on the first call (about half a second), not when
    kcsusp is imported: a process that never assembles a batch never pays for them."""
    global _LOADED
    if not USE_KERNELS:
        return None
    if _LOADED is None:
        try:
            from . import _kernels as module
        except ImportError:  # pragma: no cover - numba is a declared dependency
            module = False
        _LOADED = module
    return _LOADED or None


class numpy_path:
    """Context manager: the numpy reference path for the batched groups, the wheel load and
    the coil spring inside the block (same numbers to round-off; for a single solve it is
    faster than loading the compiled kernels)."""

    def __enter__(self):
        global USE_KERNELS
        self._was = USE_KERNELS
        USE_KERNELS = False
        return self

    def __exit__(self, *exc):
        global USE_KERNELS
        USE_KERNELS = self._was
        return False


def __getattr__(name):
    if name == "_K":  # the kernels module (or None without numba), whether switched on or not
        global USE_KERNELS
        was, USE_KERNELS = USE_KERNELS, True
        try:
            return kernels()
        finally:
            USE_KERNELS = was
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")



def _skew_batch(v):
    """[k, 3] -> [k, 3, 3] cross-product matrices."""
    k = v.shape[0]
    S = np.zeros((k, 3, 3))
    S[:, 0, 1], S[:, 0, 2] = -v[:, 2], v[:, 1]
    S[:, 1, 0], S[:, 1, 2] = v[:, 2], -v[:, 0]
    S[:, 2, 0], S[:, 2, 1] = -v[:, 1], v[:, 0]
    return S


def _sum_At_B(A, B):
    """``sum_k A_k^T B_k`` for stacks [k, r, n], [k, r, m] -> [n, m] (one matmul)."""
    k, r, n = A.shape
    return A.reshape(k * r, n).T @ B.reshape(k * r, B.shape[2])


def _columns(kin, joints):
    """Stacked WORLD twist columns ``U, W`` [k, 3, nv] of the bodies on ``joints``."""
    J = kin._J[np.asarray(joints, dtype=np.intp)]  # row 0, the chassis, is zero
    return np.ascontiguousarray(J[:, :3]), np.ascontiguousarray(J[:, 3:])


def _point_jac(U, W, p):
    """[k, 3, nv]: u + w x p for each body k at its point p[k]."""
    return U - _skew_batch(p) @ W


def _point_hessian_sum(U, W, p, f, O):
    """``sum_k f_k . d2 p_k`` [nv, nv] (symmetric), as kinematics.point_hessian summed."""
    Jp = _point_jac(U, W, p)
    SW = _skew_batch(f) @ W
    A = _sum_At_B(SW, Jp)
    OA = O * A
    return OA + OA.T


class BallJointBatch:
    """All ball joints of a model: ``phi = p2 - p1`` [3k], Jacobian [3k, nv], and the
    Hessian contraction with ``lambda`` [3k]."""

    def __init__(self, items):
        self.items = list(items)
        self.size = 3 * len(self.items)
        self.f1 = [c.frame1 for c in self.items]
        self.f2 = [c.frame2 for c in self.items]
        self.ja = [c.joint_a for c in self.items]
        self.jb = [c.joint_b for c in self.items]

    def _points(self, kin):
        p1 = np.array([kin.oMf[f].translation for f in self.f1])
        p2 = np.array([kin.oMf[f].translation for f in self.f2])
        return p1, p2

    def _inputs(self, kin):
        """Points and stacked columns at this configuration, gathered once for the residual
        and the Hessian (cached on the Kinematics snapshot)."""
        key = ("ball_batch", id(self))
        out = kin._views.get(key)
        if out is None:
            p1, p2 = self._points(kin)
            out = kin._views[key] = (p1, p2) + _columns(kin, self.ja) + _columns(kin, self.jb)
        return out

    def evaluate(self, kin):
        p1, p2, Ua, Wa, Ub, Wb = self._inputs(kin)
        K = kernels()
        if K is not None:
            return K.ball_residual(p1, p2, Ua, Wa, Ub, Wb)
        J = _point_jac(Ub, Wb, p2) - _point_jac(Ua, Wa, p1)
        return (p2 - p1).reshape(-1), J.reshape(self.size, kin.nv)

    def hessian(self, kin, lam):
        p1, p2, Ua, Wa, Ub, Wb = self._inputs(kin)
        f = np.ascontiguousarray(np.asarray(lam, float).reshape(-1, 3))
        K = kernels()
        if K is not None:
            return K.ball_hessian(p1, p2, Ua, Wa, Ub, Wb, f, kin.O)
        return _point_hessian_sum(Ub, Wb, p2, f, kin.O) - _point_hessian_sum(Ua, Wa, p1, f, kin.O)


def _c_coeff_batch(t):
    """Vectorised :func:`kcsusp.kinematics._c_coeff`: ``c(t)`` and ``c'(t)/t`` [k]."""
    small = t < C_SERIES_BELOW
    ts = np.where(small, 1.0, t)  # any safe value where the series is used
    half = 0.5 * ts
    cot = np.cos(half) / np.sin(half)
    csc2 = 1.0 / np.sin(half) ** 2
    c = 1.0 / ts ** 2 - cot / (2.0 * ts)
    dct = (-2.0 / ts ** 3 + csc2 / (4.0 * ts) + cot / (2.0 * ts * ts)) / ts
    t2 = t * t
    c = np.where(small, 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2 ** 3 / 1209600.0 + t2 ** 4 / 47900160.0, c)
    dct = np.where(small, 1.0 / 360.0 + t2 / 7560.0 + t2 * t2 / 201600.0 + t2 ** 3 / 5987520.0, dct)
    return c, dct


def _jlog3_batch(theta):
    """[k, 3] -> jlog3 [k, 3, 3] and the coefficients (c, c'/t) [k]."""
    t = np.sqrt(np.einsum("ki,ki->k", theta, theta))
    c, dct = _c_coeff_batch(t)
    S = _skew_batch(theta)
    return np.eye(3)[None] + 0.5 * S + c[:, None, None] * (S @ S), c, dct


class ChassisBushingBatch:
    """All bushings whose frame ``I`` sits on the chassis (the usual case): energy, gradient
    [nv] and Hessian [nv, nv] of their sum."""

    def __init__(self, items):
        self.items = list(items)
        self.fi = [b.frame_i for b in self.items]
        self.fj = [b.frame_j for b in self.items]
        self.jb = [b.joint_b for b in self.items]
        self.kt = np.array([b.k_trans for b in self.items])
        self.kr = np.array([b.k_rot for b in self.items])
        self._frames = self.fi + self.fj

    def evaluate(self, kin, *, hessian=True):
        k = len(self.items)
        oMf = kin.oMf
        # every frame's placement read once (copies of the same numbers), then the same
        # contiguous [k, 3, 3] and [k, 3] stacks as an element-by-element gather gives
        M = np.array([oMf[f].homogeneous for f in self._frames])
        Ri, Rj = np.ascontiguousarray(M[:k, :3, :3]), np.ascontiguousarray(M[k:, :3, :3])
        pi, pj = np.ascontiguousarray(M[:k, :3, 3]), np.ascontiguousarray(M[k:, :3, 3])
        theta = np.empty((k, 3))
        log3 = pin.log3
        for n in range(k):
            theta[n] = log3(Ri[n].T @ Rj[n])
        K = kernels()
        if K is not None:
            Ub, Wb = _columns(kin, self.jb)
            V, g, H = K.chassis_bushings(Ri, Rj, pi, pj, theta, self.kt, self.kr, Ub, Wb,
                                          np.ascontiguousarray(kin.O), hessian)
            return V, g, (H if hessian else None)
        d = np.einsum("kji,kj->ki", Ri, pj - pi)  # R_I^T (p_J - p_I)
        Jl, c, dct = _jlog3_batch(theta)
        tau = self.kr * theta
        f = -np.einsum("kij,kj->ki", Ri, self.kt * d)
        m = -np.einsum("kij,kj->ki", Rj, np.einsum("kji,kj->ki", Jl, tau))  # -R_J Jl^T tau
        Ub, Wb = _columns(kin, self.jb)
        Gp = _point_jac(Ub, Wb, pj)
        V = 0.5 * float(np.sum(d * self.kt * d) + np.sum(theta * tau))
        g = -(np.einsum("kin,ki->n", Gp, f) + np.einsum("kin,ki->n", Wb, m))
        if not hessian:
            return V, g, None
        O = kin.O
        B1 = _sum_At_B(Gp, _skew_batch(f) @ Wb)  # sum_k Jp_k^T (f_k x W_k)
        Wm = _sum_At_B(Wb, _skew_batch(m) @ Wb)  # sum_k W_k^T skew(m_k) W_k
        H = -(O.T * (B1 - B1.T) + B1.T + O.T * Wm)
        RtGp = np.transpose(Ri, (0, 2, 1)) @ Gp  # [k, 3, nv]: R_I^T Jp
        H += _sum_At_B(RtGp * self.kt[:, :, None], RtGp)
        H += Wm
        # N = Jl^T Kr + d(Jl^T tau)/d theta
        td = np.einsum("ki,ki->k", theta, tau)
        tt = np.einsum("ki,ki->k", theta, theta)
        w = theta * td[:, None] - tau * tt[:, None]  # theta x (theta x tau)
        dJ = (0.5 * _skew_batch(tau) + dct[:, None, None] * (w[:, :, None] * theta[:, None, :])
              + c[:, None, None] * (td[:, None, None] * np.eye(3)[None] + theta[:, :, None] * tau[:, None, :]
                                    - 2.0 * (tau[:, :, None] * theta[:, None, :])))
        N = np.transpose(Jl, (0, 2, 1)) * self.kr[:, None, :] + dJ
        RtW = np.transpose(Rj, (0, 2, 1)) @ Wb  # [k, 3, nv]: R_J^T W
        H += _sum_At_B(np.transpose(N @ Jl, (0, 2, 1)) @ RtW, RtW)
        return V, g, H
