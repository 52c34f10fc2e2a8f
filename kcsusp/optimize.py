"""Bushing-rate, spring-rate, hardpoint, stop and table optimisation against K&C targets,
with exact gradients.

Methods (scipy SLSQP, in log-rates ``x = ln(k / k_initial)`` so rates stay positive and
every variable has the same scale, the same for a stop's force factor and a table's ordinate
factor; hardpoint coordinates, stop gaps and the wheel radius as offsets ``x`` [mm] from the
file's value, a gap never below 0; bushing orientation angles as offsets ``x`` [deg]):

- ``goal`` -- Gembicki's goal attainment: minimise ``gamma`` subject to, per target,
  ``|F_i(x) - goal_i| <= w_i gamma`` (two-sided, so a reachable goal is met rather than
  overshot), ``F_i - goal_i <= w_i gamma`` (``sense = "at_most"``), ``goal_i - F_i <= w_i
  gamma`` (``"at_least"``), or inside ``band = [lo, hi]``; ``w_i = 0`` makes a target a hard
  constraint;
- ``lsq`` -- weighted least squares: minimise ``sum ((distance_i) / w_i)^2`` with the same
  distances (zero inside a band or on the right side of a one-sided goal).

The gradients are the sensitivities of :mod:`kcsusp.sensitivity` at each iterate (exact
for toe, camber, wheel centre, contact point, spring and hardpoint outputs; directional
derivatives for the others). Every iterate is a converged, stable equilibrium of the varied
model: a trial variant whose solve does not converge (a fold, a lock-up, no convergence) is
rejected and recorded in the history, never used; the run stops there and restarts from the
last accepted iterate inside a box of half the distance to the rejected point (a trust region,
widened again when a run ends on its edge), so the optimiser backs off the fold.

Variants are the file's :class:`~kcsusp.model.Suspension` with new rates
(:func:`kcsusp.sensitivity.with_rates`): the file is read once. With geometric variables
(hardpoint coordinates, bushing orientation angles, the wheel radius) each iterate's model is
rebuilt from the file's hardpoint spec with the moved points, turned bushings, new radius and
the new rates (:class:`_Builder`). :func:`write_model` (:mod:`kcsusp.optimize_write`) writes
the optimised model back into its hardpoint file.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import sensitivity as sens_mod
from .conventions import mirror_rotation, rotation_zyx
from .errors import InputError
from .loads import WheelLoad
from .optimize_write import write_model
from .targets import LOAD_KEYS, Problem, Target, Variables, load_targets, targets_from_dict  # noqa: F401
from .variants import _file_rotation, _zyx_angles, parameters, with_rates

METHODS = ("goal", "lsq")
#: parameter kinds that move the frames the model is built from (each iterate rebuilds it)
GEOMETRIC = ("hardpoints", "orientation", "wheel")
#: [deg] the range of each ZYX orientation angle's bounds: yaw and roll within a turn, pitch
#: short of +/-90 deg, where the ZYX angles of a frame stop being unique
ANGLE_LIMITS = {"z": (-180.0, 180.0), "y": (-89.0, 89.0), "x": (-180.0, 180.0)}


# ---------------------------------------------------------------------- result

@dataclass(frozen=True, eq=False)
class OptimisationResult:
    """``converged``: the optimiser stopped at a solution and every target is met within
    its tolerance; ``message`` says which targets were not met and by how much otherwise."""

    converged: bool
    message: str
    method: str
    targets: list  # dicts: output, unit, goal, weight, sense, band, initial, achieved, miss, met
    variables: list  # dicts: name, unit, initial, optimised, lower, upper, at_bound
    history: list  # dicts per evaluation: evaluation, iteration, objective, max_miss_weighted, accepted
    suspension: object  # the optimised compliant Suspension
    rates: dict  # bushing name -> {"k_trans", "k_rot"} [SI], "spring" -> rate [N/m]
    elapsed: float
    iterations: int
    evaluations: int
    rejected: int
    #: hardpoint name -> its optimised position [m] (this side's global frame), when any moved
    hardpoints: dict = field(default_factory=dict)
    #: nonlinear parameter name -> its optimised value [SI: a stop's gap in m; factors]
    nonlinear: dict = field(default_factory=dict)
    #: bushing name -> its optimised frame rotation (bushing frame -> global, this side),
    #: when any of its orientation angles is a variable
    orientations: dict = field(default_factory=dict)
    #: [mm] the optimised wheel radius, when it is a variable
    wheel_radius_mm: float | None = None

    def targets_table(self):
        """DataFrame: one row per target (output, goal, weight, initial, achieved, unit, miss, met)."""
        import pandas as pd

        return pd.DataFrame(self.targets)

    def variables_table(self):
        """DataFrame: one row per tuned variable (name, initial, optimised, bounds, unit)."""
        import pandas as pd

        return pd.DataFrame(self.variables)

    def to_dict(self, model_file=None) -> dict:
        """The JSON object of ``kcsusp optimize --json`` (targets and variables in their units)."""
        return {"converged": self.converged, "message": self.message, "method": self.method,
                "targets": [{k: t[k] for k in ("output", "goal", "weight", "initial", "achieved", "unit", "miss", "met")}
                            for t in self.targets],
                "variables": [{k: v[k] for k in ("name", "initial", "optimised", "lower", "upper", "unit")}
                              for v in self.variables],
                "iterations": self.iterations, "evaluations": self.evaluations, "rejected": self.rejected,
                "elapsed_s": self.elapsed, "model_file": None if model_file is None else str(model_file)}


class _Rejected(Exception):
    pass


@dataclass
class _Stopped:
    message: str
    success: bool = False


# ---------------------------------------------------------------------- the optimiser

def optimise(susp_by_mode, problem: Problem, *, method: str = "goal", max_iterations: int = 100,
             tolerance: float = 1e-9, solve_options=None, on_evaluation=None) -> OptimisationResult:
    """Optimise the rates of ``susp_by_mode`` (a compliant Suspension, or a dict mode ->
    Suspension of one file) to meet ``problem``'s targets; see the module docstring.
    ``solve_options``: :class:`~kcsusp.solve.SolveOptions` of every equilibrium solve;
    ``on_evaluation``: called with each history entry."""
    from scipy.optimize import minimize

    if method not in METHODS:
        raise InputError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if not isinstance(susp_by_mode, dict):
        susp_by_mode = {susp_by_mode.mode: susp_by_mode}
    modes_needed = {t.mode for t in problem.targets}
    missing = modes_needed - set(susp_by_mode)
    if missing:
        raise InputError(f"targets need the model in {', '.join(sorted(missing))} mode")
    base = susp_by_mode.get("compliant") or next(iter(susp_by_mode.values()))
    spec0 = sens_mod.model_spec(base) if _geometric_kinds(problem.variables.include) else None
    params, groups, x_lo, x_hi = _variables(base, problem.variables, spec0)
    linear = [_is_offset(params[g[0]]) for g in groups]
    builder = _Builder(susp_by_mode, spec0, params) if any(p.kind in GEOMETRIC for p in params) else None
    targets = problem.targets
    cases = {}
    for i, t in enumerate(targets):
        cases.setdefault(t.case(), []).append(i)
    metric_names = _metric_names(susp_by_mode, targets)
    t0 = time.perf_counter()
    cache = {}
    history = []
    counters = {"evaluations": 0, "rejected": 0, "iterations": 0}
    last_rejected = {"x": None}
    units = {}

    def rates_at(x):
        """Parameter values [SI] at ``x``: rates k0 exp(x_g), offsets (coordinates, gaps,
        the wheel radius [mm], angles [deg]) c0 + x_g in the parameter's unit."""
        values = [p.si_value for p in params]
        for g, members in enumerate(groups):
            for m in members:
                p = params[m]
                values[m] = p.si_value + p.si_per_unit * x[g] if linear[g] else p.si_value * math.exp(x[g])
        return values

    def evaluate(x):
        key = np.asarray(x, float).tobytes()
        if key in cache:
            return cache[key]
        counters["evaluations"] += 1
        values = rates_at(x)
        try:
            F, G = _evaluate(susp_by_mode, params, values, targets, cases, metric_names, units, solve_options,
                             builder)
            # chain rule to the group variables: log-rates dF/dx_g = sum_members dF/dk * k,
            # offsets [mm, deg] dF/dx_g = sum_members dF/dc * (SI per unit)
            per_unit = np.array([p.si_per_unit for p in params])
            Gx = (np.column_stack([G[:, m] @ (per_unit[m] if linear[g] else np.asarray(values)[m])
                                   for g, m in enumerate(groups)]) if groups else np.zeros((len(F), 0)))
            out = (True, F, Gx)
        except _Rejected as exc:
            counters["rejected"] += 1
            out = (False, str(exc), None)
            last_rejected["x"] = np.array(x, float)
            history.append({"evaluation": counters["evaluations"], "iteration": counters["iterations"],
                            "accepted": False, "kind": "trial", "reason": str(exc)})
        cache.clear()
        cache[key] = out
        return out

    x0 = np.zeros(len(groups))
    ok, F0, _ = evaluate(x0)
    if not ok:
        raise InputError(f"the initial model does not reach an equilibrium for every target: {F0}")
    w = np.array([t.weight for t in targets])
    weighted = lambda F: np.array([abs(t.distance(f)) / t.weight if t.weight > 0 else 0.0  # noqa: E731
                                   for t, f in zip(targets, F)])

    def record(x, kind):
        ok_, F, _ = evaluate(x)
        entry = {"evaluation": counters["evaluations"], "iteration": counters["iterations"], "accepted": ok_,
                 "kind": kind}
        if ok_:
            entry["max_weighted_miss"] = float(np.max(weighted(F), initial=0.0))
            entry["objective"] = (float(np.sum(weighted(F) ** 2)) if method == "lsq"
                                  else entry["max_weighted_miss"])
        history.append(entry)
        if on_evaluation is not None:
            on_evaluation(entry)

    # constraint rows c(z) >= 0 of goal attainment, per target: upper side wγ - (F - hi),
    # lower side wγ + (F - lo)
    def sides(t):
        lo, hi = t.band if t.band is not None else (t.goal, t.goal)
        out = []
        if t.sense in ("both", "at_most"):
            out.append((+1.0, hi))
        if t.sense in ("both", "at_least"):
            out.append((-1.0, lo))
        return out

    rows = [(i, sgn, ref) for i, t in enumerate(targets) for sgn, ref in sides(t)]
    n = len(groups)
    scale = np.array([t.weight if t.weight > 0 else 1e-3 * max(1.0, abs(t.goal)) for t in targets])

    def accepted(x):
        ok_, F, Gx = evaluate(x)
        if not ok_:
            raise _Rejected(F)
        return F, Gx

    def resid(F):
        return np.array([t.distance(f) for t, f in zip(targets, F)]) / scale

    if method == "goal":
        def fun(z):
            return z[-1]

        def jac(z):
            g = np.zeros(n + 1)
            g[-1] = 1.0
            return g

        def cons(z):
            F, _ = accepted(z[:n])
            return np.array([w[i] * z[-1] - sgn * (F[i] - ref) for i, sgn, ref in rows])

        def cons_jac(z):
            _, Gx = accepted(z[:n])
            J = np.zeros((len(rows), n + 1))
            for k, (i, sgn, ref) in enumerate(rows):
                J[k, :n] = -sgn * Gx[i]
                J[k, -1] = w[i]
            return J

        def run(x_start, lo, hi, callback):
            F, _ = accepted(x_start)
            z0 = np.append(x_start, float(np.max(weighted(F), initial=0.0)) + 1e-3)
            res = minimize(fun, z0, jac=jac, method="SLSQP", bounds=list(zip(lo, hi)) + [(None, None)],
                           constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
                           options={"maxiter": max_iterations, "ftol": tolerance},
                           callback=lambda zk: callback(zk[:n]))
            return res, res.x[:n]
    else:
        def fun(x):
            r = resid(accepted(x)[0])
            return float(r @ r)

        def jac(x):
            F, Gx = accepted(x)
            r = resid(F)
            active = np.array([t.distance(f) != 0.0 for t, f in zip(targets, F)], float)
            return 2.0 * ((r * active / scale) @ Gx)

        def run(x_start, lo, hi, callback):
            res = minimize(fun, x_start, jac=jac, method="SLSQP", bounds=list(zip(lo, hi)),
                           options={"maxiter": max_iterations, "ftol": tolerance * 1e-3}, callback=callback)
            return res, res.x

    # every iterate must be a converged equilibrium: a trial point without one stops the run,
    # which restarts from the last accepted iterate inside a box shrunk to half the distance
    # to the rejected point (a trust region); a run that ends on that box's edge widens it
    state = {"x": x0.copy()}

    def callback(xk):
        counters["iterations"] += 1
        state["x"] = np.array(xk, float)
        record(xk, "iterate")

    radius = np.inf
    res = None
    x_best = x0
    for _restart in range(30):
        lo = np.maximum(x_lo, state["x"] - radius)
        hi = np.minimum(x_hi, state["x"] + radius)
        try:
            res, x_best = run(state["x"], lo, hi, callback)
        except _Rejected:
            bad = last_rejected["x"]
            radius = 0.5 * float(np.max(np.abs(bad - state["x"]), initial=0.0))
            if radius < 1e-8:
                res = _Stopped("stopped where the varied model has no equilibrium nearby (a fold or lock-up)")
                x_best = state["x"]
                break
            continue
        state["x"] = x_best
        on_edge = np.isfinite(radius) and np.any((np.abs(x_best - lo) < 1e-9) & (lo > x_lo)
                                                 | (np.abs(x_best - hi) < 1e-9) & (hi < x_hi))
        if not on_edge:
            break
        radius *= 2.0
    else:
        res = _Stopped("stopped after 30 restarts around variants without equilibrium")
        x_best = state["x"]
    ok, F_best, _ = evaluate(x_best)
    if not ok:  # the optimiser's last point must be an accepted one; fall back to the best accepted iterate
        accepted = [h for h in history if h["accepted"]]
        raise InputError(f"the optimiser ended on a rejected variant ({F_best}); last accepted iterate: "
                         f"{accepted[-1] if accepted else 'none'}")
    record(x_best, "final")
    values = rates_at(x_best)
    rate_params = [(p, v) for p, v in zip(params, values) if p.kind in ("bushings", "spring")]
    rates = _rates_dict(base, [p for p, _ in rate_params], [v for _, v in rate_params])
    hardpoints = _hardpoints_dict(spec0, params, values) if builder is not None else {}
    orientations, wheel_radius = {}, None
    if builder is not None:
        final_spec = builder.spec(values)
        orientations = {p.target[0]: final_spec.bushings[p.target[0]].rotation for p in params
                        if p.kind == "orientation"}
        wheel_radius = final_spec.wheel.radius * 1e3 if any(p.kind == "wheel" for p in params) else None
    elapsed = time.perf_counter() - t0
    t_rows, unmet = _target_rows(targets, F0, F_best, units)
    v_rows = _variable_rows(params, groups, values, x_best, x_lo, x_hi, linear)
    converged = bool(res.success) and not unmet
    if unmet:
        message = ("targets not met (conflicting or out of reach within the bounds): " + "; ".join(unmet)
                   + f"; optimiser: {res.message}")
    else:
        message = f"every target met; optimiser: {res.message}"
    final = builder.model(base.mode, values) if builder is not None else with_rates(base, rates)
    nonlinear = {p.name: v for p, v in zip(params, values) if p.kind == "nonlinear"}
    final = _with_nonlinear(final, nonlinear)
    return OptimisationResult(converged, message, method, t_rows, v_rows, history,
                              final, rates, elapsed, counters["iterations"],
                              counters["evaluations"], counters["rejected"], hardpoints, nonlinear,
                              orientations, wheel_radius)


