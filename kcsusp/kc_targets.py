"""Targets on the K&C report: the optimiser's targets file (:mod:`kcsusp.targets`, fields in
docs/sensitivity.md) read by ``kcsusp kc --targets FILE``.

Each ``[[target]]`` is evaluated on every model of the report in its ``mode``:

- an ``output`` that is a metric of the report (``metrics.csv``), with no ``load``: the
  report's value (at the reference state for the metrics "at design");
- otherwise as the optimiser does: the equilibrium under the target's ``load`` (N, N*m at
  the contact point, traction at the wheel centre; rack and wheel travel [mm]), and there
  the named output (``toe_deg``, ``wheel_centre_mm.z``, ...) or compliance metric.

It passes when it is inside its band (or on the allowed side for ``sense = "at_most"`` /
``"at_least"``), or within its tolerance of its goal when it has no band
(:meth:`kcsusp.targets.Target.distance`, ``met_tolerance``: the optimiser's notion of met).
"""

from __future__ import annotations

import math

from .errors import InputError

#: metric -> (test, plotted column, kind, plotted y unit per x unit per metric unit):
#: where a target band on that metric is drawn. ``slope``: a rate at the reference
#: state, drawn as the wedge of slopes through the reference point; ``level``: a value.
PLOT_BANDS = {
    "bump_steer": ("bounce", "toe_deg", "slope", 1e-3),  # deg/m, x in mm
    "camber_gain": ("bounce", "camber_deg", "slope", 1e-3),
    "bump_caster": ("bounce", "caster_deg", "slope", 1e-3),
    "track_change_rate": ("bounce", "track_change_mm", "slope", 1e-3),  # mm/m
    "bounce_wheel_rate": ("bounce", "wheel_rate_N_per_mm", "level", 1.0),
    "wheel_rate": ("bounce", "wheel_rate_N_per_mm", "level", 1.0),
    "roll_centre_height": ("bounce", "roll_centre_height_mm", "level", 1.0),
    "caster": ("bounce", "caster_deg", "level", 1.0),
    "kpi": ("bounce", "kpi_deg", "level", 1.0),
    "scrub_radius": ("bounce", "scrub_radius_mm", "level", 1.0),
    "mechanical_trail": ("bounce", "mechanical_trail_mm", "level", 1.0),
    "lateral_force_steer": ("lateral", "toe_deg", "slope", 1e-3),  # deg/kN, x in N
    "lateral_force_camber": ("lateral", "camber_deg", "slope", 1e-3),
    "lateral_force_compliance": ("lateral", "wc_dy_mm", "slope", 1e-3),  # mm/kN
    "braking_steer": ("braking", "toe_deg", "slope", 1e-3),
    "braking_compliance": ("braking", "wc_dx_mm", "slope", 1e-3),
    "traction_steer": ("traction", "toe_deg", "slope", 1e-3),
    "traction_compliance": ("traction", "wc_dx_mm", "slope", 1e-3),
    "aligning_torque_steer": ("aligning", "toe_deg", "slope", 1e-2),  # deg/(100 N*m), x in N*m
    "aligning_torque_camber": ("aligning", "camber_deg", "slope", 1e-2),
    "roll_steer_left": ("roll", "left_toe_deg", "slope", 1.0),  # deg/deg
    "roll_steer_right": ("roll", "right_toe_deg", "slope", 1.0),
}


def limits(t) -> tuple:
    """``(lo, hi)`` a target allows [its unit]; +/-inf on an open side; a goal without a
    band is goal +/- its tolerance."""
    if t.band is not None:
        lo, hi = t.band
    else:
        tol = t.met_tolerance
        lo, hi = t.goal - tol, t.goal + tol
    if t.sense == "at_most":
        lo = -math.inf
    elif t.sense == "at_least":
        hi = math.inf
    return lo, hi


