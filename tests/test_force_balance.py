"""Force balance of kcsusp's equilibria: global balance of the chassis reactions, the
thesis's linear force balance in kinematic mode, and virtual work.

(a) The chassis is the only thing holding the suspension (plus the rig when one holds
    the wheel), so the loads the suspension puts on the chassis add up to the applied
    wheel load (and the rig force), as forces and as moments about any point.
(b) In kinematic mode the joint forces at a given pose follow from a linear system (the
    thesis's eqs. 3.17 / 3.18, ``thesis_force_balance`` in the independent reference
    module); evaluated on kcsusp's pose it must give kcsusp's multipliers.
(c) With a conservative load (force at a knuckle-fixed point), the change of stored
    energy between two neighbouring equilibria equals the work of the load over the
    displacement of its point of application.

Units: SI inside the tests; the reference's thesis function takes mm.
"""

from __future__ import annotations

import math
import sys
import tomllib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from conftest import FIVE_LINK_TOML  # noqa: E402
from load_cases import CASES, MAIN, MODES, kcsusp_inputs  # noqa: E402
from reference import force_balance as fb  # noqa: E402

import kcsusp  # noqa: E402
from kcsusp.solve import SolveOptions, solve  # noqa: E402

EX = np.array([1.0, 0.0, 0.0])
EZ = np.array([0.0, 0.0, 1.0])
FAR_POINT = np.array([7.0, -25.0, 11.0])  # [m], tens of metres from every hardpoint

with open(FIVE_LINK_TOML, "rb") as _fh:
    _TOML = tomllib.load(_fh)
assert _TOML["model"]["units"]["length"] == "mm"
WHEEL_RADIUS = _TOML["wheel"]["radius"] * 1e-3
assert _TOML["wheel"]["toe"] == 0.0 and _TOML["wheel"]["camber"] == 0.0
WC_DESIGN = np.array(_TOML["hardpoints"]["wheel_centre"]) * 1e-3
CP_DESIGN = WC_DESIGN - WHEEL_RADIUS * EZ  # zero camber: CP straight below WC

# A variant of the shipped model: a bushing at a knuckle-end point (a loop element, not a
# tree joint), a rotated inner bushing frame and a compliant steering rack (a joint spring
# whose reaction goes to the chassis through the rack mount).
_LR_BLOCK = """[bushings.lower_rear_inner]
k_trans = [3200.0, 420.0, 250.0]
k_rot   = [16000.0, 3000.0, 3000.0]
orientation_zyx = [0.0, 0.0, 0.0]"""
_VARIANT_EDITS = [
    ("travel_limit = 80.0", "travel_limit = 80.0\nstiffness = 5000.0"),
    (_LR_BLOCK, _LR_BLOCK.replace("[0.0, 0.0, 0.0]", "[25.0, 10.0, -15.0]") + """
[bushings.lower_front_outer]
k_trans = [8000.0, 6000.0, 4000.0]
k_rot   = [90000.0, 70000.0, 50000.0]
orientation_zyx = [10.0, -20.0, 30.0]
"""),
]


@pytest.fixture(scope="module")
def models(compliant, kinematic, tmp_path_factory):
    text = FIVE_LINK_TOML.read_text()
    for old, new in _VARIANT_EDITS:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path_factory.mktemp("variant") / "five_link_variant.toml"
    path.write_text(text)
    return {"compliant": compliant, "kinematic": kinematic,
            "variant": kcsusp.load_model(path, mode="compliant")}


_SOLVED: dict = {}


def kc_solve(models, mode, case):
    key = (mode, case)
    if key not in _SOLVED:
        res = solve(models[mode], **kcsusp_inputs(CASES[case]))
        assert res.converged, (mode, case, res.status, res.message)
        _SOLVED[key] = res
    return _SOLVED[key]


def external_load(res):
    """What acts on the suspension from outside the chassis, from the solve's inputs and
    pose only: (force [N], moment about the origin [N*m], force scale [N])."""
    load = res.inputs.load
    if load.load_point == "moving":
        c = res.contact_point
    else:
        # the knuckle-fixed point that was the contact point at design
        susp = res.suspension
        M = res.kinematics().oMi[susp.wheel.joint]
        M0 = susp.kinematics(susp.neutral()).oMi[susp.wheel.joint]
        c = (M * M0.inverse()).act(CP_DESIGN)
    _, _, c_kc = res.applied_wrench()
    np.testing.assert_allclose(c_kc, c, rtol=0, atol=1e-12)  # kcsusp applied it there
    wc = res.wheel_centre
    at_wc = load.traction * EX + (0.0 if res.rig_force is None else res.rig_force) * EZ
    f = load.force + at_wc
    m = load.moment + np.cross(c, load.force) + np.cross(wc, at_wc)
    scale = max(np.linalg.norm(load.force), np.linalg.norm(at_wc), np.linalg.norm(load.moment) / 0.3)
    return f, m, c, scale