def _target_rows(targets, F0, F_best, units):
    """Per target: goal, initial, achieved, signed miss, met; and sentences for those not met."""
    t_rows = []
    unmet = []
    for t, f0, f in zip(targets, F0, F_best):
        miss = t.distance(f)
        met = abs(miss) <= t.met_tolerance
        t_rows.append({"output": t.output, "unit": units.get(t.output, ""), "goal": t.goal, "weight": t.weight,
                       "sense": t.sense, "band": list(t.band) if t.band else None, "mode": t.mode,
                       "load": dict(t.load), "initial": float(f0), "achieved": float(f), "miss": float(miss),
                       "met": bool(met)})
        if not met:
            where = f"band [{t.band[0]:.6g}, {t.band[1]:.6g}]" if t.band else f"goal {t.goal:.6g}"
            unmet.append(f"{t.output} = {f:.6g} {units.get(t.output, '')} vs {where} "
                         f"(off by {miss:+.4g} {units.get(t.output, '')})")
    return t_rows, unmet


def _variable_rows(params, groups, values, x_best, x_lo, x_hi, linear):
    """Per variable: initial, optimised and bounds in its unit, at a bound, tie group."""
    v_rows = []
    for g, members in enumerate(groups):
        for m in members:
            p = params[m]
            if linear[g]:
                lo, hi = p.value + x_lo[g], p.value + x_hi[g]
            else:
                lo, hi = math.exp(x_lo[g]) * p.value, math.exp(x_hi[g]) * p.value
            opt = values[m] / p.si_per_unit
            v_rows.append({"name": p.name, "unit": p.unit, "initial": p.value, "optimised": opt, "lower": lo,
                           "upper": hi, "at_bound": bool(abs(x_best[g] - x_lo[g]) < 1e-9 or abs(x_best[g] - x_hi[g]) < 1e-9),
                           "group": g})
    return v_rows


