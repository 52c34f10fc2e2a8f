"""The K&C suite: analytic cases with known answers, the compliance matrix against finite
load steps, sweep gradients against the tangent, axle symmetry, and every metric's sign
against its convention text."""

import math
from pathlib import Path

import numpy as np
import pytest

import kcsusp
from kcsusp import rig
from kcsusp.axle import load_axle
from kcsusp.linearize import Linearization
from kcsusp.solve import solve

from geometries import PARALLELOGRAM, SWING, SWING_PIVOT_Z_MM

MODELS = Path(__file__).resolve().parents[1] / "models"
FIVE = MODELS / "five_link.toml"
# the five-link in its original layout (the shipped one has since moved its spring and toe link)
FIVE_ORIG = Path(__file__).resolve().parent / "data" / "five_link_original_layout.toml"
W = kcsusp.WheelLoad.from_engineering




@pytest.fixture(scope="module")
def five():
    return {m: kcsusp.load_model(FIVE, mode=m) for m in ("kinematic", "compliant")}


def _model(tmp_path, text, name):
    p = tmp_path / f"{name}.toml"
    p.write_text(text)
    return kcsusp.load_model(p, mode="kinematic")


def test_parallelogram_zero_camber_gain(tmp_path):
    """Parallelogram double wishbone: camber gain (exact, from the tangent) is zero and the
    camber curve is flat over the bounce test."""
    susp = _model(tmp_path, PARALLELOGRAM, "parallelogram")
    t = rig.bounce(susp, travels_mm=(-60.0, -30.0, 0.0, 30.0, 60.0))
    m = {x.name: x for x in rig.bounce_metrics(susp, t, mode="kinematic")}
    assert abs(m["camber_gain"].value) < 1e-9
    assert np.max(np.abs(t.column("camber_deg"))) < 1e-9


def test_swing_axle_roll_centre_at_pivot_height(tmp_path):
    """Arm lines meeting at (y = 0, z = h) in front view: the kinematic roll centre is at the
    pivot height h (above ground: h - CP_z)."""
    susp = _model(tmp_path, SWING, "swing")
    t = rig.bounce(susp, travels_mm=(-5.0, 0.0, 5.0))
    r0 = t.rows[1]
    expected = SWING_PIVOT_Z_MM - r0["cp_z_mm"]
    assert r0["roll_centre_height_mm"] == pytest.approx(expected, abs=1e-6)


def test_kinematic_model_has_zero_compliance_in_constrained_directions(five):
    """Kinematic mode: the corner moves only along its one free motion, so the 6x6
    wheel-centre compliance is rank one (every other singular value vanishes). Compliant
    mode: rank five, the one rigid direction being a force along the (rigid) tie rod at
    its outer ball joint, which moves nothing."""
    _, C, _ = rig.compliance_metrics(five["kinematic"], mode="kinematic")
    sv = np.linalg.svd(C, compute_uv=False)
    assert sv[0] > 0 and np.all(sv[1:] < 1e-9 * sv[0])
    _, Cc, eq = rig.compliance_metrics(five["compliant"], mode="compliant")
    sv = np.linalg.svd(Cc, compute_uv=False)
    assert sv[4] > 1e-6 * sv[0] and sv[5] < 1e-12 * sv[0]
    hp = eq.hardpoints()
    e = hp["tierod_outer"] - hp["tierod_inner"]
    e /= np.linalg.norm(e)
    w = np.concatenate([e, np.cross(hp["tierod_outer"] - eq.wheel_centre, e)])  # at WC
    assert np.linalg.norm(Cc @ w) < 1e-12 * sv[0]
    assert np.all(np.linalg.eigvalsh(0.5 * (Cc + Cc.T)) > -1e-12 * sv[0])  # positive semi-definite


