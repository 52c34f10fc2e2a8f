"""The K&C test rig: the standard tests on a corner or an axle, and the standard metrics.

Global ISO 8855 frame (x forward, y left, z up); every table column and metric carries its
unit in its name (mm, N, N*m, deg) and every metric states its sign convention in words
(CONVENTIONS.md). This module runs solves and linearisations; it has no physics of its
own beyond the metric definitions of :mod:`kcsusp.metrics`.

Tests (single corner): ``bounce`` (rig holds the wheel-centre height, rack fixed, other
loads zero), ``steer`` (rack lock to lock at design height), and the static load sweeps
``lateral`` (Fy at the contact point), ``braking`` (Fx < 0 at the contact point),
``traction`` (Fx > 0 at the wheel centre) and ``aligning`` (Mz), each with the design
vertical load held at the contact point and the wheel free. Axle tests: ``roll`` (opposite
wheel travel at constant total vertical load) and ``axle_steer`` (Ackermann). A point that
does not converge stays in its table (``converged = False`` and the reason) and the run
goes on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import metrics as M
from .errors import InputError, KcsuspError
from .kinematics import skew
from .linearize import Linearization
from .loads import WheelLoad
from .model import Suspension
from .nonlinear_io import stop_columns, travel_columns
from .solve import CornerResult, Equilibrium, solve

CORNER_TESTS = ("bounce", "steer", "lateral", "braking", "traction", "aligning", "load_cases")
AXLE_TESTS = ("roll", "axle_steer", "axle_lateral", "axle_braking")
ALL_TESTS = CORNER_TESTS + AXLE_TESTS

BOUNCE_MM = tuple(float(t) for t in range(-80, 81, 5))
ROLL_DEG = (-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0)
LATERAL_N = (-3000.0, -2000.0, -1000.0, 0.0, 1000.0, 2000.0, 3000.0)
BRAKING_N = (0.0, 500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0)  # braking force (Fx = -value)
TRACTION_N = (0.0, 500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0)
ALIGNING_NM = (-200.0, -150.0, -100.0, -50.0, 0.0, 50.0, 100.0, 150.0, 200.0)
GRADIENT_STEP_M = 1e-4  # +/-0.1 mm central difference where no exact tangent exists (bump caster)


@dataclass(frozen=True)
class Metric:
    """One K&C metric: value in ``unit``; ``convention`` says the sign in words."""

    name: str
    value: float
    unit: str
    convention: str
    test: str
    mode: str
    corner: str = ""
    note: str = ""

    def to_dict(self) -> dict:
        return {"name": self.name, "value": None if not math.isfinite(self.value) else self.value,
                "unit": self.unit, "convention": self.convention, "test": self.test, "mode": self.mode,
                "corner": self.corner, "note": self.note}


@dataclass
class TestResult:
    """One test on one model in one mode: a tidy table (one row per step)."""

    name: str  # e.g. "bounce_compliant"
    test: str
    mode: str
    model: str
    x: str  # the column the test sweeps
    rows: list = field(default_factory=list)
    #: the Equilibrium of each row (None where it failed), for viewers; not written to tables
    equilibria: list = field(default_factory=list, repr=False)

    def to_dataframe(self):
        import pandas as pd

        return pd.DataFrame(self.rows)

    @property
    def failed(self) -> list:
        return [r for r in self.rows if not r["converged"]]

    def column(self, name: str) -> np.ndarray:
        return np.array([r.get(name, math.nan) if r["converged"] else math.nan for r in self.rows], float)

    def plot(self, y, *, ax=None, label=None):
        """Plot column(s) ``y`` against the swept column; returns the matplotlib Axes."""
        from .plots import plot_test

        return plot_test(self, y, ax=ax, label=label)


@dataclass
class KCResult:
    """Everything one model's K&C run produced."""

    model: str
    description: str
    tests: dict = field(default_factory=dict)  # name -> TestResult
    metrics: list = field(default_factory=list)
    compliance: dict = field(default_factory=dict)  # mode -> 6x6 (or 12x12) array, SI
    notes: list = field(default_factory=list)

    def metrics_dataframe(self):
        import pandas as pd

        return pd.DataFrame([m.to_dict() for m in self.metrics])

    def to_dataframe(self, test: str):
        return self.tests[test].to_dataframe()

    def failed_points(self) -> list:
        return [(name, r) for name, t in self.tests.items() for r in t.failed]

    def metric(self, name: str, mode: str = "compliant", corner: str = "") -> Metric:
        for m in self.metrics:
            if m.name == name and m.mode == mode and (not corner or m.corner == corner):
                return m
        raise KeyError(f"no metric {name!r} in mode {mode!r}")

    def plot(self, test: str, y, **kw):
        return self.tests[test].plot(y, **kw)


# ---------------------------------------------------------------------- one point

def _nan_row(extra: dict, res: Equilibrium | None, message: str | None = None) -> dict:
    row = dict(extra)
    row["converged"] = False
    row["status"] = res.status if res is not None else "error"
    row["message"] = message or (res.message if res is not None else "")
    return row


