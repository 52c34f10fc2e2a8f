"""The K&C test rig: the standard tests on a corner or an axle, and the standard metrics.

Global ISO 8855 frame (x forward, y left, z up); every table column and metric carries its
unit in its name (mm, N, N*m, deg) and every metric states its sign convention in words
(CONVENTIONS.md). This module runs solves and linearisations; it has no physics of its
own beyond the metric definitions of :mod:`kcsusp.metrics`.

Every mode has one **reference state** (:func:`reference_state`): the rig holds each wheel
centre at its design height, rack centred, no other load. Every metric "at design" is taken
there; every force test (``lateral``, ``braking``, ``traction``, ``aligning`` and the axle's)
starts there, with the rig's vertical force kept as a dead load at the wheel centre (where
and how the rig applied it), and the compliance matrix is the linearisation there with the
rig released and its force kept as that dead load. So all curves of one mode pass through
one pose at zero added load.

Tests (single corner): ``bounce`` (rig holds the wheel-centre height, rack fixed, other
loads zero), ``steer`` (rack lock to lock at design height; front axles only), the force
sweeps above and ``load_cases`` (fixed absolute loads at the contact point, each from the
design state). Axle tests: ``roll`` (opposite wheel travel at constant total vertical
load), ``axle_steer`` (Ackermann; front axles only), ``axle_lateral``, ``axle_braking``.
Test ranges scale with the model (:class:`Ranges`). A point that does not converge stays in
its table (``converged = False`` and the reason, with the limit load of a fold) and the run
goes on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import metrics as M
from .errors import InputError, KcsuspError
from .kc_names import ALL_TESTS, AXLE_TESTS, CORNER_TESTS, KNOWN_TESTS, OPTIONAL_TESTS  # noqa: F401  (defined once, for the command line too)
from .kinematics import point_jacobian, skew
from .linearize import Linearization
from .loads import WheelLoad
from .model import Suspension
from .nonlinear_io import stop_columns, travel_columns
from .solve import CornerResult, Equilibrium, solve

STEER_TESTS = ("steer", "axle_steer")  # front axles only

ROLL_DEG = (-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0)
GRADIENT_STEP_M = 1e-4  # +/-0.1 mm central difference where no exact tangent exists (second derivatives)

#: the default test levels, relative to the model: bounce travel +/- TRAVEL_PER_RADIUS x the
#: wheel radius (80 mm on a 320 mm wheel); forces per N of the design wheel load: lateral
#: +/-0.8 (a 0.8 g corner on an evenly loaded axle), braking 0..0.8, traction 0..0.5;
#: aligning torque +/- ALIGNING_ARM_M x the design load (a 50 mm pneumatic trail)
TRAVEL_PER_RADIUS = 0.25
LATERAL_PER_LOAD = 0.8
BRAKING_PER_LOAD = 0.8
TRACTION_PER_LOAD = 0.5
ALIGNING_ARM_M = 0.05
BOUNCE_POINTS, FORCE_POINTS, ALIGNING_POINTS, STEER_POINTS = 33, 7, 9, 17
#: the toe-link adjustment sweep of a rear axle: +/- TOE_LINK_MM of the toe-link inner mount
#: (the model's rack) along its travel direction, TOE_LINK_POINTS points
TOE_LINK_MM, TOE_LINK_POINTS = 5.0, 11

#: a metric whose magnitude is below ZERO_RELATIVE x its unit's scale (UNIT_SCALE) is
#: round-off and is stored and printed as exactly 0
ZERO_RELATIVE = 1e-9
UNIT_SCALE = {"deg": 10.0, "mm": 100.0, "deg/m": 100.0, "mm/m": 100.0, "mm/mm": 1.0, "mm/rad": 100.0,
              "N/mm": 100.0, "mm/kN": 1.0, "deg/kN": 1.0, "deg/(100 N*m)": 1.0, "%": 100.0, "-": 1.0,
              "N*m/deg": 1000.0, "deg/deg": 1.0, "N/kN": 100.0, "mm/deg": 10.0,
              "deg/mm": 1.0}

#: the two-ball-joint templates: their steer axis is the line (lower, upper) through these
#: hardpoints in both modes (CONVENTIONS: steer axis)
BALL_JOINT_AXES = {"double_wishbone": ("lca_outer", "uca_outer"), "macpherson": ("lca_outer", "strut_top")}


@dataclass(frozen=True)
class Metric:
    """One K&C metric: value in ``unit``; ``convention`` says the sign in words; ``note``
    says where it was taken (the load) and, for ``nan``, why there is no value. A value
    below :data:`ZERO_RELATIVE` of its unit's scale is stored as 0 (round-off)."""

    name: str
    value: float
    unit: str
    convention: str
    test: str
    mode: str
    corner: str = ""
    note: str = ""

    def __post_init__(self):
        v = float(self.value)
        if math.isfinite(v) and abs(v) < ZERO_RELATIVE * UNIT_SCALE.get(self.unit, 1.0):
            v = 0.0
        object.__setattr__(self, "value", v)
        if not math.isfinite(v) and not self.note:
            object.__setattr__(self, "note", "not available")

    def to_dict(self) -> dict:
        """JSON-ready: name, value (None when not finite) in ``unit``, convention, test, mode, corner, note."""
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
        """The tidy table: one row per point, every column with its unit in its name."""
        import pandas as pd

        return pd.DataFrame(self.rows)

    @property
    def failed(self) -> list:
        """The rows of the points that did not converge (with their status and message)."""
        return [r for r in self.rows if not r["converged"]]

    def column(self, name: str) -> np.ndarray:
        """Column ``name`` (unit in its name) as a float array, NaN where a point failed."""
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
    #: the model's own warnings (kcsusp.Suspension.warnings), one line each
    model_warnings: list = field(default_factory=list)

    def metrics_dataframe(self):
        """Every metric as a table: one row per metric, mode and corner (``Metric.to_dict``)."""
        import pandas as pd

        return pd.DataFrame([m.to_dict() for m in self.metrics])

    def to_dataframe(self, test: str):
        """The tidy table of the test called ``test`` (e.g. ``bounce_kinematic``)."""
        return self.tests[test].to_dataframe()

    def failed_points(self) -> list:
        """``(test name, row)`` of every point that did not converge."""
        return [(name, r) for name, t in self.tests.items() for r in t.failed]

    def metric(self, name: str, mode: str = "compliant", corner: str = "") -> Metric:
        """The :class:`Metric` called ``name`` in ``mode`` (and ``corner`` of an axle); KeyError if none."""
        for m in self.metrics:
            if m.name == name and m.mode == mode and (not corner or m.corner == corner):
                return m
        raise KeyError(f"no metric {name!r} in mode {mode!r}")

    def plot(self, test: str, y, **kw):
        """Plot column(s) ``y`` of the test ``test`` against its swept column (:meth:`TestResult.plot`)."""
        return self.tests[test].plot(y, **kw)


# ---------------------------------------------------------------------- ranges