def _metric_names(susp_by_mode, targets) -> set:
    """Which target outputs are compliance metrics (names as in metrics.csv)."""
    from .sensitivity import output_catalogue
    names = set()
    for t in targets:
        susp = susp_by_mode[t.mode]
        known = {n for n, _ in output_catalogue(susp)}
        if t.output in known or t.output.startswith("chassis_reactions."):
            continue
        names.add(t.output)
    return names


def _geometric_kinds(include) -> tuple:
    """The geometric parameter kinds the ``include`` patterns name: hardpoint coordinates
    (``hardpoints.*``), bushing orientation angles (a pattern naming ``orientation_zyx``) and
    the wheel radius (``wheel.*``). A pattern such as ``bushings.<name>.*`` means that
    bushing's rates and table factors, not its orientation."""
    kinds = []
    if any(pat.startswith("hardpoints") for pat in include):
        kinds.append("hardpoints")
    if any("orientation" in pat for pat in include):
        kinds.append("orientation")
    if any(pat.startswith("wheel") for pat in include):
        kinds.append("wheel")
    return tuple(kinds)


def _variables(susp, v: Variables, spec=None):
    """Parameters, tie groups (lists of parameter indices), bounds per group: log-rates for
    rates and factors, offsets [mm] for hardpoint coordinates, stop gaps and the wheel
    radius, offsets [deg] for orientation angles (the geometric ones need the model's
    ``spec``, read from its file when not given)."""
    geometric = _geometric_kinds(v.include)
    if geometric and spec is None:
        spec = sens_mod.model_spec(susp)
    allp = parameters(susp, kinds=("bushings", "spring", "nonlinear") + geometric, spec=spec)
    names = [p.name for p in allp]
    chosen = [p for p in allp if any(fnmatch.fnmatchcase(p.name, pat) for pat in v.include)
              and not any(fnmatch.fnmatchcase(p.name, pat) for pat in v.exclude)]
    for pat in v.include:
        if not any(fnmatch.fnmatchcase(n, pat) for n in names):
            raise InputError(f"[variables].include: no variable matches {pat!r} (rates: "
                             "bushings.<name>.k_trans|k_rot.x|y|z, spring.rate; hardpoint coordinates: "
                             "hardpoints.<name>.x|y|z; bushing orientation angles: "
                             "bushings.<name>.orientation_zyx.z|y|x; wheel.radius; stops and tables: "
                             "stops.<name>.factor|gap, bushings.<name>.scale_<dir>, spring.scale)")
    if not chosen:
        raise InputError("[variables]: no variable is left to optimise")
    index = {p.name: i for i, p in enumerate(chosen)}
    groups, seen = [], set()
    for g in v.tie:
        for nme in g:
            if nme not in index:
                raise InputError(f"[variables].tie: '{nme}' is not one of the optimised rates")
            if nme in seen:
                raise InputError(f"[variables].tie: '{nme}' is in two groups")
            seen.add(nme)
        groups.append([index[nme] for nme in g])
    groups += [[i] for i, p in enumerate(chosen) if p.name not in seen]
    x_lo, x_hi = [], []
    for members in groups:
        coords = {_is_offset(chosen[m]) for m in members}
        if len(coords) > 1:
            raise InputError(f"[variables].tie: group {[chosen[m].name for m in members]} mixes factors (rates, "
                             "table factors) and lengths (hardpoint coordinates, stop gaps)")
        if coords == {True} and len({chosen[m].unit for m in members}) > 1:
            raise InputError(f"[variables].tie: group {[chosen[m].name for m in members]} mixes angles [deg] "
                             "and lengths [mm]: a tie moves its members by one common offset")
        lo, hi = -math.inf, math.inf
        for m in members:
            p = chosen[m]
            if _is_offset(p):  # x = offset from the initial coordinate, gap, radius [mm] or angle [deg]
                a, b = _offset_bounds(p, v)
                if p.kind == "nonlinear":  # a gap stays open or closes, never overlaps
                    a = max(a, -p.value)
            else:
                a, b = math.log(v.relative[0]), math.log(v.relative[1])
                for pat, (alo, ahi) in v.absolute.items():
                    if fnmatch.fnmatchcase(p.name, pat):
                        a, b = math.log(alo / p.value), math.log(ahi / p.value)
            lo, hi = max(lo, a), min(hi, b)
        if lo > 0 or hi < 0:
            raise InputError(f"[variables].bounds: the initial value of {chosen[members[0]].name} "
                             f"({chosen[members[0]].value:g} {chosen[members[0]].unit}) is outside its bounds")
        if lo > hi:
            raise InputError(f"[variables]: the bounds of tied group {[chosen[m].name for m in members]} do not overlap")
        x_lo.append(lo)
        x_hi.append(hi)
    return chosen, groups, np.array(x_lo), np.array(x_hi)


