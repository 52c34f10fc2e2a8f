"""Independent numerical audit of every K&C metric definition of the conventions.

Each metric is computed here from scratch, from solved poses only (hardpoint positions,
wheel centre, spin axis, the knuckle placement, spring seat positions and rig forces of
full equilibria), with its own reading of the conventions' formula and central differences
of full re-solves (+/-0.1 mm of wheel travel or rack, small load steps), never through
kcsusp's metric, linearisation or contact-point code, and compared with what
:mod:`kcsusp.rig` reports (and, for one model, with ``metrics.csv`` of ``kcsusp kc``).

The models are geometry written for this test only (not the shipped examples): a front
double wishbone (hub-mounted drive), a front MacPherson strut (chassis-reacted drive) and a
rear five-link (chassis-reacted drive), each with static toe and camber so that the wheel
plane is not the x-z plane, each on both sides and in both modes.

Tolerances: every re-solve converges to a relative force residual near 1e-12, so a solved
pose is good to about 1e-12 m; a central difference with step h has a round-off error near
1e-12 m / h and a truncation error of O(h^2) times the third derivative. The steps are
+/-0.1 mm of wheel travel (the conventions' check step), +/-0.01 mm of rack and spring free
length for the screw axis, +/-1 N and +/-0.2 N*m of load; halving them (or going from 100 N
down to 1 N) shows the O(h^2) error below 1e-6 of each metric. So the comparisons use a
relative tolerance of 1e-5, with an absolute floor of 1e-5 to 1e-7 in the metric's report
unit for metrics near zero; exact geometry (a ball-joint line, the wheel-geometry formulas,
a mirrored value) is compared to 1e-8 or tighter; the second derivatives (roll-centre
migration, a screw axis's bump caster) are differences of differences and are compared to
1e-3 relative.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import kcsusp
from kcsusp import rig
from kcsusp.loads import WheelLoad
from kcsusp.model import Corner
from kcsusp.solve import solve

# ----------------------------------------------------------------------------- geometry

_UNITS = 'units = { length = "mm", force = "N", angle = "deg", rotational_stiffness = "N*mm/rad" }'

DW_FRONT = f"""
[model]
template = "double_wishbone"
name = "audit_dw_front"
side = "left"
{_UNITS}
[hardpoints]
wheel_centre = [5.0, 772.0, 8.0]
lca_front    = [215.0, 340.0, -142.0]
lca_rear     = [-190.0, 362.0, -128.0]
lca_outer    = [12.0, 738.0, -165.0]
uca_front    = [105.0, 462.0, 178.0]
uca_rear     = [-150.0, 470.0, 196.0]
uca_outer    = [-38.0, 693.0, 212.0]
tierod_inner = [135.0, 372.0, -28.0]
tierod_outer = [142.0, 715.0, -40.0]
spring_upper = [-12.0, 590.0, 360.0]
spring_lower = [-8.0, 632.0, -140.0]
damper_upper = [-16.0, 582.0, 352.0]
damper_lower = [-6.0, 625.0, -136.0]
[wheel]
radius = 325.0
tyre_rate = 230.0
toe = 0.25
camber = -0.8
[spring]
body = "lca"
rate = 38.0
design_load = 4300.0
[rack]
travel_limit = 70.0
[bushings.lca_front]
k_trans = [1200.0, 7000.0, 6500.0]
k_rot   = [550000.0, 1800000.0, 1900000.0]
orientation_zyx = [6.0, 0.0, 2.0]
[bushings.lca_rear]
k_trans = [900.0, 2800.0, 3300.0]
k_rot   = [450000.0, 1400000.0, 1600000.0]
orientation_zyx = [-4.0, 3.0, 0.0]
[bushings.uca_front]
k_trans = [700.0, 4600.0, 5200.0]
k_rot   = [380000.0, 1300000.0, 1500000.0]
orientation_zyx = [0.0, 0.0, 0.0]
[bushings.uca_rear]
k_trans = [850.0, 5100.0, 4800.0]
k_rot   = [420000.0, 1600000.0, 1400000.0]
orientation_zyx = [3.0, 0.0, 0.0]
[vehicle]
axle = "front"
wheelbase = 2650.0
cg_height = 520.0
brake_fraction = 0.62
drive_fraction = 0.45
drive = "hub"
"""

MAC_FRONT = f"""
[model]
template = "macpherson"
name = "audit_macpherson_front"
side = "left"
{_UNITS}
[hardpoints]
wheel_centre = [-4.0, 742.0, 6.0]
strut_top    = [-42.0, 592.0, 570.0]
strut_lower  = [-14.0, 652.0, 128.0]
lca_front    = [160.0, 352.0, -136.0]
lca_rear     = [-240.0, 372.0, -122.0]
lca_outer    = [6.0, 716.0, -158.0]
tierod_inner = [-150.0, 362.0, 66.0]
tierod_outer = [-136.0, 694.0, 58.0]
spring_upper = [-39.2, 598.0, 525.8]
spring_lower = [-26.6, 625.0, 327.1]
[wheel]
radius = 310.0
tyre_rate = 240.0
toe = -0.15
camber = -0.5
[spring]
body = "knuckle"
rate = 30.0
design_load = 4400.0
[rack]
travel_limit = 70.0
[bushings.lca_front]
k_trans = [1600.0, 8500.0, 9500.0]
k_rot   = [520000.0, 2100000.0, 1900000.0]
orientation_zyx = [4.0, 0.0, 0.0]
[bushings.lca_rear]
k_trans = [1100.0, 2300.0, 2700.0]
k_rot   = [380000.0, 1450000.0, 1550000.0]
orientation_zyx = [0.0, -5.0, 0.0]
[bushings.strut_top]
k_trans = [1300.0, 1150.0, 2600.0]
k_rot   = [950000.0, 1050000.0, 120000.0]
orientation_zyx = [0.0, 0.0, 0.0]
[vehicle]
axle = "front"
wheelbase = 2550.0
cg_height = 540.0
brake_fraction = 0.7
drive_fraction = 1.0
drive = "chassis"
"""

FIVE_REAR = f"""
[model]
template = "five_link"
name = "audit_five_link_rear"
side = "left"
{_UNITS}
[hardpoints]
wheel_centre      = [4.0, 758.0, 5.0]
upper_front_inner = [70.0, 372.0, 236.0]
upper_front_outer = [26.0, 694.0, 204.0]
upper_rear_inner  = [-170.0, 408.0, 216.0]
upper_rear_outer  = [-36.0, 686.0, 196.0]
lower_front_inner = [128.0, 324.0, -96.0]
lower_front_outer = [16.0, 726.0, -124.0]
lower_rear_inner  = [-292.0, 366.0, -74.0]
lower_rear_outer  = [-26.0, 736.0, -136.0]
tierod_inner      = [-158.0, 336.0, 26.0]
tierod_outer      = [-146.0, 706.0, 14.0]
spring_upper      = [-66.0, 526.0, 426.0]
spring_lower      = [-132.4, 588.4, -111.2]
[wheel]
radius = 335.0
tyre_rate = 260.0
toe = 0.3
camber = -1.5
[spring]
body = "lower_rear"
rate = 85.0
design_load = 4100.0
[rack]
travel_limit = 60.0
[bushings.upper_front_inner]
k_trans = [2100.0, 2300.0, 260.0]
k_rot   = [5200.0, 5800.0, 5400.0]
orientation_zyx = [10.0, 0.0, 0.0]
[bushings.upper_rear_inner]
k_trans = [2300.0, 2100.0, 240.0]
k_rot   = [5600.0, 5300.0, 5700.0]
orientation_zyx = [-8.0, 0.0, 0.0]
[bushings.lower_front_inner]
k_trans = [28000.0, 36000.0, 2600.0]
k_rot   = [15000.0, 3200.0, 2900.0]
orientation_zyx = [0.0, 4.0, 0.0]
[bushings.lower_rear_inner]
k_trans = [3300.0, 400.0, 260.0]
k_rot   = [16500.0, 2900.0, 3100.0]
orientation_zyx = [0.0, 0.0, 5.0]
[vehicle]
axle = "rear"
wheelbase = 2800.0
cg_height = 560.0
brake_fraction = 0.32
drive_fraction = 1.0
drive = "chassis"
"""

GEOMETRIES = {"dw_front": DW_FRONT, "macpherson_front": MAC_FRONT, "five_link_rear": FIVE_REAR}
#: the ball-joint steer axis (lower, upper) of the two-ball-joint templates
BALL_JOINTS = {"dw_front": ("lca_outer", "uca_outer"), "macpherson_front": ("lca_outer", "strut_top")}
SIDE = {"left": 1, "right": -1}

H_TRAVEL = 1e-4  # m, +/-0.1 mm of wheel travel (the conventions' check step)
H_SCREW = 1e-5  # m, +/-0.01 mm of rack and of spring free length (the screw axis)
H_FORCE = 1.0  # N
H_MOMENT = 0.2  # N*m
EZ = np.array([0.0, 0.0, 1.0])


def close(value, expected, *, rel=1e-5, floor=1e-5, what=""):
    """|value - expected| <= rel |expected| + floor (floor in the metric's report unit)."""
    assert math.isfinite(value), f"{what}: kcsusp gives {value}"
    assert abs(value - expected) <= rel * abs(expected) + floor, (
        f"{what}: kcsusp {value!r}, independent {expected!r} (diff {value - expected:.3e})")


# ----------------------------------------------------------------------------- the definitions, read afresh

def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def cp_of(wc, a, radius):
    """Lowest point of the wheel circle: WC - R normalize(z - (z.a) a)."""
    return wc - radius * unit(EZ - a[2] * a)


def toe_of(a, s):
    return math.degrees(math.atan2(a[0], s * a[1]))


def camber_of(a):
    return -math.degrees(math.asin(a[2]))


def heading_of(a, s):
    return s * unit(np.cross(a, EZ))


def n_out_of(a):
    return unit(a - a[2] * EZ)


def line_at_z(p, k, z):
    return p + (z - p[2]) / k[2] * k


def axis_metrics(p, k, wc, a, s, radius):
    """Caster, KPI [deg] and the offsets [mm] of the line (p, k), k pointing up."""
    k = unit(k)
    if k[2] < 0:
        k = -k
    cp = cp_of(wc, a, radius)
    pg = line_at_z(p, k, cp[2])
    pw = line_at_z(p, k, wc[2])
    f, n = heading_of(a, s), n_out_of(a)
    # normal trail: side view (x-z); the perpendicular distance from CP to the projected axis,
    # + when the axis meets the ground ahead of CP
    kp = unit([k[0], k[2]])
    d = np.array([pg[0] - cp[0], pg[2] - cp[2]])
    dist = abs(d[0] * kp[1] - d[1] * kp[0])
    return {
        "caster": math.degrees(math.atan2(-k[0], k[2])),
        "kpi": math.degrees(math.atan2(-s * k[1], k[2])),
        "scrub_radius": 1e3 * (cp - pg) @ n,
        "mechanical_trail": 1e3 * (pg - cp) @ f,
        "kingpin_offset_wc": 1e3 * (wc - pw) @ n,
        "normal_trail": 1e3 * math.copysign(dist, pg[0] - cp[0]),
    }


def rotation_vector(R):
    """log3 of a rotation matrix (small angles, no library)."""
    c = max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0))
    th = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2.0
    return w if th < 1e-12 else w * th / math.sin(th)