@dataclass(frozen=True)
class Ranges:
    """Test ranges and load levels; ``None`` takes the default scaled to the model (module
    constants): ``travel_mm`` [mm] bounce travel each way, ``lateral_N`` [N] largest lateral
    force each way, ``braking_N`` [N] largest braking force (traction and aligning torque
    scale with the design load)."""

    travel_mm: float | None = None
    lateral_N: float | None = None
    braking_N: float | None = None
    toe_link_mm: float | None = None

    def __post_init__(self):
        for name in ("travel_mm", "lateral_N", "braking_N", "toe_link_mm"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"test range {name.replace('_mm', ' [mm]').replace('_N', ' [N]')} must be a "
                                 f"positive number, got {v!r}")

    def travel(self, susp) -> float:
        """Bounce travel each way [mm]: given, or TRAVEL_PER_RADIUS x the wheel radius, to 5 mm."""
        if self.travel_mm is not None:
            return float(self.travel_mm)
        r_mm = susp.corners[0].wheel.radius * 1e3
        return max(5.0, 5.0 * round(TRAVEL_PER_RADIUS * r_mm / 5.0))

    def bounce_mm(self, susp) -> tuple:
        """The bounce test's wheel travels [mm], + bump, from -travel to +travel."""
        t = self.travel(susp)
        return tuple(float(x) for x in np.linspace(-t, t, BOUNCE_POINTS))

    def toe_link_values(self, susp) -> tuple:
        """Toe-link mount travels [mm]: +/- the given range (default TOE_LINK_MM), at most
        the rack's travel limit."""
        lim = susp.rack.travel_limit * 1e3 if susp.rack is not None else 0.0
        t = min(float(self.toe_link_mm if self.toe_link_mm is not None else TOE_LINK_MM), lim)
        return tuple(float(x) for x in np.linspace(-t, t, TOE_LINK_POINTS))

    def lateral_values(self, susp) -> tuple:
        """The lateral test's Fy [N] at the contact point (+ left), -lateral_N to +lateral_N."""
        f = self.lateral_N if self.lateral_N is not None else _round_load(LATERAL_PER_LOAD * design_load(susp))
        return tuple(float(x) for x in np.linspace(-f, f, FORCE_POINTS))

    def braking_values(self, susp) -> tuple:
        """The braking test's braking forces [N] (Fx = -value at the contact point), 0 to braking_N."""
        f = self.braking_N if self.braking_N is not None else _round_load(BRAKING_PER_LOAD * design_load(susp))
        return tuple(float(x) for x in np.linspace(0.0, f, FORCE_POINTS))

    def traction_values(self, susp) -> tuple:
        """The traction test's forces [N], +x at the wheel centre."""
        f = _round_load(TRACTION_PER_LOAD * design_load(susp))
        return tuple(float(x) for x in np.linspace(0.0, f, FORCE_POINTS))

    def aligning_values(self, susp) -> tuple:
        """The aligning test's moments Mz [N*m] about the vertical (+ counter-clockwise seen from above)."""
        m = 10.0 * round(ALIGNING_ARM_M * design_load(susp) / 10.0) or 10.0
        return tuple(float(x) for x in np.linspace(-m, m, ALIGNING_POINTS))

    def describe(self, susp) -> str:
        """One line naming every test range with its unit."""
        return (f"bounce +/-{self.travel(susp):g} mm, lateral +/-{self.lateral_values(susp)[-1]:g} N, braking "
                f"0..{self.braking_values(susp)[-1]:g} N, traction 0..{self.traction_values(susp)[-1]:g} N, "
                f"aligning +/-{self.aligning_values(susp)[-1]:g} N*m")


def _round_load(f: float) -> float:
    """A load level [N] rounded to 50 N (at least 50 N)."""
    return max(50.0, 50.0 * round(f / 50.0))


DEFAULT_RANGES = Ranges()


# ---------------------------------------------------------------------- one point

def _limit_text(res: Equilibrium | None) -> str:
    """The load where a fold's path ends, in words ('' when there is none)."""
    lim = getattr(res, "limit", None) if res is not None else None
    if not lim or "inputs" not in lim:
        return ""
    inp = lim["inputs"]
    parts = []
    for ld in inp.loads:
        f = ld.force
        bits = [f"{k}={v:.0f} N" for k, v in zip(("Fx", "Fy", "Fz"), f) if abs(v) > 0.5]
        bits += [f"{k}={v:.0f} N*m" for k, v in zip(("Mx", "My", "Mz"), ld.moment) if abs(v) > 0.05]
        if ld.traction:
            bits.append(f"traction={ld.traction:.0f} N")
        if np.any(ld.wc_force):
            bits.append(f"Fz={ld.wc_force[2]:.0f} N at WC")
        parts.append(", ".join(bits) or "no load")
    return f"limit at {100 * lim.get('fraction', math.nan):.1f} % of the way: " + "; ".join(parts)


def _nan_row(extra: dict, res: Equilibrium | None, message: str | None = None) -> dict:
    row = dict(extra)
    row["converged"] = False
    row["status"] = res.status if res is not None else "error"
    row["message"] = message or (res.message if res is not None else "")
    lim = _limit_text(res)
    if lim:
        row["limit"] = lim
    return row


def ball_joint_names(susp: Suspension, corner) -> tuple | None:
    """(lower, upper) hardpoint names of the ball-joint steer axis of a two-ball-joint
    template (double wishbone, MacPherson), or None (the axis is the screw axis)."""
    pair = BALL_JOINT_AXES.get(susp.template)
    if pair is None:
        return None
    names = tuple(f"{corner.name}.{n}" if susp.is_axle else n for n in pair)
    return names if all(n in susp.hardpoints for n in names) else None


def _point_velocity(lin: Linearization, name: str, dv) -> tuple:
    """Position [m] of hardpoint ``name`` and its velocity for the tangent motion ``dv``."""
    susp = lin.susp
    fid = susp.hardpoints[name]
    p = lin.kin.oMf[fid].translation.copy()
    U, W = lin.kin.body(susp.model.frames[fid].parentJoint)
    return p, point_jacobian(U, W, p) @ dv


def _axis_rates(k, dk, s) -> tuple:
    """d caster, d KPI [rad] of an axis direction ``k`` (any length) moving by ``dk``."""
    caster_rate = (-dk[0] * k[2] + k[0] * dk[2]) / (k[0] ** 2 + k[2] ** 2)
    kpi_rate = s * (-dk[1] * k[2] + k[1] * dk[2]) / (k[1] ** 2 + k[2] ** 2)
    return caster_rate, kpi_rate


def corner_row(res: Equilibrium, corner: str | None = None, *, lin: Linearization | None = None,
               travel: bool = False) -> dict:
    """Outputs of one corner of an equilibrium, unit-suffixed. With ``lin`` (a
    linearisation holding the wheel centre) also the steer axis metrics (the ball-joint
    line of a double wishbone or MacPherson, with the screw axis as ``screw_*``; the screw
    axis of the others) and, with ``travel``, the kinematic roll centre and the exact local
    rates of wheel travel."""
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
        bj = ball_joint_names(susp, cn)
        screw = None
        try:
            screw = lin.steer_axis()
        except (KcsuspError, ValueError) as exc:
            row["steer_axis_note"] = str(exc)
        if bj is not None:
            hp = res.hardpoints()
            axis = M.SteerAxis.from_two_points(hp[bj[0]], hp[bj[1]])
            row.update(M.steer_geometry(axis, wc, a, cn.s, cn.wheel.radius))
            row.pop("steer_axis_pitch_mm_per_rad")
            if screw is not None:
                g = M.steer_geometry(screw, wc, a, cn.s, cn.wheel.radius)
                row.update({"screw_" + k.replace("steer_axis_", ""): v for k, v in g.items()})
                k1, k2 = axis.direction, screw.direction
                row["screw_axis_angle_deg"] = math.degrees(math.atan2(np.linalg.norm(np.cross(k1, k2)), k1 @ k2))
        elif screw is not None:
            row.update(M.steer_geometry(screw, wc, a, cn.s, cn.wheel.radius))
        if travel:
            dv, dlam = lin.travel_response(cn.name, multipliers=True)
            v_cp = lin.contact_point_jacobian() @ dv
            row["roll_centre_height_mm"] = M.roll_centre_height_above_ground(cp, v_cp) * 1e3
            row["track_change_rate_mm_per_m"] = cn.s * v_cp[1] * 1e3
            row["wheel_rate_N_per_mm"] = -dlam[lin.row(lin.rig_label(cn.name))] * 1e-3
            row["bump_steer_deg_per_m"] = math.degrees(lin.toe_gradient() @ (lin.E[3:] @ dv))
            row["camber_gain_deg_per_m"] = math.degrees(lin.camber_gradient() @ (lin.E[3:] @ dv))
            rk = lin.kin.restricted(cn.spring.support_joints())
            row["motion_ratio"] = -float(cn.spring.length_gradient(rk) @ dv[rk.idx])
            if bj is not None:  # the ball-joint line moves with the joints: exact rates
                pl, vl = _point_velocity(lin, bj[0], dv)
                pu, vu = _point_velocity(lin, bj[1], dv)
                dc, dk = _axis_rates(pu - pl, vu - vl, cn.s)
                row["bump_caster_deg_per_m"] = math.degrees(dc)
                row["bump_kpi_deg_per_m"] = math.degrees(dk)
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