class _Builder:
    """Models of the file with moved hardpoints, turned bushings, a new wheel radius and new
    rates, rebuilt from its hardpoint spec (one build per mode and parameter vector; the
    last ones kept)."""

    def __init__(self, susp_by_mode, spec0, params):
        self.susp_by_mode, self.spec0, self.params = susp_by_mode, spec0, params
        self._cache = {}

    def spec(self, values):
        """The spec with every variable at ``values`` [SI; angles in rad]."""
        s0 = self.spec0
        hp, bushings, spring, wheel = dict(s0.hardpoints), dict(s0.bushings), s0.spring, s0.wheel
        angles = {}  # bushing -> its ZYX angles [rad] as the file gives them (left side)
        for p, v in zip(self.params, values):
            if p.kind == "orientation":
                name, i = p.target
                angles.setdefault(name, _zyx_angles(_file_rotation(s0.bushings[name].rotation, s0.side)))[i] = v
            elif p.kind == "wheel":
                wheel = dataclasses.replace(wheel, radius=v)
            elif p.kind == "hardpoints":
                name, i = p.target
                c = np.array(hp[name], float)
                c[i] = v
                hp[name] = c
            elif p.kind == "bushings":
                name, what, i = p.target
                b = bushings[name]
                k = np.array(getattr(b, what), float)
                k[i] = v
                bushings[name] = dataclasses.replace(b, **{what: k})
            elif p.kind == "spring":
                spring = dataclasses.replace(spring, rate=v)
        for name, a in angles.items():
            R = rotation_zyx(a)
            bushings[name] = dataclasses.replace(bushings[name], rotation=mirror_rotation(R) if s0.side == "right" else R)
        return dataclasses.replace(s0, hardpoints=hp, bushings=bushings, spring=spring, wheel=wheel)

    def model(self, mode, values):
        from .model import suspension_from_urdf
        from .topologies import build_urdf

        key = (mode, np.asarray(values, float).tobytes())
        if key not in self._cache:
            if len(self._cache) > 8:
                self._cache.clear()
            spec = self.spec(values)
            base = self.susp_by_mode[mode]
            self._cache[key] = (suspension_from_urdf(build_urdf(spec), mode=mode, source=base.source), spec)
        return self._cache[key][0]

    def spec_of(self, mode, values):
        self.model(mode, values)
        return self._cache[(mode, np.asarray(values, float).tobytes())][1]


