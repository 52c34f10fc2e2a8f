"""First and second derivatives of points, directions and Jacobian columns on the
configuration Lie group, for the Newton tangent.

Frame: global (world) axes; twists at the world origin, ``[u; w]`` (linear first, as in
Pinocchio). Every joint is integrated on the right, ``M_j(q + v) = M_j(q) exp(S_j v_j)``
(Pinocchio's ``integrate``), so the world placement of a body is a product of
exponentials ``exp(eta_1) ... exp(eta_n) M`` over its ancestor joints, with
``eta_a`` the columns of Pinocchio's WORLD joint Jacobian. Expanding that product to
second order gives exact Hessians from first-order data only. ``O[a, b]`` is 1 when the
joint of coordinate ``a`` comes before that of ``b`` on a branch, 1/2 within one joint,
0 after; columns of non-ancestor joints are zero, so index order is enough.

This replaces ``pin.getJointKinematicHessian`` (wrong inside universal joints in pin
4.1); tests check every formula against finite differences.
"""

from __future__ import annotations

import math

import numpy as np


I3 = np.eye(3)


def skew(v) -> np.ndarray:
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def cross3(a, b) -> np.ndarray:
    """``a x b`` for 3-vectors (numpy's ``cross`` costs ten times more on tiny arrays)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def point_jacobian(U, W, p):
    """Velocity columns of the point of a body currently at ``p``: ``u_a + w_a x p``."""
    return U - skew(p) @ W


def point_hessian(U, W, p, f, O):
    """``sum_i f_i d2 p_i / dv_a dv_b`` for a material point ``p`` (symmetric)."""
    Jp = U - skew(p) @ W
    A = (skew(f) @ W).T @ Jp  # A[a, b] = f . (w_a x Jp_b)
    OA = O * A
    return OA + OA.T


def column_derivative(U, W, p, Vp, f, O):
    """``f . d/dv_b [u_a + w_a x p]`` where ``p`` moves with velocity columns ``Vp``.

    With ``Vp`` the body's own point velocity this is :func:`point_hessian`; with the
    velocity of a point on another body (a bushing's J frame seen from A) it is not.
    """
    Jp = U - skew(p) @ W
    S = skew(f) @ W
    B1 = Jp.T @ S
    return O.T * (B1 - B1.T) + S.T @ Vp


def angular_column_derivative(W, m, O):
    """``m . d w_a / dv_b`` of a body's angular velocity columns."""
    return O.T * (W.T @ skew(m) @ W)


def order_matrix(model) -> np.ndarray:
    """``O`` of the module docstring for a Pinocchio model."""
    nv = model.nv
    joint_of = np.empty(nv, dtype=int)
    for j in range(1, model.njoints):
        i, n = model.idx_vs[j], model.nvs[j]
        joint_of[i:i + n] = j
    a = joint_of[:, None]
    b = joint_of[None, :]
    return np.where(a < b, 1.0, np.where(a == b, 0.5, 0.0))


# --------------------------------------------------------------------- SO(3) helpers

C_SERIES_BELOW = 0.15  # [rad]


def _c_coeff(t: float):
    """``c(t) = 1/t^2 - (1 + cos t) / (2 t sin t)`` and ``c'(t) / t``."""
    if t < C_SERIES_BELOW:
        # the closed form cancels ~1/t^3 terms; below 0.15 rad the series is exact to round-off
        t2 = t * t
        return (1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2 ** 3 / 1209600.0 + t2 ** 4 / 47900160.0,
                1.0 / 360.0 + t2 / 7560.0 + t2 * t2 / 201600.0 + t2 ** 3 / 5987520.0)
    half = 0.5 * t
    cot = math.cos(half) / math.sin(half)
    csc2 = 1.0 / math.sin(half) ** 2
    c = 1.0 / (t * t) - cot / (2.0 * t)
    dc = -2.0 / t ** 3 + csc2 / (4.0 * t) + cot / (2.0 * t * t)
    return c, dc / t


def jlog3(theta) -> np.ndarray:
    """Inverse right Jacobian of SO(3), ``d log(R exp(w)) / dw`` at ``R = exp(theta)``."""
    c, _ = _c_coeff(math.sqrt(float(theta @ theta)))
    S = skew(theta)
    return I3 + 0.5 * S + c * (S @ S)


def jlog3_transpose_derivative(theta, tau) -> np.ndarray:
    """``d (jlog3(theta)^T tau) / d theta`` at fixed ``tau``."""
    t = math.sqrt(float(theta @ theta))
    c, dc_over_t = _c_coeff(t)
    w = cross3(theta, cross3(theta, tau))
    td = float(theta @ tau)
    th = theta[:, None]
    ta = tau[:, None]
    return (0.5 * skew(tau) + dc_over_t * (w[:, None] * theta[None, :])
            + c * (td * I3 + th * tau[None, :] - 2.0 * (ta * theta[None, :])))
