"""The K&C suite against CONVENTIONS.md: one reference state per mode (every curve of a mode
passes through it at zero added load, the compliance matrix is taken there), exact rates
against +/-0.1 mm central differences, the ball-joint steer axis beside the screw axis,
round-off stored as zero, and the axle-aware tests (roll metrics from the linearisation,
understeer / oversteer words, Ackermann error, rear axles without steer tests, scaled and
settable ranges, folds named with their limit load)."""

import math
from pathlib import Path

import numpy as np
import pytest

import kcsusp
from kcsusp import rig
from kcsusp.axle import load_axle
from kcsusp.errors import InputError
from kcsusp.linearize import Linearization
from kcsusp.solve import solve

MODELS = Path(__file__).resolve().parents[1] / "models"
FIVE = MODELS / "five_link.toml"
DW = MODELS / "double_wishbone.toml"
SOFT = Path(__file__).resolve().parent / "data" / "solver" / "five_link_soft.toml"
MODES = ("kinematic", "compliant")
H_MM = 0.1  # the CONVENTIONS check step


@pytest.fixture(scope="module")
def five():
    return {m: kcsusp.load_model(FIVE, mode=m) for m in MODES}


@pytest.fixture(scope="module")
def dw():
    return {m: kcsusp.load_model(DW, mode=m) for m in MODES}


@pytest.fixture(scope="module")
def refs(five):
    return {m: rig.reference_state(five[m]) for m in MODES}


# ------------------------------------------------------------------ one reference state

@pytest.mark.parametrize("mode", MODES)
def test_bounce_steer_and_force_curves_of_one_mode_meet_at_the_reference_pose(five, refs, mode):
    """Bounce at 0 mm, steer at rack 0 and the lateral, braking, traction and aligning
    sweeps at zero added load are one pose: toe, camber and the wheel centre agree to
    1e-9 deg / 1e-9 mm (solver tolerance 1e-10 of the force scale), and the force tests
    carry the reference rig force as their vertical load (at the wheel centre)."""
    susp, ref = five[mode], refs[mode]
    f0 = rig.reference_force(ref)
    rows = {"bounce": rig.bounce(susp, travels_mm=(-5.0, 0.0, 5.0)).rows[1],
            "steer": rig.steer(susp, n=3).rows[1],
            "lateral": rig.lateral(susp, values=(-500.0, 0.0, 500.0), ref=ref).rows[1],
            "braking": rig.braking(susp, values=(0.0, 500.0), ref=ref).rows[0],
            "traction": rig.traction(susp, values=(0.0, 500.0), ref=ref).rows[0],
            "aligning": rig.aligning(susp, values=(-50.0, 0.0, 50.0), ref=ref).rows[1]}
    base = rows["bounce"]
    assert base["rig_force_N"] == pytest.approx(f0, rel=1e-12)
    for name, r in rows.items():
        assert r["converged"], (name, r["message"])
        for col, tol in (("toe_deg", 1e-9), ("camber_deg", 1e-9), ("wc_x_mm", 1e-9), ("wc_y_mm", 1e-9),
                         ("wc_z_mm", 1e-9)):
            assert abs(r[col] - base[col]) < tol, (name, col, r[col], base[col])
        if name in ("lateral", "braking", "traction", "aligning"):
            assert r["fz_N"] == pytest.approx(f0, rel=1e-12)  # the dead load
            assert abs(r["wc_dz_mm"]) < 1e-9


def test_compliant_reference_differs_from_the_old_free_design_load_start(five, refs):
    """The compliant model under the kinematic design load at the contact point sits a few
    mm away from the design height (the bushings take part of the load): that state is not
    the reference, and the force tests no longer start there."""
    susp = five["compliant"]
    free = solve(susp, load=kcsusp.WheelLoad.from_engineering(fz=rig.design_load(susp)))
    assert abs(free.wheel_centre[2] - refs["compliant"].wheel_centre[2]) > 1e-3  # > 1 mm apart
    lat0 = rig.lateral(susp, values=(0.0,), ref=refs["compliant"]).rows[0]
    assert abs(lat0["wc_dz_mm"]) < 1e-9


