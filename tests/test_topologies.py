"""Every topology (five-link, four-link, integral link, double wishbone, MacPherson and a
generic-template layout) in both modes: assembly, mobility, balance, derivatives, mirror
symmetry, and one analytic case each."""

import re
from pathlib import Path

import numpy as np
import pytest

import kcsusp
from kcsusp.linearize import Linearization
from kcsusp.model import design_constraint_jacobian, mobility
from kcsusp.shipped import model_files
from kcsusp.solve import solve, sweep_wheel_travel

from geometries import PARALLELOGRAM
from derivative_checks import chart, fd_gradient, fd_hessian, random_state, relative_error

MODELS = Path(__file__).resolve().parents[1] / "models"
NAMES = ["five_link", "four_link", "integral_link", "double_wishbone", "macpherson", "generic_double_pivot"]
MODES = ["kinematic", "compliant"]
W = kcsusp.WheelLoad.from_engineering


@pytest.fixture(scope="module")
def models():
    cache = {}

    def get(name, mode, side=None):
        key = (name, mode, side)
        if key not in cache:
            cache[key] = kcsusp.load_model(MODELS / f"{name}.toml", mode=mode, side=side)
        return cache[key]

    return get


def design_load(susp):
    return susp.spring.sizing["design_load"]


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", NAMES)
def test_assembles_at_design(models, name, mode):
    """Every closure is closed at design to 1e-10 mm and every bushing undeflected."""
    susp = models(name, mode)
    kin = susp.kinematics(susp.neutral())
    for c in susp.closures:
        assert np.max(np.abs(c.evaluate(kin)[0])) * 1e3 < 1e-10, c.name
    for b in susp.bushings:
        d, th = b.deflection(kin)
        assert np.linalg.norm(d) < 1e-13 and np.linalg.norm(th) < 1e-13, b.name


@pytest.mark.parametrize("name", NAMES)
def test_kinematic_free_motions(models, name):
    """Kinematic mode: one free motion (wheel travel) with the rack held, two (travel and
    steer) with the rack free."""
    susp = models(name, "kinematic")
    assert mobility(susp)["free"] == 1
    kin = susp.kinematics(susp.neutral())
    J = design_constraint_jacobian(susp, kin)[:-1]  # drop the rack row
    rank = np.linalg.matrix_rank(J * susp.coordinate_scale, tol=1e-9 * np.linalg.norm(J))
    assert susp.nv - rank == 2


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", NAMES)
def test_global_balance(models, name, mode):
    """Chassis reactions balance the applied load (force and moment about two points) to
    1e-9 relative, under a combined load and rack travel."""
    susp = models(name, mode)
    res = solve(susp, load=W(fz=design_load(susp), fy=2000.0, fx=-1500.0, mz=100.0), rack_travel=0.005)
    assert res.converged, res.message
    f, m, c = res.applied_wrench()
    for o in (np.zeros(3), np.array([2.0, -1.0, 0.5])):
        tf = np.zeros(3)
        tm = np.zeros(3)
        for r in res.chassis_reactions():
            tf += r["force"]
            tm += r["moment"] + np.cross(r["point"] - o, r["force"])
        scale = np.linalg.norm(f)
        assert np.linalg.norm(tf - f) < 1e-9 * scale
        assert np.linalg.norm(tm - (m + np.cross(c - o, f))) < 1e-9 * scale * 1.0


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", ["four_link", "integral_link", "double_wishbone", "macpherson"])
def test_derivatives_match_finite_differences(models, name, mode):
    """Every element's gradient and Hessian, every constraint's Jacobian and Hessian
    contraction, against central differences in the chart at a random (non-equilibrium)
    state. Tolerance 1e-6 relative: FD truncation ~h^2 = 1e-8, rounding ~1e-16/h^2 = 1e-8."""
    susp = models(name, mode)
    q = random_state(susp, 11, 0.04)
    n = susp.nv
    for e in susp.elements:
        E = lambda v: e.evaluate(susp.kinematics(chart(susp, q, v)), hessian=False)[0]  # noqa: E731
        _, g, H = e.evaluate(susp.kinematics(q))
        assert relative_error(g, fd_gradient(E, n)) < 1e-6, e.name
        assert relative_error(H, fd_hessian(E, n)) < 1e-6, e.name
    rng = np.random.default_rng(5)
    for c in susp.closures:
        lam = rng.standard_normal(c.size) * 1000.0
        F = lambda v: lam @ c.evaluate(susp.kinematics(chart(susp, q, v)))[0]  # noqa: E731
        _, J = c.evaluate(susp.kinematics(q))
        assert relative_error(lam @ J, fd_gradient(F, n)) < 1e-6, c.name
        assert relative_error(c.hessian(susp.kinematics(q), lam), fd_hessian(F, n)) < 1e-6, c.name


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", NAMES)
def test_mirror(models, name, mode):
    """The right-side model under the mirrored load gives the mirrored pose: WC y -> -y,
    equal toe and camber (they carry the side sign), to 1e-9 mm / 1e-9 deg."""
    left, right = models(name, mode), models(name, mode, "right")
    fz = design_load(left)
    a = solve(left, load=W(fz=fz, fy=1500.0, fx=-1000.0, mz=80.0, mx=30.0), rack_travel=0.004)
    b = solve(right, load=W(fz=fz, fy=-1500.0, fx=-1000.0, mz=-80.0, mx=-30.0), rack_travel=-0.004)
    assert a.converged and b.converged
    S = np.diag([1.0, -1.0, 1.0])
    assert np.max(np.abs(S @ a.wheel_centre - b.wheel_centre)) * 1e3 < 1e-9
    assert abs(np.degrees(a.toe - b.toe)) < 1e-9 and abs(np.degrees(a.camber - b.camber)) < 1e-9
    ha, hb = a.hardpoints(), b.hardpoints()
    for k in ha:
        assert np.max(np.abs(S @ ha[k] - hb[k])) * 1e3 < 1e-9, k