# ----------------------------------------------------------------------------- poses

class Pose:
    """What a solved equilibrium is, read from its pose only."""

    def __init__(self, eq, radius, s):
        assert eq.converged, eq.message
        self.eq = eq
        self.wc = eq.wheel_centre.copy()
        self.a = eq.spin_axis.copy()
        self.hp = eq.hardpoints()
        self.cp = cp_of(self.wc, self.a, radius)
        self.toe = toe_of(self.a, s)
        self.camber = camber_of(self.a)
        self.spring_length = float(np.linalg.norm(self.hp["spring_upper"] - self.hp["spring_lower"]))
        kin = eq.kinematics()
        knuckle = eq.suspension.corners[0].wheel.joint
        self.R = kin.oMi[knuckle].rotation.copy()
        self.rig = eq.rig_force


def twist(lo: Pose, hi: Pose, h):
    """Knuckle twist per unit input from two poses at -h and +h: (omega, v at the origin)."""
    w = rotation_vector(hi.R @ lo.R.T) / (2 * h)
    v_wc = (hi.wc - lo.wc) / (2 * h)
    mid = 0.5 * (hi.wc + lo.wc)
    return w, v_wc - np.cross(w, mid)


def screw_line(w, v):
    w2 = w @ w
    return np.cross(w, v) / w2, w / math.sqrt(w2), float(w @ v) / w2


def with_free_length(susp, delta):
    """The same suspension with its spring's free length changed by ``delta`` [m] (a change
    of the spring force along the spring line: the generalised force of a spring-length
    constraint)."""
    cn = susp.corners[0]
    sp = cn.spring
    new = sp.with_free_length(sp.free_length + delta)
    elements = tuple(new if e is sp else e for e in susp.elements)
    corner = Corner(cn.name, cn.side, cn.wheel, new, cn.design_load)
    return dataclasses.replace(susp, elements=elements, corners=(corner,), _support_cache={})


# ----------------------------------------------------------------------------- the cases

