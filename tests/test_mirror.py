"""Left/right mirror symmetry (CONVENTIONS.md: the right side is the mirror y -> -y of the
left-side hardpoints; toe and camber carry the side sign ``s``).

Mirroring through the x-z plane, ``S = diag(1, -1, 1)``: points and forces map as
``S p``; moments and rotation vectors are axial vectors and map as ``-S m`` (so Fy, Mx,
Mz change sign, Fx, Fz, My keep). The rack moves along +y on both sides, so a rack
travel ``r`` on the left mirrors to ``-r`` on the right. The right-side model under the
mirrored inputs must reproduce the mirrored left-side equilibrium.

Tolerances: the brief's 1e-9 mm and 1e-9 deg. The two models are built from mirrored
numbers and solved by the same Newton iteration from mirrored start points, so they agree
to round-off (observed: bitwise); a wrong side sign anywhere (toe formula, bushing frame
mirroring, spin axis, rack direction) gives differences of 0.01 mm / 0.01 deg or more.
Forces, derived from the same poses, are compared to 1e-9 of the load.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import kcsusp
from kcsusp.solve import solve

S = np.array([1.0, -1.0, 1.0])  # polar vectors (points, forces)
AXIAL = -S  # axial vectors (moments, rotation vectors)
POS_TOL_MM = 1e-9
ANGLE_TOL_DEG = 1e-9

# (kcsusp engineering load keywords, rack travel [mm], rig wheel travel [mm] or None)
CASES = {
    "Fz4000": (dict(fz=4000.0), 0.0, None),
    "Fz6000": (dict(fz=6000.0), 0.0, None),
    "all-components": (dict(fx=1000.0, fy=3000.0, fz=4000.0, mx=50.0, my=-80.0, mz=150.0), 0.0, None),
    "Fy-3000/rack+10": (dict(fy=-3000.0, fz=4000.0), 10.0, None),
    "traction/rack-20": (dict(fz=4000.0, traction=2000.0, mz=-100.0), -20.0, None),
    "fixed/all-components": (dict(fx=-2000.0, fy=1500.0, fz=5000.0, mx=-40.0, my=60.0, mz=-120.0,
                                  load_point="fixed"), 5.0, None),
    "rig+30/rack+5": (dict(fy=2500.0, my=30.0), 5.0, 30.0),
}


def mirrored(kw: dict) -> dict:
    out = dict(kw)
    for key in ("fy", "mx", "mz"):
        if key in out:
            out[key] = -out[key]
    return out


@pytest.fixture(scope="module")
def pairs(compliant, kinematic, compliant_right, kinematic_right):
    return {"compliant": (compliant, compliant_right), "kinematic": (kinematic, kinematic_right)}


def _solve_pair(pairs, mode, case):
    left, right = pairs[mode]
    assert left.side == "left" and right.side == "right" and right.s == -1
    kw, rack_mm, travel_mm = CASES[case]
    wt = None if travel_mm is None else travel_mm * 1e-3
    rl = solve(left, load=kcsusp.WheelLoad.from_engineering(**kw), rack_travel=rack_mm * 1e-3, wheel_travel=wt)
    rr = solve(right, load=kcsusp.WheelLoad.from_engineering(**mirrored(kw)), rack_travel=-rack_mm * 1e-3,
               wheel_travel=wt)
    assert rl.converged, (mode, case, rl.message)
    assert rr.converged, (mode, case, rr.message)
    return rl, rr


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("mode", ["compliant", "kinematic"])
def test_right_side_is_the_mirrored_equilibrium(pairs, mode, case):
    """Mirror symmetry of the equilibrium: the right-side corner under the mirrored load
    and rack travel has the mirrored wheel centre, contact point, spin axis and
    hardpoints, the same toe, camber, spring force and rig force, mirrored bushing
    deflections / rotations, and mirrored joint and chassis reactions."""
    rl, rr = _solve_pair(pairs, mode, case)
    np.testing.assert_allclose(rr.wheel_centre * 1e3, S * rl.wheel_centre * 1e3, rtol=0, atol=POS_TOL_MM)
    np.testing.assert_allclose(rr.contact_point * 1e3, S * rl.contact_point * 1e3, rtol=0, atol=POS_TOL_MM)
    np.testing.assert_allclose(rr.spin_axis, S * rl.spin_axis, rtol=0, atol=math.radians(ANGLE_TOL_DEG))
    hl, hr = rl.hardpoints(), rr.hardpoints()
    assert set(hl) == set(hr)
    for name in hl:
        np.testing.assert_allclose(hr[name] * 1e3, S * hl[name] * 1e3, rtol=0, atol=POS_TOL_MM, err_msg=name)
    assert math.degrees(rr.toe) == pytest.approx(math.degrees(rl.toe), abs=ANGLE_TOL_DEG)
    assert math.degrees(rr.camber) == pytest.approx(math.degrees(rl.camber), abs=ANGLE_TOL_DEG)

    load_scale = max(rl.inputs.load.scale, 1000.0)  # [N]
    f_tol = 1e-9 * load_scale
    assert rr.spring_force == pytest.approx(rl.spring_force, abs=f_tol)
    if rl.rig_force is None:
        assert rr.rig_force is None
    else:
        assert rr.rig_force == pytest.approx(rl.rig_force, abs=f_tol)

    bl, br = rl.bushings(), rr.bushings()
    assert set(bl) == set(br)
    for name in bl:
        np.testing.assert_allclose(br[name]["deflection_mm"], S * np.array(bl[name]["deflection_mm"]),
                                   rtol=0, atol=POS_TOL_MM, err_msg=name)
        np.testing.assert_allclose(br[name]["rotation_deg"], AXIAL * np.array(bl[name]["rotation_deg"]),
                                   rtol=0, atol=ANGLE_TOL_DEG, err_msg=name)
        np.testing.assert_allclose(br[name]["force_N"], S * np.array(bl[name]["force_N"]), rtol=0, atol=f_tol)
        np.testing.assert_allclose(br[name]["moment_Nm"], AXIAL * np.array(bl[name]["moment_Nm"]), rtol=0,
                                   atol=f_tol * 0.3)

    jl = {r["joint"]: r for r in rl.joint_reactions()}
    jr = {r["joint"]: r for r in rr.joint_reactions()}
    assert set(jl) == set(jr)
    for name in jl:
        np.testing.assert_allclose(jr[name]["force"], S * jl[name]["force"], rtol=0, atol=f_tol, err_msg=name)

    cl = {r["joint"]: r for r in rl.chassis_reactions()}
    cr = {r["joint"]: r for r in rr.chassis_reactions()}
    assert set(cl) == set(cr)
    for name in cl:
        np.testing.assert_allclose(cr[name]["point"], S * cl[name]["point"], rtol=0, atol=POS_TOL_MM * 1e-3)
        np.testing.assert_allclose(cr[name]["force"], S * cl[name]["force"], rtol=0, atol=f_tol, err_msg=name)
        # moment about the mount point: an axial vector; levers < 1 m
        np.testing.assert_allclose(cr[name]["moment"], AXIAL * cl[name]["moment"], rtol=0, atol=f_tol,
                                   err_msg=name)


@pytest.mark.parametrize("mode", ["compliant", "kinematic"])
def test_unmirrored_load_breaks_the_symmetry(pairs, mode):
    """The comparison is sharp: the right side under the UNmirrored lateral load (or the
    unmirrored rack travel) is not the mirror of the left, by far more than the tolerance."""
    left, right = pairs[mode]
    kw = dict(fy=3000.0, fz=4000.0, mz=150.0)
    rl = solve(left, load=kcsusp.WheelLoad.from_engineering(**kw))
    rr = solve(right, load=kcsusp.WheelLoad.from_engineering(**kw))
    assert abs(math.degrees(rr.toe - rl.toe)) > 1e6 * ANGLE_TOL_DEG
    rl = solve(left, load=kcsusp.WheelLoad.from_engineering(fz=4000.0), rack_travel=0.01)
    rr = solve(right, load=kcsusp.WheelLoad.from_engineering(fz=4000.0), rack_travel=0.01)
    assert abs(math.degrees(rr.toe - rl.toe)) > 1e6 * ANGLE_TOL_DEG