# ---------------------------------------------------------------------- the reference state

def reference_state(susp: Suspension) -> Equilibrium:
    """The reference state of ``susp`` in its mode (CONVENTIONS: Travel and rates): the rig
    holds every wheel centre at its design height, rack centred, no other load. Its rig
    force is the mode's design wheel load. Raises :class:`~kcsusp.errors.InputError` when
    the model has no equilibrium there."""
    wt = {c.name: 0.0 for c in susp.corners} if susp.is_axle else 0.0
    eq = solve(susp, wheel_travel=wt)
    if not eq.converged:
        raise InputError(f"model '{susp.name}' ({susp.mode}) has no equilibrium at its reference state (wheel "
                         f"centre held at design height, rack centred): {eq.message}")
    return eq


def reference_force(ref: Equilibrium, corner: str | None = None) -> float:
    """The rig's vertical force [N] at the wheel centre of ``corner`` in the reference state."""
    view = ref.corner(corner) if corner else ref._view()
    return float(view.rig_force)


def reference_note(ref: Equilibrium, mode: str) -> str:
    forces = ", ".join(f"{reference_force(ref, c.name if ref.suspension.is_axle else None):.1f} N"
                       for c in ref.suspension.corners)
    return (f"{mode} model at the reference state: wheel centre held at design height by the rig "
            f"(vertical rig force {forces} at the wheel centre), rack centred, no other load")


def dead_load(ref: Equilibrium, corner: str | None = None, **kw) -> WheelLoad:
    """A test load on top of the reference state: ``kw`` (WheelLoad.from_engineering keys,
    at the contact point; traction at the wheel centre) plus the reference rig force as a
    vertical dead load at the wheel centre."""
    return WheelLoad.from_engineering(wc_fz=reference_force(ref, corner), **kw)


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


def bounce(susp: Suspension, *, travels_mm=None, progress=None) -> TestResult:
    """Parallel wheel travel: the rig holds the wheel centre at each travel [mm] (default
    :meth:`Ranges.bounce_mm`), rack fixed, other loads zero. Columns include the local exact
    rates (bump steer, camber gain, wheel rate, motion ratio, track change rate) and the
    kinematic roll centre from the tangent."""
    travels_mm = DEFAULT_RANGES.bounce_mm(susp) if travels_mm is None else travels_mm
    rows, eqs = _sweep(susp, [t * 1e-3 for t in travels_mm], lambda t: {"wheel_travel": t}, progress=progress,
                       need_lin=True, travel=True, extra=lambda t: {"wheel_travel_mm": t * 1e3})
    return TestResult(f"bounce_{susp.mode}", "bounce", susp.mode, susp.name, "wheel_travel_mm", rows, eqs)


def steer(susp: Suspension, *, n=STEER_POINTS, vehicle=None, progress=None) -> TestResult:
    """Rack lock to lock at design height (rig holds the wheel centre), other loads zero.
    With ``[vehicle] rack_ratio`` [m of rack per rad of handwheel] the rows carry the
    handwheel angle and the test sweeps it."""
    if susp.rack is None:
        raise InputError(f"model '{susp.name}' has no steering rack: no steer test")
    lim = susp.rack.travel_limit
    racks = list(np.linspace(-lim, lim, n))
    ratio = (vehicle or {}).get("rack_ratio")
    rows, eqs = _sweep(susp, racks, lambda r: {"rack_travel": r, "wheel_travel": 0.0}, progress=progress,
                       need_lin=True, extra=lambda r: _steer_extra(r, ratio))
    return TestResult(f"steer_{susp.mode}", "steer", susp.mode, susp.name, "handwheel_deg" if ratio else "rack_mm",
                      rows, eqs)


def toe_link(susp: Suspension, *, travels_mm=None, progress=None) -> TestResult:
    """Toe-link adjustment of a rear axle: the toe-link inner mount (the model's rack) moved
    along its +travel direction over ``travels_mm`` [mm] (default +/- TOE_LINK_MM) at design
    height (rig holds the WC), other loads zero; the column ``toe_link_mm`` is the mount's
    travel, as an eccentric or slotted adjuster moves it."""
    if susp.rack is None:
        raise InputError(f"model '{susp.name}' has no toe-link mount ([rack] block): no toe-link sweep")
    vals = list(travels_mm) if travels_mm is not None else list(DEFAULT_RANGES.toe_link_values(susp))
    lim = susp.rack.travel_limit * 1e3
    bad = [v for v in vals if not math.isfinite(v) or abs(v) > lim * (1 + 1e-12)]
    if bad:
        raise InputError(f"toe-link travel {bad[0]:g} mm is beyond the mount's travel limit of +/-{lim:g} mm "
                         "([rack] travel_limit)")
    rows, eqs = _sweep(susp, [v * 1e-3 for v in vals], lambda r: {"rack_travel": r, "wheel_travel": 0.0},
                       progress=progress, extra=lambda r: {"toe_link_mm": r * 1e3})
    return TestResult(f"toe_link_{susp.mode}", "toe_link", susp.mode, susp.name, "toe_link_mm", rows, eqs)


def toe_link_metrics(susp: Suspension, *, mode: str, ref: Equilibrium | None = None) -> list:
    """Toe and camber per mm of toe-link mount travel at the reference state [deg/mm], exact
    from the linearised equilibrium with the wheel centre held (the rack row driven)."""
    ref = ref if ref is not None else reference_state(susp)
    lin = Linearization(ref, hold_wheel_centre=True)
    try:
        dv = lin.rack_response()
        note = "exact, from the tangent at the reference state (wheel centre at design height)"
        rates = [math.degrees(g @ (lin.E[3:] @ dv)) * 1e-3 for g in (lin.toe_gradient(), lin.camber_gradient())]
    except InputError:  # no 'rack' row: the mount is held by a stiffness
        note = "no rigidly driven toe-link mount (a compliant [rack] has no travel input)"
        rates = [math.nan, math.nan]
    return [Metric("toe_link_toe_rate", rates[0], "deg/mm",
                   "toe change per +1 mm of toe-link inner mount travel (+y); + toe-in", "toe_link", mode, note=note),
            Metric("toe_link_camber_rate", rates[1], "deg/mm",
                   "camber change per +1 mm of toe-link inner mount travel (+y); + top outboard", "toe_link", mode,
                   note=note)]


def _steer_extra(rack_m, ratio):
    out = {"rack_mm": rack_m * 1e3}
    if ratio:
        out["handwheel_deg"] = math.degrees(rack_m / ratio)
    return out


def _load_sweep(susp, test, values, make_load, xcol, progress, ref):
    try:
        ref = ref if ref is not None else reference_state(susp)
    except InputError as exc:
        rows = [_nan_row({xcol: v}, None, str(exc)) for v in values]
        return TestResult(f"{test}_{susp.mode}", test, susp.mode, susp.name, xcol, rows, [None] * len(rows))
    rows, eqs = _sweep(susp, list(values), lambda v: {"load": make_load(v, ref)}, progress=progress,
                       extra=lambda v: {xcol: v})
    return TestResult(f"{test}_{susp.mode}", test, susp.mode, susp.name, xcol, rows, eqs)


#: the fixed absolute load cases: name -> WheelLoad keywords [N, N*m] (loads at the contact
#: point, traction at the wheel centre), each a total load solved from the design state; a
#: case a softer car cannot carry ends in a fold whose limit load the row names
LOAD_CASES = {
    "Fz2000": dict(fz=2000.0), "Fz4000": dict(fz=4000.0), "Fz6000": dict(fz=6000.0),
    "Fy+3000": dict(fy=3000.0, fz=4000.0), "Fy-3000": dict(fy=-3000.0, fz=4000.0),
    "Fx+3000": dict(fx=3000.0, fz=4000.0), "Fx-3000": dict(fx=-3000.0, fz=4000.0),
    "Mz+200": dict(mz=200.0, fz=4000.0), "Mz-200": dict(mz=-200.0, fz=4000.0),
    "traction3000": dict(traction=3000.0, fz=4000.0),
}


