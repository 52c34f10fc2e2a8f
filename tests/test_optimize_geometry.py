"""Bushing orientation angles and the wheel radius as optimiser variables (kcsusp.optimize
with ``[variables]`` patterns over ``bushings.<name>.orientation_zyx.z|y|x`` and
``wheel.radius``): a known optimum by construction, absolute bounds only, the written model
in the form its file gives the orientation.

Global ISO frame, engineering units at the edges (mm, N, deg).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import kcsusp
from kcsusp import optimize as O
from kcsusp import sensitivity as S
from kcsusp.errors import InputError, ModelFileError
from kcsusp.solve import solve
from tests.conftest import FIVE_LINK_TOML

W = kcsusp.WheelLoad.from_engineering
#: the variant the goals come from: the lower rear link's chassis bushing turned 8 deg about
#: z (its stiff axis swings towards the link; the file: 0 deg) and a 336 mm wheel (file: 330)
ANGLE, RADIUS = "bushings.lower_rear_inner.orientation_zyx.z", "wheel.radius"
TRUTH = {ANGLE: 8.0, RADIUS: 336.0}
OUTPUTS = ["toe_deg", "camber_deg", "wheel_centre_mm.x", "wheel_centre_mm.y", "wheel_centre_mm.z"]
LOADS = [{"fz": 5000.0}, {"fz": 4000.0, "fy": 3000.0}]
BOUNDS = {"bushings.*.orientation_zyx.*": [-20.0, 20.0], RADIUS: [300.0, 360.0]}


def _variant(susp, values: dict):
    """``susp`` rebuilt with the geometric parameters ``values`` [deg, mm]."""
    spec = S.model_spec(susp)
    allp = {p.name: p for p in S.parameters(susp, kinds=("orientation", "wheel"), spec=spec)}
    build = O._Builder({susp.mode: susp}, spec, [allp[n] for n in values])
    return build.model(susp.mode, [allp[n].si_per_unit * v for n, v in values.items()])


@pytest.fixture(scope="module")
def geometry_targets(compliant):
    truth = _variant(compliant, TRUTH)
    rows = []
    for load in LOADS:
        values = S.evaluate_outputs(solve(truth, load=W(**load)), OUTPUTS)
        rows += [{"output": o, "goal": float(v), "weight": 0.1 if o.endswith("deg") else 1.0, "load": load}
                 for o, v in zip(OUTPUTS, values)]
    return rows


@pytest.fixture(scope="module")
def optimised(compliant, geometry_targets):
    problem = O.targets_from_dict({"target": geometry_targets,
                                   "variables": {"include": list(TRUTH), "bounds": BOUNDS}})
    t0 = time.process_time()
    res = O.optimise(compliant, problem)
    cpu = time.process_time() - t0
    print(f"\norientation + wheel radius: {res.iterations} iterations, {res.evaluations} evaluations, "
          f"{cpu:.2f} s CPU; " + ", ".join(f"{v['name']} = {v['optimised']:.12g} {v['unit']} (truth "
                                           f"{TRUTH[v['name']]:g})" for v in res.variables))
    return res


def _file_forms(tmp_path) -> dict:
    """The five-link's file with the lower rear bushing's orientation as shipped (ZYX angles
    of 0), as a z axis (no x axis: its default) and left at its default (no key)."""
    text = FIVE_LINK_TOML.read_text()
    head, tail = text.split("[bushings.lower_rear_inner]")
    line = "orientation_zyx = [0.0, 0.0, 0.0]"
    assert tail.count(line) == 1
    forms = {"zyx": text, "axis": head + "[bushings.lower_rear_inner]" + tail.replace(line, "z_axis = [0.0, 0.0, 2.0]"),
             "default": head + "[bushings.lower_rear_inner]" + tail.replace(line + "\n", "")}
    out = {}
    for name, t in forms.items():
        p = tmp_path / f"five_link_{name}.toml"
        p.write_text(t)
        out[name] = p
    return out


def test_orientation_angle_and_wheel_radius_are_recovered_and_written(compliant, optimised, tmp_path):
    """Ten goals (toe, camber, wheel centre under 5 kN vertical and under 4 kN vertical with
    3 kN lateral) of a variant whose lower rear bushing is turned 8 deg about z and whose
    wheel radius is 336 mm: from the file's 0 deg and 330 mm the optimiser meets every goal
    and recovers both; the written model, in each form a file may give the orientation in,
    loaded and solved afresh, reproduces the achieved values."""
    res = optimised
    assert res.converged, res.message
    got = {v["name"]: v["optimised"] for v in res.variables}
    # 10 goals, 2 unknowns, met to 1e-3 of the weight: the angle to ~1e-3 deg, the radius to
    # ~1e-2 mm (d wheel_centre_mm.x / d radius is ~0.1 mm/mm)
    assert got[ANGLE] == pytest.approx(TRUTH[ANGLE], abs=1e-3)
    assert got[RADIUS] == pytest.approx(TRUTH[RADIUS], abs=1e-2)
    for t in res.targets:
        assert t["met"] and abs(t["achieved"] - t["goal"]) <= 1e-3 * t["weight"]
    assert set(res.orientations) == {"lower_rear_inner"} and res.wheel_radius_mm == pytest.approx(got[RADIUS])
    achieved = {(t["output"], tuple(sorted(t["load"].items()))): t["achieved"] for t in res.targets}
    for form, path in _file_forms(tmp_path).items():
        out = O.write_model(res, path, tmp_path / f"optimised_{form}.toml")
        text = out.read_text()
        section = text.split("[bushings.lower_rear_inner]")[1].split("\n[")[0]
        if form == "axis":
            assert "z_axis = [" in section and "x_axis = [" in section and "orientation_zyx" not in section
        else:
            assert f"orientation_zyx = [{got[ANGLE]:.12g}, 0, 0]" in section
        assert f"radius = {got[RADIUS]:.12g}" in text
        again = kcsusp.load_model(out)
        for load in LOADS:
            values = S.evaluate_outputs(solve(again, load=W(**load)), OUTPUTS)
            for o, v in zip(OUTPUTS, values):
                # the file keeps 12 digits of the angle (or axes) and of the radius
                assert v == pytest.approx(achieved[(o, tuple(sorted(load.items())))], rel=0, abs=1e-8), (form, o)


def test_orientation_and_radius_bounds_are_absolute_and_checked(compliant, geometry_targets):
    """An angle and the wheel radius take absolute bounds only (deg, mm): without one, or
    with only relative bounds, a clear error names the variable; a pitch bound reaching
    +/-90 deg, a non-positive radius and a tie of an angle with a length are refused; the
    bounds in the variable rows are the given ones; a pattern over a bushing's rates does
    not take in its orientation."""
    def problem(variables):
        return O.targets_from_dict({"target": geometry_targets, "variables": variables})

    for variables in ({"include": [ANGLE]}, {"include": [RADIUS], "bounds": {"relative": [0.5, 2.0]}}):
        with pytest.raises(InputError, match=r"needs an absolute bound in (deg|mm)"):
            O._variables(compliant, problem(variables).variables)
    pitch = "bushings.lower_rear_inner.orientation_zyx.y"
    with pytest.raises(InputError, match=r"within \[-89, 89\] deg .*pitch"):
        O._variables(compliant, problem({"include": [pitch], "bounds": {pitch: [-95.0, 10.0]}}).variables)
    with pytest.raises(ModelFileError, match="0 < lo"):
        problem({"include": [RADIUS], "bounds": {RADIUS: [-1.0, 400.0]}})
    with pytest.raises(InputError, match="mixes angles"):
        O._variables(compliant, problem({"include": [ANGLE, "hardpoints.tierod_inner.z"],
                                         "bounds": BOUNDS, "tie": [[ANGLE, "hardpoints.tierod_inner.z"]]}).variables)
    params, groups, lo, hi = O._variables(compliant, problem({"include": list(TRUTH),
                                                               "bounds": {ANGLE: [-3.0, 12.0], RADIUS: [320.0, 345.0]}}).variables)
    got = {params[g[0]].name: (lo[k] + params[g[0]].value, hi[k] + params[g[0]].value) for k, g in enumerate(groups)}
    assert got == {ANGLE: (-3.0, 12.0), RADIUS: (320.0, 345.0)}
    params, *_ = O._variables(compliant, problem({"include": ["bushings.lower_rear_inner.*"]}).variables)
    assert params and not any("orientation" in p.name for p in params)


def test_an_angle_bound_holds_and_the_miss_is_stated(compliant, geometry_targets):
    """With the angle bounded to at most 5 deg (its truth: 8) and the radius fixed, the angle
    stops on its bound and the targets it cannot reach are named with their misses."""
    raw = {"target": geometry_targets[:5], "variables": {"include": [ANGLE], "bounds": {ANGLE: [-5.0, 5.0]}}}
    res = O.optimise(compliant, O.targets_from_dict(raw))
    (v,) = res.variables
    assert v["optimised"] == pytest.approx(5.0, abs=1e-6) and v["at_bound"]
    assert not res.converged and "targets not met" in res.message and "off by" in res.message


def test_hardpoint_gradients_on_the_iterate_varied_in_place(monkeypatch):
    """With two hardpoint coordinates and a bushing rate as variables (no stops or tables),
    the geometric partials are taken on the iterate's model varied in place; at an iterate
    away from the file (rate x 1.5, both points moved 2 mm) the optimiser's gradient matches
    central differences of its own target values (1 um and 0.1 % steps) to 1e-4."""
    susp = kcsusp.load_model(FIVE_LINK_TOML, mode="compliant")
    raw = {"target": [{"output": o, "goal": 0.0, "weight": 1.0, "load": {"fz": 4000.0, "fy": 1500.0}}
                      for o in ("toe_deg", "camber_deg", "wheel_centre_mm.y")],
           "variables": {"include": ["hardpoints.lower_rear_inner.y", "hardpoints.upper_front_outer.z",
                                     "bushings.lower_rear_inner.k_trans.y"]}}
    prob = O.targets_from_dict(raw)
    spec = S.model_spec(susp)
    params, *_ = O._variables(susp, prob.variables, spec)
    builder = O._Builder({"compliant": susp}, spec, params)
    cases = {prob.targets[0].case(): [0, 1, 2]}
    used = []
    real = S._in_place_builder
    monkeypatch.setattr(S, "_in_place_builder", lambda *a: used.append(real(*a)) or used[-1])

    def evaluate(values):
        return O._evaluate({"compliant": susp}, params, values, prob.targets, cases, set(), {}, None, builder)

    values = [p.si_value * 1.5 if p.kind == "bushings" else p.si_value + 2e-3 for p in params]
    F, G = evaluate(values)
    assert used and used[0] is not None
    for j, p in enumerate(params):
        h = 1e-6 if p.kind == "hardpoints" else 1e-3 * values[j]
        up, down = list(values), list(values)
        up[j] += h
        down[j] -= h
        fd = (evaluate(up)[0] - evaluate(down)[0]) / (2 * h)
        assert G[:, j] == pytest.approx(fd, rel=1e-4), p.name
