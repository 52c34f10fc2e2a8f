"""Sensitivities (kcsusp.sensitivity) against finite differences of full re-solves on EVERY
shipped model (models/*.toml), in both modes and on both sides, for every parameter kind the
model has (bushing rates, spring rate, orientation angles, hardpoints, wheel radius, the
nonlinear elements' factors and gaps) and every output (toe, camber, wheel centre, contact
point, spring, hardpoints, bushing forces, moments, deflections and rotations, chassis
reactions).

Sampling (deterministic, cheap): per model and mode, one parameter of each kind, the kinds
split between the two sides (left takes the 1st, 3rd, ... kind, right the 2nd, 4th, ...; the
side swaps from one mode to the other, so every kind is checked on both sides across the
modes), the parameter of a kind taken at a position that moves with the model's index, so
different models check different bushings, directions and hardpoints.

Reference: central differences of re-solved equilibria (solver tolerance 1e-12) of the model
with the parameter moved by +/- h and +/- h/2, Richardson-extrapolated (truncation O(h^4));
h = 1 % of a rate or factor, 25 um of a hardpoint, a gap or the wheel radius, 0.4 mrad of an
angle. The steps are small because outputs bend on a millimetre scale where a link is held in
torsion by a soft bushing (on the four-link, 0.1 mm steps leave 2e-5 of truncation even after
the extrapolation, 25 um leave 7e-8). Their round-off (about 1e-13 of the output's scale
below, and a few times that) is below 1e-7 of most checked differences, but not of an entry
near the negligible threshold: a toe derivative of 7.6e-5 deg/mm on the double pivot (1.3e-6
rad per mm of a 1 rad scale) moved by 1.4e-5 between two solver routes of the same
equilibria at 25 um, while the step pairs 0.1/0.05 mm and 0.4/0.2 mm agree with the KKT value
to 1e-6 and 3e-8. So an entry off by more than the tolerance is checked again against the
step pair four times larger (less round-off, more truncation), and passes if it agrees with
either reference.

Negligible: an entry is checked (relative error <= 1e-5) when the effect of a typical change
of its parameter (1 % of a rate or factor; 1 mm of a hardpoint, gap or the wheel radius; 1 deg
of an angle) is at least 1e-6 of its output's scale. The scale is that of the output's
quantity in this equilibrium, not of the entry itself: forces, the largest force of the
equilibrium (the load, a reaction, a bushing or spring force); moments, that force times the
corner's size (the largest hardpoint distance from the wheel centre), since a reaction moment
about its mount is a difference of moments of that size about the origin and carries their
round-off; lengths, the corner's size; angles, 1 rad. Below that the effect is under a
millionth of what the output is made of, and the reference itself loses digits there. Every
negligible entry must still agree with the reference to 1e-6 of the scale (absolute), so a
derivative the re-solves call zero cannot come out of the KKT system large.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import kcsusp
from kcsusp import sensitivity as S
from kcsusp.solve import SolveOptions, solve
from kcsusp.shipped import model_files
from tests.conftest import ROOT

MODELS = model_files(ROOT / "models")
TIGHT = SolveOptions(tolerance=1e-12)
W = kcsusp.WheelLoad.from_engineering
TOL = 1e-5  # relative error of a checked entry
NEGLIGIBLE = 1e-6  # effect of a typical change / output scale below which an entry is not checked

#: the load case of each model: the shipped corners at 4 kN up, 1.5 kN lateral and 0.5 kN
#: braking; the stop variants where a stop is engaged (bump at 9 kN, rebound under a 1.5 kN
#: pull on the five-link and the double wishbone)
LOADS = {"five_link_stops": dict(fz=9000.0), "double_wishbone_stops": dict(fz=-1500.0)}
#: kinematic mode runs with the rig holding the wheel centre (its multiplier is a reaction)
#: and the rack moved where there is one; on the stop variants to a travel with a stop engaged
#: (the double wishbone's rebound stop engages between -80 and -90 mm: 0.5 kN at -90 mm)
TRAVEL = {"five_link_stops": 0.075, "double_wishbone_stops": -0.095}


def _step(p) -> float:
    """Finite-difference step h [SI] of the reference."""
    if p.kind in ("bushings", "spring") or (p.kind == "nonlinear" and not p.name.endswith(".gap")):
        return 1e-2 * p.si_value
    return 4e-4 if p.kind == "orientation" else 2.5e-5


def _change(p) -> float:
    """A typical change of a parameter [its unit]."""
    if p.kind in ("hardpoints", "wheel", "orientation") or p.name.endswith(".gap"):
        return 1.0
    return abs(p.value) / 100.0


def _scales(eq, outputs, values) -> np.ndarray:
    """The scale of each output's quantity in this equilibrium [its unit] (module docstring)."""
    susp = eq.suspension
    kin = eq.kinematics()
    size = max(float(np.linalg.norm(kin.oMf[f].translation - eq.wheel_centre)) for f in susp.hardpoints.values())
    forces = [abs(v) for (_, u), v in zip(outputs, values) if u == "N"]
    force = max([float(np.abs(eq.inputs.load.force).max())] + forces)
    scale = {"N": force, "N*m": force * size, "mm": size * 1e3, "deg": np.degrees(1.0)}
    return np.array([scale[u] for _, u in outputs])