def _offset_bounds(p, v: Variables) -> tuple:
    """``(lo, hi)`` of the offset [the parameter's unit] of an offset variable: the absolute
    bound of the last pattern that names it, else the hardpoint offset ``bounds.offset``
    [mm] of a coordinate or gap. An orientation angle [deg] and the wheel radius [mm] need an
    absolute bound (a relative factor on an angle of 0 deg, or on a radius, is no bound);
    an angle's bound lies inside :data:`ANGLE_LIMITS`."""
    bound = None
    for pat, b in v.absolute.items():
        if fnmatch.fnmatchcase(p.name, pat):
            bound = b
    if bound is None:
        if p.kind in ("orientation", "wheel"):
            raise InputError(f"[variables].bounds: {p.name} needs an absolute bound in {p.unit}, e.g. "
                             f"\"{p.name}\" = [{p.value - 5.0:g}, {p.value + 5.0:g}] (relative bounds and the "
                             "hardpoint offset do not apply to " + ("an angle)" if p.kind == "orientation"
                                                                    else "the wheel radius)"))
        return v.offset
    lo, hi = bound
    if p.kind == "orientation":
        amin, amax = ANGLE_LIMITS[p.name[-1]]
        if lo < amin or hi > amax:
            raise InputError(f"[variables].bounds: {p.name} = [{lo:g}, {hi:g}] deg must lie within "
                             f"[{amin:g}, {amax:g}] deg" + (" (the ZYX angles of a frame are not unique at a pitch "
                                                            "of +/-90 deg)" if p.name.endswith(".y") else ""))
    if p.kind == "wheel" and lo <= 0:
        raise InputError(f"[variables].bounds: {p.name} = [{lo:g}, {hi:g}] mm must be positive")
    return lo - p.value, hi - p.value