def corner_row(res: Equilibrium, corner: str | None = None, *, lin: Linearization | None = None,
               travel: bool = False) -> dict:
    """Outputs of one corner of an equilibrium, unit-suffixed. With ``lin`` (a
    linearisation holding the wheel centre) also the steer axis metrics, the kinematic
    roll centre and the local rates of wheel travel."""
    susp = res.suspension
    view: CornerResult = res.corner(corner) if corner else res._view()
    cn = view.corner
    wc, wc0 = view.wheel_centre, view.design_wheel_centre
    a = view.spin_axis
    cp = view.contact_point
    f, m, _ = view.applied_wrench()
    row = {
        "converged": True, "status": res.status, "message": res.message,
        "wc_x_mm": wc[0] * 1e3, "wc_y_mm": wc[1] * 1e3, "wc_z_mm": wc[2] * 1e3,
        "wc_dx_mm": (wc - wc0)[0] * 1e3, "wc_dy_mm": (wc - wc0)[1] * 1e3, "wc_dz_mm": (wc - wc0)[2] * 1e3,
        "toe_deg": math.degrees(view.toe) + 0.0, "camber_deg": math.degrees(view.camber) + 0.0,
        "cp_x_mm": cp[0] * 1e3, "cp_y_mm": cp[1] * 1e3, "cp_z_mm": cp[2] * 1e3,
        "track_change_mm": cn.s * (cp[1] - _design_cp(susp, cn)[1]) * 1e3,
        "wheelbase_change_mm": (wc - wc0)[0] * 1e3,
        "spring_length_mm": view.spring_length * 1e3,
        "spring_compression_mm": (cn.spring.free_length - view.spring_length) * 1e3,
        "spring_force_N": view.spring_force,
        "rig_force_N": view.rig_force if view.rig_force is not None else math.nan,
        "fx_N": f[0], "fy_N": f[1], "fz_N": f[2], "mz_Nm": m[2],
        "rack_mm": res.inputs.rack_travel * 1e3,
    }
    if res.warnings:  # a column only where some point has one
        row["warnings"] = "; ".join(res.warnings)
    row.update(stop_columns(res, cn))
    if lin is not None:
        try:
            axis = lin.steer_axis()
            row.update(M.steer_geometry(axis, wc, a, cn.s, cn.wheel.radius))
        except (KcsuspError, ValueError) as exc:
            row["steer_axis_note"] = str(exc)
        if travel:
            dv, dlam = lin.travel_response(cn.name, multipliers=True)
            v_cp = lin.contact_point_jacobian() @ dv
            row["roll_centre_height_mm"] = M.roll_centre_height_above_ground(cp, v_cp) * 1e3
            row["wheel_rate_N_per_mm"] = -dlam[lin.row(lin.rig_label(cn.name))] * 1e-3
            row["bump_steer_deg_per_m"] = math.degrees(lin.toe_gradient() @ (lin.E[3:] @ dv))
            row["camber_gain_deg_per_m"] = math.degrees(lin.camber_gradient() @ (lin.E[3:] @ dv))
            rk = lin.kin.restricted(cn.spring.support_joints())
            row["motion_ratio"] = -float(cn.spring.length_gradient(rk) @ dv[rk.idx])
            row.update(travel_columns(res, cn, lin, dv))
    return row


def _design_cp(susp: Suspension, corner) -> np.ndarray:
    """Design contact point [m] of ``corner`` (cached on the suspension)."""
    key = ("design_cp", corner.name)
    cache = susp._support_cache
    if key not in cache:
        kin = susp.kinematics(susp.neutral())
        a = kin.oMi[corner.wheel.joint].rotation @ corner.wheel.spin_axis_local
        cache[key] = M.contact_point(kin.oMf[corner.wheel.centre_frame].translation, a, corner.wheel.radius)
    return cache[key]


def _axle_row(res: Equilibrium, extra: dict, keys) -> dict:
    """One row of an axle test: ``extra``, the solve status, and ``keys`` of each corner's
    :func:`corner_row` prefixed ``left_`` / ``right_``."""
    row = dict(extra)
    row["converged"], row["status"], row["message"] = True, res.status, res.message
    if res.warnings:  # a column only where some point has one
        row["warnings"] = "; ".join(res.warnings)
    for side in ("left", "right"):
        r = corner_row(res, side)
        for k in keys:
            row[f"{side}_{k}"] = r[k]
    return row


def design_load(susp: Suspension, corner=None) -> float:
    """The corner's design vertical load [N]: the file's spring ``design_load``, or the
    load that a ``free_length`` / ``preload`` spring implies (:attr:`Corner.design_load`)."""
    c = corner or susp.corners[0]
    return float(c.design_load)


# ---------------------------------------------------------------------- sweeps

def _outward(values, centre=0.0):
    """Indices of ``values`` ordered outward from ``centre`` (both branches warm-start
    from the centre point, so every point stays on the branch through design)."""
    vals = np.asarray(values, float)
    i0 = int(np.argmin(np.abs(vals - centre)))
    order = [i0]
    order += [i for i in range(i0 + 1, len(vals))]
    order += [i for i in range(i0 - 1, -1, -1)]
    return order, i0


def _sweep(susp, values, make_kwargs, *, progress=None, need_lin=False, travel=False, corner=None,
           extra=lambda v: {}):
    """Solve at each value (outward from the one nearest 0), warm-started along each branch.
    Returns rows in the order of ``values``."""
    order, i0 = _outward(values)
    rows = [None] * len(values)
    eqs = [None] * len(values)
    warm = {}
    for i in order:
        v = values[i]
        branch = "up" if i >= i0 else "down"
        start = warm.get(branch, warm.get("centre"))
        try:
            res = solve(susp, warm_start=start, **make_kwargs(v))
        except KcsuspError as exc:
            rows[i] = _nan_row(extra(v), None, str(exc))
            continue
        if res.converged:
            lin = Linearization(res, hold_wheel_centre=travel, corner=corner) if need_lin else None
            row = corner_row(res, corner, lin=lin, travel=travel)
            row.update(extra(v))
            rows[i] = row
            eqs[i] = res
            if i == i0:
                warm["centre"] = res
            warm[branch] = res
        else:
            rows[i] = _nan_row(extra(v), res)
        if progress is not None:
            progress.update(1)
    return rows, eqs