# ------------------------------------------------------------------ (a) global balance
BALANCE_CASES = [(mode, case) for mode in MODES for case in CASES] + [
    ("variant", case) for case in ("Fz4000", "Fy+3000", "Mz-200", "fixed/traction3000", "rack+10/Fy-3000",
                                   "rig-40/FxFy")]


@pytest.mark.parametrize("mode,case", BALANCE_CASES)
def test_chassis_reactions_balance_the_applied_load(models, mode, case):
    """Global equilibrium: the sum of the chassis reactions (every mount, the spring seat,
    the rack) equals the applied wheel load plus the rig force, and their moments about
    the origin and about a far point equal the applied moments about the same points."""
    res = kc_solve(models, mode, case)
    f_ext, m_ext, _, scale = external_load(res)
    reactions = res.chassis_reactions()
    names = [r["joint"] for r in reactions]
    assert len(set(names)) == len(names)
    assert {"rack", "spring_upper", "upper_front_inner", "lower_rear_inner"} <= set(names)
    f_sum = sum(r["force"] for r in reactions)
    # 1e-9 of the load: the solve stops at force residuals ~1e-7 N on loads of ~4000 N,
    # i.e. ~1e-11 relative; a missing or mis-signed reaction is O(1) relative
    np.testing.assert_allclose(f_sum, f_ext, rtol=0, atol=1e-9 * scale)
    for point in (np.zeros(3), FAR_POINT):
        m_sum = sum(r["moment"] + np.cross(r["point"] - point, r["force"]) for r in reactions)
        m_exp = m_ext - np.cross(point, f_ext)
        # a force error df at lever |x - point| gives df |x - point|: the levers are below
        # 1 m about the origin and below |FAR_POINT| + 1 m about the far point
        lever = 1.0 + np.linalg.norm(point)
        np.testing.assert_allclose(m_sum, m_exp, rtol=0, atol=1e-9 * scale * lever, err_msg=str(point))


# ------------------------------------------------------------------ (b) thesis check
def _lower_rear_axes(res):
    """The lower_rear inner universal joint at the pose: a1 fixed in the chassis (its
    design value), a2 fixed in the link, rotated with it (see thesis_force_balance)."""
    susp = res.suspension
    hp = _TOML["hardpoints"]
    a1, a2 = fb.universal_axes_design(np.array(hp["lower_rear_inner"]), np.array(hp["lower_rear_outer"]))
    frame = susp.frames["lower_rear"]
    R = res.kinematics().oMf[frame].rotation @ susp.kinematics(susp.neutral()).oMf[frame].rotation.T
    return a1, R @ a2


@pytest.mark.parametrize("case", list(CASES))
def test_thesis_force_balance_gives_kcsusp_joint_forces(models, case):
    """Kinematic mode: the thesis's linear force balance evaluated on kcsusp's equilibrium
    pose (load moved to the load point, traction and rig force included as a force at
    the load point plus their moment) gives kcsusp's ball-joint forces on the knuckle
    and its spring force."""
    res = kc_solve(models, "kinematic", case)
    load = res.inputs.load
    hp = {k: v * 1e3 for k, v in res.hardpoints().items()}  # tierod_inner is on the rack: shifted
    np.testing.assert_allclose(hp["tierod_inner"] - np.array(_TOML["hardpoints"]["tierod_inner"]),
                               [0.0, res.inputs.rack_travel * 1e3, 0.0], rtol=0, atol=1e-9)
    _, _, c, _ = external_load(res)
    wc = res.wheel_centre
    at_wc = load.traction * EX + (0.0 if res.rig_force is None else res.rig_force) * EZ
    force = load.force + at_wc
    moment = load.moment + np.cross(wc - c, at_wc)  # about the load point
    a1, a2 = _lower_rear_axes(res)
    assert abs(a1 @ a2) < 1e-12  # the universal joint's constraint holds at the pose
    th = fb.thesis_force_balance(hp, force_N=force, moment_Nm=moment, load_point_mm=c * 1e3,
                                 spring_upper_mm=hp["spring_upper"], spring_lower_mm=hp["spring_lower"],
                                 universal_axes=(a1, a2))
    assert th["condition_number"] < 1e3
    got = {r["joint"]: r["force"] for r in res.joint_reactions()}
    assert set(got) == {f"{link}_outer" for link in fb.LINKS}
    # 1e-6 relative to the largest joint force: the 8x8 system has condition number ~20,
    # so the pose (1e-12 m) and residual (1e-7 N) errors of the solve give ~1e-10 relative
    f_max = max(np.linalg.norm(v) for v in th["link_forces_N"].values())
    for link, f_th in th["link_forces_N"].items():
        np.testing.assert_allclose(got[f"{link}_outer"], f_th, rtol=0, atol=1e-6 * f_max, err_msg=link)
    assert res.spring_force == pytest.approx(th["spring_force_N"], rel=1e-6)