def load_cases(susp: Suspension, *, cases=None, progress=None) -> TestResult:
    """The fixed absolute load cases (wheel free, rack centred), each solved from the design
    pose (no warm start, so each case stands alone); ``case`` names the row, and a case
    that folds names its limit load in ``limit``."""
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


def lateral(susp, *, values=None, ref=None, progress=None):
    """Lateral force Fy [N] at the contact point on top of the reference state (its rig
    force kept as a dead load at WC), wheel free."""
    values = DEFAULT_RANGES.lateral_values(susp) if values is None else values
    return _load_sweep(susp, "lateral", values, lambda v, r: dead_load(r, fy=v), "lateral_force_N", progress, ref)


def braking(susp, *, values=None, ref=None, progress=None):
    """Braking force [N] at the contact point (Fx = -value) on top of the reference state."""
    values = DEFAULT_RANGES.braking_values(susp) if values is None else values
    return _load_sweep(susp, "braking", values, lambda v, r: dead_load(r, fx=-v), "braking_force_N", progress, ref)


def traction(susp, *, values=None, ref=None, progress=None):
    """Traction (recession) force Fx [N] at the wheel centre on top of the reference state."""
    values = DEFAULT_RANGES.traction_values(susp) if values is None else values
    return _load_sweep(susp, "traction", values, lambda v, r: dead_load(r, traction=v), "traction_force_N",
                       progress, ref)


def aligning(susp, *, values=None, ref=None, progress=None):
    """Aligning torque Mz [N*m] on top of the reference state."""
    values = DEFAULT_RANGES.aligning_values(susp) if values is None else values
    return _load_sweep(susp, "aligning", values, lambda v, r: dead_load(r, mz=v), "aligning_torque_Nm", progress,
                       ref)

# ---------------------------------------------------------------------- metrics

def _wrench_at_cp(force, moment, cp, wc) -> np.ndarray:
    """A force [N] at CP and a moment [N*m] as the wrench at WC (CONVENTIONS: same force,
    plus ``(CP - WC) x F``)."""
    return np.concatenate([force, moment + np.cross(cp - wc, force)])


def _load_text(load: WheelLoad) -> str:
    f, m = load.force, load.moment
    bits = [f"{k}={v:g} N" for k, v in zip(("Fx", "Fy", "Fz"), f) if v]
    bits += [f"{k}={v:g} N*m" for k, v in zip(("Mx", "My", "Mz"), m) if v]
    if load.traction:
        bits.append(f"traction={load.traction:g} N at WC")
    return ", ".join(bits) or "no load"


def compliance_metrics(susp: Suspension, *, mode: str, ref: Equilibrium | None = None,
                       load: WheelLoad | None = None) -> tuple:
    """Metrics from the 6x6 wheel-centre compliance matrix (free corner, tyre excluded) at
    the reference state (rig released, its force kept as a dead vertical load at WC), or,
    with ``load``, at the free equilibrium under that total load (at the contact point).
    Returns (metrics, C [SI], equilibrium)."""
    if load is None:
        eq = ref if ref is not None else reference_state(susp)
        note = reference_note(eq, mode) + "; rig released, its force kept as a dead load at the wheel centre"
    else:
        eq = solve(susp, load=load)
        if not eq.converged:
            raise InputError(f"no equilibrium under the compliance load {_load_text(load)}: {eq.message}")
        note = f"{mode} model at the free equilibrium under {_load_text(load)} (rack centred)"
    out, C = compliance_metrics_at(eq, mode=mode, note=note)
    return out, C, eq


def _rack_force_response(lin: Linearization, dv, dlam) -> float | None:
    """Change of the force [N] the steering applies to the rack along its +travel
    direction, for a linear response (dv, dlam); None without a rack."""
    if "rack" in lin.labels:
        return float(-dlam[lin.row("rack")])
    from .elements import JointSpring

    for e in lin.susp.elements:
        if isinstance(e, JointSpring) and e.name == "rack":
            return float(-e.rate * dv[e.idx_v])
    return None


def compliance_metrics_at(eq: Equilibrium, *, mode: str, note: str = "") -> tuple:
    """The compliance metrics of :func:`compliance_metrics` at any converged equilibrium
    ``eq`` (free corner, tyre excluded; a rig row there is released with its force kept as
    a dead load). Returns (metrics, C [SI])."""
    susp = eq.suspension
    lin = Linearization(eq)
    C = lin.compliance_matrix()
    wc, cp = lin.wc, eq.contact_point
    tg, cg = lin.toe_gradient(), lin.camber_gradient()
    out = []

    def add(name, value, unit, conv):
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
    if susp.rack is not None:
        df = lin.E.T @ _wrench_at_cp(np.array([0.0, kN, 0.0]), np.zeros(3), cp, wc)
        dv, dlam = lin.response(df=df[:, None], multipliers=True)
        fr = _rack_force_response(lin, dv[:, 0], dlam[:, 0])
        if fr is not None:
            add("rack_force_per_lateral_force", fr, "N/kN", "force the steering (or toe-link mount) applies to the "
                "rack along its +travel direction per +1 kN Fy at the contact point")
    return out, C


def anti_metrics(susp: Suspension, C: np.ndarray, eq: Equilibrium, vehicle: dict, *, mode: str,
                 note: str = "") -> list:
    """Anti-dive / anti-lift / anti-squat [%] from the compliance matrix (CONVENTIONS.md);
    ``nan`` with the reason in the note when the ``[vehicle]`` block lacks what it needs."""
    vehicle = vehicle or {}
    axle = vehicle.get("axle", "front")
    names = {("front", "braking"): "anti_dive", ("rear", "braking"): "anti_lift",
             ("front", "acceleration"): "anti_lift", ("rear", "acceleration"): "anti_squat"}
    out = []
    missing = [k for k in ("wheelbase", "cg_height") if k not in vehicle]
    wc, cp = eq.wheel_centre, eq.contact_point
    for manoeuvre, fraction_key in (("braking", "brake_fraction"), ("acceleration", "drive_fraction")):
        name = names[(axle, manoeuvre)]
        conv = f"-100 dz_f / dz_w under {manoeuvre} ({axle} axle); 100 % = no pitch deflection"
        fraction = vehicle.get(fraction_key)
        why = None
        if not vehicle:
            why = "no [vehicle] block (wheelbase, cg_height, brake/drive fraction)"
        elif missing:
            why = f"[vehicle] has no {' or '.join(missing)}"
        elif fraction is None:
            why = f"[vehicle] has no {fraction_key}"
        elif fraction == 0.0:
            why = f"[vehicle] {fraction_key} = 0: no {manoeuvre} force on this axle"
        if why is not None:
            out.append(Metric(name, math.nan, "%", conv, "compliance", mode, note=why))
            continue
        L, h = vehicle["wheelbase"], vehicle["cg_height"]
        dfz = M.per_wheel_weight_transfer(h, L, axle, manoeuvre)
        dz_w = (C @ _wrench_at_cp(np.array([0.0, 0.0, dfz]), np.zeros(3), cp, wc))[2]
        fx, where = M.per_wheel_longitudinal_force(fraction, manoeuvre, drive=vehicle.get("drive", "chassis"))
        at = cp if where == "contact_point" else wc
        dz_f = (C @ _wrench_at_cp(np.array([fx, 0.0, 0.0]), np.zeros(3), at, wc))[2]
        try:
            value = M.anti_pitch_percent(dz_f, dz_w)
            why = note
        except ValueError as exc:
            value, why = math.nan, str(exc)
        out.append(Metric(name, value, "%", f"-100 dz_f / dz_w under {manoeuvre} ({axle} axle, fraction "
                          f"{fraction:g}, force at the {where.replace('_', ' ')}); 100 % = no pitch deflection",
                          "compliance", mode, note=why))
    return out


_STEER_AXIS_METRICS = (
    ("caster_deg", "caster", "deg", "+ when the axis top leans rearward"),
    ("kpi_deg", "kpi", "deg", "+ when the axis top leans inboard"),
    ("scrub_radius_mm", "scrub_radius", "mm", "+ when the axis meets the ground inboard of CP (Lotus: kingpin offset at ground)"),
    ("mechanical_trail_mm", "mechanical_trail", "mm", "+ when the axis meets the ground ahead of CP (Lotus: castor offset at ground)"),
    ("normal_trail_mm", "normal_trail", "mm", "+ when the side-view distance CP to axis is ahead, as mechanical trail (Lotus: mechanical trail)"),
    ("kingpin_offset_wc_mm", "kingpin_offset_wc", "mm", "+ when the axis is inboard of WC at WC height (Lotus: kingpin offset at wheel centre)"),
)


