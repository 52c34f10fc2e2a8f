"""Nonlinear force elements: bump and rebound stops, table bushings, table coil springs and
the damper as geometry.

Every element here is conservative: its force is the derivative of an energy that is the
integral of a C1 table curve (:mod:`kcsusp.curves`), so the tangent stays exact and
symmetric and Newton stays quadratic through an engagement. Each has the interface of
:class:`kcsusp.elements.ForceElement` (energy, gradient, exact Hessian, wrenches, report,
parameters); the solver loops over them like over any other element. Global frame (ISO),
SI inside: lengths [m], forces [N], rotations [rad], moments [N*m].
"""

from __future__ import annotations

import math

import numpy as np

from .curves import DEFAULT_BLEND, HermiteCurve, stop_curve  # noqa: F401  (re-exported)
from .elements import Bushing, CoilSpring, ForceElement
from .kinematics import cross3, point_hessian, point_jacobian
from .nonlinear_io import BUSHING_DIRECTIONS, STOP_KINDS


def _axial(kin, frame1, frame2, joint_a, joint_b, tension, rate, hessian):
    """Gradient and Hessian of an energy of the distance ``L`` between two points whose
    ``dV/dL = tension`` [N] and ``d tension / dL = rate`` [N/m] (as a coil spring's)."""
    p1 = kin.oMf[frame1].translation
    p2 = kin.oMf[frame2].translation
    r = p2 - p1
    L = math.sqrt(float(r @ r))
    e = r / L
    Ua, Wa = kin.body(joint_a)
    Ub, Wb = kin.body(joint_b)
    G = point_jacobian(Ub, Wb, p2) - point_jacobian(Ua, Wa, p1)
    t = tension * e
    g = G.T @ t
    if not hessian:
        return g, None
    Ge = e @ G
    Gperp = G - e[:, None] * Ge[None, :]
    H = rate * (Ge[:, None] * Ge[None, :]) + (tension / L) * (Gperp.T @ Gperp)
    H += point_hessian(Ub, Wb, p2, t, kin.O)
    if joint_a:
        H -= point_hessian(Ua, Wa, p1, t, kin.O)
    return g, H


def _axial_wrenches(kin, frame1, frame2, joint_a, joint_b, tension):
    """Wrenches (about the origin) of a tension [N] between two points, on B and on A."""
    p1 = kin.oMf[frame1].translation
    p2 = kin.oMf[frame2].translation
    e = (p2 - p1) / np.linalg.norm(p2 - p1)
    f2 = -tension * e  # on B
    return [(joint_b, f2, cross3(p2, f2)), (joint_a, -f2, cross3(p1, -f2))]


class TwoPointElement(ForceElement):
    """Shared geometry of an element acting along the line between point 1 (frame on body
    A) and point 2 (frame on body B)."""

    frame1: int
    frame2: int
    joint_a: int
    joint_b: int

    def support_joints(self):
        return (self.joint_a, self.joint_b)

    def length(self, kin) -> float:
        """Distance between the two points [m]."""
        return float(np.linalg.norm(kin.oMf[self.frame2].translation - kin.oMf[self.frame1].translation))

    def length_gradient(self, kin):
        """``dL/dv`` [nv]."""
        p1 = kin.oMf[self.frame1].translation
        p2 = kin.oMf[self.frame2].translation
        e = (p2 - p1) / np.linalg.norm(p2 - p1)
        Ua, Wa = kin.body(self.joint_a)
        Ub, Wb = kin.body(self.joint_b)
        return e @ (point_jacobian(Ub, Wb, p2) - point_jacobian(Ua, Wa, p1))

    def _axial_wrenches(self, kin, tension):
        return _axial_wrenches(kin, self.frame1, self.frame2, self.joint_a, self.joint_b, tension)