def _is_offset(p) -> bool:
    """A variable moved by an offset [mm or deg] (hardpoint coordinates, stop gaps, the
    wheel radius, orientation angles), not a factor."""
    return p.kind in GEOMETRIC or (p.kind == "nonlinear" and p.name.endswith(".gap"))


def _is_table_scale(p) -> bool:
    """A table's ordinate factor: 1 on every model (relative to its own table)."""
    return p.kind == "nonlinear" and p.name.rsplit(".", 1)[-1].startswith("scale")


def _with_nonlinear(susp, values: dict):
    """``susp`` with the nonlinear parameters ``values`` (name -> SI value: a stop's factor
    or gap, a table's ordinate factor relative to the file's table) set."""
    if not values:
        return susp
    present = {p.name: p for p in parameters(susp, kinds=("nonlinear",))}
    for name, v in values.items():
        if name in present:
            p = present[name]
            if (p.si_value if not _is_table_scale(p) else 1.0) != v:
                susp = sens_mod.variant(susp, p, v)
    return susp


def _hardpoints_dict(spec0, params, values) -> dict:
    out = {}
    for p, v in zip(params, values):
        if p.kind == "hardpoints":
            name, i = p.target
            c = out.setdefault(name, np.array(spec0.hardpoints[name], float))
            c[i] = v
    return out