def _screw_difference(susp: Suspension, ref: Equilibrium, h: float = GRADIENT_STEP_M) -> tuple:
    """Rows at -h and +h of wheel travel [m] (rig-held, each with its linearisation): for
    the rates that are second derivatives of the path (roll centre migration, the screw
    axis's caster). Raises InputError when a point does not converge."""
    rows = []
    for t in (-h, h):
        res = solve(susp, wheel_travel=t, warm_start=ref)
        if not res.converged:
            raise InputError(f"no equilibrium at {t * 1e3:+.1f} mm of wheel travel: {res.message}")
        rows.append(corner_row(res, lin=Linearization(res, hold_wheel_centre=True), travel=True))
    return rows


def reference_metrics(susp: Suspension, *, mode: str, ref: Equilibrium | None = None,
                      second_derivatives: bool = True) -> list:
    """Every metric "at design" of a corner, at its reference state: exact rates from the
    tangent (bump steer, camber gain, motion ratio, wheel rate along the bounce test, track
    change rate, kinematic roll centre), the steer axis (the ball-joint line of a double
    wishbone or MacPherson, whose caster and KPI rates are exact too, with the compliant
    screw axis as ``screw_*``; the screw axis elsewhere) and the second derivatives of the
    path (roll centre migration, a screw axis's bump caster) by a +/-0.1 mm central
    difference of the exact first derivatives (left out with ``second_derivatives=False``:
    they solve two more equilibria near ``ref``)."""
    ref = ref if ref is not None else reference_state(susp)
    lin = Linearization(ref, hold_wheel_centre=True)
    r0 = corner_row(ref, lin=lin, travel=True)
    cn = susp.corners[0]
    bj = ball_joint_names(susp, cn)
    note = reference_note(ref, mode)
    out = []

    def add(name, value, unit, conv, extra=""):
        why = note + (f"; {extra}" if extra else "")
        if not math.isfinite(value) and "steer_axis_note" in r0 and ("caster" in name or "kpi" in name or "trail" in name
                                                                     or "scrub" in name or "kingpin" in name or "pitch" in name):
            why = r0["steer_axis_note"]
        out.append(Metric(name, float(value), unit, conv, "bounce", mode, note=why))

    g = r0.get
    add("bump_steer", g("bump_steer_deg_per_m"), "deg/m", "d toe / d z_wc; + toe-in in bump", "exact, from the tangent")
    add("camber_gain", g("camber_gain_deg_per_m"), "deg/m", "d camber / d z_wc; + top outboard in bump", "exact, from the tangent")
    add("spring_motion_ratio", g("motion_ratio"), "-", "d (spring compression) / d z_wc", "exact, from the tangent")
    add("bounce_wheel_rate", g("wheel_rate_N_per_mm"), "N/mm", "d (rig force) / d z_wc along the bounce test; + resists bump",
        "exact, from the tangent")
    add("track_change_rate", g("track_change_rate_mm_per_m"), "mm/m", "d (s CP_y) / d z_wc; + track grows in bump",
        "exact, from the tangent")
    add("roll_centre_height", g("roll_centre_height_mm"), "mm", "kinematic roll centre above ground, v_y CP_y / v_z; + above ground",
        "exact, from the tangent")
    which = ("ball-joint line (" + " to ".join(bj) + ")") if bj else "instantaneous screw axis for a rack input, spring lengths held"
    for key, name, unit, conv in _STEER_AXIS_METRICS:
        add(name, g(key, math.nan), unit, conv, f"steer axis: {which}")
    if bj is None:
        add("steer_axis_pitch", g("steer_axis_pitch_mm_per_rad", math.nan), "mm/rad",
            "translation along the steer axis per radian of steer (instantaneous screw); + right-handed (a "
            "mirrored corner has the opposite hand: a right wheel's pitch is minus its mirrored left's)",
            f"steer axis: {which}")
    else:
        for key, name, unit, conv in _STEER_AXIS_METRICS:
            add("screw_" + name, g("screw_" + key, math.nan), unit, conv,
                "instantaneous screw axis of the knuckle for a rack input, spring lengths held")
        add("screw_pitch", g("screw_pitch_mm_per_rad", math.nan), "mm/rad",
            "translation along the screw axis per radian of steer; + right-handed (a mirrored corner has "
            "the opposite hand: a right wheel's pitch is minus its mirrored left's)",
            "instantaneous screw axis of the knuckle for a rack input, spring lengths held")
        add("screw_axis_angle", g("screw_axis_angle_deg", math.nan), "deg",
            "angle between the screw axis and the ball-joint line (>= 0)", "")
        add("bump_caster", g("bump_caster_deg_per_m"), "deg/m", "d caster / d z_wc; + axis top leans further rearward in bump",
            "ball-joint line, exact from the joints' velocities")
        add("bump_kpi", g("bump_kpi_deg_per_m"), "deg/m", "d KPI / d z_wc; + axis top leans further inboard in bump",
            "ball-joint line, exact from the joints' velocities")
    if not second_derivatives:
        return out
    try:
        lo, hi = _screw_difference(susp, ref)
        h2 = 2 * GRADIENT_STEP_M
        add("roll_centre_migration", (hi["roll_centre_height_mm"] - lo["roll_centre_height_mm"]) / (h2 * 1e3), "mm/mm",
            "d (roll centre height) / d z_wc; + roll centre rises relative to the ground in bump",
            "central difference at +/-0.1 mm of the exact roll-centre height (a second derivative of the path)")
        if bj is None:
            c_lo, c_hi = lo.get("caster_deg", math.nan), hi.get("caster_deg", math.nan)
            add("bump_caster", (c_hi - c_lo) / h2, "deg/m", "d caster / d z_wc; + axis top leans further rearward in bump",
                "central difference at +/-0.1 mm of the linearised screw axis (a second derivative of the path)")
    except InputError as exc:
        out.append(Metric("roll_centre_migration", math.nan, "mm/mm", "d (roll centre height) / d z_wc", "bounce", mode,
                          note=str(exc)))
        if bj is None:
            out.append(Metric("bump_caster", math.nan, "deg/m", "d caster / d z_wc", "bounce", mode, note=str(exc)))
    return out


def bounce_metrics(susp: Suspension, test: TestResult | None = None, *, mode: str,
                   ref: Equilibrium | None = None) -> list:
    """The metrics at design: :func:`reference_metrics` (the bounce test's design row is
    the reference state; ``test`` is not needed and kept for callers that pass it)."""
    return reference_metrics(susp, mode=mode, ref=ref)


def bump_caster(susp: Suspension, *, mode: str) -> Metric:
    """d caster / d z_wc at design [deg/m] (see :func:`reference_metrics`)."""
    for m in reference_metrics(susp, mode=mode):
        if m.name == "bump_caster":
            return m
    return Metric("bump_caster", math.nan, "deg/m", "d caster / d z_wc", "bounce", mode, note="no steer axis")


def sweep_slope(test: TestResult, y: str, *, x0: float = 0.0) -> float:
    """Central-difference slope d y / d x of a sweep at its point nearest ``x0`` (a check;
    the report's rates come from the tangent)."""
    x = np.array([r[test.x] for r in test.rows], float)
    yv = test.column(y)
    i = int(np.argmin(np.abs(x - x0)))
    if i == 0 or i == len(x) - 1:
        i = max(1, min(len(x) - 2, i))
        return float((yv[i + 1] - yv[i]) / (x[i + 1] - x[i]))
    return float((yv[i + 1] - yv[i - 1]) / (x[i + 1] - x[i - 1]))


# ---------------------------------------------------------------------- axle tests

def _track(axle: Suspension) -> float:
    return float(_design_cp(axle, axle.corner("left"))[1] - _design_cp(axle, axle.corner("right"))[1])