class Case:
    """One model, side and mode: what kcsusp reports, and the poses the checks read."""

    def __init__(self, name, path, side, mode):
        import tomllib

        self.name, self.side, self.mode = name, side, mode
        self.s = s = SIDE[side]
        self.file = tomllib.loads(path.read_text())  # read afresh: mm, deg; the left side
        w = self.file["wheel"]
        self.radius = radius = w["radius"] * 1e-3
        mirror = np.array([1.0, s, 1.0])
        self.design_wc = np.array(self.file["hardpoints"]["wheel_centre"]) * 1e-3 * mirror
        t, c = math.radians(w["toe"]), math.radians(w["camber"])
        self.design_a = np.array([math.cos(c) * math.sin(t), s * math.cos(c) * math.cos(t), -math.sin(c)])
        self.vehicle = {k: v for k, v in self.file["vehicle"].items()}
        self.susp = susp = kcsusp.load_model(path, mode=mode, side=side)
        self.ref_eq = ref_eq = rig.reference_state(susp)
        self.ref = Pose(ref_eq, radius, s)
        self.F = self.ref.rig
        self.reported = {m.name: m for m in rig.reference_metrics(susp, mode=mode, ref=ref_eq)}
        ms, C, eq = rig.compliance_metrics(susp, mode=mode, ref=ref_eq)
        self.reported.update({m.name: m for m in ms})
        self.reported.update({m.name: m for m in rig.anti_metrics(susp, C, eq, self.vehicle, mode=mode)})
        self._memo = {}

    def value(self, name):
        return self.reported[name].value

    def memo(self, key, fn):
        if key not in self._memo:
            self._memo[key] = fn()
        return self._memo[key]

    def pose(self, susp=None, **kw):
        return Pose(solve(susp or self.susp, warm_start=self.ref_eq if susp is None else None, **kw),
                    self.radius, self.s)

    def travel(self, t):
        """The rig-held pose at wheel travel ``t`` [m] (rack centred, no other load)."""
        return self.memo(("travel", t), lambda: self.pose(wheel_travel=t))

    def free(self, base=None, **kw):
        """The free corner under the dead load ``base`` [N] at WC (default: the reference
        rig force) plus ``kw`` (WheelLoad keys, at the contact point)."""
        F = self.F if base is None else base
        key = ("free", F) + tuple(sorted(kw.items()))
        return self.memo(key, lambda: self.pose(load=WheelLoad.from_engineering(wc_fz=F, **kw)))

    def load_rate(self, key, h, **extra):
        """(d WC [m], d toe, d camber [deg]) per unit of load ``key`` by a central difference."""
        hi, lo = self.free(**{key: h}, **extra), self.free(**{key: -h}, **extra)
        return (hi.wc - lo.wc) / (2 * h), (hi.toe - lo.toe) / (2 * h), (hi.camber - lo.camber) / (2 * h)

    def screw(self, base=None):
        """The knuckle's screw axis for a rack input with the spring length held, at the
        free corner under the dead load ``base`` [N] at WC (the rig-held pose whose rig
        force it is): rack +/-h, and spring free length +/-h (a change of the spring force,
        i.e. the generalised force of a spring-length constraint), superposed so that the
        spring length is held. Returns (point [m], unit direction, pitch [m/rad])."""
        F = self.F if base is None else base

        def compute():
            load = WheelLoad.from_engineering(wc_fz=F)
            r_hi = self.pose(load=load, rack_travel=H_SCREW)
            r_lo = self.pose(load=load, rack_travel=-H_SCREW)
            l_hi = self.pose(with_free_length(self.susp, H_SCREW), load=load)
            l_lo = self.pose(with_free_length(self.susp, -H_SCREW), load=load)
            wr, vr = twist(r_lo, r_hi, H_SCREW)
            wl, vl = twist(l_lo, l_hi, H_SCREW)
            beta = -(r_hi.spring_length - r_lo.spring_length) / (l_hi.spring_length - l_lo.spring_length)
            return screw_line(wr + beta * wl, vr + beta * vl)
        return self.memo(("screw", F), compute)

    def cp_velocity(self, t, h=H_TRAVEL):
        """CP velocity per unit WC travel at travel ``t`` (rig-held), central difference."""
        hi, lo = self.travel(t + h), self.travel(t - h)
        return (hi.cp - lo.cp) / (hi.wc[2] - lo.wc[2])


NAMES = tuple(GEOMETRIES)
COMBOS = [(n, side, mode) for n in NAMES for side in ("left", "right") for mode in ("kinematic", "compliant")]
IDS = [f"{n}-{side}-{mode}" for n, side, mode in COMBOS]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("audit_models")
    out = {}
    for name, text in GEOMETRIES.items():
        out[name] = d / f"{name}.toml"
        out[name].write_text(text)
        out[name + "_right"] = d / f"{name}_right.toml"  # the right side through [model] side
        out[name + "_right"].write_text(text.replace('side = "left"', 'side = "right"'))
    return out


@pytest.fixture(scope="module")
def cases(files):
    store = {}

    def get(name, side, mode):
        key = (name, side, mode)
        if key not in store:
            store[key] = Case(name, files[name], side, mode)
        return store[key]
    return get


@pytest.fixture(params=COMBOS, ids=IDS)
def case(request, cases):
    return cases(*request.param)


# ----------------------------------------------------------------------------- wheel geometry and the reference state

def test_wheel_geometry_toe_camber_contact_point_heading_n_out(case):
    """toe atan2(a_x, s a_y) (+ toe-in), camber -asin(a_z) (+ top outboard), CP the lowest
    point of the wheel circle, heading f forward in the wheel plane, n_out outboard."""
    from kcsusp import conventions

    for pose in (case.ref, case.travel(0.02 if case.name != "macpherson_front" else 0.015)):
        a, s = pose.a, case.s
        close(pose.eq.toe_deg, pose.toe, rel=0, floor=1e-12, what="toe")
        close(pose.eq.camber_deg, pose.camber, rel=0, floor=1e-12, what="camber")
        assert np.abs(pose.eq.contact_point - pose.cp).max() < 1e-15
        # the lowest point of the circle, by brute force over the wheel circle
        u = unit(np.cross(a, EZ))
        wv = np.cross(a, u)
        th = np.linspace(0.0, 2 * math.pi, 20001)
        circle = pose.wc[:, None] + case.radius * (np.outer(u, np.cos(th)) + np.outer(wv, np.sin(th)))
        assert abs(circle[2].min() - pose.cp[2]) < 1e-9
        f, n = heading_of(a, s), n_out_of(a)
        assert abs(f[2]) < 1e-15 and abs(f @ a) < 1e-15 and f[0] > 0.99  # horizontal, in the wheel plane, forward
        assert abs(n[2]) < 1e-15 and abs(n @ f) < 1e-15 and n @ a > 0 and s * n[1] > 0.99  # horizontal, outboard
        assert np.abs(conventions.heading(a, s) - f).max() < 1e-15
        assert np.abs(conventions.outboard_normal(a) - n).max() < 1e-15
    if case.mode == "kinematic":  # the design pose: the file's toe and camber
        w = case.file["wheel"]
        close(case.ref.toe, w["toe"], rel=0, floor=1e-9, what="design toe")
        close(case.ref.camber, w["camber"], rel=0, floor=1e-9, what="design camber")
    # toe-in turns the wheel's front toward the centreline; top outboard for + camber
    front = case.ref.wc + 0.1 * heading_of(case.ref.a, case.s)
    assert np.sign(case.s * (front[1] - case.ref.wc[1])) == -np.sign(case.ref.toe) or case.ref.toe == 0
    top = case.ref.wc + case.radius * unit(EZ - case.ref.a[2] * case.ref.a)
    assert np.sign(case.s * (top[1] - case.ref.wc[1])) == np.sign(case.ref.camber) or case.ref.camber == 0