class Stop(TwoPointElement):
    """A bump or rebound stop between two points: free over ``gap`` [m] of travel from the
    design length ``design_length`` [m], then a C1 force curve (:func:`stop_curve`) of the
    compression beyond contact.

    Closing travel ``s = sign (L_design - L)`` (``sign`` +1 for a bump stop, which closes as
    the points approach; -1 for a rebound stop, which closes as they part); compression
    beyond contact ``u = s - gap``; ``V = factor * E(u)`` with ``E = integral_0^u F``, zero
    while the gap is open. The stop's force ``factor * F(u) >= 0`` [N] pushes the points
    apart (bump) or pulls them together (rebound). Parameters: ``<name>.factor`` (scales
    every table ordinate, 1 as given) and ``<name>.gap`` [m].
    """

    def __init__(self, name, *, kind, frame1, frame2, joint_a, joint_b, design_length, gap, curve,
                 factor=1.0, mount=None, axis="points"):
        if kind not in STOP_KINDS:
            raise ValueError(f"stop '{name}': kind must be one of {', '.join(STOP_KINDS)}, got {kind!r}")
        self.name, self.kind = name, kind
        self.sign = STOP_KINDS[kind]
        self.frame1, self.frame2 = frame1, frame2
        self.joint_a, self.joint_b = joint_a, joint_b
        self.design_length = float(design_length)
        self.gap = float(gap)
        self.curve = curve
        self.factor = float(factor)
        self.mount = mount
        #: what the stop acts between ("spring", "damper" or "points"), for reports
        self.axis = axis

    def with_parameters(self, *, factor=None, gap=None) -> "Stop":
        return Stop(self.name, kind=self.kind, frame1=self.frame1, frame2=self.frame2, joint_a=self.joint_a,
                    joint_b=self.joint_b, design_length=self.design_length,
                    gap=self.gap if gap is None else gap, curve=self.curve,
                    factor=self.factor if factor is None else factor, mount=self.mount, axis=self.axis)

    def compression(self, kin) -> float:
        """Compression beyond contact ``u`` [m]; negative: the gap still open by ``-u``."""
        return self.sign * (self.design_length - self.length(kin)) - self.gap

    def _state(self, kin):
        u = self.compression(kin)
        F, dF, E = self.curve.value(u)
        return u, self.factor * F, self.factor * dF, self.factor * E

    def evaluate(self, kin, *, hessian=True):
        u, F, dF, E = self._state(kin)
        if u <= 0.0:  # open: no energy, force or rate (the curve is identically zero there)
            return 0.0, np.zeros(kin.nv), (np.zeros((kin.nv, kin.nv)) if hessian else None)
        g, H = _axial(kin, self.frame1, self.frame2, self.joint_a, self.joint_b, -self.sign * F, dF, hessian)
        return E, g, H

    def force(self, kin) -> float:
        """The stop's force [N], >= 0 (pushing apart for a bump stop, pulling for rebound)."""
        return self._state(kin)[1]

    def wrenches(self, kin):
        return self._axial_wrenches(kin, -self.sign * self.force(kin))

    def report(self, kin):
        u, F, dF, _ = self._state(kin)
        return {"name": self.name, "kind": self.kind, "between": self.axis, "engaged": bool(u > 0.0),
                "compression_mm": max(u, 0.0) * 1e3, "clearance_mm": max(-u, 0.0) * 1e3,
                "force_N": F, "rate_N_per_mm": dF * 1e-3, "length_mm": self.length(kin) * 1e3}

    def parameter_names(self):
        return (f"{self.name}.factor", f"{self.name}.gap")

    def gradient_parameter_jacobian(self, kin):
        u, F, dF, _ = self._state(kin)
        if u <= 0.0:
            return np.zeros((kin.nv, 2))
        dL = self.length_gradient(kin)
        # grad = -sign factor F(u) dL/dv;  du/dgap = -1
        d_factor = -self.sign * self.curve.value(u)[0] * dL
        d_gap = self.sign * dF * dL
        return np.column_stack([d_factor, d_gap])


class Damper(TwoPointElement):
    """The damper as geometry: a two-point element with no static force (a damper carries
    no load at rest). It reports its length [mm] and its stroke from design (positive in
    compression) and can carry stops (``between = "damper"``)."""

    def __init__(self, name, *, frame1, frame2, joint_a, joint_b, design_length, mount=None):
        self.name = name
        self.frame1, self.frame2 = frame1, frame2
        self.joint_a, self.joint_b = joint_a, joint_b
        self.design_length = float(design_length)
        self.mount = mount

    def evaluate(self, kin, *, hessian=True):
        return 0.0, np.zeros(kin.nv), (np.zeros((kin.nv, kin.nv)) if hessian else None)

    def wrenches(self, kin):
        return []

    def report(self, kin):
        L = self.length(kin)
        return {"name": self.name, "length_mm": L * 1e3, "compression_mm": (self.design_length - L) * 1e3}

    def parameter_names(self):
        return ()

    def gradient_parameter_jacobian(self, kin):
        return np.zeros((kin.nv, 0))