def axle_roll_centre(res: Equilibrium) -> tuple:
    """Kinematic roll centre of an axle at a rig-held equilibrium [m]: the front-view
    intersection of the lines through each contact point normal to its velocity for
    parallel wheel travel there (both rigs moving together, so an anti-roll bar takes no
    part, as in the corner's bounce test). Returns (height above the ground line through
    both contact points, + above; lateral position from the midpoint of the contact points
    along that line, + left). Equal to the corner's ``v_y CP_y / v_z`` on a symmetric axle
    at design."""
    lin = Linearization(res, hold_wheel_centre=True, corner="left")
    lin_r = Linearization(res, hold_wheel_centre=True, corner="right")
    dc = np.zeros((lin.J.shape[0], 1))
    dc[lin.row("rig.left")] = dc[lin.row("rig.right")] = 1.0
    dv = lin.response(dc=dc)[:, 0]
    A, b, cps = [], [], []
    for side, lc in (("left", lin), ("right", lin_r)):
        cp = res.corner(side).contact_point
        v = lc.contact_point_jacobian() @ dv
        A.append(v[1:3])
        b.append(v[1:3] @ cp[1:3])
        cps.append(cp[1:3])
    p = np.linalg.solve(np.array(A), np.array(b))
    g = cps[0] - cps[1]
    g = g / np.linalg.norm(g)
    n = np.array([-g[1], g[0]])
    if n[1] < 0:
        n = -n
    mid = 0.5 * (cps[0] + cps[1])
    return float((p - mid) @ n), float((p - mid) @ g)


def roll(axle: Suspension, *, angles_deg=ROLL_DEG, ref: Equilibrium | None = None, progress=None) -> TestResult:
    """Opposite wheel travel at constant total vertical load: for each body-roll angle phi
    the rig holds ``z_left = h + (t/2) tan(phi)``, ``z_right = h - (t/2) tan(phi)`` (t the
    design track), with the heave ``h`` found so that the two rig forces add up to their
    value at the reference state. Positive phi lifts the left wheel relative to the body
    (bump on the left, rebound on the right): the roll of a right-hand turn. Rows carry
    the axle's kinematic roll centre (:func:`axle_roll_centre`)."""
    if not axle.is_axle:
        raise InputError("the roll test needs an axle (kcsusp.axle.load_axle)")
    t = _track(axle)
    try:
        base = ref if ref is not None else reference_state(axle)
    except InputError as exc:
        return TestResult(f"roll_{axle.mode}", "roll", axle.mode, axle.name, "roll_deg",
                          [_nan_row({"roll_deg": a}, None, str(exc)) for a in angles_deg])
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
            row["left_camber_ground_deg"] = row["left_camber_deg"] + angles_deg[i]
            row["right_camber_ground_deg"] = row["right_camber_deg"] - angles_deg[i]
            try:
                hrc, yrc = axle_roll_centre(res)
                row["roll_centre_height_mm"], row["roll_centre_y_mm"] = hrc * 1e3, yrc * 1e3
            except (np.linalg.LinAlgError, KcsuspError):
                row["roll_centre_height_mm"] = row["roll_centre_y_mm"] = math.nan
            out[i] = row
            eqs[i] = res
            warm["up" if i >= i0 else "down"] = res
        if progress is not None:
            progress.update(1)
    return TestResult(f"roll_{axle.mode}", "roll", axle.mode, axle.name, "roll_deg", out, eqs)


def _steer_word(value: float, axle_name: str) -> str:
    """Understeer / oversteer for an axle steer rate with + = the axle steers out of the turn."""
    if value == 0.0 or not math.isfinite(value):
        return "neutral"
    out_of_turn = value > 0
    return "understeer" if out_of_turn == (axle_name == "front") else "oversteer"


def _axle_name(vehicle) -> tuple:
    axle = (vehicle or {}).get("axle")
    return (axle, "") if axle else ("front", " (front axle assumed: no [vehicle] axle)")


def roll_metrics(axle: Suspension, test: TestResult | None = None, *, mode: str, ref: Equilibrium | None = None,
                 vehicle=None) -> list:
    """Roll metrics at the axle's reference state, exact from its linearisation (both rigs
    held, the heave that keeps the total vertical load): roll stiffness, each wheel's roll
    steer and roll camber (to the body and to the ground), the axle's roll steer with its
    understeer / oversteer sense, and the force-based roll centre. Positive roll is that of
    a right-hand turn (left wheel in bump relative to the body)."""
    out = []
    try:
        ref = ref if ref is not None else reference_state(axle)
    except InputError as exc:
        return [Metric("roll_stiffness", math.nan, "N*m/deg", "", "roll", mode, note=str(exc))]
    note = reference_note(ref, mode) + "; exact, from the linearisation (heave at constant total vertical load)"
    t = _track(axle)
    lins = {s: Linearization(ref, hold_wheel_centre=True, corner=s) for s in ("left", "right")}
    lin = lins["left"]
    lins["right"]._lu = lin._factor()
    dvs, kr = [], np.zeros((2, 2))
    for j, side in enumerate(("left", "right")):
        dv, dlam = lin.travel_response(side, multipliers=True)
        dvs.append(dv)
        kr[:, j] = [-dlam[lin.row("rig.left")], -dlam[lin.row("rig.right")]]
    x = np.array([0.5 * t, -0.5 * t])  # per rad of roll
    hv = -kr.sum(axis=0) @ x / kr.sum()  # heave keeping the total rig force
    x = x + hv
    dv = dvs[0] * x[0] + dvs[1] * x[1]
    dF = kr @ x
    per_deg = math.pi / 180.0
    axle_name, assumed = _axle_name(vehicle)
    rates = {}
    for side in ("left", "right"):
        lc = lins[side]
        rot = lc.E[3:] @ dv
        rates[side] = (math.degrees(lc.toe_gradient() @ rot) * per_deg, math.degrees(lc.camber_gradient() @ rot) * per_deg)

    def add(name, value, unit, conv, corner="", extra=""):
        out.append(Metric(name, value, unit, conv, "roll", mode, corner=corner, note=note + extra))

    add("roll_stiffness", 0.5 * t * (dF[0] - dF[1]) * per_deg, "N*m/deg",
        "d (roll moment) / d (roll angle), roll moment = t/2 (F_left - F_right); + resists roll")
    for side, s_ground in (("left", 1.0), ("right", -1.0)):
        toe_r, cam_r = rates[side]
        add(f"roll_steer_{side}", toe_r, "deg/deg", f"{side} toe change per degree of roll (left wheel up); + toe-in", side)
        add(f"roll_camber_{side}", cam_r, "deg/deg", f"{side} camber to the body per degree of roll (left wheel up); "
            "+ top outboard", side)
        add(f"roll_camber_ground_{side}", cam_r + s_ground, "deg/deg", f"{side} camber to the ground per degree of "
            "body roll (left wheel up relative to the body, i.e. the body rolls toward the left); + top outboard", side)
    axle_steer_rate = 0.5 * (-rates["left"][0] + rates["right"][0])  # steer about +z: left = -toe, right = +toe
    add("roll_steer", axle_steer_rate, "deg/deg", "axle steer angle (mean wheel rotation about +z) per degree of "
        "roll in the turn it comes from; + steers out of the turn (understeer on a front axle, oversteer on a rear one)",
        extra=f"; {_steer_word(axle_steer_rate, axle_name)} on this {axle_name} axle{assumed}")
    # force-based roll centre from the jacking of a lateral force at both contact points
    try:
        df = np.zeros((axle.nv, 1))
        ys = []
        for side in ("left", "right"):
            lc = lins[side]
            cp = ref.corner(side).contact_point
            Jcp = lc.E[:3] - skew(cp - lc.wc) @ lc.E[3:]  # material CP velocity
            df[:, 0] += Jcp.T @ np.array([0.0, 1.0, 0.0])  # +1 N of Fy at this contact point
            ys.append(cp[1])
        _, dlam = lin.response(df=df, multipliers=True)
        dfz = [-dlam[lin.row(f"rig.{s}"), 0] for s in ("left", "right")]
        h = -(ys[0] * dfz[0] + ys[1] * dfz[1]) / 2.0
        add("force_roll_centre_height", h * 1e3, "mm", "height above ground where a lateral force on the axle produces "
            "the suspension's jacking moment: -sum(y_i dFz_i) / (2 dFy) for equal lateral forces at both contact points "
            "(y_i the contact points', dFz_i the change of the rig force at each wheel centre) with the rig holding "
            "both wheel centres; + above ground",
            extra="; equal to the kinematic roll centre for rigid links only at zero toe and camber (the rig force acts "
            "at the wheel centre, the lateral force on the knuckle-fixed contact point)")
    except (KcsuspError, ValueError) as exc:
        out.append(Metric("force_roll_centre_height", math.nan, "mm", "", "roll", mode, note=str(exc)))
    return out