def bounce(susp: Suspension, *, travels_mm=BOUNCE_MM, progress=None) -> TestResult:
    """Parallel wheel travel: the rig holds the wheel centre at each travel [mm], rack
    fixed, other loads zero. Columns include the local exact rates (bump steer, camber gain,
    wheel rate, motion ratio) and the kinematic roll centre from the tangent."""
    rows, eqs = _sweep(susp, [t * 1e-3 for t in travels_mm], lambda t: {"wheel_travel": t}, progress=progress,
                       need_lin=True, travel=True, extra=lambda t: {"wheel_travel_mm": t * 1e3})
    return TestResult(f"bounce_{susp.mode}", "bounce", susp.mode, susp.name, "wheel_travel_mm", rows, eqs)


def steer(susp: Suspension, *, n=17, progress=None) -> TestResult:
    """Rack lock to lock at design height (rig holds the wheel centre), other loads zero."""
    if susp.rack is None:
        raise InputError(f"model '{susp.name}' has no steering rack: no steer test")
    lim = susp.rack.travel_limit
    racks = list(np.linspace(-lim, lim, n))
    rows, eqs = _sweep(susp, racks, lambda r: {"rack_travel": r, "wheel_travel": 0.0}, progress=progress,
                       need_lin=True, extra=lambda r: {"rack_mm": r * 1e3})
    return TestResult(f"steer_{susp.mode}", "steer", susp.mode, susp.name, "rack_mm", rows, eqs)


def _load_sweep(susp, test, values, make_load, xcol, progress):
    fz = design_load(susp)
    rows, eqs = _sweep(susp, list(values), lambda v: {"load": make_load(v, fz)}, progress=progress,
                       extra=lambda v: {xcol: v})
    return TestResult(f"{test}_{susp.mode}", test, susp.mode, susp.name, xcol, rows, eqs)


#: the standard static load cases: name -> WheelLoad keywords [N, N*m] (loads
#: at the contact point, traction at the wheel centre), each on the stated vertical load
LOAD_CASES = {
    "Fz2000": dict(fz=2000.0), "Fz4000": dict(fz=4000.0), "Fz6000": dict(fz=6000.0),
    "Fy+3000": dict(fy=3000.0, fz=4000.0), "Fy-3000": dict(fy=-3000.0, fz=4000.0),
    "Fx+3000": dict(fx=3000.0, fz=4000.0), "Fx-3000": dict(fx=-3000.0, fz=4000.0),
    "Mz+200": dict(mz=200.0, fz=4000.0), "Mz-200": dict(mz=-200.0, fz=4000.0),
    "traction3000": dict(traction=3000.0, fz=4000.0),
}


def load_cases(susp: Suspension, *, cases=None, progress=None) -> TestResult:
    """The static load cases (wheel free, rack centred), each solved from the design pose
    (no warm start, so each case stands alone); ``case`` names the row."""
    rows = []
    for name, kw in (cases or LOAD_CASES).items():
        extra = {"case": name}
        try:
            res = solve(susp, load=WheelLoad.from_engineering(**kw))
        except KcsuspError as exc:
            rows.append(_nan_row(extra, None, str(exc)))
            continue
        if res.converged:
            row = corner_row(res)
            row.update(extra)
            rows.append(row)
        else:
            rows.append(_nan_row(extra, res))
        if progress is not None:
            progress.update(1)
    return TestResult(f"load_cases_{susp.mode}", "load_cases", susp.mode, susp.name, "case", rows)


def lateral(susp, *, values=LATERAL_N, progress=None):
    """Lateral force Fy [N] at the contact point, design vertical load held, wheel free."""
    return _load_sweep(susp, "lateral", values, lambda v, fz: WheelLoad.from_engineering(fy=v, fz=fz),
                       "lateral_force_N", progress)


def braking(susp, *, values=BRAKING_N, progress=None):
    """Braking force [N] at the contact point (Fx = -value), design vertical load held."""
    return _load_sweep(susp, "braking", values, lambda v, fz: WheelLoad.from_engineering(fx=-v, fz=fz),
                       "braking_force_N", progress)


def traction(susp, *, values=TRACTION_N, progress=None):
    """Traction (recession) force Fx [N] at the wheel centre, design vertical load held."""
    return _load_sweep(susp, "traction", values, lambda v, fz: WheelLoad.from_engineering(traction=v, fz=fz),
                       "traction_force_N", progress)


def aligning(susp, *, values=ALIGNING_NM, progress=None):
    """Aligning torque Mz [N*m], design vertical load held."""
    return _load_sweep(susp, "aligning", values, lambda v, fz: WheelLoad.from_engineering(mz=v, fz=fz),
                       "aligning_torque_Nm", progress)


# ---------------------------------------------------------------------- metrics

def _wrench_at_cp(force, moment, cp, wc) -> np.ndarray:
    """A force [N] at CP and a moment [N*m] as the wrench at WC (CONVENTIONS: same force,
    plus ``(CP - WC) x F``)."""
    return np.concatenate([force, moment + np.cross(cp - wc, force)])