def describe(t) -> str:
    """The target in words, e.g. ``[-0.2, 0.1]``, ``<= 5``, ``-0.925 +/- 0.0001``."""
    if t.band is not None:
        lo, hi = t.band
        text = f"<= {hi:g}" if t.sense == "at_most" else f">= {lo:g}" if t.sense == "at_least" else f"[{lo:g}, {hi:g}]"
    else:
        text = (f"<= {t.goal:g}" if t.sense == "at_most" else f">= {t.goal:g}" if t.sense == "at_least"
                else f"{t.goal:g} +/- {t.met_tolerance:g}")
    if t.load:
        text += " under " + ", ".join(f"{k} = {v:g}" if not isinstance(v, str) else f"{k} = {v}"
                                      for k, v in t.load.items())
    return text


def passes(t, value: float) -> bool:
    """Whether ``value`` meets target ``t`` (nan never does)."""
    if not math.isfinite(value):
        return False
    if t.band is not None or t.sense != "both":
        return t.distance(value) == 0.0 or abs(t.distance(value)) <= (t.tolerance or 0.0)
    return abs(value - t.goal) <= t.met_tolerance


def _solved_value(susp, t) -> tuple:
    """(value, unit) of target ``t`` at the equilibrium of ``susp`` under its load."""
    from .optimize import _inputs
    from .sensitivity import evaluate_outputs, output_catalogue, sensitivity
    from .solve import solve

    load, rack, travel = _inputs(t.load)
    eq = solve(susp, load=load, rack_travel=rack, wheel_travel=travel)
    if not eq.converged:
        return math.nan, "", f"no equilibrium under {describe(t)}: {eq.status}: {eq.message}"
    units = dict(output_catalogue(susp))
    if t.output in units:
        return float(evaluate_outputs(eq, [t.output])[0]), units[t.output], ""
    s = sensitivity(eq, params=[], outputs=[], metrics=True)
    names = [n for n, _ in s.outputs]
    if t.output in names:
        i = names.index(t.output)
        return float(s.values[i]), s.outputs[i][1], ""
    raise InputError(f"target '{t.output}': not a metric of the report, an output or a compliance metric of "
                     f"model '{susp.name}' (see metrics.csv and 'kcsusp sensitivity --json' for the names)")


def evaluate(problem, results, corners) -> list:
    """One row per target: ``target`` (its output), ``mode``, ``unit``, ``target`` text,
    ``lo``/``hi``, and per model ``value:<model>`` and ``pass:<model>`` (True/False), plus
    ``note``. ``corners[i]`` maps mode -> the loaded Suspension of ``results[i]``."""
    rows = []
    for t in problem.targets:
        row = {"metric": t.output, "mode": t.mode, "unit": "", "target": describe(t), "note": ""}
        lo, hi = limits(t)
        row["lo"], row["hi"] = lo, hi
        notes = []
        for r, c in zip(results, corners):
            m = None
            if not t.load:
                m = next((m for m in r.metrics if m.name == t.output and m.mode == t.mode and not m.corner), None)
            if m is not None:
                value, unit, note = m.value, m.unit, ""
                row.setdefault("source", "report metric")
            else:
                value, unit, note = _solved_value(c[t.mode], t)
                row.setdefault("source", "equilibrium under the target's load" if t.load else "equilibrium at "
                               "design load")
            row["unit"] = row["unit"] or unit
            row[f"value:{r.model}"] = value
            row[f"pass:{r.model}"] = passes(t, value)
            if note:
                notes.append(f"{r.model}: {note}")
        row["note"] = "; ".join(notes)
        rows.append(row)
    return rows


def plot_bands(problem, rows) -> list:
    """Bands to shade on the plots (:func:`kcsusp.plots.standard_plots`) for the targets
    whose output is a metric with a place in :data:`PLOT_BANDS`."""
    out = []
    for t, row in zip(problem.targets, rows):
        if t.output not in PLOT_BANDS:
            continue
        test, col, kind, scale = PLOT_BANDS[t.output]
        out.append({"test": test, "column": col, "kind": kind, "scale": scale, "lo": row["lo"], "hi": row["hi"],
                    "mode": t.mode, "label": f"target ({t.mode}): {t.output} {describe(t)} {row['unit']}"})
    return out