def _ackermann_outer(d_in_deg: float, L: float, t: float) -> float:
    """Ackermann outer angle [deg] for the inner angle [deg]: cot(d_out) = cot(d_in) + t / L."""
    if d_in_deg == 0.0:
        return 0.0
    return math.degrees(math.atan(L / (L / math.tan(math.radians(d_in_deg)) + t)))


def axle_steer(axle: Suspension, vehicle: dict, *, n=STEER_POINTS, progress=None) -> TestResult:
    """Rack lock to lock on the axle at design height (both rigs), by handwheel angle with
    ``[vehicle] rack_ratio``; each wheel's steer angle (rotation about +z: left wheel =
    -toe, right wheel = +toe), the inner and outer angles of the turn, the Ackermann outer
    angle for the inner one (``cot d_out = cot d_in + t / L``, wheelbase of the vehicle
    block, design track) and the Ackermann error ``d_out - d_out,Ackermann`` at each angle."""
    lim = axle.rack.travel_limit
    racks = list(np.linspace(-lim, lim, n))
    L = (vehicle or {}).get("wheelbase")
    ratio = (vehicle or {}).get("rack_ratio")
    t = _track(axle)
    order, i0 = _outward(racks)
    rows = [None] * n
    warm = {}
    for i in order:
        start = warm.get("up" if i >= i0 else "down", warm.get("centre"))
        res = solve(axle, rack_travel=racks[i], wheel_travel={"left": 0.0, "right": 0.0}, warm_start=start)
        extra = _steer_extra(racks[i], ratio)
        if not res.converged:
            rows[i] = _nan_row(extra, res)
        else:
            row = dict(extra)
            row["converged"], row["status"], row["message"] = True, res.status, res.message
            dl = -math.degrees(res.corner("left").toe)
            dr = math.degrees(res.corner("right").toe)
            row["left_steer_deg"], row["right_steer_deg"] = dl, dr
            left_turn = dl + dr >= 0.0
            d_in, d_out = (dl, dr) if left_turn else (-dr, -dl)
            row["turn"] = "left" if dl + dr > 0 else ("right" if dl + dr < 0 else "straight")
            row["inner_steer_deg"], row["outer_steer_deg"] = d_in, d_out
            if L:
                ideal = _ackermann_outer(d_in, L, t)
                row["ackermann_outer_steer_deg"] = ideal
                row["ackermann_error_deg"] = d_out - ideal
            rows[i] = row
            warm["up" if i >= i0 else "down"] = res
            if i == i0:
                warm["centre"] = res
        if progress is not None:
            progress.update(1)
    return TestResult(f"axle_steer_{axle.mode}", "axle_steer", axle.mode, axle.name,
                      "handwheel_deg" if ratio else "rack_mm", rows)


def ackermann_metrics(test: TestResult, vehicle: dict, *, mode: str) -> list:
    """Ackermann at each end of the rack (the larger inner angle): the percentage
    ``100 (d_in - d_out) / (d_in - d_out,Ackermann)`` (meaningful only at large angles) and
    the error ``d_out - d_out,Ackermann`` [deg]."""
    L = (vehicle or {}).get("wheelbase")
    conv_e = "outer wheel angle minus the Ackermann outer angle for the same inner angle; + outer wheel steers more (toward parallel steer)"
    conv_p = "100 (d_in - d_out) / (d_in - d_out,Ackermann); 100 % = Ackermann, 0 % = parallel steer"
    good = [r for r in test.rows if r["converged"]]
    if not L or not good:
        why = "no [vehicle] wheelbase" if not L else "no converged point of the axle steer test"
        return [Metric("ackermann_error_at_lock", math.nan, "deg", conv_e, "axle_steer", mode, note=why),
                Metric("ackermann_at_lock", math.nan, "%", conv_p, "axle_steer", mode, note=why)]
    r = max(good, key=lambda row: row["inner_steer_deg"])
    d_in, d_out, ideal = r["inner_steer_deg"], r["outer_steer_deg"], r["ackermann_outer_steer_deg"]
    where = (f"at rack {r['rack_mm']:+.1f} mm ({r['turn']} turn, inner wheel {d_in:.2f} deg, outer {d_out:.2f} deg, "
             f"Ackermann outer {ideal:.2f} deg)")
    pct = 100.0 * (d_in - d_out) / (d_in - ideal) if d_in - ideal != 0.0 else math.nan
    return [Metric("ackermann_error_at_lock", d_out - ideal, "deg", conv_e, "axle_steer", mode, note=where),
            Metric("ackermann_at_lock", pct, "%", conv_p, "axle_steer", mode,
                   note=where if math.isfinite(pct) else "no steer at lock")]


def axle_load_sweep(axle: Suspension, kind: str, *, values=None, ref: Equilibrium | None = None,
                    progress=None) -> TestResult:
    """Parallel and opposed static load tests on the axle on top of its reference state
    (each rig force kept as a dead load at its wheel centre), both wheels free.
    ``kind="lateral"``: Fy at both contact points, parallel (same direction) or opposed
    (left +F, right -F: both outward for F > 0). ``kind="braking"``: braking force at both
    contact points (Fx = -F), parallel, or opposed (left braking, right driving)."""
    if kind not in ("lateral", "braking"):
        raise InputError(f"axle load sweep kind must be 'lateral' or 'braking', got {kind!r}")
    if values is None:
        values = DEFAULT_RANGES.lateral_values(axle) if kind == "lateral" else DEFAULT_RANGES.braking_values(axle)
    values = list(values)
    try:
        ref = ref if ref is not None else reference_state(axle)
    except InputError as exc:
        rows = [_nan_row({f"{kind}_force_N": v, "arrangement": a}, None, str(exc))
                for a in ("parallel", "opposed") for v in values]
        return TestResult(f"axle_{kind}_{axle.mode}", f"axle_{kind}", axle.mode, axle.name, f"{kind}_force_N", rows)
    rows = []
    for arrangement in ("parallel", "opposed"):
        def loads(v):
            out = {}
            for c in axle.corners:
                sign = 1.0 if (arrangement == "parallel" or c.name == "left") else -1.0
                kw = dict(fy=sign * v) if kind == "lateral" else dict(fx=-sign * v)
                out[c.name] = dead_load(ref, c.name, **kw)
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