class TableBushing(Bushing):
    """A 6-DoF bushing whose directions may each follow a force-deflection (or
    moment-rotation) table instead of a linear rate, optionally with the two radial
    directions of a cylindrical bushing coupled.

    Deflection ``d`` [m] and rotation ``theta = log3(R_I^T R_J)`` [rad] in frame ``I`` as for
    :class:`~kcsusp.elements.Bushing`. ``V = sum_i E_i(d_i) + sum_i E_ri(theta_i)`` with
    ``E = integral_0 F``: ``F_i`` the C1 curve of direction ``i`` (``curves[i]``, None: the
    linear rate ``k_trans[i]`` / ``k_rot[i]``). With ``radial = (axis, curve)`` (``axis`` 0, 1
    or 2: the bushing's axis in ``I``) the two directions across the axis share one curve of
    the radial deflection magnitude ``r = |d_perp|`` (Adams-style coupling): their energy is
    ``E_r(r)`` and the force ``F_r(r)`` points along ``d_perp``, so a bushing is equally stiff
    in every radial direction. The potential stays well defined, so the tangent is exact and
    symmetric; tables through the origin leave the bushing unloaded at design.
    Parameters: ``<name>.k_<dir>`` for linear directions, ``<name>.scale_<dir>`` (ordinate
    factor, 1 as given) for table directions, ``<name>.scale_radial`` for the radial pair.
    """

    def __init__(self, name, *, curves, radial=None, **kw):
        super().__init__(name, **kw)
        self.curves = tuple(curves)
        if len(self.curves) != 6:
            raise ValueError(f"bushing '{name}': give six direction curves (None for linear)")
        self.radial = radial
        if radial is not None:
            axis = radial[0]
            self._radial_idx = [i for i in range(3) if i != axis]
            if any(self.curves[i] is not None for i in self._radial_idx):
                raise ValueError(f"bushing '{name}': a radial table replaces the tables across its axis")

    def batch_key(self):
        return None  # the chassis batch evaluates linear bushings only

    def _rates(self, d, theta):
        """Forces [N], translational tangent [3, 3] and rotational rates, moments [N*m] and
        energy [J] of the bushing directions."""
        f = np.empty(3)
        Kt = np.zeros((3, 3))
        tau = np.empty(3)
        kr = np.empty(3)
        V = 0.0
        skip = self._radial_idx if self.radial is not None else ()
        for i in range(3):
            c = self.curves[i]
            if i in skip:
                pass
            elif c is None:
                f[i], Kt[i, i] = self.k_trans[i] * d[i], self.k_trans[i]
                V += 0.5 * self.k_trans[i] * d[i] * d[i]
            else:
                f[i], Kt[i, i], e = c.value(float(d[i]))
                V += e
            c = self.curves[3 + i]
            if c is None:
                tau[i], kr[i] = self.k_rot[i] * theta[i], self.k_rot[i]
                V += 0.5 * self.k_rot[i] * theta[i] * theta[i]
            else:
                tau[i], kr[i], e = c.value(float(theta[i]))
                V += e
        if skip:
            a, b = skip
            fr, kr_, er = self._radial(d)
            f[a], f[b] = fr
            Kt[np.ix_(skip, skip)] = kr_
            V += er
        return f, Kt, tau, kr, V

    def _radial(self, d, scale=1.0):
        """Radial pair: force [2] (along the radial deflection), tangent [2, 2], energy."""
        a, b = self._radial_idx
        u = np.array([d[a], d[b]])
        r = math.hypot(u[0], u[1])
        F, dF, E = self.radial[1].value(r)
        if r < 1e-12:  # at the axis: F(r) / r -> F'(0), an isotropic rate
            k0 = self.radial[1].value(0.0)[1]
            return k0 * u, k0 * np.eye(2), 0.5 * k0 * r * r
        n = u / r
        K = dF * np.outer(n, n) + (F / r) * (np.eye(2) - np.outer(n, n))
        return F * n, K, E

    def _forces(self, kin):
        import pinocchio as pin

        from .kinematics import jlog3

        oMi, oMj = kin.oMf[self.frame_i], kin.oMf[self.frame_j]
        Ri, Rj, pj = oMi.rotation, oMj.rotation, oMj.translation
        d = Ri.T @ (pj - oMi.translation)
        theta = pin.log3(Ri.T @ Rj)
        Jl = jlog3(theta)
        ft, _, tau, _, _ = self._rates(d, theta)
        f = -Ri @ ft
        m = -Rj @ (Jl.T @ tau)
        return Ri, Rj, pj, d, theta, Jl, tau, f, m

    def evaluate(self, kin, *, hessian=True):
        from .kinematics import (angular_column_derivative, column_derivative,
                                 jlog3_transpose_derivative, skew)

        Ri, Rj, pj, d, theta, Jl, tau, f, m = self._forces(kin)
        _, Kt, _, kr, V = self._rates(d, theta)
        Ub, Wb = kin.body(self.joint_b)
        JpB = point_jacobian(Ub, Wb, pj)
        if self.joint_a:
            Ua, Wa = kin.body(self.joint_a)
            Gp = JpB - point_jacobian(Ua, Wa, pj)
            Gw = Wb - Wa
        else:
            Gp, Gw = JpB, Wb
        g = -(Gp.T @ f + Gw.T @ m)
        if not hessian:
            return V, g, None
        O = kin.O
        H = -(column_derivative(Ub, Wb, pj, JpB, f, O) + angular_column_derivative(Wb, m, O))
        if self.joint_a:
            H += column_derivative(Ua, Wa, pj, JpB, f, O) + angular_column_derivative(Wa, m, O)
            H += Gp.T @ (skew(f) @ Wa)
        GpR = Gp.T @ Ri
        H += GpR @ Kt @ GpR.T
        H += Gw.T @ (skew(m) @ Wb)
        N = Jl.T * kr + jlog3_transpose_derivative(theta, tau)
        GwR = Gw.T @ Rj
        H += GwR @ (N @ Jl) @ GwR.T
        return V, g, H

    def linear_directions(self) -> tuple:
        """Per direction (x, y, z, rx, ry, rz): True where its linear rate acts (no table, not
        in the radial pair), i.e. where ``<name>.k_<dir>`` is a rate parameter."""
        radial = self._radial_idx if self.radial is not None else ()
        return tuple(c is None and i not in radial for i, c in enumerate(self.curves))

    def parameter_names(self):
        """Six direction parameters in the linear bushing's order (``k_<dir>`` where the linear
        rate acts or is unused, ``scale_<dir>`` for a table direction), then ``scale_radial``
        for a radial pair."""
        names = tuple(f"{self.name}.{'scale' if c is not None else 'k'}_{ax}"
                      for c, ax in zip(self.curves, BUSHING_DIRECTIONS))
        return names + ((f"{self.name}.scale_radial",) if self.radial is not None else ())

    def gradient_parameter_jacobian(self, kin):
        Ri, Rj, pj, d, theta, Jl, _, _, _ = self._forces(kin)
        ft, _, tau, _, _ = self._rates(d, theta)
        Ua, Wa = kin.body(self.joint_a)
        Ub, Wb = kin.body(self.joint_b)
        Gp = point_jacobian(Ub, Wb, pj) - point_jacobian(Ua, Wa, pj)
        Gw = Wb - Wa
        # grad = Gp^T Ri f_t + Gw^T Rj Jl^T tau: linear in each rate (times d_i or theta_i)
        # and in each table's ordinates (times F_i); a radial pair's own rates do not act
        lin = self.linear_directions()
        trans = np.array([d[i] if lin[i] else (ft[i] if self.curves[i] is not None else 0.0) for i in range(3)])
        rot = np.array([theta[i] if lin[3 + i] else tau[i] for i in range(3)])
        cols = [Gp.T @ (Ri * trans), Gw.T @ (Rj @ (Jl.T * rot))]
        if self.radial is not None:
            w = np.zeros(3)
            w[self._radial_idx] = ft[self._radial_idx]
            cols.append((Gp.T @ (Ri @ w))[:, None])
        return np.hstack(cols)

    def with_scales(self, scales, radial_scale: float = 1.0) -> "TableBushing":
        """A copy whose table ordinates are scaled by ``scales`` (six factors, ignored for
        linear directions) and the radial curve by ``radial_scale``."""
        curves = [c if c is None else c.scaled(s) for c, s in zip(self.curves, scales)]
        radial = None if self.radial is None else (self.radial[0], self.radial[1].scaled(radial_scale))
        return TableBushing(self.name, curves=curves, radial=radial, frame_i=self.frame_i, frame_j=self.frame_j,
                            joint_a=self.joint_a, joint_b=self.joint_b, k_trans=self.k_trans,
                            k_rot=self.k_rot, mount=self.mount)


