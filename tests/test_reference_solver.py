"""Tests of the independent reference solver ``tests/reference/force_balance.py``.

These check the REFERENCE itself (its bushing wrench, its balance equations, its free
length, its agreement with the thesis's linear force balance), so that it can then be
trusted to check kcsusp.  It shares no code with kcsusp.

The model is the five-link in its original layout (tests/data/five_link_original_layout.toml:
the shipped models/five_link.toml's rates, its spring seat on the lower rear link's axis), on
which the magnitudes below and the seat edits were recorded; tests/test_force_balance.py
checks kcsusp against this reference on the shipped layout.

Plausible magnitudes (load at the moving contact point; WC displacement from design [mm] as
(dx, dy, dz), toe / camber [deg]):

    Fz = 4000 N (design load)  kinematic ( 0.0000,   0.0000,   0.0000)  0.0000 / 0.0000
                               compliant ( 0.7712,   0.7862,   7.0055) -0.2816 / -0.0870
    Fz = 6000 N                kinematic ( 0.7750,   0.1006,  61.6270) -1.3098 / -0.2566
                               compliant ( 0.0398,  -1.0571,  71.7205) -1.4024 / -0.3168
    Fz = 2000 N                kinematic (-1.7936, -12.0244, -64.3597)  2.1111 / -0.1726
    Fy = +3000, Fz = 4000 N    kinematic ( 0.1424,   0.5898,   7.4491) -0.1933 / -0.0103
                               compliant ( 2.9142,   1.3976,  12.3951) -0.5384 / -0.3770
    traction 3000, Fz = 4000   compliant ( 4.5131,   1.2929,   7.5684) -0.5307 / -0.3761

(free length 614.217 mm, design spring length 538.450 mm, design spring force 6819.09 N;
the wheel rate is about 32 N/mm, hence the +-60 mm for +-2000 N.)
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(Path(__file__).resolve().parent))

from reference import force_balance as fb  # noqa: E402

MODEL = Path(__file__).resolve().parent / "data" / "five_link_original_layout.toml"
WC0 = np.array([0.0, 750.0, 0.0])

LOAD_CASES = {
    "Fz2000": dict(force_N=(0.0, 0.0, 2000.0)),
    "Fz4000": dict(force_N=(0.0, 0.0, 4000.0)),
    "Fz6000": dict(force_N=(0.0, 0.0, 6000.0)),
    "Fy+3000": dict(force_N=(0.0, 3000.0, 4000.0)),
    "Fy-3000": dict(force_N=(0.0, -3000.0, 4000.0)),
    "Fx+3000": dict(force_N=(3000.0, 0.0, 4000.0)),
    "Fx-3000": dict(force_N=(-3000.0, 0.0, 4000.0)),
    "Mz+200": dict(force_N=(0.0, 0.0, 4000.0), moment_Nm=(0.0, 0.0, 200.0)),
    "Mz-200": dict(force_N=(0.0, 0.0, 4000.0), moment_Nm=(0.0, 0.0, -200.0)),
    "traction3000": dict(force_N=(0.0, 0.0, 4000.0), traction_N=3000.0),
}

_CACHE: dict = {}


def solve(mode, case):
    key = (mode, case)
    if key not in _CACHE:
        _CACHE[key] = fb.reference_equilibrium(MODEL, mode=mode, **LOAD_CASES[case])
    return _CACHE[key]


def _model_variant(tmp_path, name, replace):
    text = MODEL.read_text()
    for old, new in replace:
        assert old in text, old
        text = text.replace(old, new)
    p = tmp_path / name
    p.write_text(text)
    return p


# ------------------------------------------------------------------ SO(3) and bushing
def test_so3_helpers_against_scipy():
    rng = np.random.default_rng(1)
    for scale in (1e-7, 1e-3, 0.3, 2.0):
        phi = rng.normal(size=3)
        phi *= scale / np.linalg.norm(phi)
        r = fb.exp_so3(phi)
        assert np.allclose(r, Rotation.from_rotvec(phi).as_matrix(), atol=1e-15, rtol=0)
        assert np.allclose(fb.log_so3(r), phi, atol=1e-15 + 1e-13 * scale, rtol=0)
    # ZYX convention: R = Rz(z) Ry(y) Rx(x), i.e. intrinsic z-y'-x''
    z, y, x = 0.4, -0.2, 0.7
    assert np.allclose(fb.rot_zyx(z, y, x), Rotation.from_euler("ZYX", [z, y, x]).as_matrix(), atol=1e-15)


@pytest.mark.parametrize("scale", [1e-5, 0.05, 0.6])
def test_inverse_right_jacobian(scale):
    """log(exp(theta) exp(delta)) = theta + Jr^-1(theta) delta + O(delta^2)."""
    rng = np.random.default_rng(2)
    th = rng.normal(size=3)
    th *= scale / np.linalg.norm(th)
    h = 1e-6
    e = fb.exp_so3(th)
    num = np.column_stack(
        [(fb.log_so3(e @ fb.exp_so3(h * ax)) - fb.log_so3(e @ fb.exp_so3(-h * ax))) / (2 * h) for ax in np.eye(3)]
    )
    assert np.allclose(fb.jr_inv(th), num, atol=1e-9, rtol=0)


@pytest.mark.parametrize("rot_scale", [1e-4, 0.05, 0.5])
def test_bushing_wrench_is_minus_gradient_of_energy(rot_scale):
    """Analytic bushing wrench vs central differences of V under small world
    translations of p_J and small world rotations of frame J about p_J."""
    rng = np.random.default_rng(3)
    r_i = fb.rot_zyx(0.3, -0.5, 0.8)
    p_i = np.array([0.1, 0.4, -0.08])
    kt = np.array([2.2e6, 4.2e5, 2.5e5])  # N/m
    kr = np.array([16.0, 3.0, 5.5])  # N*m/rad
    p_j = p_i + np.array([1.5e-3, -4e-3, 2.5e-3])
    th = rng.normal(size=3)
    th *= rot_scale / np.linalg.norm(th)
    r_j = r_i @ fb.exp_so3(th)
    f, m, d, theta = fb.bushing_wrench(p_i, r_i, kt, kr, p_j, r_j)
    assert np.allclose(d, r_i.T @ (p_j - p_i))
    assert np.allclose(theta, th, atol=1e-14)
    V = lambda p, r: fb.bushing_energy(p_i, r_i, kt, kr, p, r)  # noqa: E731
    ht, hr = 1e-7, 1e-6
    f_num = -np.array([(V(p_j + ht * ax, r_j) - V(p_j - ht * ax, r_j)) / (2 * ht) for ax in np.eye(3)])
    m_num = -np.array(
        [(V(p_j, fb.exp_so3(hr * ax) @ r_j) - V(p_j, fb.exp_so3(-hr * ax) @ r_j)) / (2 * hr) for ax in np.eye(3)]
    )
    assert np.allclose(f, f_num, rtol=1e-7, atol=1e-6)
    assert np.allclose(m, m_num, rtol=1e-6, atol=1e-10 + 1e-7 * np.linalg.norm(m))
    # the moment is NOT simply -R_I Kr theta at finite rotation (that is why Jr^-1 is there)
    if rot_scale >= 0.5:
        assert not np.allclose(m, -r_i @ (kr * th), rtol=1e-3)


# ------------------------------------------------------------------ model / free length
def test_free_length_from_design_load_and_alternatives(tmp_path):
    m = fb.load_model(MODEL)
    assert m["design_load"] == 4000.0
    s_design = m["spring_force_design"]
    assert m["free_length"] == pytest.approx(m["spring_length_design"] + s_design / m["k_spring"], abs=1e-15)
    # free_length / preload given instead of design_load give the same spring
    l0_mm = m["free_length"] * 1e3
    for key, value in (("free_length", l0_mm), ("preload", s_design)):
        p = _model_variant(tmp_path, f"{key}.toml", [("design_load = 4000.0", f"{key} = {value!r}")])
        mv = fb.load_model(p)
        assert mv["free_length"] == pytest.approx(m["free_length"], abs=1e-12)
        assert mv["design_load"] == pytest.approx(4000.0, rel=1e-12)


@pytest.mark.parametrize("load_point", ["moving", "fixed"])
def test_kinematic_design_load_holds_design_pose(load_point):
    r = fb.reference_equilibrium(MODEL, mode="kinematic", force_N=(0, 0, 4000.0), load_point=load_point)
    assert r["converged"]
    assert np.max(np.abs(r["wheel_centre_mm"] - WC0)) < 1e-9
    assert abs(r["toe_deg"]) < 1e-9 and abs(r["camber_deg"]) < 1e-9
    m = fb.load_model(MODEL)
    assert r["spring_force_N"] == pytest.approx(m["spring_force_design"], rel=1e-12)
    assert r["spring_length_mm"] == pytest.approx(m["spring_length_design"] * 1e3, abs=1e-9)


def test_thesis_force_balance_at_design_reproduces_free_length_spring_force():
    m = fb.load_model(MODEL)
    hp = {k: v * 1e3 for k, v in m["hp"].items()}
    th = fb.thesis_force_balance(
        hp, force_N=(0, 0, 4000.0), moment_Nm=(0, 0, 0), load_point_mm=m["cp_design"] * 1e3,
        spring_upper_mm=hp["spring_upper"], spring_lower_mm=hp["spring_lower"],
    )
    assert th["spring_force_N"] == pytest.approx(m["spring_force_design"], rel=1e-12)
    assert th["spring_force_N"] == pytest.approx(6819.089867844948, rel=1e-9)
    assert th["condition_number"] < 1e3
    # ... and the full nonlinear solver's joint forces at that pose
    r = fb.reference_equilibrium(MODEL, mode="kinematic", force_N=(0, 0, 4000.0))
    for link in fb.LINKS:
        assert np.allclose(th["link_forces_N"][link], r["link_forces_N"][link], atol=1e-8)
    for link in fb.TWO_FORCE_LINKS:
        assert th["axial_forces_N"][link] == pytest.approx(r["link_tension_N"][link], abs=1e-8)


@pytest.mark.parametrize("spring_lower", ["on_axis", "off_axis"])
def test_thesis_force_balance_matches_nonlinear_solver_at_displaced_pose(tmp_path, spring_lower):
    """At a kinematic equilibrium away from design, the 8x8 linear system evaluated on
    the solver's pose gives the solver's multipliers.  With the spring seat off the
    lower_rear axis the universal joint carries torque and the axes must be the
    pose's (a1 fixed in the chassis, a2 rotated with the link)."""
    path = MODEL
    if spring_lower == "off_axis":
        path = _model_variant(
            tmp_path, "off_axis.toml",
            [("spring_lower      = [-132.0, 582.0, -110.0]", "spring_lower      = [-132.0, 575.0, -60.0]")],
        )
    load = dict(force_N=(500.0, 3000.0, 6000.0), moment_Nm=(50.0, 20.0, -100.0))
    r = fb.reference_equilibrium(path, mode="kinematic", rack_mm=5.0, **load)
    assert r["converged"]
    hp = r["hardpoints_mm"]
    kw = dict(load_point_mm=r["load_point_mm"], spring_upper_mm=hp["spring_upper"], spring_lower_mm=hp["spring_lower"])
    th = fb.thesis_force_balance(hp, universal_axes=r["universal_axes"]["lower_rear"], **load, **kw)
    assert th["spring_force_N"] == pytest.approx(r["spring_force_N"], rel=1e-10)
    for link in fb.LINKS:
        assert np.allclose(th["link_forces_N"][link], r["link_forces_N"][link], rtol=0, atol=1e-7)
    assert np.allclose(th["universal_torque_Nm"], r["inner_joint_wrenches"]["lower_rear"]["moment_Nm"], atol=1e-8)
    torque = np.linalg.norm(th["universal_torque_Nm"])
    th_default = fb.thesis_force_balance(hp, **load, **kw)
    if spring_lower == "on_axis":
        assert torque < 1e-9  # all lower_rear forces pass through its axis
        assert th_default["spring_force_N"] == pytest.approx(r["spring_force_N"], rel=1e-10)
    else:
        assert torque > 1.0
        assert abs(th_default["spring_force_N"] - r["spring_force_N"]) > 1e-3


