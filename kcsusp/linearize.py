"""Linearised static equilibrium: compliance matrix and rate responses from the exact KKT
matrix at a converged equilibrium, with no further Newton solves.

At an equilibrium ``(q, lambda)`` the KKT matrix ``K = [H J^T; J 0]`` (exact tangent ``H``,
active constraint rows ``J``) is the linearised governing equation: a perturbation of the
generalised force ``df`` and of the constraint targets ``dc`` moves the state by
``K [dv; dlambda] = [df; dc]``. Global axes, SI; knuckle motions are reported as the
displacement of the wheel centre and the small rotation of the knuckle (world axes).
"""

from __future__ import annotations

import numpy as np

from . import _lapack
from .constraints import WheelCentreHeight
from .errors import InputError
from .kinematics import point_jacobian, skew
from .metrics import SteerAxis


class Linearization:
    """The linearised equilibrium of ``eq`` (an :class:`~kcsusp.solve.Equilibrium`).

    ``hold_wheel_centre=False`` (default) drops the rig row, if the equilibrium has one,
    and keeps the rig force as a dead load: the free corner, as a compliance matrix
    assumes. ``True`` keeps it (or adds one) so that wheel travel is an input.
    """

    def __init__(self, eq, *, hold_wheel_centre: bool = False, corner: str | None = None):
        if not eq.converged or eq.tangent is None:
            raise InputError(f"cannot linearise a point that is not a converged equilibrium: {eq.message}")
        self.eq = eq
        self.susp = susp = eq.suspension
        #: the corner this view reports (wheel-centre Jacobian, toe, steer axis); an axle's
        #: compliance_matrix() still spans every corner
        self.corner = susp.corner(corner) if corner is not None else susp.corners[0]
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
        if hold_wheel_centre:
            held = {c.frame for c in prob.constraints if isinstance(c, WheelCentreHeight)}
            for cn in susp.corners:
                if cn.wheel.centre_frame not in held:
                    name = "rig" if not susp.is_axle else f"rig.{cn.name}"
                    rig = WheelCentreHeight(name, frame=cn.wheel.centre_frame, joint=cn.wheel.joint, target=0.0)
                    rows.append(_full_rows(rig, kin, susp.nv))
                    labels.append(name)
        for (iq, iv, lo, hi) in eq.active_bounds:
            e = np.zeros((1, susp.nv))
            e[0, iv] = 1.0
            rows.append(e)
            labels.append("rack_stop")
        self.H = H
        self.J = np.vstack(rows) if rows else np.zeros((0, susp.nv))
        self.labels = labels
        self._lu = None
        wheel = self.corner.wheel
        self.wheel = wheel
        self.wc = kin.oMf[wheel.centre_frame].translation.copy()
        #: wheel-centre Jacobian of this corner: WC displacement [m], knuckle rotation [rad] per dv
        self.E = self.wheel_centre_jacobian(self.corner.name)
        self.spin_axis = kin.oMi[wheel.joint].rotation @ wheel.spin_axis_local

    def wheel_centre_jacobian(self, corner: str) -> np.ndarray:
        """[6, nv]: WC displacement [m] and knuckle rotation [rad] of ``corner`` per dv."""
        wheel = self.susp.corner(corner).wheel
        U, W = self.kin.body(wheel.joint)
        return np.vstack([point_jacobian(U, W, self.kin.oMf[wheel.centre_frame].translation), W])

    # ---------------------------------------------------------------- linear solves
    def _factor(self):
        if self._lu is None:
            nv, m = self.H.shape[0], self.J.shape[0]
            K = np.zeros((nv + m, nv + m))
            K[:nv, :nv] = self.H
            K[:nv, nv:] = self.J.T
            K[nv:, :nv] = self.J
            self._lu = _lapack.lu_factor(K)  # scipy.linalg.lu_factor's LAPACK call, without importing scipy.linalg
        return self._lu

    def response(self, df=None, dc=None, *, multipliers=False):
        """``dv`` [nv, k] for generalised-force perturbations ``df`` [nv, k] and constraint
        target perturbations ``dc`` [m, k] (``phi = c(q) - target``: ``dc`` is the change
        of ``c(q)`` imposed); with ``multipliers=True`` also ``dlambda`` [m, k]."""
        nv, m = self.H.shape[0], self.J.shape[0]
        k = (df if df is not None else dc).shape[1]
        rhs = np.zeros((nv + m, k))
        if df is not None:
            rhs[:nv] = df
        if dc is not None:
            rhs[nv:] = dc
        sol = _lapack.lu_solve(self._factor(), rhs)
        return (sol[:nv], sol[nv:]) if multipliers else sol[:nv]

    def row(self, label: str) -> int:
        """Index of the constraint row called ``label`` (e.g. ``rig``, ``rack``)."""
        try:
            return self.labels.index(label)
        except ValueError:
            raise InputError(f"no constraint row '{label}' in this linearisation "
                             f"(rows: {', '.join(sorted(set(self.labels)))})") from None

    # ---------------------------------------------------------------- wheel centre
    def compliance_matrix(self) -> np.ndarray:
        """``C = d x_wc / d f_wc`` [m/N, m/(N*m), rad/N, rad/(N*m)]: WC translation and
        knuckle small rotation (global axes) per force and moment at WC (global axes),
        chassis fixed, tyre excluded, at this equilibrium (CONVENTIONS.md, Compliance):
        6x6 for a corner; 12x12 (left block first) for an axle."""
        E = np.vstack([self.wheel_centre_jacobian(c.name) for c in self.susp.corners])
        dv = self.response(df=E.T)
        return E @ dv

    def wheel_centre_motion(self, dv) -> np.ndarray:
        """[6, k]: WC displacement [m] and knuckle rotation [rad] for tangent motions dv."""
        return self.E @ dv

    def rack_response(self) -> np.ndarray:
        """``dv`` per metre of rack travel (rack rigidly driven), [nv]."""
        dc = np.zeros((self.J.shape[0], 1))
        dc[self.row("rack")] = 1.0
        return self.response(dc=dc)[:, 0]

    def rig_label(self, corner: str | None = None) -> str:
        """The label of the rig's row of ``corner`` (``rig``, or ``rig.<corner>`` on an axle)."""
        return "rig" if not self.susp.is_axle else f"rig.{corner or self.corner.name}"

    def travel_response(self, corner: str | None = None, *, multipliers=False):
        """``dv`` per metre of rig-held wheel-centre travel of ``corner`` [nv] (needs
        ``hold_wheel_centre=True``); with ``multipliers`` also ``dlambda``."""
        dc = np.zeros((self.J.shape[0], 1))
        dc[self.row(self.rig_label(corner))] = 1.0
        out = self.response(dc=dc, multipliers=multipliers)
        return (out[0][:, 0], out[1][:, 0]) if multipliers else out[:, 0]

    # ---------------------------------------------------------------- angle rates
    def toe_gradient(self) -> np.ndarray:
        """``d toe / d rotation`` [1/rad per rad of knuckle rotation, world axes] (3,)."""
        a, s = self.spin_axis, self.corner.s
        den = a[0] ** 2 + a[1] ** 2
        dtoe_da = np.array([s * a[1], -s * a[0], 0.0]) / den
        return dtoe_da @ (-skew(a))

    def camber_gradient(self) -> np.ndarray:
        """``d camber / d rotation`` [rad per rad of knuckle rotation, world axes] (3,)."""
        a = self.spin_axis
        dcam_da = np.array([0.0, 0.0, -1.0 / np.sqrt(max(1.0 - a[2] ** 2, 1e-300))])
        return dcam_da @ (-skew(a))

    def contact_point_jacobian(self) -> np.ndarray:
        """[3, nv]: velocity of the (moving) contact point per dv."""
        from .conventions import contact_point_jacobian

        a = self.spin_axis
        U, W = self.kin.body(self.wheel.joint)
        return point_jacobian(U, W, self.wc) + contact_point_jacobian(a, self.wheel.radius) @ (-skew(a) @ W)

    def knuckle_twist(self, dv) -> tuple:
        """World twist of the knuckle (``v`` at the world origin [m], ``w`` [rad]) for dv."""
        U, W = self.kin.body(self.wheel.joint)
        return U @ dv, W @ dv

    # ---------------------------------------------------------------- steer axis
    def steer_axis(self) -> SteerAxis:
        """Instantaneous screw axis of the knuckle for a rack input with the spring length
        held (CONVENTIONS.md, steer axis): rig row dropped, a spring-length row added, at
        this linearised equilibrium."""
        susp = self.susp
        rows, labels = [], []
        keep = [i for i, l in enumerate(self.labels) if not l.startswith("rig")]
        for cn in susp.corners:  # every corner's travel locked by its spring length
            spring = cn.spring
            rk = self.kin.restricted(spring.support_joints())
            gl = np.zeros(susp.nv)
            gl[rk.idx] = spring.length_gradient(rk)
            rows.append(gl)
            labels.append(f"spring_length.{cn.name}")
        J = np.vstack([self.J[keep], np.array(rows)])
        labels = [self.labels[i] for i in keep] + labels
        nv, m = susp.nv, J.shape[0]
        K = np.zeros((nv + m, nv + m))
        K[:nv, :nv] = self.H
        K[:nv, nv:] = J.T
        K[nv:, :nv] = J
        if "rack" not in labels:
            raise InputError(f"model '{susp.name}' has no rigidly driven steering rack: no steer axis "
                             "(the screw axis of a rack input)")
        rhs = np.zeros(nv + m)
        rhs[nv + labels.index("rack")] = 1.0
        dv = np.linalg.solve(K, rhs)[:nv]
        v, w = self.knuckle_twist(dv)
        try:
            return SteerAxis.from_screw(w, v)
        except ValueError as exc:
            raise InputError(str(exc)) from None