class TableSpring(CoilSpring):
    """A coil spring with a force-deflection curve, a preload spacer and/or a helper spring.

    Compression ``x = L0 - L`` [m], ``L`` the seat distance and ``L0`` the effective free
    length: the spring's own free length plus the thickness ``spacer`` of a preload spacer
    under its seat (a file's ``free_length`` sizing gives the spring's own; ``design_load`` and
    ``preload`` sizing solve ``L0`` directly, through :meth:`deflection_at`). ``V = E(x)``,
    ``E = integral_0^x F``, ``F`` the C1 compression force [N] of ``curve``
    (:func:`spring_curve`). Parameter: ``<name>.scale`` (ordinate factor, 1 as given).
    """

    def __init__(self, name, *, curve, spacer=0.0, frame1, frame2, joint_a, joint_b, free_length,
                 mount=None, sizing=None, options=None):
        rate = curve.value(0.0)[1]
        super().__init__(name, frame1=frame1, frame2=frame2, joint_a=joint_a, joint_b=joint_b,
                         rate=rate, free_length=free_length, mount=mount, sizing=sizing)
        self.curve = curve
        self.spacer = float(spacer)
        #: the model file's options (table, spacer, helper), kept for reports
        self.options = dict(options or {})

    def with_free_length(self, free_length: float) -> "TableSpring":
        return TableSpring(self.name, curve=self.curve, spacer=self.spacer, frame1=self.frame1,
                           frame2=self.frame2, joint_a=self.joint_a, joint_b=self.joint_b,
                           free_length=free_length, mount=self.mount, sizing=self.sizing, options=self.options)

    def with_scale(self, scale: float) -> "TableSpring":
        other = self.with_free_length(self.free_length)
        other.curve = self.curve.scaled(scale)
        return other

    def deflection_at(self, force: float) -> float:
        """``L0 - L`` [m] at which the spring pushes with ``force`` [N] (the curve inverted)."""
        return _invert(self.curve, float(force))

    def tension_at(self, length: float, free_length: float) -> float:
        return -self.curve.value(free_length - length)[0]

    def evaluate(self, kin, *, hessian=True):
        F, dF, E = self.curve.value(self.free_length - self.length(kin))
        g, H = _axial(kin, self.frame1, self.frame2, self.joint_a, self.joint_b, -F, dF, hessian)
        return E, g, H

    def force(self, kin) -> float:
        return self.curve.value(self.free_length - self.length(kin))[0]

    def wrenches(self, kin):
        return _axial_wrenches(kin, self.frame1, self.frame2, self.joint_a, self.joint_b, -self.force(kin))

    def report(self, kin):
        L = self.length(kin)
        F, dF, _ = self.curve.value(self.free_length - L)
        return {"length_mm": L * 1e3, "force_N": F, "free_length_mm": self.free_length * 1e3,
                "spacer_mm": self.spacer * 1e3, "rate_N_per_mm": dF * 1e-3}

    def parameter_names(self):
        return (f"{self.name}.scale",)

    def gradient_parameter_jacobian(self, kin):
        F = self.curve.value(self.free_length - self.length(kin))[0]
        return (-F * self.length_gradient(kin))[:, None]