# ------------------------------------------------------------------ equilibrium checks
def _global_wrench(r, force, moment, traction=0.0):
    """Sum of everything acting on the moving bodies from outside: chassis/rack joints,
    spring, applied loads, rig.  Moment about the origin, N and N*m."""
    f = np.zeros(3)
    m = np.zeros(3)
    for w in r["inner_joint_wrenches"].values():
        p = w["point_mm"] * 1e-3
        f += w["force_N"]
        m += np.cross(p, w["force_N"]) + w["moment_Nm"]
    fs = r["spring_force_on_link_N"]
    f += fs
    m += np.cross(r["hardpoints_mm"]["spring_lower"] * 1e-3, fs)
    F = np.asarray(force, float)
    f += F
    m += np.cross(r["load_point_mm"] * 1e-3, F) + np.asarray(moment, float)
    ft = np.array([traction, 0.0, 0.0])
    if r["rig_force_N"] is not None:
        ft = ft + np.array([0.0, 0.0, r["rig_force_N"]])
    f += ft
    m += np.cross(r["wheel_centre_mm"] * 1e-3, ft)
    return f, m


@pytest.mark.parametrize("mode", ["kinematic", "compliant"])
@pytest.mark.parametrize("case", ["Fy+3000", "Mz-200", "traction3000"])
def test_global_balance(mode, case):
    r = solve(mode, case)
    kw = LOAD_CASES[case]
    f, m = _global_wrench(r, kw["force_N"], kw.get("moment_Nm", (0, 0, 0)), kw.get("traction_N", 0.0))
    assert np.max(np.abs(f)) < 1e-8
    assert np.max(np.abs(m)) < 1e-8
    # the knuckle alone: ball-joint forces + loads
    kn_f = sum(r["link_forces_N"].values()) + np.asarray(kw["force_N"]) + np.array([kw.get("traction_N", 0.0), 0, 0])
    assert np.max(np.abs(kn_f)) < 1e-8