def compliance_metrics(susp: Suspension, *, mode: str) -> tuple:
    """Metrics from the 6x6 wheel-centre compliance matrix at the design-load equilibrium
    (free corner, tyre excluded). Returns (metrics, C [SI], equilibrium)."""
    fz = design_load(susp)
    eq = solve(susp, load=WheelLoad.from_engineering(fz=fz))
    if not eq.converged:
        raise InputError(f"no equilibrium under the design load: {eq.message}")
    out, C = compliance_metrics_at(eq, mode=mode)
    return out, C, eq


def compliance_metrics_at(eq: Equilibrium, *, mode: str) -> tuple:
    """The compliance metrics of :func:`compliance_metrics` at any converged equilibrium
    ``eq`` (free corner, tyre excluded). Returns (metrics, C [SI])."""
    susp = eq.suspension
    lin = Linearization(eq)
    C = lin.compliance_matrix()
    wc, cp = lin.wc, eq.contact_point
    tg, cg = lin.toe_gradient(), lin.camber_gradient()
    out = []

    def add(name, value, unit, conv, note=""):
        out.append(Metric(name, float(value), unit, conv, "compliance", mode, note=note))

    def resp(force, moment=np.zeros(3), at_cp=True):
        w = _wrench_at_cp(force, moment, cp if at_cp else wc, wc)
        return C @ w

    kN = 1000.0
    x = resp(np.array([0.0, kN, 0.0]))
    add("lateral_force_compliance", x[1] * 1e3, "mm/kN", "WC lateral displacement per +1 kN Fy at the contact point; + outward on the left wheel (+y)")
    add("lateral_force_steer", math.degrees(tg @ x[3:]), "deg/kN", "toe change per +1 kN Fy at the contact point; + toe-in")
    add("lateral_force_camber", math.degrees(cg @ x[3:]), "deg/kN", "camber change per +1 kN Fy at the contact point; + top outboard")
    x = resp(np.array([-kN, 0.0, 0.0]))
    add("braking_compliance", x[0] * 1e3, "mm/kN", "WC longitudinal displacement per 1 kN braking force (Fx = -1 kN at the contact point); + forward")
    add("braking_steer", math.degrees(tg @ x[3:]), "deg/kN", "toe change per 1 kN braking force at the contact point; + toe-in")
    x = resp(np.array([kN, 0.0, 0.0]), at_cp=False)
    add("traction_compliance", x[0] * 1e3, "mm/kN", "WC longitudinal displacement per Fx = +1 kN at the wheel centre (recession when negative); + forward")
    add("traction_steer", math.degrees(tg @ x[3:]), "deg/kN", "toe change per Fx = +1 kN at the wheel centre; + toe-in")
    x = resp(np.zeros(3), np.array([0.0, 0.0, 100.0]))
    add("aligning_torque_steer", math.degrees(tg @ x[3:]), "deg/(100 N*m)", "toe change per +100 N*m Mz; + toe-in")
    add("aligning_torque_camber", math.degrees(cg @ x[3:]), "deg/(100 N*m)", "camber change per +100 N*m Mz; + top outboard")
    wheel_rate = 1.0 / C[2, 2]
    add("wheel_rate", wheel_rate * 1e-3, "N/mm", "d Fz / d z_wc with only the WC height held (1 / C_zz), tyre excluded; + resists bump")
    add("vertical_compliance", C[2, 2] * 1e6, "mm/kN", "WC vertical displacement per +1 kN Fz at WC (1 / wheel rate); + up")
    kt = susp.corners[0].wheel.tyre_rate
    if kt:
        add("ride_rate", wheel_rate * kt / (wheel_rate + kt) * 1e-3, "N/mm", "wheel rate in series with the tyre rate, 1 / (1/k_wheel + 1/k_tyre); + resists bump")
    return out, C


def anti_metrics(susp: Suspension, C: np.ndarray, eq: Equilibrium, vehicle: dict, *, mode: str) -> list:
    """Anti-dive / anti-lift / anti-squat [%] from the compliance matrix (CONVENTIONS.md)."""
    if not vehicle or "wheelbase" not in vehicle or "cg_height" not in vehicle:
        return []
    axle = vehicle.get("axle", "front")
    L, h = vehicle["wheelbase"], vehicle["cg_height"]
    wc, cp = eq.wheel_centre, eq.contact_point
    out = []
    for manoeuvre, fraction_key in (("braking", "brake_fraction"), ("acceleration", "drive_fraction")):
        fraction = vehicle.get(fraction_key)
        if fraction is None or fraction == 0.0:
            continue
        dfz = M.per_wheel_weight_transfer(h, L, axle, manoeuvre)
        dz_w = (C @ _wrench_at_cp(np.array([0.0, 0.0, dfz]), np.zeros(3), cp, wc))[2]
        fx, where = M.per_wheel_longitudinal_force(fraction, manoeuvre, drive=vehicle.get("drive", "chassis"))
        at = cp if where == "contact_point" else wc
        dz_f = (C @ _wrench_at_cp(np.array([fx, 0.0, 0.0]), np.zeros(3), at, wc))[2]
        name = {("front", "braking"): "anti_dive", ("rear", "braking"): "anti_lift",
                ("front", "acceleration"): "anti_lift", ("rear", "acceleration"): "anti_squat"}[(axle, manoeuvre)]
        out.append(Metric(name, M.anti_pitch_percent(dz_f, dz_w), "%",
                          f"-100 dz_f / dz_w under {manoeuvre} ({axle} axle, fraction {fraction:g}, "
                          f"force at the {where.replace('_', ' ')}); 100 % = no pitch deflection",
                          "compliance", mode))
    return out