def _full_rows(c, kin, nv):
    rk = kin.restricted(c.support_joints())
    _, Jc = c.evaluate(rk)
    out = np.zeros((c.size, nv))
    out[:, rk.idx] = Jc
    return out


def wheel_rate_split(eq, corner: str | None = None) -> list:
    """The wheel rate ``1 / C_zz`` of a converged equilibrium split by contributor [N/m].

    With ``u`` the motion of the free corner (rig row dropped, as in
    :meth:`Linearization.compliance_matrix`) for a vertical force at the wheel centre,
    scaled to unit wheel-centre travel, the KKT equations give ``u^T H u = 1 / C_zz``
    exactly (``J u = 0``). The exact tangent ``H`` is a sum over the force elements
    (spring, each bushing, anti-roll bar, stops, compliant rack), the applied loads, and the
    constraint rows weighted by their multipliers (the geometric stiffness of the loaded
    links and joints, and of a rig force kept as a dead load): each contributor's share is
    its ``u^T H_part u``. An element's share is its rate times its deflection per unit travel
    squared, plus its force times the curvature of that deflection.

    Returns ``[(name, kind, rate [N/m]), ...]`` with kind ``spring``, ``bushing``,
    ``anti_roll_bar``, ``element`` (anything else), ``load`` or ``constraints``; the rates
    sum to ``1 / C_zz`` (to round-off, which a test checks at 1e-9 relative)."""
    from .elements import AntiRollBar, Bushing, CoilSpring
    from .loads import generalized_force

    lin = Linearization(eq, corner=corner)
    susp, kin = lin.susp, lin.kin
    nv = susp.nv
    ez = lin.E[2:3].T  # unit vertical force at this corner's wheel centre
    dv = lin.response(df=ez)[:, 0]
    czz = float(lin.E[2] @ dv)
    if not czz > 0.0:
        raise InputError(f"no positive vertical compliance at this equilibrium (C_zz = {czz:g} m/N)")
    u = dv / czz  # unit WC travel

    def quad(h, idx=None):
        if idx is None:
            return float(u @ h @ u)
        ui = u[idx]
        return float(ui @ h @ ui)

    prob = eq._problem()
    parts = []
    for e in prob.elements:
        sj = e.support_joints() if hasattr(e, "support_joints") else None
        if sj is None:
            he = e.evaluate(kin, hessian=True)[2]
            val = quad(he)
        else:
            rk = kin.restricted(sj)
            he = e.evaluate(rk, hessian=True)[2]
            val = quad(he, rk.idx)
        kind = ("spring" if isinstance(e, CoilSpring) else "bushing" if isinstance(e, Bushing)
                else "anti_roll_bar" if isinstance(e, AntiRollBar) else "element")
        parts.append((e.name, kind, val))
    load_part = 0.0
    for cn, load in zip(susp.corners, prob.inputs.loads):
        rk = kin.restricted((cn.wheel.joint,))
        _, dQ = generalized_force(susp, rk, load, hessian=True, wheel=cn.wheel)
        load_part -= quad(dQ, rk.idx)
    if load_part != 0.0:
        parts.append(("applied load", "load", load_part))
    lam = eq.multipliers
    k = 0
    cons_part = 0.0
    for c, n in zip(prob.constraints, prob.sizes):
        sj = c.support_joints() if hasattr(c, "support_joints") else None
        if sj is None:
            hc = c.hessian(kin, lam[k:k + n])
            if hc is not None:
                cons_part += quad(hc)
        else:
            rk = kin.restricted(sj)
            hc = c.hessian(rk, lam[k:k + n])
            if hc is not None:
                cons_part += quad(hc, rk.idx)
        k += n
    parts.append(("link and joint forces", "constraints", cons_part))
    if nv != len(u):  # pragma: no cover - the tangent and the model always agree
        raise InputError("tangent size does not match the model")
    return parts


#: the public API of this module (docs/python-api.md)
__all__ = [
    "Linearization", "wheel_rate_split"
]