@pytest.mark.parametrize("mode", MODES)
def test_compliance_matrix_at_the_reference_is_the_free_corner_under_the_dead_load(five, refs, mode):
    """The compliance matrix of the rig-held reference state with the rig released (its
    force kept in the tangent as a dead load) equals the one of the free corner solved
    under that dead load at the wheel centre: same pose, same matrix (1e-9 of max|C|)."""
    susp, ref = five[mode], refs[mode]
    C_ref = Linearization(ref).compliance_matrix()
    free = solve(susp, load=rig.dead_load(ref))
    assert free.converged
    np.testing.assert_allclose(free.wheel_centre, ref.wheel_centre, atol=1e-12)
    C_free = Linearization(free).compliance_matrix()
    assert np.max(np.abs(C_free - C_ref)) < 1e-9 * np.max(np.abs(C_ref))
    _, C, eq = rig.compliance_metrics(susp, mode=mode, ref=ref)
    assert eq is ref and np.array_equal(C, C_ref)


def test_compliance_at_another_load_says_so(five):
    """run_kc(load=...) / --load: the compliance metrics at the free equilibrium under the
    given total load; the notes name it, and the wheel rate there matches the slope of the
    free corner's vertical load (+/-1 N, 1e-5 relative)."""
    from kcsusp.kc import compliance_load

    susp = five["compliant"]
    load = compliance_load("fz=3500")
    ms, C, eq = rig.compliance_metrics(susp, mode="compliant", load=load)
    assert all("Fz=3500 N" in m.note and "free equilibrium" in m.note for m in ms)
    zs = [solve(susp, load=kcsusp.WheelLoad.from_engineering(fz=3500.0 + d), warm_start=eq).wheel_centre[2]
          for d in (-1.0, 1.0)]
    wheel_rate = 2.0 / (zs[1] - zs[0]) * 1e-3  # N/mm
    # a vertical load at the (moving) contact point, not at WC: compare with d z / d Fz of C at CP
    cp, wc = eq.contact_point, eq.wheel_centre
    x = C @ np.concatenate([[0, 0, 1.0], np.cross(cp - wc, [0, 0, 1.0])])
    assert 1e-3 / x[2] == pytest.approx(wheel_rate, rel=1e-5)
    with pytest.raises(InputError, match="not KEY=NUMBER"):
        compliance_load("fz:3500")
    with pytest.raises(InputError, match="unknown key"):
        compliance_load({"fq": 1.0})


# ------------------------------------------------------------------ exact rates

def _bounce_fd(susp, h_mm=H_MM):
    return rig.bounce(susp, travels_mm=(-h_mm, 0.0, h_mm))


@pytest.mark.parametrize("mode", MODES)
def test_track_change_rate_is_exact_against_a_01mm_difference(five, refs, mode):
    """track_change_rate from the tangent agrees with the +/-0.1 mm central difference of
    the track change to 1e-6 relative (the difference's own error is ~5e-8 here), where the
    old +/-5 mm difference of the sweep was 1e-4 off."""
    susp = five[mode]
    ms = {m.name: m for m in rig.reference_metrics(susp, mode=mode, ref=refs[mode])}
    t = _bounce_fd(susp)
    fd = rig.sweep_slope(t, "track_change_mm") * 1e3  # mm/m
    assert ms["track_change_rate"].value == pytest.approx(fd, rel=1e-6)
    coarse = rig.sweep_slope(rig.bounce(susp, travels_mm=(-5.0, 0.0, 5.0)), "track_change_mm") * 1e3
    assert abs(coarse - ms["track_change_rate"].value) > 1e-5 * abs(fd)  # the coarse step is visibly off
    assert "exact" in ms["track_change_rate"].note and "reference state" in ms["track_change_rate"].note


@pytest.mark.parametrize("mode", MODES)
def test_roll_centre_and_its_migration_against_position_differences(five, refs, mode):
    """The tangent's roll-centre height equals the construction from contact-point
    positions at +/-0.1 mm (1e-6 relative); roll_centre_migration (a second derivative,
    +/-0.1 mm difference of the exact height) agrees with a +/-0.05 mm difference of it
    (1e-6 relative)."""
    susp = five[mode]
    ms = {m.name: m.value for m in rig.reference_metrics(susp, mode=mode, ref=refs[mode])}
    t = _bounce_fd(susp)
    cp = [np.array([r["cp_x_mm"], r["cp_y_mm"], r["cp_z_mm"]]) for r in t.rows]
    v = (cp[2] - cp[0]) / (2 * H_MM)
    rc_positions = v[1] * cp[1][1] / v[2]
    assert ms["roll_centre_height"] == pytest.approx(rc_positions, rel=1e-6)
    half = _bounce_fd(susp, 0.05)
    fd = (half.rows[2]["roll_centre_height_mm"] - half.rows[0]["roll_centre_height_mm"]) / 0.1
    assert ms["roll_centre_migration"] == pytest.approx(fd, rel=1e-6)