@pytest.mark.parametrize("mode", ["kinematic", "compliant"])
def test_rigid_bodies_and_joints_are_respected(mode):
    r = solve(mode, "Fx+3000")
    m = fb.load_model(MODEL)
    hp0 = {k: v * 1e3 for k, v in m["hp"].items()}
    hp = r["hardpoints_mm"]
    kn = [f"{l}_outer" for l in fb.LINKS] + ["wheel_centre"]
    for i, a in enumerate(kn):
        for b in kn[i + 1:]:
            assert np.linalg.norm(hp[a] - hp[b]) == pytest.approx(np.linalg.norm(hp0[a] - hp0[b]), abs=1e-9)
    for l in fb.LINKS:
        L0 = np.linalg.norm(hp0[f"{l}_outer"] - hp0[f"{l}_inner"])
        assert np.linalg.norm(hp[f"{l}_outer"] - hp[f"{l}_inner"]) == pytest.approx(L0, abs=1e-9)
    for end in ("inner", "outer"):
        d0 = np.linalg.norm(hp0["spring_lower"] - hp0[f"lower_rear_{end}"])
        assert np.linalg.norm(hp["spring_lower"] - hp[f"lower_rear_{end}"]) == pytest.approx(d0, abs=1e-9)
    for l in fb.LINKS:
        fixed = mode == "kinematic" or f"{l}_inner" not in m["bushings"]
        moved = np.linalg.norm(hp[f"{l}_inner"] - hp0[f"{l}_inner"])
        assert (moved < 1e-9) if fixed else (moved > 1e-3)
    if mode == "compliant":
        for name, b in r["bushings"].items():
            bu = m["bushings"][name]
            assert np.allclose(b["force_N"], -bu["kt"] * b["deflection_mm"] * 1e-3, rtol=1e-12, atol=1e-9)
            assert np.allclose(b["deflection_mm"], hp[name] - hp0[name], atol=1e-12)  # frames = global here
            assert np.max(np.abs(b["rotation_deg"])) < 10.0
        # universal joints carry no torque on two-force links
    for l in ("upper_front", "upper_rear", "lower_front", "tierod"):
        if l in r["universal_axes"]:
            assert np.linalg.norm(r["inner_joint_wrenches"][l]["moment_Nm"]) < 1e-9