@pytest.mark.parametrize("mode", ["kinematic", "compliant"])
def test_compliance_matrix_against_finite_load_steps(five, mode):
    """Each column of C equals the central difference of the wheel-centre motion under a
    +/-1 N (or +/-1 N*m) load step at WC; tolerance 1e-5 of max|C| (the central step's
    error is second order, ~1e-8 relative here)."""
    from kcsusp.loads import load_application_point

    susp = five[mode]
    fz = rig.design_load(susp)
    # a conservative base load (the knuckle-fixed load point), so that the perturbed solves
    # differ from the base only by the step
    eq = solve(susp, load=W(fz=fz, load_point="fixed"))
    lin = Linearization(eq)
    C = lin.compliance_matrix()
    cp, _ = load_application_point(susp, eq.kinematics(), eq.inputs.load)
    wc = eq.wheel_centre
    for k, (f, m) in enumerate([((1.0, 0, 0), (0, 0, 0)), ((0, 1.0, 0), (0, 0, 0)), ((0, 0, 1.0), (0, 0, 0)),
                                ((0, 0, 0), (1.0, 0, 0)), ((0, 0, 0), (0, 1.0, 0)), ((0, 0, 0), (0, 0, 1.0))]):
        f, m = np.array(f, float), np.array(m, float)
        # the same wrench at WC as (f at WC, m): apply f at CP with moment m - (CP - WC) x f
        mc = m - np.cross(cp - wc, f)
        xs = []
        for sgn in (1.0, -1.0):
            load = W(fx=sgn * f[0], fy=sgn * f[1], fz=fz + sgn * f[2], mx=sgn * mc[0], my=sgn * mc[1],
                     mz=sgn * mc[2], load_point="fixed")
            r = solve(susp, load=load, warm_start=eq)
            assert r.converged
            kin = r.kinematics()
            R = kin.oMi[susp.wheel.joint].rotation @ eq.kinematics().oMi[susp.wheel.joint].rotation.T
            import pinocchio as pin

            xs.append(np.concatenate([r.wheel_centre, pin.log3(R)]))
        fd = (xs[0] - xs[1]) / 2.0
        col = C[:, k]
        assert np.max(np.abs(fd - col)) < 1e-5 * np.max(np.abs(C)), (k, fd, col)


def test_bounce_gradients_agree_with_sweep(five):
    """Bump steer and camber gain from the tangent agree with central differences of a
    +/-0.1 mm sweep to 1e-4 relative (CONVENTIONS: +/-10 mm would be up to 1 % off)."""
    for mode, susp in five.items():
        t = rig.bounce(susp, travels_mm=(-0.1, 0.0, 0.1))
        r = t.rows[1]
        for col, rate in (("toe_deg", "bump_steer_deg_per_m"), ("camber_deg", "camber_gain_deg_per_m")):
            fd = rig.sweep_slope(t, col) * 1e3  # per mm -> per m
            assert fd == pytest.approx(r[rate], rel=1e-4, abs=1e-6), (mode, col)
        fd_rate = rig.sweep_slope(t, "rig_force_N")  # N/mm
        assert fd_rate == pytest.approx(r["wheel_rate_N_per_mm"], rel=1e-4)


@pytest.mark.parametrize("mode", ["kinematic", "compliant"])
def test_load_sweep_gradients_agree_with_compliance(mode):
    """Lateral, braking, traction and aligning sweeps: the slope at zero of toe, camber
    and WC displacement agrees with the compliance-matrix metric (10 N / 1 N*m steps,
    1e-4 relative; braking 1e-3, its slope taken at 10 N). On the five-link in its original
    layout, whose braking curvature the 1e-3 was sized for."""
    susp = kcsusp.load_model(FIVE_ORIG, mode=mode)
    ms = {m.name: m.value for m in rig.compliance_metrics(susp, mode=mode)[0]}
    lat = rig.lateral(susp, values=(-10.0, 0.0, 10.0))
    assert rig.sweep_slope(lat, "toe_deg") * 1e3 == pytest.approx(ms["lateral_force_steer"], rel=1e-4, abs=1e-9)
    assert rig.sweep_slope(lat, "camber_deg") * 1e3 == pytest.approx(ms["lateral_force_camber"], rel=1e-4, abs=1e-9)
    assert rig.sweep_slope(lat, "wc_dy_mm") * 1e3 == pytest.approx(ms["lateral_force_compliance"], rel=1e-4)
    br = rig.braking(susp, values=(0.0, 10.0, 20.0))
    assert rig.sweep_slope(br, "toe_deg", x0=10.0) * 1e3 == pytest.approx(ms["braking_steer"], rel=1e-3, abs=1e-9)
    assert rig.sweep_slope(br, "wc_dx_mm", x0=10.0) * 1e3 == pytest.approx(ms["braking_compliance"], rel=1e-3)
    tr = rig.traction(susp, values=(-10.0, 0.0, 10.0))
    assert rig.sweep_slope(tr, "wc_dx_mm") * 1e3 == pytest.approx(ms["traction_compliance"], rel=1e-4)
    al = rig.aligning(susp, values=(-1.0, 0.0, 1.0))
    assert rig.sweep_slope(al, "toe_deg") * 100 == pytest.approx(ms["aligning_torque_steer"], rel=1e-4, abs=1e-9)