def test_every_rate_metric_at_design_agrees_with_a_01mm_difference(five, refs):
    """Audit: bump steer, camber gain, motion ratio, bounce wheel rate, track change rate
    and bump caster of the compliant five-link against +/-0.1 mm central differences of
    the bounce test's toe, camber, spring length, rig force, track change and caster
    (1e-5 relative, or 1e-5 in the metric's unit for the near-zero camber gain, where the
    difference's truncation error is 2e-7 deg/m)."""
    susp = five["compliant"]
    ms = {m.name: m.value for m in rig.reference_metrics(susp, mode="compliant", ref=refs["compliant"])}
    t = _bounce_fd(susp)
    for metric, col, scale in (("bump_steer", "toe_deg", 1e3), ("camber_gain", "camber_deg", 1e3),
                               ("spring_motion_ratio", "spring_compression_mm", 1.0),
                               ("bounce_wheel_rate", "rig_force_N", 1.0),
                               ("track_change_rate", "track_change_mm", 1e3), ("bump_caster", "caster_deg", 1e3)):
        assert ms[metric] == pytest.approx(rig.sweep_slope(t, col) * scale, rel=1e-5, abs=1e-5), metric


# ------------------------------------------------------------------ steer axis

def test_double_wishbone_steer_axis_is_the_ball_joint_line_with_the_screw_axis_beside_it(dw):
    """Double wishbone: caster and KPI are those of the line through the outer ball joints
    (from the hardpoints, independently) in both modes; in kinematic mode the screw axis is
    that line (CONVENTIONS: holding the spring length makes them coincide, 1e-7 deg); in
    compliant mode the screw axis is reported as screw_* and differs."""
    for mode in MODES:
        susp = dw[mode]
        ref = rig.reference_state(susp)
        ms = {m.name: m for m in rig.reference_metrics(susp, mode=mode, ref=ref)}
        hp = ref.hardpoints()
        k = hp["uca_outer"] - hp["lca_outer"]
        assert ms["caster"].value == pytest.approx(math.degrees(math.atan2(-k[0], k[2])), abs=1e-12)
        assert ms["kpi"].value == pytest.approx(math.degrees(math.atan2(-k[1], k[2])), abs=1e-12)
        assert "ball-joint line" in ms["caster"].note
        assert "steer_axis_pitch" not in ms and "screw_pitch" in ms
        if mode == "kinematic":
            assert ms["screw_axis_angle"].value < 1e-7
            assert ms["screw_caster"].value == pytest.approx(ms["caster"].value, abs=1e-7)
            assert abs(ms["screw_pitch"].value) < 1e-6
        else:
            assert ms["screw_axis_angle"].value > 1e-3


def test_ball_joint_caster_and_kpi_rates_are_exact(dw):
    """bump_caster and bump_kpi of the ball-joint line (from the joints' velocities) agree
    with +/-0.1 mm central differences of the bounce test's caster and KPI (1e-5)."""
    for mode in MODES:
        susp = dw[mode]
        ms = {m.name: m.value for m in rig.reference_metrics(susp, mode=mode)}
        t = _bounce_fd(susp)
        assert ms["bump_caster"] == pytest.approx(rig.sweep_slope(t, "caster_deg") * 1e3, rel=1e-5)
        assert ms["bump_kpi"] == pytest.approx(rig.sweep_slope(t, "kpi_deg") * 1e3, rel=1e-5)


# ------------------------------------------------------------------ round-off and nan

def test_round_off_is_stored_as_zero_and_real_values_are_kept():
    """A metric below 1e-9 of its unit's scale (10 deg, 100 mm/rad, ...) is exactly 0; one
    just above is kept; a nan metric always says why."""
    assert rig.Metric("caster", 5e-31, "deg", "", "bounce", "k").value == 0.0
    assert rig.Metric("pitch", -7.6e-15, "mm/rad", "", "bounce", "k").value == 0.0
    assert rig.Metric("caster", 2e-8, "deg", "", "bounce", "k").value == 2e-8
    assert rig.Metric("x", math.nan, "deg", "", "bounce", "k").note


