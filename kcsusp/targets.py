"""K&C targets files (TOML) for :mod:`kcsusp.optimize`: targets, variables, bounds, ties.

Every field is documented in docs/sensitivity.md. Loads in N and N*m at the contact point
(traction at the wheel centre), rack and wheel travel in mm; goals, weights, bands and
tolerances in the output's unit; absolute bounds in the parameter's unit (N/mm, N*mm/rad;
mm for hardpoint coordinates, stop gaps and the wheel radius; deg for orientation angles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .errors import ModelFileError

SENSES = ("both", "at_most", "at_least")
LOAD_KEYS = ("fx", "fy", "fz", "mx", "my", "mz", "traction")


@dataclass(frozen=True)
class Target:
    """One K&C target: an output (or compliance metric) of the equilibrium under ``load``
    (N, N*m; rack and wheel travel [mm]) in ``mode``."""

    output: str
    goal: float
    weight: float
    sense: str = "both"
    band: tuple | None = None
    load: dict = field(default_factory=dict)
    mode: str = "compliant"
    tolerance: float | None = None  # [output unit]; default 1e-3 * weight

    def case(self) -> tuple:
        return (self.mode, tuple(sorted(self.load.items())))

    def distance(self, value: float) -> float:
        """Signed miss [output unit]: > 0 outside the goal (too high), < 0 too low, 0 met
        exactly (or inside the band / on the allowed side)."""
        lo, hi = self.band if self.band is not None else (self.goal, self.goal)
        if self.sense == "at_most":
            return max(value - hi, 0.0)
        if self.sense == "at_least":
            return min(value - lo, 0.0)
        if value > hi:
            return value - hi
        if value < lo:
            return value - lo
        return 0.0

    @property
    def met_tolerance(self) -> float:
        if self.tolerance is not None:
            return self.tolerance
        return 1e-3 * self.weight if self.weight > 0 else 1e-9 * max(1.0, abs(self.goal))


@dataclass(frozen=True)
class Variables:
    """Which rates, hardpoint coordinates, orientation angles, the wheel radius and nonlinear
    parameters move: ``include`` / ``exclude`` patterns over parameter names, bounds (rates
    and factors: relative factors on the initial value; hardpoint coordinates and stop gaps:
    an ``offset`` [mm] from the initial value, a gap never below 0; orientation angles [deg]
    and the wheel radius [mm]: an absolute bound only; any: absolute [lo, hi] per pattern in
    the parameter's unit) and ties (each group of rates or factors moves by one common
    factor, each group of coordinates, gaps or angles by one common offset)."""

    include: tuple = ("bushings.*.k_trans.*", "bushings.*.k_rot.*")
    exclude: tuple = ()
    relative: tuple = (0.1, 10.0)
    absolute: dict = field(default_factory=dict)
    tie: tuple = ()
    #: [mm] the move of a hardpoint coordinate from its initial value, lo <= 0 <= hi
    offset: tuple = (-5.0, 5.0)


@dataclass(frozen=True)
class Problem:
    targets: tuple
    variables: Variables
    source: str | None = None


def load_targets(path) -> Problem:
    """Read a targets file (TOML; see docs/sensitivity.md for every field)."""
    from .spec import read_toml  # bounded, UTF-8, one-line errors naming the file

    return targets_from_dict(read_toml(path), source=str(path))


def _num(v, where, src):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise ModelFileError(f"{where} must be a finite number, got {v!r}", source=src)
    return float(v)


def targets_from_dict(raw: dict, *, source: str | None = None) -> Problem:
    for key in raw:
        if key not in ("target", "variables"):
            raise ModelFileError(f"unknown table [{key}] (known: target, variables)", source=source)
    items = raw.get("target")
    if not isinstance(items, list) or not items:
        raise ModelFileError("no [[target]] entries", source=source)
    targets = []
    for k, t in enumerate(items, 1):
        where = f"target {k}"
        known = ("output", "goal", "weight", "sense", "band", "load", "mode", "tolerance")
        for key in t:
            if key not in known:
                raise ModelFileError(f"{where}: unknown key '{key}' (known: {', '.join(known)})", source=source)
        if not isinstance(t.get("output"), str):
            raise ModelFileError(f"{where}: 'output' (an output or metric name) is missing", source=source)
        where = f"target {k} ({t['output']})"
        band = t.get("band")
        if band is not None:
            if not isinstance(band, list) or len(band) != 2:
                raise ModelFileError(f"{where}: band must be [lo, hi]", source=source)
            band = (_num(band[0], f"{where} band", source), _num(band[1], f"{where} band", source))
            if band[0] > band[1]:
                raise ModelFileError(f"{where}: band lower end {band[0]} is above its upper end {band[1]}",
                                     source=source)
        if "goal" not in t and band is None:
            raise ModelFileError(f"{where}: give a goal or a band", source=source)
        goal = _num(t["goal"], f"{where} goal", source) if "goal" in t else 0.5 * (band[0] + band[1])
        weight = _num(t.get("weight", 1.0), f"{where} weight", source)
        if weight < 0:
            raise ModelFileError(f"{where}: weight must be >= 0 (0: a hard constraint), got {weight}", source=source)
        sense = t.get("sense", "both")
        if sense not in SENSES:
            raise ModelFileError(f"{where}: sense must be one of {', '.join(SENSES)}, got {sense!r}", source=source)
        mode = t.get("mode", "compliant")
        if mode not in ("compliant", "kinematic"):
            raise ModelFileError(f"{where}: mode must be compliant or kinematic, got {mode!r}", source=source)
        load = t.get("load", {})
        if not isinstance(load, dict):
            raise ModelFileError(f"{where}: load must be a table, e.g. {{ fz = 5000.0 }}", source=source)
        clean = {}
        for key, v in load.items():
            if key not in (*LOAD_KEYS, "rack_travel", "wheel_travel", "load_point"):
                raise ModelFileError(f"{where}: unknown load key '{key}' (known: {', '.join(LOAD_KEYS)}, "
                                     "rack_travel, wheel_travel [mm], load_point)", source=source)
            clean[key] = v if key == "load_point" else _num(v, f"{where} load.{key}", source)
        tol = _num(t["tolerance"], f"{where} tolerance", source) if "tolerance" in t else None
        targets.append(Target(t["output"], goal, weight, sense, band, clean, mode, tol))
    v = raw.get("variables", {})
    known = ("include", "exclude", "bounds", "tie")
    for key in v:
        if key not in known:
            raise ModelFileError(f"[variables]: unknown key '{key}' (known: {', '.join(known)})", source=source)

    def patterns(key, default):
        val = v.get(key, default)
        if isinstance(val, str):
            val = [val]
        if not isinstance(val, (list, tuple)) or not all(isinstance(p, str) for p in val):
            raise ModelFileError(f"[variables].{key} must be a list of name patterns", source=source)
        return tuple(val)

    bounds = v.get("bounds", {})
    if not isinstance(bounds, dict):
        raise ModelFileError("[variables].bounds must be a table: { relative = [lo, hi], \"pattern\" = [lo, hi] }",
                             source=source)
    relative = (0.1, 10.0)
    offset = (-5.0, 5.0)
    absolute = {}
    for key, b in bounds.items():
        if not isinstance(b, list) or len(b) != 2:
            raise ModelFileError(f"[variables].bounds.{key} must be [lo, hi]", source=source)
        lo, hi = _num(b[0], f"bounds.{key}", source), _num(b[1], f"bounds.{key}", source)
        if key == "offset":
            if not lo <= 0.0 <= hi:
                raise ModelFileError(f"[variables].bounds.offset [mm] must satisfy lo <= 0 <= hi, got [{lo}, {hi}]",
                                     source=source)
            offset = (lo, hi)
            continue
        if "orientation_zyx" in key:  # an angle [deg]: any sign (its range is checked per angle)
            if not lo <= hi:
                raise ModelFileError(f"[variables].bounds.{key} must satisfy lo <= hi, got [{lo}, {hi}]",
                                     source=source)
            absolute[key] = (lo, hi)
            continue
        if key.startswith("hardpoints.") or key.endswith(".gap"):
            low = 0.0 if key.endswith(".gap") else -math.inf  # a stop's gap [mm] cannot be negative
            if not low <= lo <= hi:
                raise ModelFileError(f"[variables].bounds.{key} must satisfy {'0 <= ' if low == 0 else ''}lo <= hi, "
                                     f"got [{lo}, {hi}]", source=source)
            absolute[key] = (lo, hi)
            continue
        if not 0 < lo <= hi:
            raise ModelFileError(f"[variables].bounds.{key} must satisfy 0 < lo <= hi, got [{lo}, {hi}]",
                                 source=source)
        if key == "relative":
            relative = (lo, hi)
        else:
            absolute[key] = (lo, hi)
    tie = v.get("tie", [])
    if not isinstance(tie, list) or not all(isinstance(g, list) and all(isinstance(n, str) for n in g) for g in tie):
        raise ModelFileError("[variables].tie must be a list of lists of parameter names", source=source)
    variables = Variables(patterns("include", Variables.include), patterns("exclude", ()), relative, absolute,
                          tuple(tuple(g) for g in tie), offset)
    return Problem(tuple(targets), variables, source)
