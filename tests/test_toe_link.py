"""The toe-link adjustment sweep of a rear axle (``--tests toe_link``): the toe-link inner
mount (the model's rack) moved along its travel direction at design height. Checked: the
sweep passes through the reference state, its exact rates agree with central differences of
full re-solves, the default range and its clamp, and the test is refused where it does not
apply (a front axle's rack is its steering)."""

import math
from pathlib import Path

import pytest

import kcsusp
from kcsusp import rig
from kcsusp.cli import main
from kcsusp.errors import InputError
from kcsusp.solve import solve

MODELS = Path(__file__).resolve().parents[1] / "models"
FIVE = MODELS / "five_link.toml"
DW = MODELS / "double_wishbone.toml"
MODES = ("kinematic", "compliant")
REAR = {"axle": "rear"}


@pytest.fixture(scope="module")
def five():
    return {m: kcsusp.load_model(FIVE, mode=m) for m in MODES}


@pytest.fixture(scope="module")
def runs(five):
    return {m: rig.run_suite(five[m], tests=("toe_link",), vehicle=REAR) for m in MODES}


@pytest.mark.parametrize("mode", MODES)
def test_sweep_passes_through_the_reference_state(five, runs, mode):
    """11 points over +/-5 mm, all converged; the centre point is the reference state (toe,
    wheel centre) and the wheel centre stays at design height (the rig holds it)."""
    tests, _, _, _ = runs[mode]
    tr = tests[f"toe_link_{mode}"]
    xs = [r["toe_link_mm"] for r in tr.rows]
    assert len(xs) == rig.TOE_LINK_POINTS and xs[0] == -5.0 and xs[-1] == 5.0 and 0.0 in xs
    assert all(r["converged"] for r in tr.rows)
    ref = rig.reference_state(five[mode])
    centre = tr.rows[xs.index(0.0)]
    assert centre["toe_deg"] == pytest.approx(math.degrees(ref.toe), abs=1e-9)
    assert max(abs(r["wc_dz_mm"]) for r in tr.rows) < 1e-6
    assert all(abs(r["rack_mm"] - r["toe_link_mm"]) < 1e-12 for r in tr.rows)


@pytest.mark.parametrize("mode", MODES)
def test_exact_rates_agree_with_a_central_difference_of_re_solves(five, runs, mode):
    """toe_link_toe_rate and toe_link_camber_rate [deg/mm] from the tangent against
    (f(+h) - f(-h)) / 2h of full solves, h = 0.01 mm: the truncation error is h^2/6 f''' and
    the toe curve bends by well under 1e-3 deg/mm over 5 mm (the sweep), so 1e-6 relative
    holds with margin."""
    _, metrics, _, _ = runs[mode]
    got = {m.name: m for m in metrics if m.test == "toe_link"}
    assert set(got) == {"toe_link_toe_rate", "toe_link_camber_rate"}
    susp = five[mode]
    ref = rig.reference_state(susp)
    h = 1e-5  # m
    plus, minus = (solve(susp, rack_travel=s * h, wheel_travel=0.0, warm_start=ref) for s in (1.0, -1.0))
    assert plus.converged and minus.converged
    fd_toe = math.degrees((plus.toe - minus.toe) / (2 * h)) * 1e-3
    fd_camber = math.degrees((plus.camber - minus.camber) / (2 * h)) * 1e-3
    assert got["toe_link_toe_rate"].value == pytest.approx(fd_toe, rel=1e-6)
    assert got["toe_link_camber_rate"].value == pytest.approx(fd_camber, rel=1e-6, abs=1e-9)
    assert got["toe_link_toe_rate"].unit == "deg/mm" and "exact" in got["toe_link_toe_rate"].note
    assert abs(got["toe_link_toe_rate"].value) > 0.05  # the five-link's toe link does steer the wheel


def test_range_is_settable_and_clamped_to_the_mount_travel(five):
    susp = five["kinematic"]
    lim = susp.rack.travel_limit * 1e3
    assert rig.Ranges(toe_link_mm=3.0).toe_link_values(susp)[-1] == 3.0
    assert rig.Ranges(toe_link_mm=10 * lim).toe_link_values(susp) == pytest.approx(
        tuple(x * lim / 5.0 for x in range(-5, 6)))
    with pytest.raises(InputError, match="toe_link"):
        rig.Ranges(toe_link_mm=0.0)
    with pytest.raises(InputError, match="travel limit"):
        rig.toe_link(susp, travels_mm=[0.0, 2 * lim])
    assert rig.points_in(("toe_link",), susp, None, vehicle=REAR) == rig.TOE_LINK_POINTS
    assert rig.points_in(("toe_link",), susp, None, vehicle={"axle": "front"}) == 0


def test_front_axle_skips_it_with_a_note_and_it_is_not_in_the_default_suite():
    susp = kcsusp.load_model(DW, mode="kinematic")
    tests, metrics, _, notes = rig.run_suite(susp, tests=("toe_link",), vehicle={"axle": "front"})
    assert not tests and not [m for m in metrics if m.test == "toe_link"]
    assert any("toe-link sweep skipped" in n and "steer test" in n for n in notes)
    assert "toe_link" not in rig.ALL_TESTS and "toe_link" in rig.KNOWN_TESTS


def test_cli_kc_runs_the_toe_link_sweep_when_named(tmp_path, capsys):
    out = tmp_path / "kc"
    assert main(["kc", str(FIVE), "--tests", "toe_link", "--toe-link", "2", "--no-plots", "--quiet",
                 "--out", str(out)]) == 0
    import pandas as pd

    tables = sorted(p.name for p in (out / "tables").iterdir())
    assert any(n.startswith("toe_link_compliant") for n in tables), tables
    m = pd.read_csv(out / "metrics.csv")
    assert set(m[m["test"] == "toe_link"]["metric"]) == {"toe_link_toe_rate", "toe_link_camber_rate"}
    t = next(p for p in (out / "tables").iterdir() if p.name.startswith("toe_link_kinematic") and p.suffix == ".csv")
    assert pd.read_csv(t)["toe_link_mm"].max() == 2.0
    assert main(["kc", str(FIVE), "--tests", "toe_lnk", "--out", str(tmp_path / "x")]) == 1
    assert "toe_link" in capsys.readouterr().err
