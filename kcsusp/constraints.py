"""Constraint rows: loop-closing ball joints and the drivers a rig applies (rack travel,
wheel-centre height).

Each constraint gives its residual ``phi`` [m], its Jacobian ``J = d phi / dv`` in the
tangent space, the Hessian contraction ``sum_i lambda_i d2 phi_i / dv2``, and the
wrenches its multipliers put on the bodies it joins. In the Lagrangian
``L = V - W + lambda . phi`` the multiplier of a ball joint is the force [N] the joint
applies to its first body (the second body takes ``-lambda``). World axes; moments about
the world origin.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from .kinematics import cross3, point_hessian, point_jacobian, skew

EZ = np.array([0.0, 0.0, 1.0])


class Constraint(ABC):
    name: str
    size: int
    mount: str | None = None

    def support_joints(self):
        """Joints whose bodies the rows touch (None: the full tangent), see ForceElement."""
        return None

    @abstractmethod
    def evaluate(self, kin):
        """``(phi [size], J [size, nv])``."""

    @abstractmethod
    def hessian(self, kin, lam) -> np.ndarray:
        ...

    @abstractmethod
    def wrenches(self, kin, lam):
        ...


class BallJoint(Constraint):
    """Spherical joint: point of frame 2 (body B) coincides with point of frame 1 (body A).
    ``phi = p2 - p1`` [m], world axes."""

    size = 3

    def __init__(self, name, *, frame1, frame2, joint_a, joint_b, mount=None):
        self.name = name
        self.frame1, self.frame2 = frame1, frame2
        self.joint_a, self.joint_b = joint_a, joint_b
        self.mount = mount

    def support_joints(self):
        return (self.joint_a, self.joint_b)

    def batch_key(self):
        """Ball joints evaluate together (:mod:`kcsusp.batched`)."""
        return "ball"

    @staticmethod
    def batch(items):
        from .batched import BallJointBatch

        return BallJointBatch(items)

    def evaluate(self, kin):
        p1 = kin.oMf[self.frame1].translation
        p2 = kin.oMf[self.frame2].translation
        Ua, Wa = kin.body(self.joint_a)
        Ub, Wb = kin.body(self.joint_b)
        return p2 - p1, point_jacobian(Ub, Wb, p2) - point_jacobian(Ua, Wa, p1)

    def hessian(self, kin, lam):
        p1 = kin.oMf[self.frame1].translation
        p2 = kin.oMf[self.frame2].translation
        Ub, Wb = kin.body(self.joint_b)
        H = point_hessian(Ub, Wb, p2, lam, kin.O)
        if self.joint_a:
            Ua, Wa = kin.body(self.joint_a)
            H -= point_hessian(Ua, Wa, p1, lam, kin.O)
        return H

    def wrenches(self, kin, lam):
        p1 = kin.oMf[self.frame1].translation
        p2 = kin.oMf[self.frame2].translation
        return [(self.joint_b, -lam, cross3(p2, -lam)), (self.joint_a, lam, cross3(p1, lam))]

    def force_on_second(self, lam):
        """Force [N] the joint applies to body B (frame 2), world axes."""
        return -np.asarray(lam)


class JointDriver(Constraint):
    """Prescribes one prismatic joint coordinate: ``phi = q - target`` [m] (rack travel)."""

    size = 1

    def __init__(self, name, *, joint, idx_q, idx_v, axis_world, target=0.0, mount=None):
        self.name = name
        self.joint = joint
        self.idx_q, self.idx_v = idx_q, idx_v
        self.axis = np.asarray(axis_world, float)
        self.target = float(target)
        self.mount = mount

    def evaluate(self, kin):
        J = np.zeros((1, kin.nv))
        J[0, self.idx_v] = 1.0
        return np.array([kin.q[self.idx_q] - self.target]), J

    def hessian(self, kin, lam):
        return None

    def wrenches(self, kin, lam):
        f = -lam[0] * self.axis
        p = kin.oMi[self.joint].translation
        return [(self.joint, f, cross3(p, f)), (0, -f, cross3(p, -f))]


class WheelCentreHeight(Constraint):
    """The rig holds the wheel centre at height ``target`` [m]: ``phi = z_WC - target``.

    Its multiplier is minus the vertical force [N] the rig applies at the wheel centre."""

    size = 1

    def __init__(self, name, *, frame, joint, target):
        self.name = name
        self.frame = frame
        self.joint = joint
        self.target = float(target)

    def support_joints(self):
        return (self.joint,)

    def evaluate(self, kin):
        p = kin.oMf[self.frame].translation
        U, W = kin.body(self.joint)
        return np.array([p[2] - self.target]), point_jacobian(U, W, p)[2:3]

    def hessian(self, kin, lam):
        U, W = kin.body(self.joint)
        return point_hessian(U, W, kin.oMf[self.frame].translation, lam[0] * EZ, kin.O)

    def wrenches(self, kin, lam):
        p = kin.oMf[self.frame].translation
        f = -lam[0] * EZ
        return [(self.joint, f, cross3(p, f))]


class PointOnLine(Constraint):
    """A point of body A stays on a line of body B (a strut sliding and turning in its top
    mount): ``phi_i = n_i . (p - c)``, i = 1, 2, with ``c`` the origin of the line frame and
    ``n_1, n_2`` its x and y axes (the line runs along its z axis), world axes [m]. The
    multipliers are the two components [N] of the force the line applies to the point's
    body, along ``-n_1`` and ``-n_2``."""

    size = 2

    def __init__(self, name, *, point_frame, line_frame, joint_a, joint_b, mount=None):
        self.name = name
        self.point_frame, self.line_frame = point_frame, line_frame
        self.joint_a, self.joint_b = joint_a, joint_b
        self.mount = mount

    def support_joints(self):
        return (self.joint_a, self.joint_b)

    def _geometry(self, kin):
        p = kin.oMf[self.point_frame].translation
        L = kin.oMf[self.line_frame]
        R = L.rotation
        return p, L.translation, R[:, 0], R[:, 1]

    def evaluate(self, kin):
        p, c, n1, n2 = self._geometry(kin)
        r = p - c
        Ua, Wa = kin.body(self.joint_a)
        Ub, Wb = kin.body(self.joint_b)
        Dr = point_jacobian(Ua, Wa, p) - point_jacobian(Ub, Wb, c)
        J = np.vstack([n1 @ Dr + cross3(n1, r) @ Wb, n2 @ Dr + cross3(n2, r) @ Wb])
        return np.array([n1 @ r, n2 @ r]), J

    def hessian(self, kin, lam):
        p, c, n1, n2 = self._geometry(kin)
        f = lam[0] * n1 + lam[1] * n2
        r = p - c
        Ua, Wa = kin.body(self.joint_a)
        Ub, Wb = kin.body(self.joint_b)
        O = kin.O
        Dr = point_jacobian(Ua, Wa, p) - point_jacobian(Ub, Wb, c)
        X = Wb.T @ (skew(f) @ Dr)  # X[a, b] = (w_a x f) . dr_b
        H = X + X.T - point_hessian(Ub, Wb, c, f, O) + point_hessian(np.zeros_like(Wb), Wb, f, r, O)
        if self.joint_a:
            H += point_hessian(Ua, Wa, p, f, O)
        return H

    def wrenches(self, kin, lam):
        p, c, n1, n2 = self._geometry(kin)
        f = lam[0] * n1 + lam[1] * n2  # dL/dp: the point's body takes -f, the line's body +f at p
        return [(self.joint_a, -f, cross3(p, -f)), (self.joint_b, f, cross3(p, f))]


class AxisAlignment(Constraint):
    """Two bodies keep an axis parallel: the z axis ``e`` of frame 1 (body A) stays
    perpendicular to the x and y axes ``n_1, n_2`` of frame 2 (body B): ``phi_i = n_i . e``
    [-]. With a ball joint it makes a revolute joint; with a point-on-line joint a
    cylindrical one. The multipliers are moments [N*m] about ``n_i x e``."""

    size = 2

    def __init__(self, name, *, frame1, frame2, joint_a, joint_b, mount=None):
        self.name = name
        self.frame1, self.frame2 = frame1, frame2
        self.joint_a, self.joint_b = joint_a, joint_b
        self.mount = mount

    def support_joints(self):
        return (self.joint_a, self.joint_b)

    def _axes(self, kin):
        e = kin.oMf[self.frame1].rotation[:, 2]
        R2 = kin.oMf[self.frame2].rotation
        return e, R2[:, 0], R2[:, 1]

    def evaluate(self, kin):
        e, n1, n2 = self._axes(kin)
        _, Wa = kin.body(self.joint_a)
        _, Wb = kin.body(self.joint_b)
        G = Wb - Wa
        # d(n . e) = w_B . (n x e) + w_A . (e x n)
        J = np.vstack([cross3(n1, e) @ G, cross3(n2, e) @ G])
        return np.array([n1 @ e, n2 @ e]), J

    def hessian(self, kin, lam):
        e, n1, n2 = self._axes(kin)
        f = lam[0] * n1 + lam[1] * n2  # a direction on B
        _, Wa = kin.body(self.joint_a)
        _, Wb = kin.body(self.joint_b)
        O = kin.O
        Z = np.zeros_like(Wb)
        H = point_hessian(Z, Wb, f, e, O) + point_hessian(Z, Wa, e, f, O)
        X = (skew(f) @ Wb).T @ (skew(e) @ Wa)  # X[a, b] = (w^B_a x f) . (w^A_b x e)
        return H + X + X.T

    def wrenches(self, kin, lam):
        e, n1, n2 = self._axes(kin)
        # the constraint moment on B is -(lam_1 n1 x e + lam_2 n2 x e), A takes the opposite
        m = -(lam[0] * cross3(n1, e) + lam[1] * cross3(n2, e))
        z = np.zeros(3)
        return [(self.joint_b, z, m), (self.joint_a, z, -m)]


class AxisPerpendicular(AxisAlignment):
    """The cross of a universal (Hooke) joint: the z axis ``e`` of frame 1 (body A) stays
    perpendicular to the x axis ``n`` of frame 2 (body B): ``phi = n . e`` [-], one row.
    With a ball joint at the same point it makes a universal joint (two rotations free, the
    twist about ``e x n`` locked). The multiplier is a moment [N*m] about ``n x e``."""

    size = 1

    def evaluate(self, kin):
        e, n, _ = self._axes(kin)
        _, Wa = kin.body(self.joint_a)
        _, Wb = kin.body(self.joint_b)
        return np.array([n @ e]), (cross3(n, e) @ (Wb - Wa))[None, :]

    def hessian(self, kin, lam):
        return super().hessian(kin, np.array([lam[0], 0.0]))

    def wrenches(self, kin, lam):
        return super().wrenches(kin, np.array([lam[0], 0.0]))


class DistanceLink(Constraint):
    """A massless rigid link between a point of body A and a point of body B:
    ``phi = |p2 - p1| - length`` [m]; its multiplier is the link's compression force [N]."""

    size = 1

    def __init__(self, name, *, frame1, frame2, joint_a, joint_b, length, mount=None):
        self.name = name
        self.frame1, self.frame2 = frame1, frame2
        self.joint_a, self.joint_b = joint_a, joint_b
        self.length = float(length)
        self.mount = mount

    def support_joints(self):
        return (self.joint_a, self.joint_b)

    def _geometry(self, kin):
        p1 = kin.oMf[self.frame1].translation
        p2 = kin.oMf[self.frame2].translation
        r = p2 - p1
        L = float(np.sqrt(r @ r))
        return p1, p2, r / L, L

    def evaluate(self, kin):
        p1, p2, e, L = self._geometry(kin)
        Ua, Wa = kin.body(self.joint_a)
        Ub, Wb = kin.body(self.joint_b)
        G = point_jacobian(Ub, Wb, p2) - point_jacobian(Ua, Wa, p1)
        return np.array([L - self.length]), (e @ G)[None, :]

    def hessian(self, kin, lam):
        p1, p2, e, L = self._geometry(kin)
        Ua, Wa = kin.body(self.joint_a)
        Ub, Wb = kin.body(self.joint_b)
        G = point_jacobian(Ub, Wb, p2) - point_jacobian(Ua, Wa, p1)
        Gperp = G - e[:, None] * (e @ G)[None, :]
        t = lam[0] * e
        H = (lam[0] / L) * (Gperp.T @ Gperp) + point_hessian(Ub, Wb, p2, t, kin.O)
        if self.joint_a:
            H -= point_hessian(Ua, Wa, p1, t, kin.O)
        return H

    def wrenches(self, kin, lam):
        p1, p2, e, L = self._geometry(kin)
        f = -lam[0] * e  # on B
        return [(self.joint_b, f, cross3(p2, f)), (self.joint_a, -f, cross3(p1, -f))]
