"""Independent check against a peer multibody engine: exudyn's native static solver on the
same suspension (Project Chrono's generic double wishbone, ``models/double_wishbone_chrono.toml``,
built in exudyn by ``scripts/peer_exudyn.py`` from the file's numbers, without kcsusp) must
find the same static equilibrium: wheel centre, toe and camber, under vertical, lateral and
braking loads and with the rig holding the wheel centre in bump and rebound, in both modes.

Three variants, with their tolerances (wheel centre [mm] on any axis; toe and camber [deg]):

- ``kinematic``: both tools solve the same equations (rigid joints, the same spring and load),
  each to a 1e-10 relative residual, which puts each within ~1e-9 mm of the exact answer
  (measured: exudyn at 1e-10 is 2e-9 mm from its own 1e-13 answer; the two tools agree to
  1e-9 mm, 3e-10 deg); 1e-6 mm and 1e-7 deg leave a thousandfold margin over that, and a
  wrong hardpoint, spring rate or load point moves the answer by millimetres.
- ``compliant``: exudyn's 6-DoF connector with kcsusp's bushing law (translation in the
  bushing frame I, the rotation vector ``log3(R_I^T R_J)`` and its energy-consistent moment)
  as a Python user function: again the same equations (measured: <= 5.5e-9 mm, 1.6e-10 deg,
  bushings and rig included), so the same 1e-6 mm and 1e-7 deg.
- ``compliant_native``: exudyn's own connector law (Tait-Bryan angles, ``K theta`` applied as
  the moment), which differs from kcsusp's at second order in the bushing rotations and not
  for a rotation about one axis, which the pivot rotation is. Measured: <= 6.4e-5 mm and
  2.0e-5 deg under the load cases (pivots turned up to 6.4 deg, at 9 kN), <= 5.2e-4 mm and
  1e-4 deg on the rig (pivots turned up to 23 deg at -100 mm); the tolerances are 3x those, and
  ``test_native_law_tolerance_sees_one_percent_of_a_rate`` proves they still see a 1 % error
  of a bushing rate (the smallest effect of a 1 % change of any radial, axial or torsional
  rate here is 1.2e-3 mm at the wheel centre under these loads).
"""

import math
import sys

import numpy as np
import pytest

pytest.importorskip("exudyn")

import kcsusp  # noqa: E402
from kcsusp.solve import solve  # noqa: E402

from conftest import ROOT  # noqa: E402

sys.path.insert(0, str(ROOT / "scripts"))
import peer_exudyn  # noqa: E402

MODEL = ROOT / "models" / "double_wishbone_chrono.toml"
#: vertical, lateral (+Fy: toward the car's left, outboard on this left wheel), braking (Fx < 0) [N]
LOAD_CASES = {"vertical": (0.0, 0.0, 6000.0), "lateral": (0.0, 3000.0, 6000.0),
              "braking": (-3000.0, 0.0, 6000.0), "vertical_9kN": (0.0, 0.0, 9000.0)}
TRAVELS = (-0.1, -0.05, 0.05, 0.1)   # [m] rig-held wheel-centre travel
#: variant -> (kcsusp mode, exudyn model options)
VARIANTS = {"kinematic": ("kinematic", {}), "compliant": ("compliant", {"rotation_vector": True}),
            "compliant_native": ("compliant", {})}
#: (wheel centre [mm], toe and camber [deg]) under the load cases and on the rig
TOL = {"kinematic": {"load": (1e-6, 1e-7), "rig": (1e-6, 1e-7)},
       "compliant": {"load": (1e-6, 1e-7), "rig": (1e-6, 1e-7)},
       "compliant_native": {"load": (2e-4, 6e-5), "rig": (1.5e-3, 3e-4)}}


def differences(eq, corner):
    """Largest wheel-centre difference [mm] (any axis) and toe, camber differences [deg]."""
    wc = float(np.abs(eq.wheel_centre - corner.wheel_centre()).max()) * 1e3
    return wc, abs(math.degrees(eq.toe - corner.toe())), abs(math.degrees(eq.camber - corner.camber()))


@pytest.fixture(scope="module")
def models():
    cache = {}

    def get(variant, rig=False):
        key = (variant, rig)
        if key not in cache:
            mode, options = VARIANTS[variant]
            cache[key] = (kcsusp.load_model(MODEL, mode=mode),
                          peer_exudyn.ExudynCorner(MODEL, mode=mode, rig=rig, **options))
        return cache[key]

    return get