def _rates_dict(susp, params, values) -> dict:
    out = {}
    for p, v in zip(params, values):
        if p.kind == "spring":
            out["spring"] = v
            continue
        name, what, i = p.target
        b = next(e for e in susp.bushings if e.name == name)
        d = out.setdefault(name, {"k_trans": b.k_trans.copy(), "k_rot": b.k_rot.copy()})
        d[what][i] = v
    return out


def _inputs(load: dict):
    kw = {k: float(load[k]) for k in LOAD_KEYS if k in load}
    wl = WheelLoad.from_engineering(**kw, load_point=load.get("load_point", "moving"))
    wt = load.get("wheel_travel")
    return wl, float(load.get("rack_travel", 0.0)) * 1e-3, None if wt is None else float(wt) * 1e-3


def _evaluate(susp_by_mode, params, values, targets, cases, metric_names, units, solve_options=None,
              builder=None):
    """Target values F [their units] and dF/dp [per SI unit] at parameter values ``values``."""
    from .solve import solve

    F = np.zeros(len(targets))
    G = np.zeros((len(targets), len(params)))
    for (mode, _), idx in cases.items():
        base = susp_by_mode[mode]
        present = {p.name for p in parameters(base, kinds=("nonlinear",))}
        # a kinematic model's bushings are rigid joints: their rates and orientations do not act
        own = [j for j, p in enumerate(params) if (mode == "compliant" or p.kind not in ("bushings", "orientation"))
               and (p.kind != "nonlinear" or p.name in present)]
        spec = rebuild = None
        nonlinear = {params[j].name: values[j] for j in own if params[j].kind == "nonlinear"}
        if builder is not None:
            susp = builder.model(mode, values)
            spec = builder.spec_of(mode, values)
            index = {p.name: j for j, p in enumerate(params)}

            def rebuild(p, v, mode=mode, nonlinear=nonlinear):
                """This iterate's variant (rates, geometry, stops and tables) with the
                geometric parameter ``p`` at ``v`` [SI]: the geometric partials' models."""
                moved = list(values)
                moved[index[p.name]] = v
                return _with_nonlinear(builder.model(mode, moved), nonlinear)

            if not nonlinear:  # the iterate's spec is the whole model: vary it in place
                geometric = [params[j] for j in own if params[j].kind in GEOMETRIC]
                rebuild = sens_mod._in_place_builder(susp, spec, geometric) or rebuild
        else:
            rated = [j for j in own if params[j].kind in ("bushings", "spring")]
            rates = _rates_dict(base, [params[j] for j in rated], [values[j] for j in rated])
            susp = with_rates(base, rates)
        susp = _with_nonlinear(susp, nonlinear)
        load, rack, travel = _inputs(targets[idx[0]].load)
        eq = solve(susp, load=load, rack_travel=rack, wheel_travel=travel, options=solve_options)
        if not eq.converged:
            raise _Rejected(f"{mode} variant under {targets[idx[0]].load}: {eq.status}: {eq.message}")
        outs = sorted({targets[i].output for i in idx if targets[i].output not in metric_names})
        use_metrics = any(targets[i].output in metric_names for i in idx)
        own_params = [params[j] for j in own]
        kinds = ("bushings", "spring", "nonlinear") + (GEOMETRIC if spec is not None else ())
        s = sens_mod.sensitivity(eq, params=[p for p in parameters(susp, kinds=kinds, spec=spec)
                                             if p.name in {q.name for q in own_params}],
                                 outputs=outs if outs else [], metrics=use_metrics, spec=spec, rebuild=rebuild)
        names = [nm for nm, _ in s.outputs]
        col = {p.name: k for k, p in enumerate(s.parameters)}
        for i in idx:
            t = targets[i]
            if t.output not in names:
                raise InputError(f"target '{t.output}': not an output or compliance metric of the model "
                                 f"(see 'kcsusp sensitivity --json' for the names)")
            r = names.index(t.output)
            units[t.output] = s.outputs[r][1]
            F[i] = s.values[r]
            for j in own:
                # derivatives are per engineering unit; the chain rule wants per SI unit; a
                # table factor of the variant is relative to its current value
                G[i, j] = s.derivatives[r, col[params[j].name]] / params[j].si_per_unit
                if _is_table_scale(params[j]):
                    G[i, j] /= values[j]
    return F, G


