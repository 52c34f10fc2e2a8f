"""Property tests (hypothesis) of the solver's answer on every shipped model and on five-link
geometries with hardpoints moved by up to 5 mm: a result is either converged, balanced to
1e-9 and on the design assembly branch, or flagged with a status and a message; and the same
inputs solved three ways (cold, warm from a point of their path, after a failed solve) give
the same answer."""

import re
from pathlib import Path

import numpy as np
import tomllib
from hypothesis import HealthCheck, given, settings, strategies as st

import kcsusp
from kcsusp import path as P
from kcsusp.solve import solve
from kcsusp.shipped import model_files

from balance import assert_balanced
from conftest import ROOT

W = kcsusp.WheelLoad.from_engineering
MODELS = model_files(ROOT / "models")
_CACHE = {}
FLAGGED = ("fold", "lock-up", "unstable", "no-convergence")


def _model(path, mode):
    key = (str(path), mode)
    if key not in _CACHE:
        _CACHE[key] = kcsusp.load_model(path, mode=mode)
    return _CACHE[key]


def _check(susp, res):
    if not res.converged:
        assert res.status in FLAGGED and res.message
        if res.status in ("fold", "lock-up"):
            assert res.last_equilibrium is not None and res.limit is not None
        return False
    if not susp.is_axle and res.inputs.wheel_travel is None:
        assert_balanced(res)
    kin = susp.kinematics(res.q)
    nclos = sum(c.size for c in susp.closures)
    assert P._sign_of(susp, kin, None, res.tangent[1][:nclos] if nclos else np.zeros((0, susp.nv))) \
        == P.design_sign(susp)
    return True


def _same(a, b):
    ha, hb = a.hardpoints(), b.hardpoints()
    assert max(np.max(np.abs(ha[k] - hb[k])) for k in ha) * 1e3 < 1e-9
    assert abs(np.degrees(a.toe - b.toe)) < 1e-9 and abs(np.degrees(a.camber - b.camber)) < 1e-9


def _three_ways(susp, kwargs, res):
    """Warm from the point halfway along the path, and again after a solve that fails."""
    start = P.start_inputs(susp, res.inputs)
    half = start.blend(res.inputs, 0.5)
    mid = solve(susp, load=half.load, rack_travel=half.rack_travel, wheel_travel=half.wheel_travel)
    if mid.converged:
        _same(solve(susp, warm_start=mid, **kwargs), res)
    solve(susp, load=W(fz=80000.0))
    _same(solve(susp, **kwargs), res)


inputs = st.fixed_dictionaries({
    "fx": st.floats(-4000, 4000), "fy": st.floats(-4000, 4000), "fz": st.floats(-2000, 12000),
    "mz": st.floats(-300, 300), "traction": st.floats(-3000, 3000),
    "rack_mm": st.floats(-30, 30), "travel_mm": st.one_of(st.none(), st.floats(-120, 120)),
})


@settings(max_examples=24, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(model=st.sampled_from(MODELS), mode=st.sampled_from(["kinematic", "compliant"]), x=inputs)
def test_every_answer_balanced_on_branch_or_flagged(model, mode, x):
    """Random combined loads, rack and wheel travel on every shipped model and mode."""
    susp = _model(model, mode)
    rack = x["rack_mm"] * 1e-3 if susp.rack is not None else 0.0
    travel = None if x["travel_mm"] is None else x["travel_mm"] * 1e-3
    load = W(fx=x["fx"], fy=x["fy"], fz=x["fz"] if travel is None else 0.0, mz=x["mz"], traction=x["traction"])
    kwargs = dict(load=load, rack_travel=rack, wheel_travel=travel)
    res = solve(susp, **kwargs)
    if _check(susp, res):
        _three_ways(susp, kwargs, res)


def _perturbed(seed: int) -> Path:
    rng = np.random.default_rng(seed)
    text = (ROOT / "models" / "five_link.toml").read_text()
    raw = tomllib.loads(text)
    for name, xyz in raw["hardpoints"].items():
        new = [v + float(rng.uniform(-5.0, 5.0)) for v in xyz]
        text = re.sub(rf"^{name}\s*=\s*\[[^\]]*\]", f"{name} = [{new[0]!r}, {new[1]!r}, {new[2]!r}]", text,
                      flags=re.M)
    path = Path(f"/tmp/kcsusp_perturbed_{seed}.toml")
    path.write_text(text)
    return path


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), mode=st.sampled_from(["kinematic", "compliant"]),
       fz=st.floats(0, 9000), fy=st.floats(-3000, 3000))
def test_perturbed_five_links_balanced_on_branch_or_flagged(seed, mode, fz, fy):
    """Five-link hardpoints moved by up to 5 mm: converged and balanced, or flagged."""
    path = _perturbed(seed)
    try:
        susp = kcsusp.load_model(path, mode=mode)
    except kcsusp.KcsuspError as exc:  # a perturbed file the loader refuses says why
        assert str(exc)
        return
    finally:
        path.unlink()
    res = solve(susp, load=W(fz=fz, fy=fy))
    if _check(susp, res):
        _three_ways(susp, dict(load=W(fz=fz, fy=fy)), res)
