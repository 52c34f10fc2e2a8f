"""Force elements: linear 6-DoF bushings, coil springs, the steering-rack spring.

Each element gives its energy, its gradient and its exact Hessian in the tangent space
of the configuration (see :mod:`kcsusp.kinematics`), the wrenches it puts on the bodies
it joins (world axes, moments about the world origin), a report in engineering units,
and the derivative of its gradient with respect to its own parameters (for adjoint
sensitivities). The solver loops over elements and never asks which kind it holds.
Internal units SI.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import math

import numpy as np
import pinocchio as pin

from .kinematics import (cross3, angular_column_derivative, column_derivative, jlog3,
                         jlog3_transpose_derivative, point_hessian, point_jacobian, skew)


class ForceElement(ABC):
    """An energy-storing element. ``evaluate`` returns ``(V [J], grad [nv], hess [nv, nv])``.

    ``support_joints()`` names the joints whose bodies the element touches (``None``: it
    needs the full tangent); the assembler then evaluates it on a
    :class:`~kcsusp.model.RestrictedKinematics` over those coordinates only.
    """

    name: str
    #: chassis attachment this element reports its reaction under (None: not on the chassis)
    mount: str | None = None

    def support_joints(self):
        return None

    @abstractmethod
    def evaluate(self, kin, *, hessian: bool = True):
        ...

    @abstractmethod
    def wrenches(self, kin):
        """``[(joint_id, force [N], moment about origin [N*m]), ...]`` on each body joined."""

    @abstractmethod
    def report(self, kin) -> dict:
        ...

    @abstractmethod
    def parameter_names(self) -> tuple:
        ...

    @abstractmethod
    def gradient_parameter_jacobian(self, kin) -> np.ndarray:
        """``d grad / d p`` [nv, len(parameter_names())] at the current state."""


def _wrench_about_origin(f, m, p):
    return f, m + cross3(p, f)


class Bushing(ForceElement):
    """Linear 6-DoF bushing between frame ``I`` (body A) and frame ``J`` (body B).

    Deflection ``d = R_I^T (p_J - p_I)`` [m] and ``theta = log3(R_I^T R_J)`` [rad] in
    ``I``; ``V = 1/2 d^T Kt d + 1/2 theta^T Kr theta``, ``Kt = diag(k_trans)`` [N/m],
    ``Kr = diag(k_rot)`` [N*m/rad] (CONVENTIONS.md, Bushings). The force on B is
    ``-dV/dp_J``; A takes the reaction.
    """

    def __init__(self, name, *, frame_i, frame_j, joint_a, joint_b, k_trans, k_rot, mount=None):
        self.name = name
        self.frame_i, self.frame_j = frame_i, frame_j
        self.joint_a, self.joint_b = joint_a, joint_b
        self.k_trans = np.asarray(k_trans, float)
        self.k_rot = np.asarray(k_rot, float)
        self.mount = mount

    def support_joints(self):
        return (self.joint_a, self.joint_b)

    def batch_key(self):
        """Bushings on the chassis evaluate together (:mod:`kcsusp.batched`)."""
        return "chassis" if self.joint_a == 0 else None

    @staticmethod
    def batch(items):
        from .batched import ChassisBushingBatch

        return ChassisBushingBatch(items)

    def deflection(self, kin):
        oMi, oMj = kin.oMf[self.frame_i], kin.oMf[self.frame_j]
        Ri, Rj = oMi.rotation, oMj.rotation
        d = Ri.T @ (oMj.translation - oMi.translation)
        theta = pin.log3(Ri.T @ Rj)
        return d, theta

    def _forces(self, kin):
        oMi, oMj = kin.oMf[self.frame_i], kin.oMf[self.frame_j]
        Ri, Rj, pj = oMi.rotation, oMj.rotation, oMj.translation
        d = Ri.T @ (pj - oMi.translation)
        theta = pin.log3(Ri.T @ Rj)
        Jl = jlog3(theta)
        tau = self.k_rot * theta
        f = -Ri @ (self.k_trans * d)  # force on B [N], world
        m = -Rj @ (Jl.T @ tau)  # moment on B [N*m], world
        return Ri, Rj, pj, d, theta, Jl, tau, f, m

    def evaluate(self, kin, *, hessian=True):
        Ri, Rj, pj, d, theta, Jl, tau, f, m = self._forces(kin)
        Ub, Wb = kin.body(self.joint_b)
        JpB = point_jacobian(Ub, Wb, pj)
        if self.joint_a:
            Ua, Wa = kin.body(self.joint_a)
            Gp = JpB - point_jacobian(Ua, Wa, pj)
            Gw = Wb - Wa
        else:  # body A is the chassis: its columns are zero
            Gp, Gw = JpB, Wb
        V = 0.5 * d @ (self.k_trans * d) + 0.5 * theta @ tau
        g = -(Gp.T @ f + Gw.T @ m)
        if not hessian:
            return V, g, None
        O = kin.O
        H = -(column_derivative(Ub, Wb, pj, JpB, f, O) + angular_column_derivative(Wb, m, O))
        if self.joint_a:
            H += column_derivative(Ua, Wa, pj, JpB, f, O) + angular_column_derivative(Wa, m, O)
            H += Gp.T @ (skew(f) @ Wa)
        GpR = Gp.T @ Ri  # [n, 3]
        H += (GpR * self.k_trans) @ GpR.T
        H += Gw.T @ (skew(m) @ Wb)
        N = Jl.T * self.k_rot + jlog3_transpose_derivative(theta, tau)
        GwR = Gw.T @ Rj
        H += GwR @ (N @ Jl) @ GwR.T
        return V, g, H

    def wrenches(self, kin):
        _, _, pj, _, _, _, _, f, m = self._forces(kin)
        fb, mb = _wrench_about_origin(f, m, pj)
        return [(self.joint_b, fb, mb), (self.joint_a, -fb, -mb)]

    def report(self, kin):
        Ri, _, _, d, theta, _, _, f, m = self._forces(kin)
        return {
            "deflection_mm": (d * 1e3).tolist(),
            "rotation_deg": np.degrees(theta).tolist(),
            "force_N": (Ri.T @ f).tolist(),
            "moment_Nm": (Ri.T @ m).tolist(),
            "rotation_beyond_10deg": bool(np.degrees(np.linalg.norm(theta)) > 10.0),
        }

    def parameter_names(self):
        return tuple(f"{self.name}.k_{ax}" for ax in ("x", "y", "z")) + tuple(
            f"{self.name}.k_r{ax}" for ax in ("x", "y", "z"))

    def gradient_parameter_jacobian(self, kin):
        Ri, Rj, pj, d, theta, Jl, _, _, _ = self._forces(kin)
        Ua, Wa = kin.body(self.joint_a)
        Ub, Wb = kin.body(self.joint_b)
        Gp = point_jacobian(Ub, Wb, pj) - point_jacobian(Ua, Wa, pj)
        Gw = Wb - Wa
        # grad = Gp^T Ri Kt d + Gw^T Rj Jl^T Kr theta, linear in the rates
        trans = Gp.T @ (Ri * d)
        rot = Gw.T @ (Rj @ (Jl.T * theta))
        return np.hstack([trans, rot])


class CoilSpring(ForceElement):
    """Linear coil spring between point 1 (body A) and point 2 (body B).

    ``V = 1/2 k (L - L0)^2``, ``k`` [N/m], free length ``L0`` [m]. Its force is reported
    as compression positive: ``k (L0 - L)`` [N].
    """

    def __init__(self, name, *, frame1, frame2, joint_a, joint_b, rate, free_length, mount=None, sizing=None):
        self.name = name
        #: how the model file sized it: {"design_load": N} | {"free_length": m} | {"preload": N}
        self.sizing = dict(sizing or {})
        self.frame1, self.frame2 = frame1, frame2
        self.joint_a, self.joint_b = joint_a, joint_b
        self.rate = float(rate)
        self.free_length = float(free_length)
        self.mount = mount

    def support_joints(self):
        return (self.joint_a, self.joint_b)

    def with_free_length(self, free_length: float) -> "CoilSpring":
        """The same spring with another free length [m]."""
        return CoilSpring(self.name, frame1=self.frame1, frame2=self.frame2, joint_a=self.joint_a,
                          joint_b=self.joint_b, rate=self.rate, free_length=free_length, mount=self.mount,
                          sizing=self.sizing)

    def length(self, kin) -> float:
        return float(np.linalg.norm(kin.oMf[self.frame2].translation - kin.oMf[self.frame1].translation))

    def deflection_at(self, force: float) -> float:
        """``L0 - L`` [m] at which the spring pushes its seats apart with ``force`` [N]."""
        return force / self.rate

    def tension_at(self, length: float, free_length: float) -> float:
        """Tension ``dV/dL`` [N] at seat distance ``length`` for free length ``free_length`` [m]."""
        return self.rate * (length - free_length)

    def _geometry(self, kin):
        p1 = kin.oMf[self.frame1].translation
        p2 = kin.oMf[self.frame2].translation
        r = p2 - p1
        L = math.sqrt(float(r @ r))
        return p1, p2, r / L, L

    def length_gradient(self, kin):
        """``dL/dv`` [nv]."""
        p1, p2, e, _ = self._geometry(kin)
        Ua, Wa = kin.body(self.joint_a)
        Ub, Wb = kin.body(self.joint_b)
        return e @ (point_jacobian(Ub, Wb, p2) - point_jacobian(Ua, Wa, p1))

    def evaluate(self, kin, *, hessian=True):
        from .loads import _kernels

        kernels = _kernels()
        if kernels is not None:
            Ua, Wa = kin.body(self.joint_a)
            Ub, Wb = kin.body(self.joint_b)
            V, g, H = kernels.coil_spring(np.ascontiguousarray(Ua), np.ascontiguousarray(Wa),
                                          np.ascontiguousarray(Ub), np.ascontiguousarray(Wb),
                                          kin.oMf[self.frame1].translation, kin.oMf[self.frame2].translation,
                                          self.rate, self.free_length, np.ascontiguousarray(kin.O), hessian)
            return V, g, (H if hessian else None)
        p1, p2, e, L = self._geometry(kin)
        S = self.rate * (L - self.free_length)  # tension [N]
        Ua, Wa = kin.body(self.joint_a)
        Ub, Wb = kin.body(self.joint_b)
        G = point_jacobian(Ub, Wb, p2) - point_jacobian(Ua, Wa, p1)
        V = 0.5 * self.rate * (L - self.free_length) ** 2
        t = S * e
        g = G.T @ t
        if not hessian:
            return V, g, None
        Ge = e @ G
        Gperp = G - e[:, None] * Ge[None, :]
        H = self.rate * (Ge[:, None] * Ge[None, :]) + (S / L) * (Gperp.T @ Gperp)
        H += point_hessian(Ub, Wb, p2, t, kin.O)
        if self.joint_a:
            H -= point_hessian(Ua, Wa, p1, t, kin.O)
        return V, g, H

    def wrenches(self, kin):
        p1, p2, e, L = self._geometry(kin)
        f2 = -self.rate * (L - self.free_length) * e  # on B
        return [(self.joint_b, f2, cross3(p2, f2)), (self.joint_a, -f2, cross3(p1, -f2))]

    def force(self, kin) -> float:
        """Compression force [N], positive when the spring pushes its seats apart."""
        return self.rate * (self.free_length - self.length(kin))

    def report(self, kin):
        return {"length_mm": self.length(kin) * 1e3, "force_N": self.force(kin),
                "free_length_mm": self.free_length * 1e3}

    def parameter_names(self):
        return (f"{self.name}.rate",)

    def gradient_parameter_jacobian(self, kin):
        p1, p2, e, L = self._geometry(kin)
        Ua, Wa = kin.body(self.joint_a)
        Ub, Wb = kin.body(self.joint_b)
        G = point_jacobian(Ub, Wb, p2) - point_jacobian(Ua, Wa, p1)
        return (G.T @ ((L - self.free_length) * e))[:, None]


class JointSpring(ForceElement):
    """A linear spring on one prismatic joint coordinate (the rack's steering stiffness):
    ``V = 1/2 k (q - q_ref)^2`` [k in N/m], ``q_ref`` set per solve (commanded travel)."""

    def __init__(self, name, *, joint, idx_q, idx_v, axis_world, rate, mount=None):
        self.name = name
        self.joint = joint
        self.idx_q, self.idx_v = idx_q, idx_v
        self.axis = np.asarray(axis_world, float)
        self.rate = float(rate)
        self.mount = mount
        self.reference = 0.0

    def with_reference(self, reference: float) -> "JointSpring":
        other = JointSpring(self.name, joint=self.joint, idx_q=self.idx_q, idx_v=self.idx_v,
                            axis_world=self.axis, rate=self.rate, mount=self.mount)
        other.reference = float(reference)
        return other

    def evaluate(self, kin, *, hessian=True):
        x = kin.q[self.idx_q] - self.reference
        g = np.zeros(kin.nv)
        g[self.idx_v] = self.rate * x
        if not hessian:
            return 0.5 * self.rate * x * x, g, None
        H = np.zeros((kin.nv, kin.nv))
        H[self.idx_v, self.idx_v] = self.rate
        return 0.5 * self.rate * x * x, g, H

    def wrenches(self, kin):
        x = kin.q[self.idx_q] - self.reference
        f = -self.rate * x * self.axis
        p = kin.oMi[self.joint].translation
        return [(self.joint, f, cross3(p, f)), (0, -f, cross3(p, -f))]

    def report(self, kin):
        x = kin.q[self.idx_q] - self.reference
        return {"deflection_mm": 1e3 * x, "force_N": -self.rate * x}

    def parameter_names(self):
        return (f"{self.name}.rate",)

    def gradient_parameter_jacobian(self, kin):
        out = np.zeros((kin.nv, 1))
        out[self.idx_v, 0] = kin.q[self.idx_q] - self.reference
        return out


class AntiRollBar(ForceElement):
    """Anti-roll bar as a torsion spring between the two sides of an axle.

    Its drop links act vertically at a point on each side (normally on the spring bodies);
    the bar twists by ``theta = (dz_left - dz_right) / lever`` [rad] (``dz`` the vertical
    displacement of each attachment from design [m], ``lever`` the arm length [m]) and
    stores ``V = 1/2 rate theta^2`` (``rate`` [N*m/rad]). The chassis takes the couple of the
    two vertical drop-link forces through the bar's mounts.
    """

    mount = "anti_roll_bar"

    def __init__(self, name, *, frame_left, frame_right, joint_left, joint_right, rate, lever, z0_left, z0_right):
        self.name = name
        self.frame_left, self.frame_right = frame_left, frame_right
        self.joint_left, self.joint_right = joint_left, joint_right
        self.rate, self.lever = float(rate), float(lever)
        self.z0_left, self.z0_right = z0_left, z0_right

    def support_joints(self):
        return (self.joint_left, self.joint_right)

    def twist(self, kin) -> float:
        """Bar twist [rad], positive when the left attachment rises relative to the right."""
        zl = kin.oMf[self.frame_left].translation[2] - self.z0_left
        zr = kin.oMf[self.frame_right].translation[2] - self.z0_right
        return (zl - zr) / self.lever

    def evaluate(self, kin, *, hessian=True):
        th = self.twist(kin)
        pl, pr = kin.oMf[self.frame_left].translation, kin.oMf[self.frame_right].translation
        Ul, Wl = kin.body(self.joint_left)
        Ur, Wr = kin.body(self.joint_right)
        G = (point_jacobian(Ul, Wl, pl)[2] - point_jacobian(Ur, Wr, pr)[2]) / self.lever
        torque = self.rate * th
        g = torque * G
        V = 0.5 * self.rate * th * th
        if not hessian:
            return V, g, None
        ez = np.array([0.0, 0.0, torque / self.lever])
        H = self.rate * (G[:, None] * G[None, :]) + point_hessian(Ul, Wl, pl, ez, kin.O) - point_hessian(Ur, Wr, pr, ez, kin.O)
        return V, g, H

    def _forces(self, kin):
        F = self.rate * self.twist(kin) / self.lever
        pl, pr = kin.oMf[self.frame_left].translation, kin.oMf[self.frame_right].translation
        fl = np.array([0.0, 0.0, -F])
        return pl, pr, fl

    def wrenches(self, kin):
        pl, pr, fl = self._forces(kin)
        fr = -fl
        ml, mr = cross3(pl, fl), cross3(pr, fr)
        return [(self.joint_left, fl, ml), (self.joint_right, fr, mr), (0, -(fl + fr), -(ml + mr))]

    def report(self, kin):
        pl, pr, fl = self._forces(kin)
        return {"twist_deg": float(np.degrees(self.twist(kin))), "torque_Nm": self.rate * self.twist(kin),
                "drop_link_force_left_N": float(fl[2]), "drop_link_force_right_N": float(-fl[2])}

    def parameter_names(self):
        return (f"{self.name}.rate",)

    def gradient_parameter_jacobian(self, kin):
        th = self.twist(kin)
        pl, pr = kin.oMf[self.frame_left].translation, kin.oMf[self.frame_right].translation
        Ul, Wl = kin.body(self.joint_left)
        Ur, Wr = kin.body(self.joint_right)
        G = (point_jacobian(Ul, Wl, pl)[2] - point_jacobian(Ur, Wr, pr)[2]) / self.lever
        return (th * G)[:, None]