def test_nan_metrics_say_why(five, refs):
    """Without a [vehicle] block the anti-pitch metrics are nan and their notes say so;
    with one but no brake fraction, the note names the missing key."""
    susp = five["compliant"]
    _, C, eq = rig.compliance_metrics(susp, mode="compliant", ref=refs["compliant"])
    none = rig.anti_metrics(susp, C, eq, {}, mode="compliant")
    assert none and all(math.isnan(m.value) and "no [vehicle] block" in m.note for m in none)
    partial = rig.anti_metrics(susp, C, eq, {"axle": "rear", "wheelbase": 2.8, "cg_height": 0.55,
                                             "drive_fraction": 1.0}, mode="compliant")
    by = {m.name: m for m in partial}
    assert math.isnan(by["anti_lift"].value) and "brake_fraction" in by["anti_lift"].note
    assert math.isfinite(by["anti_squat"].value)
    _, metrics, _, _ = rig.run_suite(susp, tests=("bounce",), vehicle={})
    for m in metrics:
        assert math.isfinite(m.value) or m.note, m.name


# ------------------------------------------------------------------ the axle

@pytest.fixture(scope="module")
def axle():
    return {m: load_axle(FIVE, mode=m) for m in MODES}


@pytest.mark.parametrize("mode", MODES)
def test_roll_metrics_are_exact_against_small_roll_steps(axle, mode):
    """Roll stiffness, roll steer and roll camber (to the body and to the ground) from the
    linearisation agree with +/-0.01 deg central differences of the roll test (1e-5
    relative; a 1e-6 absolute floor for the near-zero camber rates), and the ground camber
    is the body camber +/- 1 deg/deg."""
    ax = axle[mode]
    ref = rig.reference_state(ax)
    t = rig.roll(ax, angles_deg=(-0.01, 0.0, 0.01), ref=ref)
    ms = {m.name: m.value for m in rig.roll_metrics(ax, mode=mode, ref=ref, vehicle={"axle": "rear"})}
    for metric, col in (("roll_stiffness", "roll_moment_Nm"), ("roll_steer_left", "left_toe_deg"),
                        ("roll_steer_right", "right_toe_deg"), ("roll_camber_left", "left_camber_deg"),
                        ("roll_camber_right", "right_camber_deg"), ("roll_camber_ground_left", "left_camber_ground_deg"),
                        ("roll_camber_ground_right", "right_camber_ground_deg")):
        assert ms[metric] == pytest.approx(rig.sweep_slope(t, col), rel=1e-5, abs=1e-6), metric
    assert ms["roll_camber_ground_left"] == pytest.approx(ms["roll_camber_left"] + 1.0, abs=1e-12)
    assert ms["roll_steer"] == pytest.approx(0.5 * (-ms["roll_steer_left"] + ms["roll_steer_right"]), abs=1e-12)


def test_axle_roll_centre_at_zero_roll_is_the_corner_roll_centre_and_mirrors(axle, five):
    """The axle's kinematic roll centre at zero roll is the corner's (v_y CP_y / v_z, 1e-9
    mm; parallel travel, so the anti-roll bar takes no part) on the centreline; at +/-2 deg of roll it moves by the same height and mirrored
    lateral offsets (symmetric axle, 1e-6 mm)."""
    ax = axle["compliant"]
    t = rig.roll(ax, angles_deg=(-2.0, 0.0, 2.0))
    corner = rig.bounce(five["compliant"], travels_mm=(0.0,)).rows[0]
    assert t.rows[1]["roll_centre_height_mm"] == pytest.approx(corner["roll_centre_height_mm"], abs=1e-9)
    assert abs(t.rows[1]["roll_centre_y_mm"]) < 1e-9
    assert t.rows[0]["roll_centre_height_mm"] == pytest.approx(t.rows[2]["roll_centre_height_mm"], abs=1e-6)
    assert t.rows[0]["roll_centre_y_mm"] == pytest.approx(-t.rows[2]["roll_centre_y_mm"], abs=1e-6)
    assert abs(t.rows[2]["roll_centre_y_mm"]) > 1e-3  # it does move


def test_understeer_words_follow_the_axle():
    """+ (steer out of the turn) is understeer on a front axle and oversteer on a rear one."""
    assert rig._steer_word(0.1, "front") == "understeer" and rig._steer_word(-0.1, "front") == "oversteer"
    assert rig._steer_word(0.1, "rear") == "oversteer" and rig._steer_word(-0.1, "rear") == "understeer"