def test_reference_state_is_the_wheel_centre_at_design_height_and_every_force_test_starts_there(case):
    """The rig holds WC at its design height (the file's wheel_centre z), rack centred, no
    other load; the free corner under its rig force as a dead load at WC is the same pose
    (so every force test and the compliance matrix start from it). In kinematic mode the
    rig force is the file's design load carried from CP to WC by virtual work
    (F_wc = F_cp dCP_z / dz_wc): equal to it only where CP moves with WC."""
    ref = case.ref
    close(ref.wc[2], case.design_wc[2], rel=0, floor=1e-12, what="reference WC height [m]")
    assert ref.eq.inputs.rack_travel == 0.0
    free = case.free()
    assert np.abs(free.wc - ref.wc).max() < 1e-10 and np.abs(free.a - ref.a).max() < 1e-10
    if case.mode == "kinematic":
        v = case.cp_velocity(0.0)
        close(case.F, case.file["spring"]["design_load"] * v[2], rel=1e-7, floor=0, what="kinematic rig force [N]")
    for m in case.reported.values():  # every metric at design states its load
        if "reference state" in m.note:
            assert f"{case.F:.1f} N" in m.note, m
    # the force tests start at the reference state: their first point at zero added load
    for sweep in (rig.lateral, rig.braking, rig.traction, rig.aligning):
        tr = sweep(case.susp, values=[0.0], ref=case.ref_eq)
        r = tr.rows[0]
        assert r["converged"]
        assert abs(r["toe_deg"] - ref.toe) < 1e-9 and abs(r["wc_z_mm"] - ref.wc[2] * 1e3) < 1e-9


# ----------------------------------------------------------------------------- the steer axis

AXIS_KEYS = ("caster", "kpi", "scrub_radius", "mechanical_trail", "normal_trail", "kingpin_offset_wc")


def test_steer_axis_ball_joint_line_and_screw_axis(case):
    """Double wishbone / MacPherson: the line through the ball joints (to the strut top);
    every template: the screw axis of the knuckle for a rack input with the spring length
    held (``screw_*`` beside a ball-joint line), with its pitch. Caster atan2(-k_x, k_z),
    KPI atan2(-s k_y, k_z), scrub (CP - P_g).n_out, mechanical trail (P_g - CP).f, kingpin
    offset at WC (WC - P_w).n_out, normal trail the side-view distance CP to the axis.
    Tolerances: the screw axis from +/-0.01 mm differences is good to ~1e-7 deg and
    ~1e-6 mm (its O(h^2) error, measured by halving h); the ball-joint line is exact."""
    ref = case.ref
    p, k, pitch = case.screw()
    screw = axis_metrics(p, k, ref.wc, ref.a, case.s, case.radius)
    prefix = ""
    if case.name in BALL_JOINTS:
        lo, up = BALL_JOINTS[case.name]
        line = axis_metrics(ref.hp[lo], ref.hp[up] - ref.hp[lo], ref.wc, ref.a, case.s, case.radius)
        for key in AXIS_KEYS:
            close(case.value(key), line[key], rel=1e-12, floor=1e-12, what=f"{key} (ball-joint line)")
        prefix = "screw_"
        kl = unit(ref.hp[up] - ref.hp[lo])
        close(case.value("screw_axis_angle"), math.degrees(math.acos(min(1.0, abs(kl @ k)))), rel=1e-4, floor=2e-6,
              what="screw_axis_angle")
        close(case.value("screw_pitch"), pitch * 1e3, rel=1e-5, floor=1e-5, what="screw_pitch [mm/rad]")
        if case.name == "dw_front" and case.mode == "kinematic":
            # spring length held locks both arms: the knuckle turns about the ball-joint line
            assert math.acos(min(1.0, abs(kl @ k))) < 1e-6
            for joint in (lo, up):
                r = ref.hp[joint] - p
                assert np.linalg.norm(r - (r @ k) * k) < 1e-8  # [m] the joint lies on the screw axis
            assert abs(pitch) < 1e-8  # [m/rad]
    else:
        close(case.value("steer_axis_pitch"), pitch * 1e3, rel=1e-5, floor=1e-5, what="steer_axis_pitch [mm/rad]")
    for key in AXIS_KEYS:
        floor = 1e-6 if key in ("caster", "kpi") else 1e-5
        close(case.value(prefix + key), screw[key], rel=1e-6, floor=floor, what=f"{prefix}{key} (screw axis)")
    # normal trail = mechanical trail * cos(caster) holds at zero toe only; at this toe the
    # side-view distance is (P_g - CP)_x cos(caster)
    pg = line_at_z(p, k, ref.cp[2])
    close(screw["normal_trail"], 1e3 * (pg - ref.cp)[0] * math.cos(math.radians(screw["caster"])), rel=1e-9,
          floor=1e-9, what="normal trail identity")


# ----------------------------------------------------------------------------- travel and rates

def _caster_kpi(k, s):
    return math.degrees(math.atan2(-k[0], k[2])), math.degrees(math.atan2(-s * k[1], k[2]))