def test_parallelogram_double_wishbone_has_zero_camber_gain(tmp_path):
    """Equal, parallel arms (and a tie rod parallel and equal to them): the knuckle translates
    without rotating, so camber and toe stay exactly zero over +/-80 mm of bump."""
    p = tmp_path / "parallelogram.toml"
    p.write_text(PARALLELOGRAM)
    susp = kcsusp.load_model(p, mode="kinematic")
    sweep = sweep_wheel_travel(susp, np.linspace(-0.08, 0.08, 9))
    assert all(r.converged for r in sweep)
    for r in sweep:
        assert abs(np.degrees(r.camber)) < 1e-9 and abs(np.degrees(r.toe)) < 1e-9
    # and the wheel centre really moved: the test is not vacuous
    assert abs(sweep[0].wheel_centre[1] - sweep[4].wheel_centre[1]) > 1e-3


def _distance_to_axis(axis, p):
    r = p - axis.point
    return float(np.linalg.norm(r - (r @ axis.direction) * axis.direction))


def test_macpherson_steer_axis_through_top_mount_and_lower_ball_joint(models):
    """Kinematic MacPherson: the instantaneous screw axis for a rack input (spring length
    held) passes through the top mount and the lower ball joint, with zero pitch."""
    susp = models("macpherson", "kinematic")
    eq = solve(susp, load=W(fz=design_load(susp)))
    axis = Linearization(eq).steer_axis()
    hp = eq.hardpoints()
    assert _distance_to_axis(axis, hp["strut_top"]) < 1e-9
    assert _distance_to_axis(axis, hp["lca_outer"]) < 1e-9
    assert abs(axis.pitch) < 1e-9