def bounce_metrics(susp: Suspension, test: TestResult, *, mode: str) -> list:
    """Metrics at design (0 mm) of a bounce test: exact rates from the tangent there."""
    out = []
    rows = test.rows
    i0 = int(np.argmin([abs(r["wheel_travel_mm"]) for r in rows]))
    r0 = rows[i0]
    if not r0["converged"]:
        return out
    note = f"{mode} model, bounce test (rig holds the WC height, other loads zero), rig force {r0['rig_force_N']:.0f} N"

    def add(name, key, unit, conv, scale=1.0, value=None):
        v = r0.get(key, math.nan) * scale if value is None else value
        out.append(Metric(name, float(v), unit, conv, "bounce", mode, note=note))

    add("bump_steer", "bump_steer_deg_per_m", "deg/m", "d toe / d z_wc at design; + toe-in in bump")
    add("camber_gain", "camber_gain_deg_per_m", "deg/m", "d camber / d z_wc at design; + top outboard in bump")
    add("spring_motion_ratio", "motion_ratio", "-", "d (spring compression) / d z_wc at design")
    add("bounce_wheel_rate", "wheel_rate_N_per_mm", "N/mm", "d (rig force) / d z_wc along the bounce test at design")
    add("roll_centre_height", "roll_centre_height_mm", "mm", "kinematic roll centre above ground: CP_z + v_y CP_y / v_z - CP_z; + above ground")
    for key, name, unit, conv in (("caster_deg", "caster", "deg", "axis top leans rearward"),
                                  ("kpi_deg", "kpi", "deg", "axis top leans inboard"),
                                  ("scrub_radius_mm", "scrub_radius", "mm", "axis meets the ground inboard of CP (Lotus: kingpin offset at ground)"),
                                  ("mechanical_trail_mm", "mechanical_trail", "mm", "axis meets the ground ahead of CP (Lotus: castor offset at ground)"),
                                  ("normal_trail_mm", "normal_trail", "mm", "side-view distance CP to axis, as mechanical trail (Lotus: mechanical trail)"),
                                  ("kingpin_offset_wc_mm", "kingpin_offset_wc", "mm", "axis inboard of WC at WC height (Lotus: kingpin offset at wheel centre)"),
                                  ("steer_axis_pitch_mm_per_rad", "steer_axis_pitch", "mm/rad", "translation along the steer axis per radian of steer (instantaneous screw)")):
        add(name, key, unit, "+ when " + conv if not conv.startswith("translation") else conv)
    # gradients along the sweep, from the table (finite differences of the tangent values)
    z = test.column("wheel_travel_mm")
    tc = test.column("track_change_mm")
    rc = test.column("roll_centre_height_mm")
    if i0 > 0 and i0 < len(rows) - 1 and np.all(np.isfinite([tc[i0 - 1], tc[i0 + 1]])):
        dz = (z[i0 + 1] - z[i0 - 1])
        add("track_change_rate", None, "mm/m", "d (s CP_y) / d z_wc at design (central difference of the sweep); + track grows in bump",
            value=(tc[i0 + 1] - tc[i0 - 1]) / dz * 1e3)
        add("roll_centre_migration", None, "mm/mm", "d (roll centre height) / d z_wc at design (central difference of the sweep)",
            value=(rc[i0 + 1] - rc[i0 - 1]) / dz)
    return out


def bump_caster(susp: Suspension, *, mode: str) -> Metric:
    """d caster / d z_wc at design [deg/m] by a central difference of the linearised steer
    axis at +/-0.1 mm (the steer axis is itself a first derivative)."""
    vals = []
    for t in (-GRADIENT_STEP_M, GRADIENT_STEP_M):
        res = solve(susp, wheel_travel=t)
        if not res.converged:
            return Metric("bump_caster", math.nan, "deg/m", "d caster / d z_wc; + axis top leans further rearward in bump",
                          "bounce", mode, note=res.message)
        try:
            ax = Linearization(res).steer_axis()
        except KcsuspError as exc:
            return Metric("bump_caster", math.nan, "deg/m", "d caster / d z_wc; + axis top leans further rearward "
                          "in bump", "bounce", mode, note=str(exc))
        vals.append(math.degrees(M.caster(ax.direction)))
    return Metric("bump_caster", (vals[1] - vals[0]) / (2 * GRADIENT_STEP_M), "deg/m",
                  "d caster / d z_wc at design; + axis top leans further rearward in bump", "bounce", mode,
                  note="central difference of the linearised steer axis at +/-0.1 mm")


def sweep_slope(test: TestResult, y: str, *, x0: float = 0.0) -> float:
    """Central-difference slope d y / d x of a sweep at its point nearest ``x0``."""
    x = np.array([r[test.x] for r in test.rows], float)
    yv = test.column(y)
    i = int(np.argmin(np.abs(x - x0)))
    if i == 0 or i == len(x) - 1:
        i = max(1, min(len(x) - 2, i))
        return float((yv[i + 1] - yv[i]) / (x[i + 1] - x[i]))
    return float((yv[i + 1] - yv[i - 1]) / (x[i + 1] - x[i - 1]))


# ---------------------------------------------------------------------- axle tests