def test_bounce_rates_at_design(case):
    """+/-0.1 mm of rig-held wheel travel: bump steer d toe / d z_wc, camber gain, track
    change rate d (s CP_y) / d z_wc [mm/m], spring motion ratio d (compression) / d z_wc
    from the seat positions, wheel rate along the bounce test d (rig force) / d z_wc, the
    kinematic roll centre above ground v_y CP_y / v_z, and the bump caster / KPI of a
    ball-joint line from the joint positions. Relative tolerance 1e-5: the O(h^2) error of
    the +/-0.1 mm difference is below 1e-6 of each rate (measured by halving h)."""
    up, dn = case.travel(H_TRAVEL), case.travel(-H_TRAVEL)
    dz = up.wc[2] - dn.wc[2]
    close(dz, 2 * H_TRAVEL, rel=1e-9, floor=0, what="rig-held travel")
    s = case.s
    close(case.value("bump_steer"), (up.toe - dn.toe) / dz, rel=1e-5, floor=1e-5, what="bump_steer [deg/m]")
    close(case.value("camber_gain"), (up.camber - dn.camber) / dz, rel=1e-5, floor=1e-5, what="camber_gain [deg/m]")
    close(case.value("track_change_rate"), 1e3 * s * (up.cp[1] - dn.cp[1]) / dz, rel=1e-5, floor=1e-5,
          what="track_change_rate [mm/m]")
    close(case.value("spring_motion_ratio"), -(up.spring_length - dn.spring_length) / dz, rel=1e-5, floor=1e-8,
          what="spring_motion_ratio")
    close(case.value("bounce_wheel_rate"), 1e-3 * (up.rig - dn.rig) / dz, rel=1e-5, floor=1e-5,
          what="bounce_wheel_rate [N/mm]")
    v = case.cp_velocity(0.0)
    rc = 1e3 * v[1] * case.ref.cp[1] / v[2]  # RC_z - CP_z, the height above ground
    close(case.value("roll_centre_height"), rc, rel=1e-5, floor=1e-5, what="roll_centre_height [mm]")
    if case.name in BALL_JOINTS:
        lo, hi = BALL_JOINTS[case.name]
        c_up = _caster_kpi(up.hp[hi] - up.hp[lo], s)
        c_dn = _caster_kpi(dn.hp[hi] - dn.hp[lo], s)
        close(case.value("bump_caster"), (c_up[0] - c_dn[0]) / dz, rel=1e-5, floor=1e-5, what="bump_caster [deg/m]")
        close(case.value("bump_kpi"), (c_up[1] - c_dn[1]) / dz, rel=1e-5, floor=1e-5, what="bump_kpi [deg/m]")


def test_second_derivatives_of_the_path(case):
    """Roll-centre migration d (RC height above ground) / d z_wc and the bump caster of a
    screw axis: the same +/-0.1 mm central difference kcsusp takes, of the roll centre
    (from CP velocities by differences at +/-0.1 mm about each point) and of the screw axis
    of the rig-held poses at +/-0.1 mm (each from its own re-solves). Differences of
    differences: relative tolerance 1e-3 (round-off of ~1e-9 in each rate over 0.2 mm)."""
    h = H_TRAVEL
    rcs = []
    for t in (-h, h):
        v = case.cp_velocity(t)
        rcs.append(1e3 * v[1] * case.travel(t).cp[1] / v[2])
    close(case.value("roll_centre_migration"), (rcs[1] - rcs[0]) / (2 * h * 1e3), rel=1e-3, floor=1e-4,
          what="roll_centre_migration [mm/mm]")
    if case.name not in BALL_JOINTS:
        c = [_caster_kpi(case.screw(base=case.travel(t).rig)[1], case.s)[0] for t in (-h, h)]
        close(case.value("bump_caster"), (c[1] - c[0]) / (2 * h), rel=1e-3, floor=1e-3, what="bump_caster [deg/m]")


# ----------------------------------------------------------------------------- compliance

def test_compliance_metrics_from_load_steps(case):
    """Free corner under the reference rig force as a dead load at WC, +/-1 N (0.2 N*m)
    steps: lateral force compliance [mm/kN] / steer / camber [deg/kN] per +1 kN Fy at CP;
    braking compliance and steer per Fx = -1 kN at CP; traction compliance and steer per
    Fx = +1 kN at WC; aligning-torque steer and camber per +100 N*m Mz; "steer" is the
    change of toe. Wheel rate 1/C_zz = d Fz / d z_wc for a vertical force at WC [N/mm],
    vertical compliance its inverse, ride rate in series with the file's tyre rate.
    Relative tolerance 1e-5 (the O(h^2) error of the 1 N steps is below 1e-7, measured
    over 1..100 N steps)."""
    d, t, c = case.load_rate("fy", H_FORCE)
    close(case.value("lateral_force_compliance"), d[1] * 1e6, rel=1e-5, floor=1e-6, what="lateral_force_compliance")
    close(case.value("lateral_force_steer"), t * 1e3, rel=1e-5, floor=1e-6, what="lateral_force_steer")
    close(case.value("lateral_force_camber"), c * 1e3, rel=1e-5, floor=1e-6, what="lateral_force_camber")
    d, t, c = case.load_rate("fx", H_FORCE)  # braking = -Fx
    close(case.value("braking_compliance"), -d[0] * 1e6, rel=1e-5, floor=1e-6, what="braking_compliance")
    close(case.value("braking_steer"), -t * 1e3, rel=1e-5, floor=1e-6, what="braking_steer")
    d, t, c = case.load_rate("traction", H_FORCE)
    close(case.value("traction_compliance"), d[0] * 1e6, rel=1e-5, floor=1e-6, what="traction_compliance")
    close(case.value("traction_steer"), t * 1e3, rel=1e-5, floor=1e-6, what="traction_steer")
    d, t, c = case.load_rate("mz", H_MOMENT)
    close(case.value("aligning_torque_steer"), t * 100, rel=1e-5, floor=1e-6, what="aligning_torque_steer")
    close(case.value("aligning_torque_camber"), c * 100, rel=1e-5, floor=1e-6, what="aligning_torque_camber")
    hi, lo = case.free(base=case.F + H_FORCE), case.free(base=case.F - H_FORCE)
    czz = (hi.wc[2] - lo.wc[2]) / (2 * H_FORCE)
    close(case.value("wheel_rate"), 1e-3 / czz, rel=1e-5, floor=0, what="wheel_rate [N/mm]")
    close(case.value("vertical_compliance"), czz * 1e6, rel=1e-5, floor=0, what="vertical_compliance [mm/kN]")
    # with only the WC height held: the same number as the bounce test's rate
    close(case.value("wheel_rate"), case.value("bounce_wheel_rate"), rel=1e-9, floor=0, what="1/C_zz vs bounce")
    kw, kt = 1e-3 / czz, case.file["wheel"]["tyre_rate"]
    close(case.value("ride_rate"), kw * kt / (kw + kt), rel=1e-5, floor=0, what="ride_rate [N/mm]")


def _anti(case, vehicle, manoeuvre):
    """-100 dz_f / dz_w from load steps, per the conventions' reading (ISO axes)."""
    L, h = vehicle["wheelbase"], vehicle["cg_height"]
    front = vehicle["axle"] == "front"
    transfer = h / (2 * L) * (1.0 if front == (manoeuvre == "braking") else -1.0)
    dz_w = case.load_rate("fz", H_FORCE)[0][2] * transfer  # vertical force at CP
    if manoeuvre == "braking":
        dz_f = case.load_rate("fx", H_FORCE)[0][2] * (-vehicle["brake_fraction"] / 2)
    else:
        key = "traction" if vehicle["drive"] == "chassis" else "fx"  # at WC / at CP
        dz_f = case.load_rate(key, H_FORCE)[0][2] * (vehicle["drive_fraction"] / 2)
    return -100.0 * dz_f / dz_w