def test_double_wishbone_steer_axis_through_ball_joints(models):
    """Kinematic double wishbone: the rack-input screw axis is the ball-joint line."""
    susp = models("double_wishbone", "kinematic")
    eq = solve(susp, wheel_travel=0.03)
    axis = Linearization(eq).steer_axis()
    hp = eq.hardpoints()
    assert _distance_to_axis(axis, hp["uca_outer"]) < 1e-9
    assert _distance_to_axis(axis, hp["lca_outer"]) < 1e-9


@pytest.mark.parametrize("mode", MODES)
def test_generic_five_link_equals_template(tmp_path, models, mode):
    """A generic-template description of the five-link gives the template's results to 1e-9."""
    text = (MODELS / "five_link.toml").read_text().replace('template = "five_link"', 'template = "generic"')
    layout = "\n[layout]\nrack_at = \"tierod_inner\"\n" + "".join(
        f'[[layout.links]]\nbody = "{b}"\ninner = "{b}_inner"\nouter = "{b}_outer"\n'
        + ('parent = "rack"\n' if b == "tierod" else "")
        for b in ("upper_front", "upper_rear", "lower_front", "lower_rear", "tierod"))
    p = tmp_path / "five_link_generic.toml"
    p.write_text(text + layout)
    gen = kcsusp.load_model(p, mode=mode)
    ref = models("five_link", mode)
    for load in (W(fz=6000.0), W(fz=4000.0, fy=3000.0), W(fz=4000.0, mz=-200.0)):
        a, b = solve(gen, load=load), solve(ref, load=load)
        assert a.converged and b.converged
        assert np.max(np.abs(a.wheel_centre - b.wheel_centre)) * 1e3 < 1e-9
        assert abs(np.degrees(a.toe - b.toe)) < 1e-9


# ---------------------------------------------------------------- topology errors in words

def test_missing_tie_rod_is_named(tmp_path):
    """A layout without its tie rod: the knuckle has a free steer motion, said in words."""
    text = (MODELS / "generic_double_pivot.toml").read_text()
    text = re.sub(r'\[\[layout.links\]\]\nbody = "tierod"\n.*?parent = "rack"\n', "", text, flags=re.S)
    text = re.sub(r"^tierod_(inner|outer) .*\n", "", text, flags=re.M).replace('rack_at = "tierod_inner"\n', "")
    p = tmp_path / "no_tierod.toml"
    p.write_text(text)
    with pytest.raises(kcsusp.GeometryError, match="knuckle has 2 free motions.*tie rod"):
        kcsusp.load_model(p)


def test_coincident_arm_pivots_named(tmp_path):
    text = (MODELS / "double_wishbone.toml").read_text().replace(
        "lca_rear     = [-200.0, 370.0, -140.0]", "lca_rear     = [200.0, 350.0, -150.0]")
    p = tmp_path / "bad_arm.toml"
    p.write_text(text)
    with pytest.raises(kcsusp.GeometryError, match="arm 'lca': two coincident chassis points.*pivot axis is undefined"):
        kcsusp.load_model(p)


def test_one_bushing_on_an_arm_is_refused(tmp_path):
    text = (MODELS / "double_wishbone.toml").read_text()
    text = re.sub(r"\[bushings.lca_rear\]\n(.*\n){3}", "", text)
    p = tmp_path / "one_bushing.toml"
    p.write_text(text)
    with pytest.raises(kcsusp.ModelFileError, match="arm 'lca': give bushings at both pivots"):
        kcsusp.load_model(p)


def test_shipped_urdfs_equal_regeneration():
    """Every shipped models/urdf/<name>.urdf is what its hardpoint file generates (same
    elements and names, numbers to 1e-12 relative: tests/urdf_compare.py), and every
    shipped hardpoint file has its URDF."""
    from kcsusp.spec import load_spec
    from kcsusp.topologies import build_urdf
    from urdf_compare import assert_same_model

    names = [p.stem for p in model_files(MODELS)]
    assert names == sorted(p.stem for p in (MODELS / "urdf").glob("*.urdf"))
    for name in names:
        assert_same_model((MODELS / "urdf" / f"{name}.urdf").read_text(),
                          build_urdf(load_spec(MODELS / f"{name}.toml")), label=f"{name}: ")


