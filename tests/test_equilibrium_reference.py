"""kcsusp's static equilibrium against the independent reference solver.

``tests/reference/force_balance.py`` solves the same five-link corner in maximal
coordinates (six rigid bodies, Lagrange multipliers, finite-difference Newton) and shares
no code with kcsusp, so agreement to round-off level checks kcsusp's model building
(hardpoints, universal-joint axes, bushing frames, spring free length from the design
load), its energy gradients, its load application and its Newton solver all at once.

Tolerances. Both solvers converge to force residuals of order 1e-7 N and position
residuals of order 1e-12 m; the observed agreement is below 1e-8 mm everywhere. The
brief's 1e-6 mm / 1e-6 deg leave two orders of magnitude for round-off yet are five or
more orders below any modelling mistake (a wrong sign, lever or free length moves the
wheel centre by 0.01 mm or more). Derived quantities take the tolerance that a 1e-6 mm /
1e-6 deg pose error implies (rate times deflection tolerance); each is stated below.
"""

from __future__ import annotations

import functools
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from conftest import FIVE_LINK_TOML  # noqa: E402
from load_cases import CASES, MODES, kcsusp_inputs  # noqa: E402
from reference import force_balance as fb  # noqa: E402

from kcsusp.solve import solve  # noqa: E402

POS_TOL_MM = 1e-6  # brief: every point to 1e-6 mm (observed < 1e-8 mm)
ANGLE_TOL_DEG = 1e-6  # brief: toe / camber / bushing rotations to 1e-6 deg
SPRING_RATE_N_PER_MM = 90.0  # models/five_link.toml [spring].rate
# spring force = rate * (L0 - L): a length error of POS_TOL_MM gives rate * POS_TOL_MM
SPRING_FORCE_TOL_N = SPRING_RATE_N_PER_MM * POS_TOL_MM
# the rig force is a multiplier: both solvers stop at force residuals ~1e-7 N, and the
# linear force balance of this corner is well conditioned (condition number ~20, see
# test_force_balance.py), so 1e-5 N is 100x the expected error and 1e-9 of the loads
RIG_FORCE_TOL_N = 1e-5


@functools.lru_cache(maxsize=None)
def reference(mode: str, case: str) -> dict:
    """Reference equilibrium of one case (about 50 ms each, shared by the tests)."""
    r = fb.reference_equilibrium(FIVE_LINK_TOML, mode=mode, **CASES[case])
    assert r["converged"], (mode, case, r["residual_history"])
    return r


@pytest.fixture(scope="module")
def models(compliant, kinematic):
    return {"compliant": compliant, "kinematic": kinematic}


_SOLVED: dict = {}


def kc_solve(models, mode, case):
    key = (mode, case)
    if key not in _SOLVED:
        _SOLVED[key] = solve(models[mode], **kcsusp_inputs(CASES[case]))
    return _SOLVED[key]


CASE_IDS = list(CASES)


@pytest.mark.parametrize("case", CASE_IDS)
@pytest.mark.parametrize("mode", MODES)
def test_pose_matches_reference(models, mode, case):
    """Equilibrium pose: wheel centre, contact point, load point, every hardpoint, toe and
    camber of kcsusp equal those of the independent maximal-coordinate solver."""
    res = kc_solve(models, mode, case)
    ref = reference(mode, case)
    assert res.converged, (mode, case, res.status, res.message)
    np.testing.assert_allclose(res.wheel_centre * 1e3, ref["wheel_centre_mm"], rtol=0, atol=POS_TOL_MM)
    np.testing.assert_allclose(res.contact_point * 1e3, ref["contact_point_mm"], rtol=0, atol=POS_TOL_MM)
    # where the force acted: the current contact point ("moving") or the knuckle point that
    # was the contact point at design ("fixed")
    _, _, load_point = res.applied_wrench()
    np.testing.assert_allclose(load_point * 1e3, ref["load_point_mm"], rtol=0, atol=POS_TOL_MM)
    hp = res.hardpoints()
    assert set(hp) == set(ref["hardpoints_mm"])
    for name, p_ref in ref["hardpoints_mm"].items():
        np.testing.assert_allclose(hp[name] * 1e3, p_ref, rtol=0, atol=POS_TOL_MM, err_msg=name)
    assert math.degrees(res.toe) == pytest.approx(ref["toe_deg"], abs=ANGLE_TOL_DEG)
    assert math.degrees(res.camber) == pytest.approx(ref["camber_deg"], abs=ANGLE_TOL_DEG)
    # spin axis: unit, outboard, the same as the reference's (angle tolerance in rad)
    np.testing.assert_allclose(res.spin_axis, ref["spin_axis"], rtol=0, atol=math.radians(ANGLE_TOL_DEG))