def _sample(susp, spec, index: int, side: str, mode: str, engaged=()) -> list:
    """One parameter per kind, the kinds split between the sides (module docstring); a
    model with nonlinear elements checks those of its tables and engaged stops (an open
    stop acts on nothing; the other kinds are its base model's)."""
    by_kind = {}
    for p in S.parameters(susp, spec=spec):
        by_kind.setdefault(p.kind, []).append(p)
    if "nonlinear" in by_kind:
        ps = [p for p in by_kind["nonlinear"] if not p.name.startswith("stops.") or p.name.split(".")[1] in engaged]
        return [ps[(index + (side == "right") + 2 * (mode == "kinematic")) % len(ps)]]
    kinds = [k for k in S.KINDS if k in by_kind]
    first = (side == "left") == (mode == "compliant")
    out = []
    for k in kinds[0 if first else 1::2]:
        ps = by_kind[k]
        out.append(ps[(7 * index + 3 * kinds.index(k) + (side == "right")) % len(ps)])
    return out


def _reference(susp, spec, eq, p, names, h=None) -> np.ndarray:
    def central(h):
        vals = []
        for s in (1.0, -1.0):
            e = solve(S.variant(susp, p, p.si_value + s * h, spec=spec), load=eq.inputs.load,
                      rack_travel=eq.inputs.rack_travel, wheel_travel=eq.inputs.wheel_travel, options=TIGHT)
            assert e.converged, (p.name, e.message)
            assert len(e.active_bounds) == len(eq.active_bounds)
            vals.append(S.evaluate_outputs(e, names))
        return (vals[0] - vals[1]) / (2 * h) * p.si_per_unit

    h = _step(p) if h is None else h
    d1, d2 = central(h), central(h / 2)
    return (4 * d2 - d1) / 3


CASES = [pytest.param(path, mode, side, id=f"{path.stem}-{mode}-{side}")
         for path in MODELS for mode in ("compliant", "kinematic") for side in ("left", "right")]


@pytest.mark.parametrize("path, mode, side", CASES)
def test_every_shipped_model_matches_resolves(path: Path, mode: str, side: str):
    index = MODELS.index(path)
    susp = kcsusp.load_model(path, mode=mode, side=side)
    spec = S.model_spec(susp)
    sign = 1.0 if side == "left" else -1.0
    load = W(**LOADS.get(path.stem, dict(fz=4000.0, fy=sign * 1500.0, fx=-500.0)))
    travel = rack = None
    if mode == "kinematic":
        travel = TRAVEL.get(path.stem, 0.02)
        rack = 0.003 if susp.rack is not None else 0.0
    eq = solve(susp, load=load, rack_travel=rack or 0.0, wheel_travel=travel, options=TIGHT)
    assert eq.converged, eq.message
    engaged = {s["name"] for s in eq.to_dict().get("stops", []) if s["engaged"]}
    if path.stem in TRAVEL:  # the stop variants are checked with a stop engaged
        assert engaged
    params = _sample(susp, spec, index, side, mode, engaged)
    assert params
    sens = S.sensitivity(eq, params=params, spec=spec)
    names = [n for n, _ in sens.outputs]
    scale = _scales(eq, sens.outputs, sens.values)
    checked = 0
    for j, p in enumerate(params):
        ref = _reference(susp, spec, eq, p, names)
        got = sens.derivatives[:, j]
        big = np.abs(ref) * _change(p) >= NEGLIGIBLE * scale
        err = np.abs(got - ref)[big] / np.abs(ref)[big]
        if err.size and err.max() > TOL:
            # an entry near the negligible threshold can be drowned in the re-solves' round-off
            # at the small step: its entries are checked against the 4x larger step pair too
            wide = _reference(susp, spec, eq, p, names, h=4 * _step(p))
            err = np.minimum(err, np.abs(got - wide)[big] / np.abs(wide)[big])
        if err.size:
            i = int(np.argmax(err))
            assert err[i] <= TOL, (p.name, np.array(names)[big][i], got[big][i], ref[big][i], err[i])
        small = ~big
        off = np.abs(got - ref)[small] * _change(p) / scale[small]
        if off.size:
            i = int(np.argmax(off))
            assert off[i] <= NEGLIGIBLE, (p.name, np.array(names)[small][i], got[small][i], ref[small][i])
        checked += int(big.sum())
    # something of substance was compared in every case
    assert checked > 0