def test_symmetric_axle_mirrored_curves():
    """Roll and axle steer on the symmetric five-link axle: the left curve at +x equals the
    right curve at -x (toe and camber), to 1e-9 deg."""
    axle = load_axle(FIVE, mode="compliant")
    t = rig.roll(axle, angles_deg=(-2.0, 0.0, 2.0))
    lt, rt = t.column("left_toe_deg"), t.column("right_toe_deg")
    lc, rc = t.column("left_camber_deg"), t.column("right_camber_deg")
    np.testing.assert_allclose(lt, rt[::-1], atol=1e-9)
    np.testing.assert_allclose(lc, rc[::-1], atol=1e-9)
    total = t.column("total_vertical_load_N")
    np.testing.assert_allclose(total, total[1], rtol=1e-6)  # constant total vertical load
    s = rig.axle_steer(axle, {"wheelbase": 2.8}, n=5)
    ls, rs = s.column("left_steer_deg"), s.column("right_steer_deg")
    np.testing.assert_allclose(ls, -rs[::-1], atol=1e-9)


def test_force_roll_centre_equals_kinematic_in_kinematic_mode():
    """For rigid links the jacking-force roll centre (from the KKT multipliers of the rig)
    equals the kinematic roll centre (from the contact-point velocity): two routes, one
    number, to 1e-6 mm."""
    axle = load_axle(FIVE, mode="kinematic")
    corner = kcsusp.load_model(FIVE, mode="kinematic")
    fr = {m.name: m.value for m in rig.roll_metrics(axle, rig.roll(axle, angles_deg=(-1.0, 0.0, 1.0)),
                                                    mode="kinematic")}
    b = rig.bounce(corner, travels_mm=(0.0,))
    assert fr["force_roll_centre_height"] == pytest.approx(b.rows[0]["roll_centre_height_mm"], abs=1e-6)


def test_roll_stiffness_adds_the_anti_roll_bar(tmp_path):
    """Kinematic axle: the roll stiffness is the springs' (k_w t^2 / 2) plus the bar's, and
    removing the bar removes exactly the bar's share (within 1 %: the sweep's central
    difference over +/-1 deg)."""
    text = FIVE.read_text()
    no_bar = text.split("# axle tests")[0] + "\n[vehicle]\naxle = \"rear\"\n"
    p = tmp_path / "nobar.toml"
    p.write_text(no_bar)
    with_bar = load_axle(FIVE, mode="kinematic")
    without = load_axle(p, mode="kinematic")
    k_with = rig.roll_metrics(with_bar, rig.roll(with_bar, angles_deg=(-1.0, 0.0, 1.0)), mode="k")[0].value
    k_without = rig.roll_metrics(without, rig.roll(without, angles_deg=(-1.0, 0.0, 1.0)), mode="k")[0].value
    corner = kcsusp.load_model(FIVE, mode="kinematic")
    kw = rig.bounce(corner, travels_mm=(0.0,)).rows[0]["wheel_rate_N_per_mm"] * 1e3
    t = 2 * rig._design_cp(corner, corner.corners[0])[1]
    springs_only = kw * t * t / 2 * math.pi / 180  # N*m/deg
    assert k_without == pytest.approx(springs_only, rel=1e-2)
    assert k_with > k_without * 1.05