def test_axle_lateral_force_steer_and_rack_force_against_the_sweep(axle):
    """The axle's lateral force steer (mean wheel steer about +z, + out of the turn) and the
    rack force per kN of parallel lateral force agree with +/-10 N steps of the parallel
    axle lateral sweep (1e-4 relative); the note says under- or oversteer for a rear axle."""
    ax = axle["kinematic"]
    ref = rig.reference_state(ax)
    ms = {m.name: m for m in rig.axle_compliance_metrics(ax, mode="kinematic", ref=ref, vehicle={"axle": "rear"})[0]}
    t = rig.axle_load_sweep(ax, "lateral", values=(-10.0, 0.0, 10.0), ref=ref)
    par = [r for r in t.rows if r["arrangement"] == "parallel"]
    steer = [0.5 * (-r["left_toe_deg"] + r["right_toe_deg"]) for r in par]
    fd = -(steer[2] - steer[0]) / 20.0 * 1e3  # + out of the turn, per kN
    m = ms["axle_lateral_force_steer"]
    assert m.value == pytest.approx(fd, rel=1e-4)
    assert ("understeer" if m.value < 0 else "oversteer") in m.note
    rack = []
    for fy in (-10.0, 10.0):
        loads = {c.name: rig.dead_load(ref, c.name, fy=fy) for c in ax.corners}
        rack.append(_rack_force(solve(ax, load=loads, warm_start=ref)))
    assert ms["axle_rack_force_per_lateral_force"].value == pytest.approx((rack[1] - rack[0]) / 20.0 * 1e3, rel=1e-4)


def test_ackermann_error_is_zero_for_an_ackermann_pair_and_at_centre():
    """The Ackermann outer angle satisfies cot(d_out) - cot(d_in) = t / L; the axle steer
    test's error is d_out - d_out,Ackermann, zero at the centre, and the at-lock metrics
    come from the larger inner angle."""
    L, t = 2.7, 1.55
    for d_in in (5.0, 20.0, 35.0):
        d_out = rig._ackermann_outer(d_in, L, t)
        assert 1 / math.tan(math.radians(d_out)) - 1 / math.tan(math.radians(d_in)) == pytest.approx(t / L, rel=1e-12)
    ax = load_axle(DW, mode="kinematic")
    s = rig.axle_steer(ax, {"wheelbase": L, "rack_ratio": 0.008}, n=5)
    assert s.x == "handwheel_deg"
    mid = s.rows[2]
    assert abs(mid["ackermann_error_deg"]) < 1e-9 and abs(mid["inner_steer_deg"]) < 1e-9
    for r in s.rows:
        assert r["ackermann_error_deg"] == pytest.approx(r["outer_steer_deg"] - r["ackermann_outer_steer_deg"], abs=1e-12)
        assert r["handwheel_deg"] == pytest.approx(math.degrees(r["rack_mm"] * 1e-3 / 0.008), rel=1e-12)
    ms = {m.name: m for m in rig.ackermann_metrics(s, {"wheelbase": L}, mode="kinematic")}
    best = max(s.rows, key=lambda r: r["inner_steer_deg"])
    assert ms["ackermann_error_at_lock"].value == pytest.approx(best["ackermann_error_deg"], abs=1e-12)
    assert math.isnan(rig.ackermann_metrics(s, {}, mode="kinematic")[0].value)


def test_rear_axle_has_no_steer_tests_and_a_front_one_steers_by_handwheel(five):
    """[vehicle] axle = "rear": no steer or Ackermann test (a note says why); front with a
    rack ratio: the steer test sweeps the handwheel angle."""
    susp = five["kinematic"]
    ax = load_axle(FIVE, mode="kinematic")
    tests, _, _, notes = rig.run_suite(susp, axle=ax, tests=("steer", "axle_steer"), vehicle={"axle": "rear"})
    assert not tests and any("rear axle" in n for n in notes)
    assert rig.points_in(("steer", "axle_steer"), susp, ax, vehicle={"axle": "rear"}) == 0
    tests, metrics, _, _ = rig.run_suite(susp, tests=("steer",), vehicle={"axle": "front", "rack_ratio": 0.008})
    st = tests["steer_kinematic"]
    assert st.x == "handwheel_deg" and all(r["converged"] for r in st.rows)


# ------------------------------------------------------------------ ranges and folds