def test_compliant_equations_are_the_gradient_of_the_potential():
    """With a conservative load (force at the knuckle-fixed point) the equilibrium is a
    stationary point of bushings + spring - load work on the constraint manifold."""
    kw = dict(force_N=(1500.0, 2500.0, 5000.0), moment_Nm=(0, 0, 0), traction_N=800.0, rack_mm=3.0,
              load_point="fixed", wheel_travel_mm=None, side_override=None)
    prob, model, u, hist, ok, _ = fb._solve(MODEL, mode="compliant", **kw)
    assert ok
    z = u * prob.zscale
    h = 1e-7
    e = np.eye(prob.n)[:36]
    pert = np.concatenate([z + h * e, z - h * e])
    grad = (prob.potential(pert[:36]) - prob.potential(pert[36:])) / (2 * h)
    c = prob.constraints_si(pert)
    G = ((c[:36] - c[36:]) / (2 * h)).T  # constraints x pose
    _, sv, vt = np.linalg.svd(G)
    null = vt[np.sum(sv > 1e-8 * sv[0]):].T  # feasible pose directions
    assert null.shape[1] == 36 - G.shape[0]
    assert np.max(np.abs(null.T @ grad)) < 1e-6 * np.max(np.abs(grad))


def test_rig_holds_the_free_equilibrium_with_zero_force():
    free = fb.reference_equilibrium(MODEL, mode="compliant", force_N=(0, 1000.0, 6000.0))
    held = fb.reference_equilibrium(
        MODEL, mode="compliant", force_N=(0, 1000.0, 6000.0), wheel_travel_mm=free["wheel_centre_mm"][2]
    )
    assert held["converged"] and abs(held["rig_force_N"]) < 1e-7
    assert np.allclose(held["wheel_centre_mm"], free["wheel_centre_mm"], atol=1e-9)
    # kinematic: with no wheel load at design height the rig carries the design load
    k = fb.reference_equilibrium(MODEL, mode="kinematic", wheel_travel_mm=0.0)
    assert k["rig_force_N"] == pytest.approx(4000.0, rel=1e-12)