# ------------------------------------------------------------------ (c) virtual work
def stored_energy(res):
    """Energy of every force element at the pose [J] (kinematic mode: the spring only)."""
    kin = res.kinematics()
    return sum(e.evaluate(kin, hessian=False)[0] for e in res.suspension.elements)


# load increments: 1 N of force along x, y, z and a skew direction, 0.3 N*m of moment
# about x and z (1 N at the 0.3 m reference lever) and 1 N of traction
INCREMENTS = [
    ("dFx", (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0),
    ("dFy", (0.0, 1.0, 0.0), (0.0, 0.0, 0.0), 0.0),
    ("dFz", (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0),
    ("dFskew", tuple(np.array([1.0, -1.0, 1.0]) / math.sqrt(3.0)), (0.0, 0.0, 0.0), 0.0),
    ("dMx", (0.0, 0.0, 0.0), (0.3, 0.0, 0.0), 0.0),
    ("dMz", (0.0, 0.0, 0.0), (0.0, 0.0, 0.3), 0.0),
    ("dT", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0),
]
WORK_CASES = list(MAIN) + ["rack+10"]
WORK_TOL = 1e-6
# The stored energy is not stationary at an equilibrium (only V - W is), so an energy
# carries a pose error dq to first order, ~|F| |dq|. The default stopping tolerance (force
# residual ~1e-10 of the load) leaves dq ~1e-11 m, which is 2e-6 of the ~4 um that a 1 N
# increment moves the load point sideways under Fz = 6000 N (observed: kinematic Fz6000,
# dFx). Converging further (residual ~1e-12 of the load, still ~100 eps) makes the
# noise ~1e-9, so the check resolves the mechanics, not the stopping rule.
TIGHT = SolveOptions(tolerance=1e-12)


@pytest.mark.parametrize("case", WORK_CASES)
@pytest.mark.parametrize("mode", MODES)
def test_virtual_work_equals_energy_change(models, mode, case):
    """Virtual work: for a small increment of a conservative load (force at the
    knuckle-fixed design contact point, constant moment, traction at WC; rack held), the
    stored energy changes by the work of the mean load over the displacement of its
    point of application, dV = F_mean . dc + M_mean . dtheta + T_mean dx_WC, to second
    order; the first-order estimate with the initial load misses by dF . dc / 2."""
    susp = models[mode]
    base_kw = kcsusp_inputs({**CASES[case], "load_point": "fixed"})
    base = base_kw["load"]
    r0 = solve(susp, **base_kw, options=TIGHT)
    assert r0.converged
    V0 = stored_energy(r0)
    _, _, c0, _ = external_load(r0)
    R0 = r0.kinematics().oMi[susp.wheel.joint].rotation
    worst_second, worst_first = 0.0, 0.0
    for name, df, dm, dt in INCREMENTS:
        df, dm = np.array(df), np.array(dm)
        load = kcsusp.WheelLoad(base.force + df, base.moment + dm, base.traction + dt, "fixed")
        r1 = solve(susp, load=load, rack_travel=base_kw["rack_travel"], warm_start=r0, options=TIGHT)
        assert r1.converged, name
        _, _, c1, _ = external_load(r1)
        dc = c1 - c0
        dtheta = pin.log3(r1.kinematics().oMi[susp.wheel.joint].rotation @ R0.T)  # world rotation
        dx = r1.wheel_centre[0] - r0.wheel_centre[0]
        dV = stored_energy(r1) - V0
        F_mean, M_mean, T_mean = base.force + df / 2, base.moment + dm / 2, base.traction + dt / 2
        work = F_mean @ dc + M_mean @ dtheta + T_mean * dx
        # the natural size of the work terms (they may partly cancel in dV)
        size = (np.linalg.norm(F_mean) * np.linalg.norm(dc) + np.linalg.norm(M_mean) * np.linalg.norm(dtheta)
                + abs(T_mean * dx))
        err2 = abs(dV - work) / size
        err1 = abs(dV - (base.force @ dc + base.moment @ dtheta + base.traction * dx)) / size
        # WORK_TOL: the trapezoidal rule errs by ~(dF/F)^2 ~ 1e-7 for 1 N on ~4000 N and the
        # tightly converged energies carry ~1e-9 relative noise (see TIGHT); observed <= 5e-8
        assert err2 < WORK_TOL, (name, dV, work, err2)
        worst_second = max(worst_second, err2)
        worst_first = max(worst_first, err1)
    # the check resolves the second-order term: the first-order estimate is off by
    # dF . C . dF / 2, i.e. ~(dF / 2F) ~ 1e-4 relative, far above WORK_TOL
    assert worst_first > 10 * WORK_TOL, (worst_first, worst_second)