def roll(axle: Suspension, *, angles_deg=ROLL_DEG, progress=None) -> TestResult:
    """Opposite wheel travel at constant total vertical load: for each body-roll angle phi
    the rig holds ``z_left = h + (t/2) tan(phi)``, ``z_right = h - (t/2) tan(phi)`` (t the
    design track), with the heave ``h`` found so that the two rig forces add up to their
    value at phi = 0. Positive phi lifts the left wheel relative to the body (bump on the
    left, rebound on the right)."""
    if not axle.is_axle:
        raise InputError("the roll test needs an axle (kcsusp.axle.load_axle)")
    cl, cr = axle.corner("left"), axle.corner("right")
    t = float(_design_cp(axle, cl)[1] - _design_cp(axle, cr)[1])
    base = solve(axle, wheel_travel={"left": 0.0, "right": 0.0})
    if not base.converged:
        return TestResult(f"roll_{axle.mode}", "roll", axle.mode, axle.name, "roll_deg",
                          [_nan_row({"roll_deg": a}, base) for a in angles_deg])
    total0 = base.corner("left").rig_force + base.corner("right").rig_force
    order, i0 = _outward(angles_deg)
    out = [None] * len(angles_deg)
    eqs = [None] * len(angles_deg)
    warm = {"up": base, "down": base}
    for i in order:
        phi = math.radians(angles_deg[i])
        dz = 0.5 * t * math.tan(phi)
        start = warm["up" if i >= i0 else "down"]
        h = 0.0 if i == i0 else (start.inputs.wheel_travels[0] + start.inputs.wheel_travels[1]) / 2
        res = None
        for _ in range(8):  # Newton on the heave for constant total load (exact slope from the KKT)
            res = solve(axle, wheel_travel={"left": h + dz, "right": h - dz}, warm_start=start)
            if not res.converged:
                break
            total = res.corner("left").rig_force + res.corner("right").rig_force
            if abs(total - total0) < 1e-6 * abs(total0):
                break
            lin = Linearization(res, hold_wheel_centre=True)
            dc = np.zeros((lin.J.shape[0], 1))
            dc[lin.row("rig.left")] = 1.0
            dc[lin.row("rig.right")] = 1.0
            _, dlam = lin.response(dc=dc, multipliers=True)
            slope = -(dlam[lin.row("rig.left"), 0] + dlam[lin.row("rig.right"), 0])
            h += (total0 - total) / slope
            start = res
        extra = {"roll_deg": angles_deg[i], "heave_mm": h * 1e3}
        if res is None or not res.converged:
            out[i] = _nan_row(extra, res)
        else:
            row = _axle_row(res, extra, ("toe_deg", "camber_deg", "rig_force_N", "wc_dz_mm", "spring_force_N",
                                         "track_change_mm"))
            row["roll_moment_Nm"] = 0.5 * t * (row["left_rig_force_N"] - row["right_rig_force_N"])
            row["total_vertical_load_N"] = row["left_rig_force_N"] + row["right_rig_force_N"]
            out[i] = row
            eqs[i] = res
            warm["up" if i >= i0 else "down"] = res
        if progress is not None:
            progress.update(1)
    return TestResult(f"roll_{axle.mode}", "roll", axle.mode, axle.name, "roll_deg", out, eqs)


def roll_metrics(axle: Suspension, test: TestResult, *, mode: str) -> list:
    out = []
    note = "roll test: opposite wheel travel at constant total vertical load; chassis fixed"
    for name, col, unit, conv in (
            ("roll_stiffness", "roll_moment_Nm", "N*m/deg", "d (roll moment) / d (roll angle), roll moment = t/2 (F_left - F_right); + resists roll"),
            ("roll_steer_left", "left_toe_deg", "deg/deg", "left toe change per degree of roll (left wheel up); + toe-in"),
            ("roll_steer_right", "right_toe_deg", "deg/deg", "right toe change per degree of roll (left wheel up); + toe-in"),
            ("roll_camber_left", "left_camber_deg", "deg/deg", "left camber (to the body) per degree of roll (left wheel up); + top outboard"),
            ("roll_camber_right", "right_camber_deg", "deg/deg", "right camber (to the body) per degree of roll (left wheel up); + top outboard")):
        out.append(Metric(name, sweep_slope(test, col), unit, conv, "roll", mode, note=note + "; central difference at 0 deg"))
    # force-based roll centre from the jacking of a lateral force at both contact points
    try:
        res = solve(axle, wheel_travel={"left": 0.0, "right": 0.0})
        lin = Linearization(res, hold_wheel_centre=True)
        df = np.zeros((axle.nv, 1))
        ys = []
        for side in ("left", "right"):
            lin_c = Linearization(res, hold_wheel_centre=True, corner=side)
            cp = res.corner(side).contact_point
            Jcp = lin_c.E[:3] - skew(cp - lin_c.wc) @ lin_c.E[3:]  # material CP velocity
            df[:, 0] += Jcp.T @ np.array([0.0, 1.0, 0.0])  # +1 N of Fy at this contact point
            ys.append(cp[1])
        _, dlam = lin.response(df=df, multipliers=True)
        dfz = [-dlam[lin.row(f"rig.{s}"), 0] for s in ("left", "right")]
        h = -(ys[0] * dfz[0] + ys[1] * dfz[1]) / 2.0
        out.append(Metric("force_roll_centre_height", h * 1e3, "mm",
                          "height above ground where a lateral force on the axle produces the suspension's "
                          "jacking moment: -sum(y_i dFz_i) / (2 dFy) for equal lateral forces at both contact points "
                          "with the rig holding both wheel centres; + above ground", "roll", mode))
    except (KcsuspError, ValueError) as exc:
        out.append(Metric("force_roll_centre_height", math.nan, "mm", "", "roll", mode, note=str(exc)))
    return out