@pytest.mark.parametrize("case", CASE_IDS)
@pytest.mark.parametrize("mode", MODES)
def test_spring_and_rig_match_reference(models, mode, case):
    """Spring length and compression force, and the vertical force the rig applies at the
    wheel centre, equal the reference's."""
    res = kc_solve(models, mode, case)
    ref = reference(mode, case)
    assert res.spring_length * 1e3 == pytest.approx(ref["spring_length_mm"], abs=POS_TOL_MM)
    assert res.spring_force == pytest.approx(ref["spring_force_N"], abs=SPRING_FORCE_TOL_N)
    if ref["rig_force_N"] is None:
        assert res.rig_force is None
    else:
        assert res.rig_force == pytest.approx(ref["rig_force_N"], abs=RIG_FORCE_TOL_N)


def _bushing_rates():
    """Diagonal rates of every inner bushing, read from the model file: N/mm, N*m/rad."""
    import tomllib

    with open(FIVE_LINK_TOML, "rb") as fh:
        data = tomllib.load(fh)
    assert data["model"]["units"]["rotational_stiffness"] == "N*mm/rad"
    return {name: (np.asarray(b["k_trans"]), np.asarray(b["k_rot"]) * 1e-3)
            for name, b in data["bushings"].items()}


@pytest.mark.parametrize("case", CASE_IDS)
def test_bushings_match_reference(models, case):
    """Compliant mode: every bushing's deflection d and rotation vector theta (in its frame
    I) and the force and moment it puts on the link equal the reference's; kinematic mode
    has no bushings."""
    res = kc_solve(models, "compliant", case)
    ref = reference("compliant", case)
    got = res.bushings()
    assert set(got) == set(ref["bushings"]) and len(got) == 4
    rates = _bushing_rates()
    for name, rb in ref["bushings"].items():
        g = got[name]
        np.testing.assert_allclose(g["deflection_mm"], rb["deflection_mm"], rtol=0, atol=POS_TOL_MM, err_msg=name)
        np.testing.assert_allclose(g["rotation_deg"], rb["rotation_deg"], rtol=0, atol=ANGLE_TOL_DEG, err_msg=name)
        kt, kr = rates[name]
        # force = -Kt d: a deflection error of POS_TOL_MM gives kt * POS_TOL_MM per axis
        np.testing.assert_allclose(g["force_N"], rb["force_N"], rtol=0, atol=kt.max() * POS_TOL_MM, err_msg=name)
        # moment = -Jr^-T Kr theta: kr [N*m/rad] times the rotation tolerance in rad
        np.testing.assert_allclose(g["moment_Nm"], rb["moment_Nm"], rtol=0,
                                   atol=kr.max() * math.radians(ANGLE_TOL_DEG), err_msg=name)
        # the small-angle flag of CONVENTIONS.md: |theta| beyond 10 deg (the arms swing
        # past it at +-60 mm of travel, so both values occur in these cases)
        assert g["rotation_beyond_10deg"] == bool(np.linalg.norm(rb["rotation_deg"]) > 10.0), name
    assert kc_solve(models, "kinematic", case).bushings() == {}
    assert reference("kinematic", case)["bushings"] == {}


def test_cases_are_not_trivial(models):
    """The load cases move the wheel: kinematic and compliant poses differ by far more than
    the tolerance, and so do the moving and fixed load points under a lateral load, so
    the comparisons above could fail."""
    for case in CASE_IDS:
        if case == "Fz4000":
            continue  # the design load holds the kinematic design pose by construction
        d = np.linalg.norm(kc_solve(models, "compliant", case).wheel_centre
                           - kc_solve(models, "kinematic", case).wheel_centre) * 1e3
        assert d > 1e4 * POS_TOL_MM, case
    mov = kc_solve(models, "compliant", "Fy+3000")
    fix = kc_solve(models, "compliant", "fixed/Fy+3000")
    assert abs(math.degrees(mov.toe - fix.toe)) > 1e3 * ANGLE_TOL_DEG