ANTI_NAMES = {("front", "braking"): "anti_dive", ("rear", "braking"): "anti_lift",
              ("front", "acceleration"): "anti_lift", ("rear", "acceleration"): "anti_squat"}


def test_anti_dive_lift_squat(case):
    """Anti-dive / anti-lift / anti-squat [%] = -100 dz_f / dz_w: weight transfer +h/(2L)
    on the front wheels under braking (-h/(2L) on the rear; the opposite under
    acceleration) as Fz at CP; braking Fx = -beta/2 at CP; drive Fx = +delta/2 at WC
    (chassis-reacted) or at CP (hub drive). The file's [vehicle] block, and the same with
    the other drive reaction, on the front and the rear models. Tolerance 1e-5 relative."""
    for drive in ("chassis", "hub"):
        vehicle = dict(case.vehicle, drive=drive)
        got = {m.name + ":" + m.convention.split("under ")[1].split(" ")[0]: m
               for m in rig.anti_metrics(case.susp, rig.compliance_metrics(case.susp, mode=case.mode,
                                                                           ref=case.ref_eq)[1],
                                         case.ref_eq, vehicle, mode=case.mode)}
        for manoeuvre in ("braking", "acceleration"):
            name = ANTI_NAMES[(vehicle["axle"], manoeuvre)]
            m = got[f"{name}:{manoeuvre}"]
            close(m.value, _anti(case, vehicle, manoeuvre), rel=1e-5, floor=1e-6, what=f"{name} ({manoeuvre}, {drive})")
            if drive == case.vehicle["drive"]:
                assert case.reported[name].value == m.value


def test_load_point_option_moving_and_hub_fixed(case):
    """By default a CP load acts at the contact point of the current pose; with
    ``load_point = "fixed"`` at the knuckle-fixed point that was CP at design. Checked two
    ways: the applied wrench's point (the design CP carried by the knuckle's solved
    placement; the current CP) and the response: a fixed-point Fy equals Fy at the moving
    CP plus the moment (P_fixed - CP) x Fy, from +/-1 N and +/-0.2 N*m steps."""
    if case.mode != "compliant":
        pytest.skip("the point matters where the knuckle has left its design pose: compliant mode")
    kin0 = case.susp.kinematics(case.susp.neutral())
    j = case.susp.corners[0].wheel.joint
    R0 = kin0.oMi[j].rotation
    cp0 = cp_of(case.design_wc, case.design_a, case.radius)
    ref = case.ref
    carried = ref.wc + ref.R @ R0.T @ (cp0 - case.design_wc)
    eq = solve(case.susp, load=WheelLoad.from_engineering(wc_fz=case.F, fy=500.0, load_point="fixed"))
    pose = Pose(eq, case.radius, case.s)
    carried_here = pose.wc + pose.R @ R0.T @ (cp0 - case.design_wc)
    assert np.abs(eq.applied_wrench()[2] - carried_here).max() < 1e-12
    eq = solve(case.susp, load=WheelLoad.from_engineering(wc_fz=case.F, fy=500.0))
    assert np.abs(eq.applied_wrench()[2] - Pose(eq, case.radius, case.s).cp).max() < 1e-12
    # response to a fixed-point Fy at the reference state
    hi = case.free(fy=H_FORCE, load_point="fixed")
    lo = case.free(fy=-H_FORCE, load_point="fixed")
    d_fixed = (hi.wc - lo.wc) / (2 * H_FORCE)
    arm = carried - ref.cp
    moment = np.cross(arm, [0.0, 1.0, 0.0])  # per N of Fy
    d = case.load_rate("fy", H_FORCE)[0]
    for i, key in enumerate(("mx", "my", "mz")):
        d = d + moment[i] * case.load_rate(key, H_MOMENT)[0]
    # the two load points differ by 1e-5 (double wishbone) to 1e-2 (five-link) of the
    # response here; the superposition matches the fixed point's to 1e-3 of that difference
    effect = np.abs(d_fixed - case.load_rate("fy", H_FORCE)[0]).max()
    assert effect > 1e-6 * np.abs(d_fixed).max()
    assert np.abs(d_fixed - d).max() < 1e-3 * effect, (d_fixed, d)


# ----------------------------------------------------------------------------- left and right

#: metrics that change sign on the mirrored (right) wheel: a +Fy or +Mz load on the right
#: wheel is the mirror of -Fy / -Mz on the left one; a mirrored screw has the opposite hand
MIRROR_ODD = {"lateral_force_steer", "lateral_force_camber", "aligning_torque_steer", "aligning_torque_camber",
              "steer_axis_pitch", "screw_pitch", "rack_force_per_lateral_force"}


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("mode", ("kinematic", "compliant"))
def test_right_wheel_is_the_mirrored_left_one(cases, name, mode):
    """Every metric of the right wheel (the mirror y -> -y) equals the left wheel's, with
    the sign of those whose load or hand mirrors; the roll centre height of the right
    wheel (RC_z = CP_z + v_y CP_y / v_z) is the same as the mirrored left's."""
    left, right = cases(name, "left", mode), cases(name, "right", mode)
    assert np.abs(right.ref.wc - left.ref.wc * [1, -1, 1]).max() < 1e-12
    for key, m in left.reported.items():
        r = right.reported[key].value
        expected = -m.value if key in MIRROR_ODD else m.value
        if key == "rack_force_per_lateral_force":
            continue  # the rack's +travel direction is +y on both sides: not a mirror quantity
        if math.isfinite(m.value):
            close(r, expected, rel=1e-8, floor=1e-9, what=f"{key} right vs left")
        else:
            assert not math.isfinite(r), key
    v = right.cp_velocity(0.0)
    rc_z = right.ref.cp[2] + v[1] * right.ref.cp[1] / v[2]
    vl = left.cp_velocity(0.0)
    close(rc_z, left.ref.cp[2] + vl[1] * left.ref.cp[1] / vl[2], rel=1e-8, floor=1e-12, what="RC_z [m]")


# ----------------------------------------------------------------------------- the bounce table and the report

