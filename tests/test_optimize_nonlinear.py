"""Optimisation of the nonlinear elements' parameters (kcsusp.optimize with ``[variables]``
patterns over ``stops.<name>.gap|factor``, ``bushings.<name>.scale_<dir>``,
``spring.scale``): a known optimum by construction, bounds, the written model.

Global ISO frame, engineering units at the edges (mm, N, deg; factors dimensionless).
"""

from __future__ import annotations

import numpy as np
import pytest

import kcsusp
from kcsusp import optimize as O
from kcsusp import sensitivity as S
from kcsusp.errors import InputError, ModelFileError
from kcsusp.solve import solve
from tests.conftest import ROOT

STOPS_TOML = ROOT / "models" / "five_link_stops.toml"
W = kcsusp.WheelLoad.from_engineering
#: the bump stop carries part of 9 kN (engaged); the lateral table of the lower rear link's
#: bushing carries 3 kN of side force
CASES = [({"fz": 9000.0}, ["wheel_centre_mm.z", "spring_force_N"]),
         ({"fz": 4000.0, "fy": 3000.0}, ["wheel_centre_mm.y", "toe_deg"])]
GAP, SCALE = 26.0, 1.3  # [mm], [-] the variant the targets come from (file: 30 mm, 1)


@pytest.fixture(scope="module")
def stops_model():
    return kcsusp.load_model(STOPS_TOML, mode="compliant")


def _truth(susp):
    params = {p.name: p for p in S.parameters(susp, kinds=("nonlinear",))}
    truth = S.variant(susp, params["stops.bump_stop.gap"], GAP * 1e-3)
    truth = S.variant(truth, params["bushings.lower_rear_inner.scale_y"], SCALE)
    return truth


def _targets(susp):
    truth = _truth(susp)
    rows = []
    for load, outs in CASES:
        values = S.evaluate_outputs(solve(truth, load=W(**load)), outs)
        rows += [{"output": o, "goal": float(v), "weight": 0.1 if o.endswith("deg") else 1.0, "load": load}
                 for o, v in zip(outs, values)]
    return {"target": rows,
            "variables": {"include": ["stops.bump_stop.gap", "bushings.lower_rear_inner.scale_y"],
                          "bounds": {"relative": [0.5, 2.0], "stops.bump_stop.gap": [20.0, 40.0]}}}


@pytest.mark.parametrize("method", ["goal", "lsq"])
def test_stop_gap_and_table_scale_are_recovered_and_the_written_model_reproduces_them(stops_model, method,
                                                                                     tmp_path):
    """Targets from the five-link with stops whose bump-stop gap is 26 mm (file: 30) and
    whose lower rear bushing's lateral table is 1.3 times the file's: from the file's values
    the optimiser meets every goal and recovers both parameters; the written model file
    (gap and scaled table ordinates in the file's units), loaded and solved afresh,
    reproduces the achieved values."""
    problem = O.targets_from_dict(_targets(stops_model))
    res = O.optimise(stops_model, problem, method=method)
    assert res.converged, res.message
    got = {v["name"]: v["optimised"] for v in res.variables}
    # the goals pin both parameters: 4 targets, 2 unknowns; the goals' tolerance (1e-3 of
    # the weight) allows a few um of gap and a few 1e-4 of scale
    assert got["stops.bump_stop.gap"] == pytest.approx(GAP, abs=2e-2)
    assert got["bushings.lower_rear_inner.scale_y"] == pytest.approx(SCALE, abs=2e-3)
    for t in res.targets:
        assert t["met"] and abs(t["achieved"] - t["goal"]) <= 1e-3 * t["weight"]
    out = O.write_model(res, STOPS_TOML, tmp_path / "optimised.toml")
    again = kcsusp.load_model(out)
    achieved = {(t["output"], tuple(sorted(t["load"].items()))): t["achieved"] for t in res.targets}
    for load, outs in CASES:
        values = S.evaluate_outputs(solve(again, load=W(**load)), outs)
        for o, v in zip(outs, values):
            # the file keeps 12 digits of the gap and of each table ordinate
            assert v == pytest.approx(achieved[(o, tuple(sorted(load.items())))], rel=1e-8, abs=1e-8)
    text = out.read_text()
    assert f"gap = {got['stops.bump_stop.gap']:.12g}" in text