def test_ranges_scale_with_the_model_and_are_settable(five):
    """Default ranges: +/-0.25 R of travel (to 5 mm), +/-0.8 x the design load laterally and
    0..0.8 x it braking (to 50 N); given values replace them; bad values are one-line errors."""
    susp = five["compliant"]
    r = rig.Ranges()
    R_mm = susp.corners[0].wheel.radius * 1e3
    assert r.travel(susp) == 5.0 * round(0.25 * R_mm / 5.0)
    fz = rig.design_load(susp)
    assert r.lateral_values(susp)[-1] == 50.0 * round(0.8 * fz / 50.0) == -r.lateral_values(susp)[0]
    assert r.braking_values(susp)[-1] == 50.0 * round(0.8 * fz / 50.0) and r.braking_values(susp)[0] == 0.0
    g = rig.Ranges(travel_mm=40.0, lateral_N=1500.0, braking_N=900.0)
    assert g.bounce_mm(susp)[0] == -40.0 and g.bounce_mm(susp)[-1] == 40.0 and 0.0 in g.bounce_mm(susp)
    assert g.lateral_values(susp)[-1] == 1500.0 and g.braking_values(susp)[-1] == 900.0
    with pytest.raises(InputError, match="travel"):
        rig.Ranges(travel_mm=-5.0)


def test_a_fixed_load_case_that_folds_is_named_with_its_limit_load(monkeypatch):
    """The soft five-link cannot carry 9 kN: the load case folds, its row names the limit
    load, which is the solver's bracketed limit, and run_suite's notes (the summary) name
    the case and that load."""
    susp = kcsusp.load_model(SOFT, mode="kinematic")
    monkeypatch.setattr(rig, "LOAD_CASES", {"Fz4000": {"fz": 4000.0}, "Fz9000": {"fz": 9000.0}})
    tests, _, _, notes = rig.run_suite(susp, tests=("load_cases",), vehicle={})
    rows = {r["case"]: r for r in tests["load_cases_kinematic"].rows}
    assert rows["Fz4000"]["converged"] and not rows["Fz9000"]["converged"]
    limit = solve(susp, load=kcsusp.WheelLoad.from_engineering(fz=9000.0)).limit["inputs"].loads[0].force[2]
    assert f"Fz={limit:.0f} N" in rows["Fz9000"]["limit"]
    assert any("Fz9000" in n and f"Fz={limit:.0f} N" in n for n in notes)


def test_cli_ranges_and_load(tmp_path):
    """kcsusp kc --lateral/--braking set the tables' extents (--travel is passed the same
    way, checked on Ranges above); --load moves the compliance metrics' state, and the
    notes in metrics.csv say so."""
    import pandas as pd

    from kcsusp.cli import main

    out = tmp_path / "r"
    rc = main(["kc", str(FIVE), "--tests", "lateral,braking", "--out", str(out), "--quiet", "--no-plots",
               "--travel", "20", "--lateral", "1200", "--braking", "700", "--load", "fz=3500"])
    assert rc == 0
    lat = pd.read_csv(out / "tables" / "lateral_compliant.csv")
    assert lat["lateral_force_N"].abs().max() == 1200.0
    assert pd.read_csv(out / "tables" / "braking_kinematic.csv")["braking_force_N"].max() == 700.0
    m = pd.read_csv(out / "metrics.csv")
    comp = m[m["test"] == "compliance"]
    assert len(comp) and comp["note"].str.contains("Fz=3500 N").all()
    assert "bounce +/-20 mm, lateral +/-1200 N, braking 0..700 N" in (out / "summary.txt").read_text()


def _rack_force(eq) -> float:
    """The force [N] the steering applies to the rack along +travel at an equilibrium: the
    rack driver's multiplier, or the compliant steering spring's force."""
    from kcsusp.elements import JointSpring

    prob = eq._problem()
    k = 0
    for c, n in zip(prob.constraints, prob.sizes):
        if c.name == "rack":
            return float(-eq.multipliers[k])
        k += n
    for e in prob.elements:
        if isinstance(e, JointSpring) and e.name == "rack":
            return float(-e.rate * (eq.q[e.idx_q] - e.reference))
    raise AssertionError("no rack")


@pytest.mark.parametrize("mode", MODES)
def test_rack_force_per_lateral_force_against_the_sweep(five, refs, mode):
    """rack_force_per_lateral_force (from the linearisation at the reference state) equals
    the slope of the rack force over +/-10 N of the lateral sweep (1e-4 relative)."""
    susp, ref = five[mode], refs[mode]
    ms = {m.name: m.value for m in rig.compliance_metrics(susp, mode=mode, ref=ref)[0]}
    t = rig.lateral(susp, values=(-10.0, 0.0, 10.0), ref=ref)
    f = [_rack_force(e) for e in t.equilibria]
    assert ms["rack_force_per_lateral_force"] == pytest.approx((f[2] - f[0]) / 20.0 * 1e3, rel=1e-4)