def test_bounce_rows_away_from_design(cases):
    """Rows of the bounce table at +/-20 mm (right five-link, compliant and kinematic):
    toe, camber, CP, track change s (CP_y - CP_y,design) (+ outward), wheelbase change
    WC_x - WC_x,design (+ forward), and the row's local rates against +/-0.1 mm re-solves."""
    for mode in ("kinematic", "compliant"):
        case = cases("five_link_rear", "right", mode)
        cp0 = cp_of(case.design_wc, case.design_a, case.radius)
        tr = rig.bounce(case.susp, travels_mm=(-20.0, 0.0, 20.0))
        for row in tr.rows:
            t = row["wheel_travel_mm"] * 1e-3
            pose = case.travel(t)
            close(row["toe_deg"], pose.toe, rel=0, floor=1e-9, what="toe_deg")
            close(row["camber_deg"], pose.camber, rel=0, floor=1e-9, what="camber_deg")
            close(row["track_change_mm"], 1e3 * case.s * (pose.cp[1] - cp0[1]), rel=0, floor=1e-8,
                  what="track_change_mm")
            close(row["wheelbase_change_mm"], 1e3 * (pose.wc[0] - case.design_wc[0]), rel=0, floor=1e-8,
                  what="wheelbase_change_mm")
            close(row["wc_dz_mm"], row["wheel_travel_mm"], rel=0, floor=1e-8, what="wc_dz_mm")
            up, dn = case.travel(t + H_TRAVEL), case.travel(t - H_TRAVEL)
            dz = up.wc[2] - dn.wc[2]
            close(row["bump_steer_deg_per_m"], (up.toe - dn.toe) / dz, rel=1e-5, floor=1e-5, what="row bump steer")
            close(row["camber_gain_deg_per_m"], (up.camber - dn.camber) / dz, rel=1e-5, floor=1e-5,
                  what="row camber gain")
            close(row["track_change_rate_mm_per_m"], 1e3 * case.s * (up.cp[1] - dn.cp[1]) / dz, rel=1e-5,
                  floor=1e-5, what="row track change rate")
            close(row["wheel_rate_N_per_mm"], 1e-3 * (up.rig - dn.rig) / dz, rel=1e-5, floor=1e-5,
                  what="row wheel rate")
            v = (up.cp - dn.cp) / dz
            close(row["roll_centre_height_mm"], 1e3 * v[1] * pose.cp[1] / v[2], rel=1e-5, floor=1e-5,
                  what="row roll centre height")


def test_kc_report_metrics_csv_carries_the_same_numbers(files, cases, tmp_path):
    """``kcsusp kc`` on a right-side file ([model] side = "right"): metrics.csv holds, in
    both modes, the numbers checked above against independent re-solves."""
    import pandas as pd

    from kcsusp.kc import run_kc

    res = run_kc([files["dw_front_right"]], tmp_path / "report", tests=("bounce",), quiet=True, plots=False)
    df = pd.read_csv(tmp_path / "report" / "metrics.csv")
    col = f"value:{res[0].model}"
    for mode in ("kinematic", "compliant"):
        case = cases("dw_front", "right", mode)
        rows = df[(df["mode"] == mode) & (df["corner"].isna())].set_index("metric")
        checked = 0
        for key, m in case.reported.items():
            if key in rows.index and math.isfinite(m.value):
                close(float(rows.loc[key, col]), m.value, rel=1e-12, floor=1e-12, what=f"metrics.csv {key} {mode}")
                checked += 1
        assert checked >= 30


# ----------------------------------------------------------------------------- the axle (two corners)

class AxleCase:
    """An axle (left + right corners of one file, one rack) at its reference state."""

    def __init__(self, name, path, mode):
        import tomllib

        from kcsusp.axle import load_axle

        self.file = tomllib.loads(path.read_text())
        self.radius = self.file["wheel"]["radius"] * 1e-3
        self.axle = load_axle(path, mode=mode)
        self.mode = mode
        self.ref = rig.reference_state(self.axle)
        self.F = {c: self.ref.corner(c).rig_force for c in ("left", "right")}
        w = self.file["wheel"]
        t, c = math.radians(w["toe"]), math.radians(w["camber"])
        wc0 = np.array(self.file["hardpoints"]["wheel_centre"]) * 1e-3
        a0 = np.array([math.cos(c) * math.sin(t), math.cos(c) * math.cos(t), -math.sin(c)])
        self.track = 2 * cp_of(wc0, a0, self.radius)[1]  # design track, CP to CP [m]

    def state(self, eq):
        assert eq.converged, eq.message
        out = {}
        for side, s in SIDE.items():
            v = eq.corner(side)
            a, wc = v.spin_axis, v.wheel_centre
            out[side] = dict(wc=wc, cp=cp_of(wc, a, self.radius), toe=toe_of(a, s), camber=camber_of(a),
                             rig=v.rig_force)
        return out

    def held(self, zl, zr, **kw):
        return self.state(solve(self.axle, wheel_travel={"left": zl, "right": zr}, warm_start=self.ref, **kw))

    def free(self, fl, fr):
        """Both corners free under their reference rig forces as dead loads at WC plus the
        forces ``fl``, ``fr`` (dicts of WheelLoad keys) at the contact points."""
        loads = {c: WheelLoad.from_engineering(wc_fz=self.F[c], **f) for c, f in (("left", fl), ("right", fr))}
        return self.state(solve(self.axle, load=loads))


@pytest.fixture(scope="module")
def axles(files):
    store = {}

    def get(name, mode):
        if (name, mode) not in store:
            store[(name, mode)] = AxleCase(name, files[name], mode)
        return store[(name, mode)]
    return get