def test_gap_bounds_hold_and_a_gap_never_goes_below_zero(stops_model):
    """A goal the gap cannot reach inside its bounds ends at the bound with the miss stated;
    the default offset bounds of a gap stop at 0; a negative gap bound is refused."""
    raw = _targets(stops_model)
    raw["target"] = [t for t in raw["target"] if t["output"] == "wheel_centre_mm.z"]
    raw["variables"] = {"include": ["stops.bump_stop.gap"], "bounds": {"stops.bump_stop.gap": [28.0, 40.0]}}
    res = O.optimise(stops_model, O.targets_from_dict(raw))
    (v,) = res.variables
    assert v["optimised"] == pytest.approx(28.0, abs=1e-6) and v["at_bound"]
    assert not res.converged and "wheel_centre_mm.z" in res.message
    wide = {"include": ["stops.*.gap"], "bounds": {"offset": [-100.0, 5.0]}}
    params, groups, lo, hi = O._variables(stops_model, O.targets_from_dict(
        {"target": raw["target"], "variables": wide}).variables)
    assert {p.name for p in params} == {"stops.bump_stop.gap", "stops.rebound_stop.gap"}
    for k, members in enumerate(groups):  # the offset's lower end stops at a closed gap
        assert params[members[0]].value + lo[k] == pytest.approx(0.0)
    negative = {"include": ["stops.*.gap"], "bounds": {"stops.bump_stop.gap": [-1.0, 5.0]}}
    with pytest.raises(ModelFileError, match="0 <= lo"):
        O.targets_from_dict({"target": raw["target"], "variables": negative})
    with pytest.raises(InputError, match="stops.<name>.factor"):
        O.optimise(stops_model, O.targets_from_dict({"target": raw["target"],
                                                     "variables": {"include": ["stops.*.gapp"]}}))


def test_hardpoint_gradients_hold_the_iterates_stop_gap(stops_model):
    """With a hardpoint coordinate and a stop gap both variables, the coordinate's gradient
    is taken on this iterate's variant (its gap, not the file's): at a gap of 24 mm (file:
    30) under 9 kN, the bump stop engaged, the optimiser's gradient matches central
    differences of its own target values (steps of 1 um of both; the differences'
    truncation and round-off are ~1e-6 relative, the file's-gap gradient was 28 % off)."""
    raw = {"target": [{"output": o, "goal": 0.0, "weight": 1.0, "load": {"fz": 9000.0}}
                      for o in ("wheel_centre_mm.z", "toe_deg")],
           "variables": {"include": ["hardpoints.spring_lower.z", "stops.bump_stop.gap"]}}
    prob = O.targets_from_dict(raw)
    spec = S.model_spec(stops_model)
    params, *_ = O._variables(stops_model, prob.variables, spec)
    builder = O._Builder({"compliant": stops_model}, spec, params)
    cases = {prob.targets[0].case(): [0, 1]}

    def evaluate(values):
        return O._evaluate({"compliant": stops_model}, params, values, prob.targets, cases, set(), {}, None, builder)

    values = [p.si_value if p.kind != "nonlinear" else 24e-3 for p in params]
    F, G = evaluate(values)
    for j in range(len(params)):
        h = 1e-6
        up, down = list(values), list(values)
        up[j] += h
        down[j] -= h
        fd = (evaluate(up)[0] - evaluate(down)[0]) / (2 * h)
        assert G[:, j] == pytest.approx(fd, rel=1e-4), params[j].name