#: metric derivatives: checked where the effect of a typical change is at least this share of
#: the scale of the metric's quantity (the largest metric of the same unit at this point)
NEGLIGIBLE_METRIC = 1e-4
METRIC_CASES = [pytest.param(path, mode, id=f"{path.stem}-{mode}")
                for path in MODELS if path.stem not in TRAVEL  # the stop variants: their base models
                for mode in ("compliant", "kinematic")]


@pytest.mark.parametrize("path, mode", METRIC_CASES)
def test_compliance_metric_derivatives_match_resolved_metrics_on_every_topology(path: Path, mode: str):
    """The compliance metrics (lateral, braking, traction and aligning compliance, steer and
    camber, wheel and ride rate, rack force) at 4 kN: their derivatives against the metrics of
    re-solved variants (the reference above); one parameter per model and mode, the kind
    cycling over the models (hardpoints first), of two candidates of that kind the one
    whose derivatives are larger (two hardpoints when neither moves the metrics). A metric is a rate of the linearised
    equilibrium, nearly singular where a link is held in torsion by a soft bushing, and its
    re-solved values carry about 1e-11 of their size in round-off; so negligible here is
    an effect below 1e-4 of the metric quantity's scale (the largest metric of its unit at
    this point: a steer metric of a kinematic corner without compliance is a round-off
    size of its own, next to its camber metric). The scale judgment is per unit because
    one metric of a kind can vanish by the layout (a kinematic rack has no aligning-torque
    steer) while the others do not."""
    from kcsusp.rig import compliance_metrics_at

    index = MODELS.index(path)
    susp = kcsusp.load_model(path, mode=mode)
    spec = S.model_spec(susp)
    eq = solve(susp, load=W(fz=4000.0), options=TIGHT)
    assert eq.converged, eq.message
    by_kind = {}
    for p in S.parameters(susp, spec=spec):
        by_kind.setdefault(p.kind, []).append(p)
    # one parameter per case, the kind cycling with the model (a kinematic corner's bushing
    # orientations act on nothing, as the outputs' check above finds)
    kinds = [k for k in ("hardpoints",) + S.KINDS if k in by_kind and not (mode == "kinematic" and k == "orientation")]
    kinds = list(dict.fromkeys(kinds))
    ps = by_kind[kinds[index % len(kinds)]]
    # two candidates spread over the kind; the one that moves the metrics more is checked
    # (a spring seat moved along the spring, or the wheel radius of the sliding pillar,
    # moves none of them; when neither does, two hardpoints are the candidates)
    def spread(ps):
        return list(dict.fromkeys(ps[(5 * index + 2 + k * len(ps) // 2) % len(ps)] for k in range(2)))

    candidates = spread(ps)
    sens = S.sensitivity(eq, params=candidates, outputs=[], metrics=True, spec=spec)
    units = [u for _, u in sens.outputs]
    scale = np.array([max(abs(v) for v, uu in zip(sens.values, units) if uu == u) for u in units])
    moves = [float(np.max(np.abs(sens.derivatives[:, j]) * _change(p) / scale)) for j, p in enumerate(candidates)]
    if max(moves) < 10 * NEGLIGIBLE_METRIC and ps is not by_kind["hardpoints"]:
        # neither does: two hardpoints instead
        candidates = spread(by_kind["hardpoints"])
        sens = S.sensitivity(eq, params=candidates, outputs=[], metrics=True, spec=spec)
        moves = [float(np.max(np.abs(sens.derivatives[:, j]) * _change(p) / scale)) for j, p in enumerate(candidates)]
    best = int(np.argmax(moves))
    params = [candidates[best]]
    sens = dataclasses.replace(sens, parameters=params, derivatives=sens.derivatives[:, [best]])

    def metrics(e):
        return np.array([m.value for m in compliance_metrics_at(e, mode=mode)[0]])

    checked = 0
    for j, p in enumerate(params):
        def central(h):
            v = [metrics(solve(S.variant(susp, p, p.si_value + s * h, spec=spec), load=eq.inputs.load,
                               options=TIGHT)) for s in (1.0, -1.0)]
            return (v[0] - v[1]) / (2 * h) * p.si_per_unit

        h = _step(p)
        ref = (4 * central(h / 2) - central(h)) / 3
        got = sens.derivatives[:, j]
        big = np.abs(ref) * _change(p) >= NEGLIGIBLE_METRIC * scale
        err = np.abs(got - ref)[big] / np.abs(ref)[big]
        if err.size:
            i = int(np.argmax(err))
            assert err[i] <= TOL, (p.name, np.array(sens.outputs)[big][i], got[big][i], ref[big][i], err[i])
        off = np.abs(got - ref)[~big] * _change(p) / scale[~big]
        if off.size:
            i = int(np.argmax(off))
            assert off[i] <= NEGLIGIBLE_METRIC, (p.name, np.array(sens.outputs)[~big][i], got[~big][i], ref[~big][i])
        checked += int(big.sum())
    assert checked > 0