@pytest.mark.parametrize("name", ("dw_front", "five_link_rear"))
@pytest.mark.parametrize("mode", ("kinematic", "compliant"))
def test_axle_roll_and_two_corner_compliance(axles, cases, name, mode):
    """Roll (positive: a right-hand turn's, left wheel in bump relative to the body) at
    constant total vertical load: roll stiffness, each wheel's roll steer (toe) and roll
    camber, camber to the ground (+1 deg/deg left, -1 right), the axle's roll steer (mean
    rotation about +z, + out of the turn); parallel / opposed lateral and braking
    compliance and steer of the left wheel and the axle lateral force steer (+ out of the
    turn), from +/-0.1 mm and +/-1 N re-solves of the axle. Relative tolerance 1e-5."""
    ax = axles(name, mode)
    t = ax.track
    h = H_TRAVEL
    # roll: travel +/- (t/2) phi, heave so that the total rig force stays: linear in phi, h
    ph = h / (0.5 * t)  # rad of roll for 0.1 mm at the wheel
    r_hi, r_lo = ax.held(0.5 * t * ph, -0.5 * t * ph), ax.held(-0.5 * t * ph, 0.5 * t * ph)
    z_hi, z_lo = ax.held(h, h), ax.held(-h, -h)

    def d(hi, lo, side, key, step):
        return (hi[side][key] - lo[side][key]) / (2 * step)

    tot = lambda st: st["left"]["rig"] + st["right"]["rig"]  # noqa: E731
    heave = -((tot(r_hi) - tot(r_lo)) / (2 * ph)) / ((tot(z_hi) - tot(z_lo)) / (2 * h))  # [m per rad]

    def rate(side, key):  # per rad of roll, heave included
        return d(r_hi, r_lo, side, key, ph) + heave * d(z_hi, z_lo, side, key, h)

    per_deg = math.pi / 180
    got = {m.name: m.value for m in rig.roll_metrics(ax.axle, mode=mode, ref=ax.ref,
                                                        vehicle={"axle": ax.file["vehicle"]["axle"]})}
    roll_moment = 0.5 * t * (rate("left", "rig") - rate("right", "rig"))
    close(got["roll_stiffness"], roll_moment * per_deg, rel=1e-5, floor=0, what="roll_stiffness [N*m/deg]")
    for side, ground in (("left", 1.0), ("right", -1.0)):
        close(got[f"roll_steer_{side}"], rate(side, "toe") * per_deg, rel=1e-5, floor=1e-7, what=f"roll_steer_{side}")
        close(got[f"roll_camber_{side}"], rate(side, "camber") * per_deg, rel=1e-5, floor=1e-7,
              what=f"roll_camber_{side}")
        close(got[f"roll_camber_ground_{side}"], rate(side, "camber") * per_deg + ground, rel=1e-5, floor=1e-7,
              what=f"roll_camber_ground_{side}")
    # rotation about +z: left wheel -toe, right wheel +toe; + out of a right-hand turn = +z
    close(got["roll_steer"], 0.5 * (-rate("left", "toe") + rate("right", "toe")) * per_deg, rel=1e-5, floor=1e-7,
          what="roll_steer")
    # two-corner loads from the reference state, both wheels free
    comp = {m.name: m.value for m in rig.axle_compliance_metrics(ax.axle, mode=mode, ref=ax.ref,
                                                                    vehicle={"axle": ax.file["vehicle"]["axle"]})[0]}
    H = H_FORCE
    for kind, key, sign_r in (("parallel_lateral", "fy", 1), ("opposed_lateral", "fy", -1),
                              ("parallel_braking", "fx", 1), ("opposed_braking", "fx", -1)):
        unit_force = 1.0 if key == "fy" else -1.0  # braking: Fx = -1 kN at the contact point
        hi = ax.free({key: unit_force * H}, {key: sign_r * unit_force * H})
        lo = ax.free({key: -unit_force * H}, {key: -sign_r * unit_force * H})
        i = 1 if key == "fy" else 0
        close(comp[f"{kind}_compliance"], 1e6 * (hi["left"]["wc"][i] - lo["left"]["wc"][i]) / (2 * H), rel=1e-5,
              floor=1e-6, what=f"{kind}_compliance [mm/kN]")
        close(comp[f"{kind}_steer"], 1e3 * d(hi, lo, "left", "toe", H), rel=1e-5, floor=1e-6,
              what=f"{kind}_steer [deg/kN]")
        if kind == "parallel_lateral":
            # +Fy on both wheels: a left-hand turn; out of the turn is about -z
            about_z = 0.5 * (-d(hi, lo, "left", "toe", H) + d(hi, lo, "right", "toe", H))
            close(comp["axle_lateral_force_steer"], -1e3 * about_z, rel=1e-5, floor=1e-6,
                  what="axle_lateral_force_steer [deg/kN]")
    # the force-based roll centre as defined: -sum(y_i dFz_i) / (2 dFy), rigs holding both
    # wheel centres, +/-1 N of Fy at both contact points (y_i: the contact points')
    hi = ax.held(0.0, 0.0, load={c: WheelLoad.from_engineering(fy=H) for c in ("left", "right")})
    lo = ax.held(0.0, 0.0, load={c: WheelLoad.from_engineering(fy=-H) for c in ("left", "right")})
    st = ax.state(ax.ref)
    jack = sum(st[c]["cp"][1] * d(hi, lo, c, "rig", H) for c in ("left", "right"))
    close(got["force_roll_centre_height"], -1e3 * jack / 2, rel=1e-5, floor=1e-6, what="force_roll_centre_height")
    if mode == "kinematic":
        # rigid links, by virtual work: CP_y v_y / v_z,WC with v the velocity of the knuckle-fixed
        # point at CP (the force's work) and v_z,WC the rig's; the kinematic roll centre takes the
        # geometric contact point's velocity instead, v_y CP_y / v_z,CP: the two agree only where
        # CP moves vertically with WC and the knuckle's rotation about the spin axis moves CP
        # along the heading only (no toe, no camber)
        corner = cases(name, "left", mode)
        up, dn = corner.travel(h), corner.travel(-h)
        w, v0 = twist(dn, up, h)
        cp = corner.ref.cp
        v_mat = v0 + np.cross(w, cp)
        v_wc = (up.wc[2] - dn.wc[2]) / (2 * h)
        close(got["force_roll_centre_height"], 1e3 * cp[1] * v_mat[1] / v_wc, rel=1e-5, floor=1e-6,
              what="force_roll_centre_height (virtual work)")
        kin = corner.value("roll_centre_height")
        assert abs(got["force_roll_centre_height"] - kin) > 1e-3 * abs(kin)  # toed, cambered: they differ


@pytest.mark.parametrize("mode", ("kinematic", "compliant"))
def test_ackermann_at_lock(axles, mode):
    """Front axle, rack at each end: steer angles (rotation about +z: left -toe, right
    +toe), the inner wheel the one that steers more into the turn, the Ackermann outer
    angle cot d_out = cot d_in + t / L (design track, wheelbase), the error d_out -
    d_out,Ackermann and the percentage 100 (d_in - d_out) / (d_in - d_out,Ackermann) at the
    larger inner angle."""
    ax = axles("dw_front", mode)
    L = ax.file["vehicle"]["wheelbase"] * 1e-3
    lim = ax.axle.rack.travel_limit
    best = None
    for r in (-lim, lim):
        st = ax.state(solve(ax.axle, rack_travel=r, wheel_travel={"left": 0.0, "right": 0.0}))
        dl, dr = -st["left"]["toe"], st["right"]["toe"]
        d_in, d_out = (dl, dr) if dl + dr >= 0 else (-dr, -dl)
        ideal = math.degrees(math.atan(1.0 / (1.0 / math.tan(math.radians(d_in)) + ax.track / L)))
        if best is None or d_in > best[0]:
            best = (d_in, d_out, ideal)
    d_in, d_out, ideal = best
    vehicle = {"wheelbase": L, "axle": "front"}
    got = {m.name: m.value for m in rig.ackermann_metrics(rig.axle_steer(ax.axle, vehicle, n=3), vehicle, mode=mode)}
    close(got["ackermann_error_at_lock"], d_out - ideal, rel=1e-7, floor=1e-9, what="ackermann_error_at_lock")
    close(got["ackermann_at_lock"], 100 * (d_in - d_out) / (d_in - ideal), rel=1e-7, floor=1e-9,
          what="ackermann_at_lock")