def test_right_side_is_the_mirror_image():
    left = fb.reference_equilibrium(MODEL, mode="compliant", force_N=(1000, 2000, 4000), moment_Nm=(30, 40, 100))
    right = fb.reference_equilibrium(
        MODEL, mode="compliant", force_N=(1000, -2000, 4000), moment_Nm=(-30, 40, -100), side_override="right"
    )
    mir = np.array([1.0, -1.0, 1.0])
    assert np.allclose(right["wheel_centre_mm"], mir * left["wheel_centre_mm"], atol=1e-9)
    assert right["toe_deg"] == pytest.approx(left["toe_deg"], abs=1e-9)
    assert right["camber_deg"] == pytest.approx(left["camber_deg"], abs=1e-9)


def test_rack_steers_toe_in():
    r = fb.reference_equilibrium(MODEL, mode="kinematic", force_N=(0, 0, 4000.0), rack_mm=10.0)
    assert np.allclose(r["hardpoints_mm"]["tierod_inner"], [-150.0, 340.0, 20.0], atol=1e-9)
    assert r["toe_deg"] == pytest.approx(3.9894155661726822, abs=1e-7)  # rear tie rod pushed out: toe-in


def test_moving_and_fixed_load_points_differ_under_lateral_load():
    mov = fb.reference_equilibrium(MODEL, mode="compliant", force_N=(0, 3000, 4000), load_point="moving")
    fix = fb.reference_equilibrium(MODEL, mode="compliant", force_N=(0, 3000, 4000), load_point="fixed")
    assert np.allclose(mov["load_point_mm"], mov["contact_point_mm"], atol=1e-12)
    assert not np.allclose(fix["load_point_mm"], fix["contact_point_mm"], atol=1e-3)
    assert abs(mov["toe_deg"] - fix["toe_deg"]) > 1e-3


# ------------------------------------------------------------------ the load cases
@pytest.mark.parametrize("case", list(LOAD_CASES))
def test_load_cases_converge_and_compliant_differs(case):
    kin = solve("kinematic", case)
    com = solve("compliant", case)
    for r in (kin, com):
        assert r["converged"], (case, r["mode"], r["residual_history"])
        assert r["residual_norm"] < 1e-11
        assert r["residual_si"]["position_mm"] < 1e-11
        assert r["residual_si"]["force_N"] < 1e-8
    assert np.linalg.norm(com["wheel_centre_mm"] - kin["wheel_centre_mm"]) > 0.5  # bushings are soft
    assert set(com["bushings"]) == {"upper_front_inner", "upper_rear_inner", "lower_front_inner", "lower_rear_inner"}
    assert kin["bushings"] == {}


def test_recorded_magnitudes():
    """The numbers in the module docstring (regression guard for the reference)."""
    expect = {
        ("compliant", "Fz4000"): ((0.7712, 0.7862, 7.0055), -0.2816, -0.0870),
        ("kinematic", "Fz6000"): ((0.7750, 0.1006, 61.6270), -1.3098, -0.2566),
        ("compliant", "Fy+3000"): ((2.9142, 1.3976, 12.3951), -0.5384, -0.3770),
    }
    for (mode, case), (dwc, toe, camber) in expect.items():
        r = solve(mode, case)
        assert np.allclose(r["wheel_centre_mm"] - WC0, dwc, atol=6e-5)
        assert r["toe_deg"] == pytest.approx(toe, abs=6e-5)
        assert r["camber_deg"] == pytest.approx(camber, abs=6e-5)
        assert math.isfinite(r["spring_force_N"])