def test_every_metric_sign_matches_its_convention(five):
    """Each metric states a sign in words, and the sign of a finite step agrees with it:
    e.g. bump steer < 0 here means toe-out in bump, so toe at +1 mm is below toe at 0."""
    susp = five["compliant"]
    tests, metrics, _, _ = rig.run_suite(susp, tests=("bounce",), vehicle={})
    for m in metrics:
        assert m.unit and m.convention, m.name
        if m.unit not in ("-", "%"):
            assert "+" in m.convention or "per" in m.convention or "/" in m.convention, m.name
    by = {m.name: m.value for m in metrics}
    b = rig.bounce(susp, travels_mm=(-0.01, 0.0, 0.01))  # central: the camber curve peaks near 0
    dtoe = b.rows[2]["toe_deg"] - b.rows[0]["toe_deg"]
    dcam = b.rows[2]["camber_deg"] - b.rows[0]["camber_deg"]
    assert math.copysign(1, dtoe) == math.copysign(1, by["bump_steer"])
    assert math.copysign(1, dcam) == math.copysign(1, by["camber_gain"])
    ms = {m.name: m.value for m in rig.compliance_metrics(susp, mode="compliant")[0]}
    lat = rig.lateral(susp, values=(0.0, 1000.0))
    assert math.copysign(1, lat.rows[1]["toe_deg"] - lat.rows[0]["toe_deg"]) == math.copysign(1, ms["lateral_force_steer"])
    assert ms["wheel_rate"] > 0 and ms["ride_rate"] < ms["wheel_rate"]


def test_two_models_overlay_and_delta(tmp_path):
    """Two models: plots overlay both, the metrics table has a delta column equal to the
    difference of the two value columns, and the HTML report embeds the plots."""
    import pandas as pd

    from kcsusp.kc import run_kc

    out = tmp_path / "r"
    run_kc([MODELS / "five_link.toml", MODELS / "four_link.toml"], out, tests=("bounce", "lateral"), quiet=True)
    df = pd.read_csv(out / "metrics.csv")
    a, b = "value:five_link_example", "value:four_link_example"
    assert {a, b, "delta:four_link_example"} <= set(df.columns)
    np.testing.assert_allclose(df["delta:four_link_example"], df[b] - df[a], equal_nan=True)
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 3 and "four_link_example" in html
    bounce = pd.read_csv(out / "tables" / "bounce_compliant.csv")
    assert set(bounce["model"]) == {"five_link_example", "four_link_example"}


def test_axle_parallel_and_opposed_sweeps_agree_with_the_12x12_compliance():
    """Axle load sweeps: the slope at zero of the left toe and WC displacement under parallel
    and opposed lateral forces equals the 12x12-compliance metrics (10 N steps, 1e-4)."""
    axle = load_axle(FIVE, mode="compliant")
    ms = {m.name: m.value for m in rig.axle_compliance_metrics(axle, mode="compliant")[0]}
    t = rig.axle_load_sweep(axle, "lateral", values=(-10.0, 0.0, 10.0))
    for arrangement in ("parallel", "opposed"):
        rows = [r for r in t.rows if r["arrangement"] == arrangement]
        assert all(r["converged"] for r in rows)
        dy = (rows[2]["left_wc_dy_mm"] - rows[0]["left_wc_dy_mm"]) / 20.0 * 1e3
        dtoe = (rows[2]["left_toe_deg"] - rows[0]["left_toe_deg"]) / 20.0 * 1e3
        assert dy == pytest.approx(ms[f"{arrangement}_lateral_compliance"], rel=1e-4)
        assert dtoe == pytest.approx(ms[f"{arrangement}_lateral_steer"], rel=1e-4)
    # symmetric axle: opposed forces give mirrored wheels, parallel ones do not
    opp = [r for r in t.rows if r["arrangement"] == "opposed"][2]
    assert opp["left_toe_deg"] == pytest.approx(opp["right_toe_deg"], abs=1e-9)


@pytest.mark.parametrize("mode", ["kinematic", "compliant"])
def test_rack_response_against_rack_steps(five, mode):
    """Linearization.rack_response (d state / d rack travel, rig holding the wheel centre)
    gives the toe rate that +/-0.01 mm rack steps give (central difference, 1e-5 relative)."""
    susp = five[mode]
    eq = solve(susp, wheel_travel=0.0)
    lin = Linearization(eq, hold_wheel_centre=True)
    dv = lin.rack_response()
    rate = lin.toe_gradient() @ (lin.E[3:] @ dv)  # rad per m of rack
    h = 1e-5
    a = solve(susp, wheel_travel=0.0, rack_travel=h, warm_start=eq)
    b = solve(susp, wheel_travel=0.0, rack_travel=-h, warm_start=eq)
    assert (a.toe - b.toe) / (2 * h) == pytest.approx(rate, rel=1e-5)
    assert abs(rate) > 1.0  # the rack steers the wheel: several rad per m