def axle_steer(axle: Suspension, vehicle: dict, *, n=17, progress=None) -> TestResult:
    """Rack lock to lock on the axle at design height; each wheel's steer angle
    (rotation about +z: left wheel = -toe, right wheel = +toe) and the Ackermann
    percentage ``100 (d_in - d_out) / (d_in - d_out,Ackermann)`` with the wheelbase of the
    vehicle block and the design track."""
    lim = axle.rack.travel_limit
    racks = list(np.linspace(-lim, lim, n))
    L = (vehicle or {}).get("wheelbase")
    t = float(_design_cp(axle, axle.corner("left"))[1] - _design_cp(axle, axle.corner("right"))[1])
    order, i0 = _outward(racks)
    rows = [None] * n
    warm = {}
    for i in order:
        start = warm.get("up" if i >= i0 else "down", warm.get("centre"))
        res = solve(axle, rack_travel=racks[i], wheel_travel={"left": 0.0, "right": 0.0}, warm_start=start)
        extra = {"rack_mm": racks[i] * 1e3}
        if not res.converged:
            rows[i] = _nan_row(extra, res)
        else:
            row = dict(extra)
            row["converged"], row["status"], row["message"] = True, res.status, res.message
            dl = -math.degrees(res.corner("left").toe)
            dr = math.degrees(res.corner("right").toe)
            row["left_steer_deg"], row["right_steer_deg"] = dl, dr
            row["ackermann_percent"] = math.nan
            if L and abs(dl) > 1.0 and abs(dr) > 1.0 and dl * dr > 0:
                d_in, d_out = (dl, dr) if dl > 0 else (-dr, -dl)  # left turn: inner = left
                d_in_r = math.radians(d_in)
                d_out_ack = math.degrees(math.atan(L / (L / math.tan(d_in_r) + t)))
                row["ackermann_percent"] = 100.0 * (d_in - d_out) / (d_in - d_out_ack)
            rows[i] = row
            warm["up" if i >= i0 else "down"] = res
            if i == i0:
                warm["centre"] = res
        if progress is not None:
            progress.update(1)
    return TestResult(f"axle_steer_{axle.mode}", "axle_steer", axle.mode, axle.name, "rack_mm", rows)


def axle_load_sweep(axle: Suspension, kind: str, *, values=None, progress=None) -> TestResult:
    """Parallel and opposed static load tests on the axle, design vertical loads held, both
    wheels free. ``kind="lateral"``: Fy at both contact points, parallel (same direction) or
    opposed (left +F, right -F: both outward for F > 0). ``kind="braking"``: braking force at
    both contact points (Fx = -F), parallel, or opposed (left braking, right driving)."""
    if kind not in ("lateral", "braking"):
        raise InputError(f"axle load sweep kind must be 'lateral' or 'braking', got {kind!r}")
    values = list(values if values is not None else (LATERAL_N if kind == "lateral" else BRAKING_N))
    fz = {c.name: design_load(axle, c) for c in axle.corners}
    rows = []
    for arrangement in ("parallel", "opposed"):
        def loads(v):
            out = {}
            for c in axle.corners:
                sign = 1.0 if (arrangement == "parallel" or c.name == "left") else -1.0
                if kind == "lateral":
                    out[c.name] = WheelLoad.from_engineering(fy=sign * v, fz=fz[c.name])
                else:
                    out[c.name] = WheelLoad.from_engineering(fx=-sign * v, fz=fz[c.name])
            return out

        order, i0 = _outward(values)
        part = [None] * len(values)
        warm = {}
        for i in order:
            start = warm.get("up" if i >= i0 else "down", warm.get("centre"))
            res = solve(axle, load=loads(values[i]), warm_start=start)
            extra = {f"{kind}_force_N": values[i], "arrangement": arrangement}
            if not res.converged:
                part[i] = _nan_row(extra, res)
            else:
                part[i] = _axle_row(res, extra, ("toe_deg", "camber_deg", "wc_dx_mm", "wc_dy_mm", "wc_dz_mm"))
                warm["up" if i >= i0 else "down"] = res
                if i == i0:
                    warm["centre"] = res
            if progress is not None:
                progress.update(1)
        rows += part
    return TestResult(f"axle_{kind}_{axle.mode}", f"axle_{kind}", axle.mode, axle.name, f"{kind}_force_N", rows)