def axle_compliance_metrics(axle: Suspension, *, mode: str, ref: Equilibrium | None = None, vehicle=None) -> tuple:
    """12x12 axle compliance at the axle's reference state (both rigs released, their
    forces kept as dead loads at the wheel centres) and from it the parallel / opposed
    lateral and braking compliances and steers of the left wheel, the axle's lateral force
    steer (understeer / oversteer) and the rack force per lateral force."""
    ref = ref if ref is not None else reference_state(axle)
    note = reference_note(ref, mode) + "; rigs released, their forces kept as dead loads at the wheel centres"
    lin = Linearization(ref, corner="left")
    lin_r = Linearization(ref, corner="right")
    C = lin.compliance_matrix()
    tg, tg_r = lin.toe_gradient(), lin_r.toe_gradient()
    wl, wr = ref.corner("left"), ref.corner("right")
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
                          mode, corner="left", note=note))
        out.append(Metric(name.replace("compliance", "steer"), math.degrees(tg @ x[3:6]), "deg/kN",
                          f"left toe change, {conv}; + toe-in", "axle_compliance", mode, corner="left", note=note))
        if name == "parallel_lateral_compliance":
            # +Fy on both wheels: a left-hand turn's cornering force; steer out of the turn is about -z
            d_axle = 0.5 * (-math.degrees(tg @ x[3:6]) + math.degrees(tg_r @ x[9:12]))
            axle_name, assumed = _axle_name(vehicle)
            out.append(Metric("axle_lateral_force_steer", -d_axle, "deg/kN", "axle steer angle (mean wheel rotation "
                              "about +z) per +1 kN of cornering force at each contact point; + steers out of the turn "
                              "(understeer on a front axle, oversteer on a rear one)", "axle_compliance", mode,
                              note=f"{note}; {_steer_word(-d_axle, axle_name)} on this {axle_name} axle{assumed}"))
            if axle.rack is not None:
                dv, dlam = lin.response(df=(np.vstack([lin.E, lin_r.E]).T @ w)[:, None], multipliers=True)
                frk = _rack_force_response(lin, dv[:, 0], dlam[:, 0])
                if frk is not None:
                    out.append(Metric("axle_rack_force_per_lateral_force", frk, "N/kN", "force the steering (or "
                                      "toe-link mount) applies to the rack along its +travel direction per +1 kN Fy at "
                                      "each contact point", "axle_compliance", mode, note=note))
    return out, C


# ---------------------------------------------------------------------- the whole suite

def is_rear(vehicle) -> bool:
    return (vehicle or {}).get("axle") == "rear"


def run_suite(corner: Suspension, *, axle: Suspension | None = None, tests=ALL_TESTS, vehicle=None,
              progress=None, ranges: Ranges | None = None, load: WheelLoad | None = None) -> tuple:
    """Every requested test and metric of one model in one mode, from the mode's reference
    state. ``ranges``: the test ranges (default scaled to the model); ``load``: take the
    compliance metrics at the free equilibrium under this total load instead. Returns
    (tests dict, metrics list, compliance dict, notes)."""
    mode = corner.mode
    ranges = ranges or DEFAULT_RANGES
    out_tests, out_metrics, comp, notes = {}, [], {}, []
    unknown = [t for t in tests if t not in KNOWN_TESTS]
    if unknown:
        raise InputError(f"unknown test(s) {unknown} (known: {', '.join(KNOWN_TESTS)})")
    rear = is_rear(vehicle)
    try:
        ref = reference_state(corner)
    except InputError as exc:
        notes.append(f"{mode}: {exc}; no tests from it")
        return out_tests, out_metrics, comp, notes
    notes.append(f"{mode} reference state: wheel centre held at design height, rig force "
                 f"{reference_force(ref):.1f} N (design load {design_load(corner):.1f} N); the force tests start "
                 "there with the rig force kept as a dead load at the wheel centre")
    runners = {
        "bounce": lambda: bounce(corner, travels_mm=ranges.bounce_mm(corner), progress=progress),
        "steer": lambda: steer(corner, vehicle=vehicle, progress=progress),
        "lateral": lambda: lateral(corner, values=ranges.lateral_values(corner), ref=ref, progress=progress),
        "braking": lambda: braking(corner, values=ranges.braking_values(corner), ref=ref, progress=progress),
        "traction": lambda: traction(corner, values=ranges.traction_values(corner), ref=ref, progress=progress),
        "aligning": lambda: aligning(corner, values=ranges.aligning_values(corner), ref=ref, progress=progress),
        "load_cases": lambda: load_cases(corner, progress=progress),
        "toe_link": lambda: toe_link(corner, travels_mm=ranges.toe_link_values(corner), progress=progress)}
    for name in tests:
        if name in runners:
            if name == "toe_link" and (corner.rack is None or not rear):
                notes.append(f"toe-link sweep skipped: model '{corner.name}' "
                             + ("has no toe-link mount ([rack] block)" if corner.rack is None else
                                "is not a rear axle (set [vehicle] axle = \"rear\"; a front axle's rack is its "
                                "steering: see the steer test)"))
                continue
            if name == "steer" and (corner.rack is None or rear):
                notes.append(f"steer test skipped: model '{corner.name}' "
                             + ("is a rear axle ([vehicle] axle = \"rear\": its rack is a toe link)" if rear
                                else "has no steering rack"))
                continue
            tr = runners[name]()
            out_tests[tr.name] = tr
            for row in tr.rows:
                if not row["converged"] and row.get("limit"):
                    what = row.get("case") or f"{tr.x} = {row.get(tr.x)}"
                    notes.append(f"{mode} {name} {what} folds (the softer car cannot carry it): {row['limit']}")
    if "bounce" in tests:
        out_metrics += reference_metrics(corner, mode=mode, ref=ref)
    if f"toe_link_{mode}" in out_tests:
        out_metrics += toe_link_metrics(corner, mode=mode, ref=ref)
    try:
        ms, C, eq = compliance_metrics(corner, mode=mode, ref=ref, load=load)
        out_metrics += ms
        comp["corner"] = C
        out_metrics += anti_metrics(corner, C, eq, vehicle or {}, mode=mode, note=ms[0].note if ms else "")
    except KcsuspError as exc:
        notes.append(f"{mode}: compliance matrix not available: {exc}")
    if axle is not None:
        try:
            aref = reference_state(axle)
        except InputError as exc:
            notes.append(f"{mode}: axle: {exc}; no axle tests")
            return out_tests, out_metrics, comp, notes
        if "roll" in tests:
            tr = roll(axle, ref=aref, progress=progress)
            out_tests[tr.name] = tr
            out_metrics += roll_metrics(axle, tr, mode=mode, ref=aref, vehicle=vehicle)
        for kind in ("lateral", "braking"):
            if f"axle_{kind}" in tests:
                vals = ranges.lateral_values(axle) if kind == "lateral" else ranges.braking_values(axle)
                tr = axle_load_sweep(axle, kind, values=vals, ref=aref, progress=progress)
                out_tests[tr.name] = tr
        if "axle_steer" in tests and axle.rack is not None and not rear:
            tr = axle_steer(axle, vehicle, progress=progress)
            out_tests[tr.name] = tr
            out_metrics += ackermann_metrics(tr, vehicle, mode=mode)
        elif "axle_steer" in tests and rear and mode == "kinematic":
            notes.append("axle steer (Ackermann) test skipped: a rear axle ([vehicle] axle = \"rear\")")
        try:
            ms, C12 = axle_compliance_metrics(axle, mode=mode, ref=aref, vehicle=vehicle)
            out_metrics += ms
            comp["axle"] = C12
        except KcsuspError as exc:
            notes.append(f"{mode}: axle compliance not available: {exc}")
    return out_tests, out_metrics, comp, notes


def points_in(tests, corner: Suspension, axle: Suspension | None, *, vehicle=None, ranges: Ranges | None = None) -> int:
    """How many equilibria ``run_suite`` will solve in its sweeps (for a progress bar)."""
    ranges = ranges or DEFAULT_RANGES
    rear = is_rear(vehicle)
    n = 0
    sizes = {"bounce": BOUNCE_POINTS, "steer": STEER_POINTS, "lateral": FORCE_POINTS, "braking": FORCE_POINTS,
             "traction": FORCE_POINTS, "aligning": ALIGNING_POINTS, "load_cases": len(LOAD_CASES),
             "toe_link": TOE_LINK_POINTS}
    for t in tests:
        if t in sizes and not (t == "steer" and (corner.rack is None or rear)) \
                and not (t == "toe_link" and (corner.rack is None or not rear)):
            n += sizes[t]
        elif axle is not None and t == "roll":
            n += len(ROLL_DEG)
        elif axle is not None and t == "axle_steer" and axle.rack is not None and not rear:
            n += STEER_POINTS
        elif axle is not None and t in ("axle_lateral", "axle_braking"):
            n += 2 * FORCE_POINTS
    return n


#: the public API of this module (docs/python-api.md)
__all__ = [
    "bounce", "steer", "toe_link", "lateral", "braking", "traction", "aligning", "load_cases",
    "compliance_metrics", "roll", "axle_steer", "axle_load_sweep", "axle_compliance_metrics",
    "run_suite", "design_load", "reference_state", "Metric", "TestResult", "KCResult", "Ranges"
]