# ---------------------------------------------------------------- a trailing-arm layout

SEMI = MODELS / "generic_semi_trailing.toml"


@pytest.mark.parametrize("mode", MODES)
def test_semi_trailing_arm_generic_layout(mode):
    """The generic semi-trailing arm (the knuckle is itself an arm on two chassis pivots, no
    rack): one free motion, balance of chassis reactions, mirror symmetry, derivatives."""
    susp = kcsusp.load_model(SEMI, mode=mode)
    assert susp.rack is None and mobility(kcsusp.load_model(SEMI, mode="kinematic"))["free"] == 1
    res = solve(susp, load=W(fz=3800.0, fy=1500.0, fx=-1000.0, mz=60.0))
    assert res.converged, res.message
    f, m, c = res.applied_wrench()
    tf = sum(r["force"] for r in res.chassis_reactions())
    tm = sum(r["moment"] + np.cross(r["point"] - c, r["force"]) for r in res.chassis_reactions())
    assert np.linalg.norm(tf - f) < 1e-9 * np.linalg.norm(f)
    assert np.linalg.norm(tm - m) < 1e-9 * np.linalg.norm(f)
    right = kcsusp.load_model(SEMI, mode=mode, side="right")
    b = solve(right, load=W(fz=3800.0, fy=-1500.0, fx=-1000.0, mz=-60.0))
    assert np.max(np.abs(np.diag([1, -1, 1]) @ res.wheel_centre - b.wheel_centre)) * 1e3 < 1e-9
    assert abs(np.degrees(res.toe - b.toe)) < 1e-9 and abs(np.degrees(res.camber - b.camber)) < 1e-9
    q = random_state(susp, 2, 0.05)
    for e in susp.elements:
        E = lambda v: e.evaluate(susp.kinematics(chart(susp, q, v)), hessian=False)[0]  # noqa: E731
        _, g, H = e.evaluate(susp.kinematics(q))
        assert relative_error(g, fd_gradient(E, susp.nv)) < 1e-6 and relative_error(H, fd_hessian(E, susp.nv)) < 1e-6


def test_semi_trailing_arm_toe_and_camber_from_the_pivot_axis():
    """Kinematic semi-trailing arm: the wheel turns about the fixed pivot axis, so toe and
    camber at a rig-held travel follow from Rodrigues' formula with the angle that puts the
    wheel centre at that height (found here by a scalar root, no Pinocchio): to 1e-9 deg."""
    from scipy.optimize import brentq

    from kcsusp.conventions import camber, spin_axis_from_angles, toe
    from kcsusp.spec import load_spec

    spec = load_spec(SEMI)
    hp = spec.hardpoints
    p0, u = hp["arm_inner"], hp["arm_outer"] - hp["arm_inner"]
    u = u / np.linalg.norm(u)

    def rot(alpha):
        K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
        return np.eye(3) + np.sin(alpha) * K + (1 - np.cos(alpha)) * K @ K

    susp = kcsusp.load_model(SEMI, mode="kinematic")
    a0 = spin_axis_from_angles(0.0, 0.0, 1)
    for travel in (-0.06, -0.02, 0.03, 0.07):
        alpha = brentq(lambda al: (p0 + rot(al) @ (hp["wheel_centre"] - p0))[2] - travel, -1.0, 1.0, xtol=1e-15)
        a = rot(alpha) @ a0
        res = solve(susp, wheel_travel=travel)
        assert res.converged
        assert abs(np.degrees(res.toe - toe(a, 1))) < 1e-9
        assert abs(np.degrees(res.camber - camber(a))) < 1e-9
        assert abs(np.degrees(res.camber)) > 0.3  # not vacuous: a semi-trailing arm cambers in travel


