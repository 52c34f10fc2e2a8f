"""Linearised static equilibrium: compliance matrix and rate responses from the exact KKT
matrix at a converged equilibrium, with no further Newton solves.

At an equilibrium ``(q, lambda)`` the KKT matrix ``K = [H J^T; J 0]`` (exact tangent ``H``,
active constraint rows ``J``) is the linearised governing equation: a perturbation of the
generalised force ``df`` and of the constraint targets ``dc`` moves the state by
``K [dv; dlambda] = [df; dc]``. Global axes, SI; knuckle motions are reported as the
displacement of the wheel centre and the small rotation of the knuckle (world axes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .constraints import WheelCentreHeight
from .errors import InputError
from .kinematics import point_jacobian, skew


@dataclass(frozen=True)
class ScrewAxis:
    """Instantaneous screw axis: ``point`` [m] (closest to the origin), unit ``direction``
    pointing up, ``pitch`` [m/rad] (translation along the axis per radian)."""

    point: np.ndarray
    direction: np.ndarray
    pitch: float


class Linearization:
    """The linearised equilibrium of ``eq`` (an :class:`~kcsusp.solve.Equilibrium`).

    ``hold_wheel_centre=False`` (default) drops the rig row, if the equilibrium has one,
    and keeps the rig force as a dead load: the free corner, as a compliance matrix
    assumes. ``True`` keeps it (or adds one) so that wheel travel is an input.
    """

    def __init__(self, eq, *, hold_wheel_centre: bool = False):
        if not eq.converged or eq.tangent is None:
            raise InputError(f"cannot linearise a point that is not a converged equilibrium: {eq.message}")
        self.eq = eq
        self.susp = susp = eq.suspension
        prob = eq._problem()
        self.kin = kin = eq.kinematics()
        H, J = eq.tangent
        rows = []
        labels = []
        k = 0
        for c, n in zip(prob.constraints, prob.sizes):
            if not (isinstance(c, WheelCentreHeight) and not hold_wheel_centre):
                rows.append(J[k:k + n])
                labels.extend([c.name] * n)
            k += n
        if hold_wheel_centre and prob.rig is None:
            rig = WheelCentreHeight("rig", frame=susp.wheel.centre_frame, joint=susp.wheel.joint, target=0.0)
            rows.append(_full_rows(rig, kin, susp.nv))
            labels.append("rig")
        for (iq, iv, lo, hi) in eq.active_bounds:
            e = np.zeros((1, susp.nv))
            e[0, iv] = 1.0
            rows.append(e)
            labels.append("rack_stop")
        self.H = H
        self.J = np.vstack(rows) if rows else np.zeros((0, susp.nv))
        self.labels = labels
        self._lu = None
        U, W = kin.body(susp.wheel.joint)
        self.wc = kin.oMf[susp.wheel.centre_frame].translation.copy()
        #: wheel-centre Jacobian: displacement of WC [m] and knuckle rotation [rad] per dv
        self.E = np.vstack([point_jacobian(U, W, self.wc), W])
        self.spin_axis = kin.oMi[susp.wheel.joint].rotation @ susp.wheel.spin_axis_local

    # ---------------------------------------------------------------- linear solves
    def _factor(self):
        if self._lu is None:
            nv, m = self.H.shape[0], self.J.shape[0]
            K = np.zeros((nv + m, nv + m))
            K[:nv, :nv] = self.H
            K[:nv, nv:] = self.J.T
            K[nv:, :nv] = self.J
            self._lu = sla.lu_factor(K, check_finite=False)
        return self._lu

    def response(self, df=None, dc=None):
        """``dv`` [nv, k] for generalised-force perturbations ``df`` [nv, k] and constraint
        target perturbations ``dc`` [m, k] (``phi = c(q) - target``: ``dc`` is the change
        of ``c(q)`` imposed)."""
        nv, m = self.H.shape[0], self.J.shape[0]
        k = (df if df is not None else dc).shape[1]
        rhs = np.zeros((nv + m, k))
        if df is not None:
            rhs[:nv] = df
        if dc is not None:
            rhs[nv:] = dc
        return sla.lu_solve(self._factor(), rhs, check_finite=False)[:nv]

    def row(self, label: str) -> int:
        try:
            return self.labels.index(label)
        except ValueError:
            raise InputError(f"no constraint row '{label}' in this linearisation "
                             f"(rows: {', '.join(sorted(set(self.labels)))})") from None

    # ---------------------------------------------------------------- wheel centre
    def compliance_matrix(self) -> np.ndarray:
        """6x6 ``C = d x_wc / d f_wc`` [m/N, m/(N*m), rad/N, rad/(N*m)]: WC translation and
        knuckle small rotation (global axes) per force and moment at WC (global axes),
        chassis fixed, tyre excluded, at this equilibrium (CONVENTIONS.md, Compliance)."""
        dv = self.response(df=self.E.T)
        return self.E @ dv

    def wheel_centre_motion(self, dv) -> np.ndarray:
        """[6, k]: WC displacement [m] and knuckle rotation [rad] for tangent motions dv."""
        return self.E @ dv

    def rack_response(self) -> np.ndarray:
        """``dv`` per metre of rack travel (rack rigidly driven), [nv]."""
        dc = np.zeros((self.J.shape[0], 1))
        dc[self.row("rack")] = 1.0
        return self.response(dc=dc)[:, 0]

    def travel_response(self) -> np.ndarray:
        """``dv`` per metre of rig-held wheel-centre travel, [nv] (needs
        ``hold_wheel_centre=True``)."""
        dc = np.zeros((self.J.shape[0], 1))
        dc[self.row("rig")] = 1.0
        return self.response(dc=dc)[:, 0]

    # ---------------------------------------------------------------- angle rates
    def toe_gradient(self) -> np.ndarray:
        """``d toe / d rotation`` [1/rad per rad of knuckle rotation, world axes] (3,)."""
        a, s = self.spin_axis, self.susp.s
        den = a[0] ** 2 + a[1] ** 2
        dtoe_da = np.array([s * a[1], -s * a[0], 0.0]) / den
        return dtoe_da @ (-skew(a))

    def camber_gradient(self) -> np.ndarray:
        a = self.spin_axis
        dcam_da = np.array([0.0, 0.0, -1.0 / np.sqrt(max(1.0 - a[2] ** 2, 1e-300))])
        return dcam_da @ (-skew(a))

    def contact_point_jacobian(self) -> np.ndarray:
        """[3, nv]: velocity of the (moving) contact point per dv."""
        from .conventions import contact_point, contact_point_jacobian

        a = self.spin_axis
        U, W = self.kin.body(self.susp.wheel.joint)
        return point_jacobian(U, W, self.wc) + contact_point_jacobian(a, self.susp.wheel.radius) @ (-skew(a) @ W)

    def knuckle_twist(self, dv) -> tuple:
        """World twist of the knuckle (``v`` at the world origin [m], ``w`` [rad]) for dv."""
        U, W = self.kin.body(self.susp.wheel.joint)
        return U @ dv, W @ dv

    # ---------------------------------------------------------------- steer axis
    def steer_axis(self) -> ScrewAxis:
        """Instantaneous screw axis of the knuckle for a rack input with the spring length
        held (CONVENTIONS.md, steer axis): rig row dropped, a spring-length row added, at
        this linearised equilibrium."""
        susp = self.susp
        spring = susp.spring
        rk = self.kin.restricted(spring.support_joints())
        gl = np.zeros(susp.nv)
        gl[rk.idx] = spring.length_gradient(rk)
        keep = [i for i, l in enumerate(self.labels) if l != "rig"]
        J = np.vstack([self.J[keep], gl[None, :]])
        labels = [self.labels[i] for i in keep] + ["spring_length"]
        nv, m = susp.nv, J.shape[0]
        K = np.zeros((nv + m, nv + m))
        K[:nv, :nv] = self.H
        K[:nv, nv:] = J.T
        K[nv:, :nv] = J
        rhs = np.zeros(nv + m)
        rhs[nv + labels.index("rack")] = 1.0
        dv = np.linalg.solve(K, rhs)[:nv]
        v, w = self.knuckle_twist(dv)
        return screw_axis(w, v)


def screw_axis(w, v) -> ScrewAxis:
    """Screw axis of the twist (``w`` [rad], ``v`` at the origin [m])."""
    nw2 = float(w @ w)
    if nw2 < 1e-24:
        raise InputError("the knuckle does not rotate for this input: no steer axis")
    point = np.cross(w, v) / nw2
    pitch = float(w @ v) / nw2
    direction = w / np.sqrt(nw2)
    if direction[2] < 0:
        direction = -direction
    return ScrewAxis(point, direction, pitch)


def _full_rows(c, kin, nv):
    rk = kin.restricted(c.support_joints())
    _, Jc = c.evaluate(rk)
    out = np.zeros((c.size, nv))
    out[:, rk.idx] = Jc
    return out