@pytest.mark.parametrize("variant", list(VARIANTS))
@pytest.mark.parametrize("case", list(LOAD_CASES))
def test_load_case_equilibrium_matches_exudyn(models, variant, case):
    """The equilibrium under a contact-patch load (at the knuckle-fixed design contact point
    in both tools) has the same wheel centre, toe and camber in kcsusp and exudyn."""
    susp, corner = models(variant)
    fx, fy, fz = LOAD_CASES[case]
    eq = solve(susp, load=kcsusp.WheelLoad.from_engineering(fx=fx, fy=fy, fz=fz, load_point="fixed"))
    assert eq.converged, eq.message
    corner.reset()
    corner.set_load([fx, fy, fz])
    assert corner.solve()
    wc, toe, camber = differences(eq, corner)
    tol_mm, tol_deg = TOL[variant]["load"]
    assert wc < tol_mm and toe < tol_deg and camber < tol_deg, (wc, toe, camber)


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_rig_held_travel_matches_exudyn(models, variant):
    """With the rig holding the wheel centre in bump and rebound (no other load), both tools
    find the same pose: wheel centre, toe (bump steer) and camber."""
    susp, corner = models(variant, rig=True)
    toes = []
    for travel in TRAVELS:
        eq = solve(susp, wheel_travel=travel)
        assert eq.converged, eq.message
        corner.reset()
        corner.set_wheel_travel(travel)
        assert corner.solve()
        wc, toe, camber = differences(eq, corner)
        tol_mm, tol_deg = TOL[variant]["rig"]
        assert wc < tol_mm and toe < tol_deg and camber < tol_deg, (travel, wc, toe, camber)
        assert corner.wheel_centre()[2] == pytest.approx(corner.design_wc[2] + travel, abs=1e-9)
        toes.append(eq.toe)
    # this geometry steers in bump (its tie rod is not on the instant-centre line): toe changes
    # by degrees over the travel, far beyond the tolerance
    assert max(toes) - min(toes) > math.radians(1.0)


def test_native_law_tolerance_sees_one_percent_of_a_rate(monkeypatch):
    """The native-law tolerance is tight enough to see a 1 % error of one bushing rate: exudyn
    with the lower front bushing's axial rate 1 % high is outside it under the braking load."""
    original = peer_exudyn.read_double_wishbone

    def stiffer(path):
        data = original(path)
        bushing = data["bushings"]["lca_front"]
        bushing["k_trans"] = bushing["k_trans"] * np.array([1.01, 1.0, 1.0])
        return data

    monkeypatch.setattr(peer_exudyn, "read_double_wishbone", stiffer)
    corner = peer_exudyn.ExudynCorner(MODEL, mode="compliant")
    fx, fy, fz = LOAD_CASES["braking"]
    eq = solve(kcsusp.load_model(MODEL, mode="compliant"),
               load=kcsusp.WheelLoad.from_engineering(fx=fx, fy=fy, fz=fz, load_point="fixed"))
    corner.set_load([fx, fy, fz])
    assert corner.solve()
    wc, _, _ = differences(eq, corner)
    assert wc > 3 * TOL["compliant_native"]["load"][0], wc


def test_peer_reads_the_file_in_si():
    """The peer's reading of the model file: mm -> m, N/mm -> N/m, N*mm/rad -> N*m/rad, and the
    bushing frame's x axis along the arm's pivot axis as the file's yaw and pitch say."""
    data = peer_exudyn.read_double_wishbone(MODEL)
    hp = data["hardpoints"]
    assert hp["wheel_centre"] == pytest.approx([-0.040, 1.100, -0.026])
    assert data["spring_rate"] == pytest.approx(369149.0)
    assert data["free_length"] == pytest.approx(0.339)
    assert data["radius"] == pytest.approx(0.467)
    bushing = data["bushings"]["lca_front"]
    assert bushing["k_trans"][0] == pytest.approx(1.0e6) and bushing["k_rot"][0] == pytest.approx(600.0)
    axis = hp["lca_front"] - hp["lca_rear"]
    assert bushing["rotation"][:, 0] @ axis / np.linalg.norm(axis) == pytest.approx(1.0, abs=1e-8)
    R = bushing["rotation"]
    assert R.T @ R == pytest.approx(np.eye(3), abs=1e-12)