def test_pure_trailing_arm_keeps_toe_and_camber(tmp_path):
    """A trailing arm pivoting about a lateral (y) axis: bump rotates the wheel about its own
    spin axis direction, so toe and camber stay exactly zero."""
    text = SEMI.read_text().replace("arm_outer    = [495.6, 580.0, 30.0]", "arm_outer    = [350.0, 580.0, 40.0]")
    p = tmp_path / "trailing.toml"
    p.write_text(text)
    susp = kcsusp.load_model(p, mode="kinematic")
    for travel in (-0.05, 0.05):
        res = solve(susp, wheel_travel=travel)
        assert res.converged
        assert abs(np.degrees(res.toe)) < 1e-9 and abs(np.degrees(res.camber)) < 1e-9
        assert abs(res.wheel_centre[0]) > 1e-3  # the wheel centre swings fore-aft: not vacuous


# ---------------------------------------------------------------- general joints of the generic layout

PILLAR = MODELS / "generic_sliding_pillar.toml"


@pytest.mark.parametrize("mode", MODES)
def test_general_joints_derivatives_balance_mirror(mode):
    """Sliding pillar (a cylindrical joint = point-on-line + axis alignment, a distance-link
    tie rod): one free motion, FD derivatives of the new rows, reaction balance, mirror."""
    susp = kcsusp.load_model(PILLAR, mode=mode)
    assert mobility(kcsusp.load_model(PILLAR, mode="kinematic"))["free"] == 1
    q = random_state(susp, 8, 0.05)
    rng = np.random.default_rng(3)
    for c in susp.closures:
        lam = rng.standard_normal(c.size) * 1000.0
        F = lambda v: lam @ c.evaluate(susp.kinematics(chart(susp, q, v)))[0]  # noqa: E731
        _, J = c.evaluate(susp.kinematics(q))
        assert relative_error(lam @ J, fd_gradient(F, susp.nv)) < 1e-6, c.name
        assert relative_error(c.hessian(susp.kinematics(q), lam), fd_hessian(F, susp.nv)) < 1e-6, c.name
    res = solve(susp, load=W(fz=3000.0, fy=1200.0, fx=-800.0, mz=40.0, mx=25.0), rack_travel=0.004)
    assert res.converged, res.message
    f, m, c = res.applied_wrench()
    tf = sum(r["force"] for r in res.chassis_reactions())
    tm = sum(r["moment"] + np.cross(r["point"] - c, r["force"]) for r in res.chassis_reactions())
    assert np.linalg.norm(tf - f) < 1e-9 * np.linalg.norm(f) and np.linalg.norm(tm - m) < 1e-9 * np.linalg.norm(f)
    right = kcsusp.load_model(PILLAR, mode=mode, side="right")
    b = solve(right, load=W(fz=3000.0, fy=-1200.0, fx=-800.0, mz=-40.0, mx=-25.0), rack_travel=-0.004)
    assert np.max(np.abs(np.diag([1, -1, 1]) @ res.wheel_centre - b.wheel_centre)) * 1e3 < 1e-9
    assert abs(np.degrees(res.toe - b.toe)) < 1e-9


def test_sliding_pillar_toe_from_the_tie_rod_and_zero_camber():
    """The knuckle slides on a vertical pillar and turns about it: camber stays zero, and
    toe at a rig-held travel is the pillar rotation that keeps the tie rod's length (found
    here by a scalar root on the hardpoints alone): to 1e-9 deg."""
    from scipy.optimize import brentq

    from kcsusp.spec import load_spec

    hp = load_spec(PILLAR).hardpoints
    axis_pt = hp["pillar_lower"]
    L = np.linalg.norm(hp["tierod_outer"] - hp["tierod_inner"])

    def outer(psi, z):
        c, s = np.cos(psi), np.sin(psi)
        R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
        return axis_pt + R @ (hp["tierod_outer"] - axis_pt) + np.array([0, 0, z])

    susp = kcsusp.load_model(PILLAR, mode="kinematic")
    for z in (-0.06, -0.02, 0.03, 0.06):
        psi = brentq(lambda p: np.linalg.norm(outer(p, z) - hp["tierod_inner"]) - L, -0.5, 0.5, xtol=1e-15)
        res = solve(susp, wheel_travel=z)
        assert res.converged
        assert abs(np.degrees(res.camber)) < 1e-9
        assert abs(np.degrees(res.toe) - np.degrees(-psi)) < 1e-9  # left wheel: toe = -yaw
        assert abs(np.degrees(psi)) > 0.1  # not vacuous