def axle_compliance_metrics(axle: Suspension, *, mode: str) -> tuple:
    """12x12 axle compliance at the design loads and the parallel / opposed lateral and
    braking compliances and steers of the left wheel from it."""
    loads = {c.name: WheelLoad.from_engineering(fz=design_load(axle, c)) for c in axle.corners}
    eq = solve(axle, load=loads)
    if not eq.converged:
        raise InputError(f"no axle equilibrium under the design loads: {eq.message}")
    lin = Linearization(eq, corner="left")
    C = lin.compliance_matrix()
    tg = lin.toe_gradient()
    wl, wr = eq.corner("left"), eq.corner("right")
    out = []
    for name, fl, fr, conv in (
            ("parallel_lateral_compliance", [0, 1e3, 0], [0, 1e3, 0], "both contact points +1 kN Fy"),
            ("opposed_lateral_compliance", [0, 1e3, 0], [0, -1e3, 0], "+1 kN outward at both contact points"),
            ("parallel_braking_compliance", [-1e3, 0, 0], [-1e3, 0, 0], "1 kN braking at both contact points"),
            ("opposed_braking_compliance", [-1e3, 0, 0], [1e3, 0, 0], "1 kN braking left, 1 kN driving right")):
        w = np.concatenate([_wrench_at_cp(np.array(fl, float), np.zeros(3), wl.contact_point, wl.wheel_centre),
                            _wrench_at_cp(np.array(fr, float), np.zeros(3), wr.contact_point, wr.wheel_centre)])
        x = C @ w
        comp = x[1] if "lateral" in name else x[0]
        out.append(Metric(name, comp * 1e3, "mm/kN", f"left WC {'lateral' if 'lateral' in name else 'longitudinal'} "
                          f"displacement, {conv}; + toward +{'y' if 'lateral' in name else 'x'}", "axle_compliance",
                          mode, corner="left"))
        out.append(Metric(name.replace("compliance", "steer"), math.degrees(tg @ x[3:6]), "deg/kN",
                          f"left toe change, {conv}; + toe-in", "axle_compliance", mode, corner="left"))
    return out, C


# ---------------------------------------------------------------------- the whole suite

def run_suite(corner: Suspension, *, axle: Suspension | None = None, tests=ALL_TESTS, vehicle=None,
              progress=None) -> tuple:
    """Every requested test and metric of one model in one mode. Returns (tests dict,
    metrics list, compliance dict, notes)."""
    mode = corner.mode
    out_tests, out_metrics, comp, notes = {}, [], {}, []
    unknown = [t for t in tests if t not in ALL_TESTS]
    if unknown:
        raise InputError(f"unknown test(s) {unknown} (known: {', '.join(ALL_TESTS)})")
    runners = {"bounce": bounce, "steer": steer, "lateral": lateral, "braking": braking, "traction": traction,
               "aligning": aligning, "load_cases": load_cases}
    for name in tests:
        if name in runners:
            if name == "steer" and corner.rack is None:
                notes.append(f"steer test skipped: model '{corner.name}' has no steering rack")
                continue
            tr = runners[name](corner, progress=progress)
            out_tests[tr.name] = tr
            if name == "steer" and (vehicle or {}).get("rack_ratio"):
                # handwheel angle from the rack ratio [m of rack per rad of handwheel]
                for row in tr.rows:
                    row["handwheel_deg"] = math.degrees(row["rack_mm"] * 1e-3 / vehicle["rack_ratio"])
            if name == "bounce":
                out_metrics += bounce_metrics(corner, tr, mode=mode)
                out_metrics.append(bump_caster(corner, mode=mode))
    try:
        ms, C, eq = compliance_metrics(corner, mode=mode)
        out_metrics += ms
        comp["corner"] = C
        out_metrics += anti_metrics(corner, C, eq, vehicle or {}, mode=mode)
    except KcsuspError as exc:
        notes.append(f"{mode}: compliance matrix not available: {exc}")
    if axle is not None:
        if "roll" in tests:
            tr = roll(axle, progress=progress)
            out_tests[tr.name] = tr
            out_metrics += roll_metrics(axle, tr, mode=mode)
        for kind in ("lateral", "braking"):
            if f"axle_{kind}" in tests:
                tr = axle_load_sweep(axle, kind, progress=progress)
                out_tests[tr.name] = tr
        if "axle_steer" in tests and axle.rack is not None:
            tr = axle_steer(axle, vehicle, progress=progress)
            out_tests[tr.name] = tr
            ack = [r["ackermann_percent"] for r in tr.rows if r["converged"] and math.isfinite(r.get("ackermann_percent", math.nan))]
            if ack:
                out_metrics.append(Metric("ackermann_at_lock", float(tr.rows[-1].get("ackermann_percent", math.nan)),
                                          "%", "100 (d_in - d_out) / (d_in - d_out,Ackermann) at full rack travel "
                                          "(left turn); 100 % = Ackermann, 0 % = parallel steer", "axle_steer", mode))
        try:
            ms, C12 = axle_compliance_metrics(axle, mode=mode)
            out_metrics += ms
            comp["axle"] = C12
        except KcsuspError as exc:
            notes.append(f"{mode}: axle compliance not available: {exc}")
    return out_tests, out_metrics, comp, notes


def points_in(tests, corner: Suspension, axle: Suspension | None) -> int:
    """How many equilibria ``run_suite`` will solve in its sweeps (for a progress bar)."""
    n = 0
    sizes = {"bounce": len(BOUNCE_MM), "steer": 17, "lateral": len(LATERAL_N), "braking": len(BRAKING_N),
             "traction": len(TRACTION_N), "aligning": len(ALIGNING_NM), "load_cases": len(LOAD_CASES)}
    for t in tests:
        if t in sizes and not (t == "steer" and corner.rack is None):
            n += sizes[t]
        elif axle is not None and t == "roll":
            n += len(ROLL_DEG)
        elif axle is not None and t == "axle_steer" and axle.rack is not None:
            n += 17
        elif axle is not None and t in ("axle_lateral", "axle_braking"):
            n += 2 * (len(LATERAL_N) if t == "axle_lateral" else len(BRAKING_N))
    return n
