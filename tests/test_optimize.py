"""Rate optimisation (kcsusp.optimize): known optima by construction, bounds and ties,
conflicting targets, folds rejected, the written model, the targets file.

Global ISO frame, engineering units at the edges (mm, N, deg, N/mm, N*mm/rad).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import kcsusp
from kcsusp import optimize as O
from kcsusp import sensitivity as S
from kcsusp.errors import ModelFileError
from kcsusp.solve import SolveOptions, solve
from tests.conftest import FIVE_LINK_TOML, ROOT

LOAD = kcsusp.WheelLoad.from_engineering(fz=5000.0)
OUTPUTS = ["toe_deg", "camber_deg", "wheel_centre_mm.x", "wheel_centre_mm.y", "wheel_centre_mm.z"]


@pytest.fixture(scope="module")
def truth_targets(compliant):
    """Targets computed from a variant with other rates of two bushings: the optimum (every
    goal met exactly) exists by construction."""
    truth = S.with_rates(compliant, {
        "lower_rear_inner": {"k_trans": [3200e3 * 1.5, 420e3 * 0.6, 250e3 * 1.3]},
        "upper_front_inner": {"k_trans": [2200e3 * 0.7, 2200e3 * 1.2, 250e3]}})
    values = S.evaluate_outputs(solve(truth, load=LOAD), OUTPUTS)
    return {"target": [{"output": o, "goal": float(v), "weight": 0.1 if o.endswith("deg") else 1.0,
                        "load": {"fz": 5000.0}} for o, v in zip(OUTPUTS, values)],
            "variables": {"include": ["bushings.*.k_trans.*", "bushings.*.k_rot.*"]}}


@pytest.mark.parametrize("method", ["goal", "lsq"])
def test_known_optimum_is_reached_and_the_written_model_reproduces_it(compliant, truth_targets, method, tmp_path):
    """From the shipped rates, both methods meet five goals that a variant reaches (24 rates);
    the hardpoint file written with the optimised rates, loaded and solved afresh, gives the
    achieved values again (to the 9 digits the file keeps)."""
    problem = O.targets_from_dict(truth_targets)
    res = O.optimise(compliant, problem, method=method)
    assert res.converged, res.message
    for t in res.targets:
        assert t["met"]
        assert abs(t["achieved"] - t["goal"]) <= 1e-3 * t["weight"]
    assert all(h["accepted"] for h in res.history if h["kind"] == "iterate")
    out = O.write_model(res, FIVE_LINK_TOML, tmp_path / "optimised.toml")
    again = solve(kcsusp.load_model(out), load=LOAD)
    assert np.allclose(S.evaluate_outputs(again, OUTPUTS), [t["achieved"] for t in res.targets],
                       rtol=0, atol=1e-6)


def test_bounds_and_ties_are_respected(compliant, truth_targets):
    """Tied rates move by one factor (equal rates stay equal); an absolute bound holds the
    rate it names inside it; every rate stays in its relative bounds."""
    raw = dict(truth_targets)
    raw["variables"] = {"include": ["bushings.*.k_trans.*"],
                        "bounds": {"relative": [0.5, 2.0], "bushings.lower_rear_inner.k_trans.y": [380.0, 450.0]},
                        "tie": [["bushings.upper_front_inner.k_trans.x", "bushings.upper_front_inner.k_trans.y"]]}
    res = O.optimise(compliant, O.targets_from_dict(raw), method="goal")
    v = {r["name"]: r for r in res.variables}
    assert len(v) == 12
    assert v["bushings.upper_front_inner.k_trans.x"]["optimised"] == pytest.approx(
        v["bushings.upper_front_inner.k_trans.y"]["optimised"], rel=1e-12)
    y = v["bushings.lower_rear_inner.k_trans.y"]
    assert (y["lower"], y["upper"]) == pytest.approx((380.0, 450.0))
    for r in v.values():
        assert r["lower"] * (1 - 1e-9) <= r["optimised"] <= r["upper"] * (1 + 1e-9)
        assert r["lower"] >= 0.5 * r["initial"] * (1 - 1e-12) and r["upper"] <= 2.0 * r["initial"] * (1 + 1e-12)
    # the truth needs lower_rear_inner k_trans.y at 0.6x (252 N/mm): out of its bound, so it ends there
    assert y["at_bound"] and y["optimised"] == pytest.approx(380.0, rel=1e-6)


def test_conflicting_targets_are_reported_with_by_how_much(compliant):
    """Two goals for the same toe under the same load cannot both be met: goal attainment
    splits the difference (equal weights: half each way) and says so."""
    eq = solve(compliant, load=LOAD)
    toe = S.evaluate_outputs(eq, ["toe_deg"])[0]
    raw = {"target": [{"output": "toe_deg", "goal": toe + 0.004, "weight": 0.1, "load": {"fz": 5000.0}},
                      {"output": "toe_deg", "goal": toe - 0.004, "weight": 0.1, "load": {"fz": 5000.0}}],
           "variables": {"include": ["bushings.lower_rear_inner.k_trans.*"]}}
    res = O.optimise(compliant, O.targets_from_dict(raw))
    assert not res.converged
    assert "targets not met" in res.message and "toe_deg" in res.message and "off by" in res.message
    misses = sorted(t["miss"] for t in res.targets)
    assert misses == pytest.approx([-0.004, 0.004], abs=1e-6)


def test_a_variant_that_folds_is_rejected_never_used():
    """A wheel-centre goal that pulls the spring rate toward variants with no equilibrium
    under 6 kN (past the mechanism's travel): those trial variants are rejected and recorded,
    every iterate is a converged equilibrium, and the goal that lies short of the fold is met.
    On the five-link in its original layout, whose fold the 250 mm goal was set against."""
    compliant = kcsusp.load_model(ROOT / "tests" / "data" / "five_link_original_layout.toml", mode="compliant")
    raw = {"target": [{"output": "wheel_centre_mm.z", "goal": 250.0, "weight": 1.0, "load": {"fz": 6000.0}}],
           "variables": {"include": ["spring.rate"], "bounds": {"relative": [0.02, 2.0]}}}
    quick = SolveOptions(limit_tolerance=2e-2, max_iterations=25)  # a fold is bracketed after a few halvings
    res = O.optimise(compliant, O.targets_from_dict(raw), method="goal", solve_options=quick)
    assert res.rejected >= 1
    assert any(not h["accepted"] and "fold" in h.get("reason", "") for h in res.history)
    assert all(h["accepted"] for h in res.history if h["kind"] in ("iterate", "final"))
    assert res.converged, res.message
    stiff = res.variables[0]["optimised"]
    eq = solve(S.with_rates(compliant, {"spring": stiff * 1e3}), load=kcsusp.WheelLoad.from_engineering(fz=6000.0))
    assert eq.converged and S.evaluate_outputs(eq, ["wheel_centre_mm.z"])[0] == pytest.approx(250.0, abs=1e-3)


def test_targets_file_errors_name_the_field(tmp_path):
    """Unknown keys, a missing goal, a bad sense or bound are one-line ModelFileErrors."""
    bad = [("[[target]]\noutput = 'toe_deg'\ngoal = 1\nwieght = 2\n", "unknown key 'wieght'"),
           ("[[target]]\noutput = 'toe_deg'\n", "give a goal or a band"),
           ("[[target]]\noutput = 'toe_deg'\ngoal = 1\nsense = 'below'\n", "sense must be one of"),
           ("[[target]]\noutput = 'toe_deg'\ngoal = 1\n[variables]\nbounds = { relative = [2.0, 1.0] }\n",
            "0 < lo <= hi")]
    for text, msg in bad:
        p = tmp_path / "t.toml"
        p.write_text(text)
        with pytest.raises(ModelFileError, match=msg):
            O.load_targets(p)


def test_cli_optimize_on_the_shipped_targets_writes_a_model_kc_accepts(tmp_path, capsys):
    """``kcsusp optimize`` on the shipped five-link targets: every goal met, the JSON object
    as documented, tables and plot written, and the optimised hardpoint file is a model that
    ``kcsusp solve`` and ``kcsusp kc`` accept, reproducing the achieved values."""
    from kcsusp.cli import main

    targets = ROOT / "models" / "five_link_targets.toml"
    code = main(["optimize", str(FIVE_LINK_TOML), str(targets), "--out", str(tmp_path), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["converged"], d["message"]
    assert [t["output"] for t in d["targets"]] == OUTPUTS
    assert {"name", "initial", "optimised", "lower", "upper", "unit"} <= set(d["variables"][0])
    for name in ("targets.csv", "targets.parquet", "variables.csv", "history.csv", "convergence.png",
                 "urdf/five_link_optimised.urdf"):
        assert (tmp_path / name).exists(), name
    model = d["model_file"]
    assert main(["solve", model, "--fz", "5000", "--json"]) == 0
    solved = json.loads(capsys.readouterr().out)
    for t in d["targets"]:
        head, *rest = t["output"].split(".")
        value = solved[head] if not rest else solved[head]["xyz".index(rest[0])]
        assert value == pytest.approx(t["achieved"], abs=1e-6)
    assert main(["kc", model, "--tests", "lateral", "--no-plots", "--quiet", "--out", str(tmp_path / "kc")]) == 0


def test_targets_in_both_modes_recover_the_rates_that_made_them(compliant, kinematic):
    """A kinematic-mode target (only the spring rate acts there) and a compliant one under
    another load: the spring rate and the bushing rate that produced the goals come back."""
    truth_k = S.with_rates(kinematic, {"spring": 110e3})
    truth_c = S.with_rates(compliant, {"spring": 110e3, "lower_rear_inner": {"k_trans": [3200e3, 300e3, 250e3]}})
    z = S.evaluate_outputs(solve(truth_k, load=LOAD), ["wheel_centre_mm.z"])[0]
    lateral = kcsusp.WheelLoad.from_engineering(fz=5000.0, fy=2000.0)
    toe = S.evaluate_outputs(solve(truth_c, load=lateral), ["toe_deg"])[0]
    raw = {"target": [{"output": "wheel_centre_mm.z", "goal": float(z), "weight": 1.0, "mode": "kinematic",
                       "load": {"fz": 5000.0}},
                      {"output": "toe_deg", "goal": float(toe), "weight": 0.1, "load": {"fz": 5000.0, "fy": 2000.0}}],
           "variables": {"include": ["spring.rate", "bushings.lower_rear_inner.k_trans.y"]}}
    res = O.optimise({"compliant": compliant, "kinematic": kinematic}, O.targets_from_dict(raw))
    assert res.converged, res.message
    got = {v["name"]: v["optimised"] for v in res.variables}
    assert got["spring.rate"] == pytest.approx(110.0, rel=1e-6)
    assert got["bushings.lower_rear_inner.k_trans.y"] == pytest.approx(300.0, rel=1e-5)


HP_TRUTH = {"hardpoints.tierod_inner.z": 1.5, "hardpoints.upper_front_inner.y": -2.0}


@pytest.fixture(scope="module")
def hardpoint_targets(kinematic):
    """Toe and camber at +/-50 mm of rig travel of a variant with the tie-rod inner point
    1.5 mm higher and the upper front inner point 2 mm inboard: an optimum by construction."""
    spec = S.model_spec(kinematic)
    allp = {p.name: p for p in S.parameters(kinematic, kinds=("hardpoints",), spec=spec)}
    build = O._Builder({"kinematic": kinematic}, spec, [allp[n] for n in HP_TRUTH])
    truth = build.model("kinematic", [allp[n].si_value + 1e-3 * d for n, d in HP_TRUTH.items()])
    targets = []
    for wt in (50.0, -50.0):
        e = solve(truth, wheel_travel=wt * 1e-3)
        for name, value in (("toe_deg", np.degrees(e.toe)), ("camber_deg", np.degrees(e.camber))):
            targets.append({"output": name, "goal": float(value), "weight": 1.0, "mode": "kinematic",
                            "load": {"wheel_travel": wt}})
    return targets


def test_hardpoint_coordinates_are_optimised_to_a_known_optimum_and_written(kinematic, compliant,
                                                                             hardpoint_targets, tmp_path):
    """Hardpoint coordinates as variables (offsets in mm from the file's value): the
    construction's offsets are recovered, every target met, and the written hardpoint file
    (coordinates in the file's units) reproduces the achieved toe and camber."""
    prob = O.targets_from_dict({"target": hardpoint_targets, "variables": {"include": list(HP_TRUTH)}})
    r = O.optimise({"kinematic": kinematic, "compliant": compliant}, prob)
    assert r.converged, r.message
    got = {v["name"]: v["optimised"] - v["initial"] for v in r.variables}
    for name, d in HP_TRUTH.items():
        assert got[name] == pytest.approx(d, abs=1e-4)
    out = O.write_model(r, FIVE_LINK_TOML, tmp_path / "opt.toml")
    again = kcsusp.load_model(out, mode="kinematic")
    for t, row in zip(hardpoint_targets, r.targets):
        e = solve(again, wheel_travel=t["load"]["wheel_travel"] * 1e-3)
        value = np.degrees(e.toe if t["output"] == "toe_deg" else e.camber)
        assert value == pytest.approx(row["achieved"], abs=1e-8)
        assert value == pytest.approx(t["goal"], abs=1e-6)
    assert "upper_front_inner = [60, 378" in out.read_text()


def test_hardpoint_offset_bounds_hold_and_mixed_ties_are_refused(kinematic, compliant, hardpoint_targets):
    """With the offsets bounded to +/-1 mm the tie-rod point stops on its bound (its truth
    is +1.5 mm) and the targets it cannot reach are named; a tie of a rate with a
    coordinate and a bad offset bound are clear errors."""
    prob = O.targets_from_dict({"target": hardpoint_targets,
                                "variables": {"include": list(HP_TRUTH), "bounds": {"offset": [-3.0, 1.0]}}})
    r = O.optimise({"kinematic": kinematic, "compliant": compliant}, prob)
    row = next(v for v in r.variables if v["name"] == "hardpoints.tierod_inner.z")
    assert row["optimised"] - row["initial"] == pytest.approx(1.0, abs=1e-9) and row["at_bound"]
    assert row["upper"] == pytest.approx(row["initial"] + 1.0)
    assert not r.converged and "targets not met" in r.message
    with pytest.raises(ModelFileError, match="offset"):
        O.targets_from_dict({"target": hardpoint_targets, "variables": {"bounds": {"offset": [1.0, 2.0]}}})
    prob = O.targets_from_dict({"target": hardpoint_targets, "variables": {
        "include": ["spring.rate", "hardpoints.tierod_inner.z"],
        "tie": [["spring.rate", "hardpoints.tierod_inner.z"]]}})
    with pytest.raises(kcsusp.errors.InputError, match="mixes factors .* and lengths .*hardpoint coordinates"):
        O.optimise({"kinematic": kinematic, "compliant": compliant}, prob)


def test_a_targets_file_beside_the_models_is_told_apart_and_used(tmp_path, capsys):
    """The shipped targets file sits in models/ beside the model files: it is a targets
    file (``[[target]]``, no ``[model]``) and no listing of the models holds it, whatever its
    name; a file that does not parse stays a model file (loading it names its error);
    ``kcsusp kc MODEL --targets`` reads it from there."""
    import shutil

    from kcsusp.cli import main
    from kcsusp.shipped import is_targets_file, model_files, shipped_models, targets_files

    shipped = ROOT / "models" / "five_link_targets.toml"
    assert is_targets_file(shipped) and not is_targets_file(FIVE_LINK_TOML)
    assert shipped not in model_files(ROOT / "models") and FIVE_LINK_TOML in model_files(ROOT / "models")
    assert targets_files(ROOT / "models") == [shipped]
    assert "five_link_targets" not in shipped_models()
    assert main(["models"]) == 0
    assert "five_link_targets" not in capsys.readouterr().out
    folder = tmp_path / "models"
    folder.mkdir()
    shutil.copy(FIVE_LINK_TOML, folder / "a.toml")
    shutil.copy(shipped, folder / "goals.toml")  # the rule reads the content, not the name
    (folder / "broken.toml").write_text("[[target]\n")
    (folder / "b_targets.toml").write_text((folder / "a.toml").read_text())  # a model, whatever its name
    assert [p.name for p in model_files(folder)] == ["a.toml", "b_targets.toml", "broken.toml"]
    assert [p.name for p in targets_files(folder)] == ["goals.toml"]
    out = tmp_path / "kc"
    assert main(["kc", str(FIVE_LINK_TOML), "--targets", str(shipped), "--tests", "bounce", "--no-plots",
                 "--quiet", "--out", str(out)]) == 0
    import pandas as pd

    m = pd.read_csv(out / "metrics.csv")
    rows = m[m.test == "targets"]
    assert sorted(rows.metric) == sorted(OUTPUTS)