def test_distance_links_equal_two_force_links(tmp_path, models):
    """Kinematic five-link with four of its links as generic distance joints (a universal +
    ball two-force link is kinematically a distance constraint): same answers to 1e-9."""
    text = (MODELS / "five_link.toml").read_text().replace('template = "five_link"', 'template = "generic"')
    layout = ('\n[layout]\nrack_at = "tierod_inner"\n'
              '[[layout.links]]\nbody = "lower_rear"\ninner = "lower_rear_inner"\nouter = "lower_rear_outer"\n')
    for link, body1 in (("upper_front", "chassis"), ("upper_rear", "chassis"), ("lower_front", "chassis"),
                        ("tierod", "rack")):
        layout += (f'[[layout.joints]]\nname = "{link}"\ntype = "distance"\nbody1 = "{body1}"\nbody2 = "knuckle"\n'
                   f'at = "{link}_inner"\nto = "{link}_outer"\n')
    # no bushings at the distance links (they are rigid): drop those tables
    import re

    for link in ("upper_front", "upper_rear", "lower_front"):
        text = re.sub(rf"\[bushings\.{link}_inner\]\n(.*\n){{3}}", "", text)
    p = tmp_path / "five_link_distances.toml"
    p.write_text(text + layout)
    gen = kcsusp.load_model(p, mode="kinematic")
    ref = models("five_link", "kinematic")
    assert gen.nv == ref.nv - 8
    for kw in (dict(load=W(fz=6000.0)), dict(load=W(fz=4000.0, fy=3000.0)), dict(wheel_travel=0.05, rack_travel=0.01)):
        a, b = solve(gen, **kw), solve(ref, **kw)
        assert a.converged and b.converged
        assert np.max(np.abs(a.wheel_centre - b.wheel_centre)) * 1e3 < 1e-9
        assert abs(np.degrees(a.toe - b.toe)) < 1e-9 and abs(np.degrees(a.camber - b.camber)) < 1e-9
        assert a.spring_force == pytest.approx(b.spring_force, rel=1e-9)


def test_revolute_joint_equals_pivoting_knuckle(tmp_path):
    """A floating knuckle held by a generic revolute joint on the pivot axis equals the
    same arm built as a pivoting knuckle (knuckle_pivot), in kinematic mode, to 1e-9."""
    text = SEMI.read_text()
    joint = ('[layout]\n[[layout.joints]]\nname = "pivot"\ntype = "revolute"\nbody1 = "chassis"\nbody2 = "knuckle"\n'
             'at = "arm_inner"\naxis = ["arm_inner", "arm_outer"]\n')
    text = text.replace('[layout]\nknuckle_pivot = ["arm_inner", "arm_outer"]   # the pivot axis, on the chassis\n', joint)
    import re

    text = re.sub(r"\[bushings\.arm_(inner|outer)\]\n(.*\n){3}", "", text)
    p = tmp_path / "revolute.toml"
    p.write_text(text)
    a_s = kcsusp.load_model(p, mode="kinematic")
    b_s = kcsusp.load_model(SEMI, mode="kinematic")
    for kw in (dict(load=W(fz=3800.0, fy=1000.0)), dict(wheel_travel=-0.04)):
        a, b = solve(a_s, **kw), solve(b_s, **kw)
        assert a.converged and b.converged
        assert np.max(np.abs(a.wheel_centre - b.wheel_centre)) * 1e3 < 1e-9
        assert abs(np.degrees(a.camber - b.camber)) < 1e-9