def plot_history(result: OptimisationResult, path) -> Path:
    """Convergence history: the largest weighted miss max_i |F_i - goal_i| / w_i (goal
    attainment's gamma) or the least-squares objective per accepted evaluation; rejected
    variants marked."""
    from .plots import _figure

    fig, axes = _figure(1, 1, (7.0, 4.0))
    ax = axes[0][0]
    acc = [h for h in result.history if h["accepted"]]
    ax.semilogy([h["evaluation"] for h in acc], [max(h["objective"], 1e-16) for h in acc], ".-",
                label="max weighted miss (gamma)" if result.method == "goal" else "sum of squared weighted misses")
    rej = [h for h in result.history if not h["accepted"]]
    if rej:
        ax.plot([h["evaluation"] for h in rej], [1.0] * len(rej), "rx", label="rejected variant (no equilibrium)")
    ax.set_xlabel("model evaluation (equilibrium + sensitivities)")
    ax.set_ylabel("objective")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"convergence: {result.iterations} iterations, {result.evaluations} evaluations, {result.elapsed:.2f} s")
    fig.savefig(path, dpi=110)
    return Path(path)


def run(model_path, targets_path, out_dir, *, method: str = "goal", plots: bool = True) -> tuple:
    """``kcsusp optimize``: load the model (both modes when the targets need them) and the
    targets, optimise, write ``targets.csv|parquet`` (initial, goal, weight, achieved),
    ``variables.csv|parquet`` (initial, optimised, bounds), ``history.csv``, ``convergence.png``,
    the optimised hardpoint file ``<stem>_optimised.toml`` and its URDF. Returns
    (result, path of the optimised model file)."""
    from .model import load_model
    from .topologies import build_urdf
    from .spec import load_spec

    model_path = Path(model_path)
    if model_path.suffix.lower() != ".toml":
        raise InputError(f"{model_path}: optimisation writes a new hardpoint file, so it needs one (.toml)")
    problem = load_targets(targets_path)
    modes = sorted({t.mode for t in problem.targets} | {"compliant"})
    susp = {m: load_model(model_path, mode=m) for m in modes}
    result = optimise(susp, problem, method=method)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    import pandas as pd

    for name, df in (("targets", result.targets_table()), ("variables", result.variables_table())):
        flat = df.copy()
        for col in ("band", "load"):
            if col in flat:
                flat[col] = flat[col].map(lambda v: "" if v is None else str(v))
        flat.to_csv(out / f"{name}.csv", index=False)
        flat.to_parquet(out / f"{name}.parquet", index=False)
    pd.DataFrame(result.history).to_csv(out / "history.csv", index=False)
    if plots:
        plot_history(result, out / "convergence.png")
    model_out = out / f"{model_path.stem}_optimised.toml"
    write_model(result, model_path, model_out, note=f"{Path(targets_path).name}, method {method}")
    urdf_dir = out / "urdf"
    urdf_dir.mkdir(exist_ok=True)
    (urdf_dir / f"{model_path.stem}_optimised.urdf").write_text(build_urdf(load_spec(model_out)))
    return result, model_out


def format_result(result: OptimisationResult) -> str:
    lines = [f"{'converged' if result.converged else 'NOT CONVERGED'} ({result.method}): {result.message}",
             f"{result.iterations} iterations, {result.evaluations} evaluations ({result.rejected} rejected "
             f"variants without equilibrium), {result.elapsed:.2f} s", "",
             f"{'target':<24}{'unit':>8}{'goal':>12}{'weight':>8}{'initial':>12}{'achieved':>12}  met"]
    for t in result.targets:
        lines.append(f"{t['output']:<24}{t['unit']:>8}{t['goal']:12.5g}{t['weight']:8.3g}{t['initial']:12.5g}"
                     f"{t['achieved']:12.5g}  {'yes' if t['met'] else 'NO (off by %+.4g)' % t['miss']}")
    lines += ["", f"{'variable':<40}{'unit':>10}{'initial':>12}{'optimised':>12}{'lower':>11}{'upper':>11}"]
    for v in result.variables:
        lines.append(f"{v['name']:<40}{v['unit']:>10}{v['initial']:12.5g}{v['optimised']:12.5g}"
                     f"{v['lower']:11.4g}{v['upper']:11.4g}{'  at bound' if v['at_bound'] else ''}")
    return "\n".join(lines)


#: the public API of this module (docs/python-api.md)
__all__ = [
    "run", "optimise", "write_model", "OptimisationResult"
]