def _invert(curve, force: float) -> float:
    """``x`` with ``F(x) = force`` on a non-decreasing curve (bisection to rounding)."""
    lo, hi = -1e-3, 1e-3
    while curve.value(lo)[0] > force:
        lo *= 2.0
        if lo < -1e3:
            raise ValueError(f"the spring curve never comes down to {force:.6g} N")
    while curve.value(hi)[0] < force:
        hi *= 2.0
        if hi > 1e3:
            raise ValueError(f"the spring curve never reaches {force:.6g} N")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if curve.value(mid)[0] < force:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


HELPER_BLEND = 1e-3  # [m] half-width of the C1 blend where a helper spring goes solid


def spring_curve(*, rate=None, table=None, helper_rate=None, helper_travel=None) -> HermiteCurve:
    """Compression force [N] against compression [m] of a coil spring: the monotone cubic
    through ``table`` ((x, y) from ``[0, 0]``), or the straight line of ``rate`` [N/m].

    A helper spring (``helper_rate`` [N/m], in series with a linear main spring, solid after
    ``helper_travel`` [m] of its own travel): rate ``k k_h / (k + k_h)`` until the helper is
    solid at the compression ``x_s = helper_travel (1 + k_h / k)``, ``k`` after, joined C1 by
    the cubic over ``x_s -/+ 1 mm`` (:data:`HELPER_BLEND`)."""
    if table is not None:
        if helper_rate is not None:
            raise ValueError("a helper spring needs a linear main spring (rate), not a table")
        x, y = table
        return HermiteCurve.pchip(x, y, x_ref=0.0)
    if helper_rate is None:
        return HermiteCurve([0.0, 1.0], [0.0, rate], [rate, rate], x_ref=0.0)
    k, kh, s = float(rate), float(helper_rate), float(helper_travel)
    ks = k * kh / (k + kh)
    xs = s * (1.0 + kh / k)
    w = min(HELPER_BLEND, 0.5 * xs)
    fs = ks * xs  # force at which the helper goes solid
    xa, xb = xs - w, xs + w
    return HermiteCurve([0.0, xa, xb], [0.0, ks * xa, fs + k * w], [ks, ks, k], x_ref=0.0)
