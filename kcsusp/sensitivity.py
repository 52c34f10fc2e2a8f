"""Sensitivities of equilibrium outputs to model parameters, from the converged KKT system.

At a converged equilibrium ``(q, lambda)`` of ``r(q, lambda, p) = 0``, ``phi(q, p) = 0``
the derivative of the state with respect to the parameters ``p`` solves, for every
parameter at once (the direct method, one LU factorisation)::

    [H  A^T] [dq/dp  ]     [dr/dp  ]
    [A   0 ] [dlam/dp] = - [dphi/dp]

with ``(H, J)`` the exact tangent kept on the equilibrium (``A`` is ``J`` plus the active
rack stops). No equilibrium is solved again.

The partials ``dr/dp``, ``dphi/dp``:

- bushing rates: exact, from each element's ``gradient_parameter_jacobian`` (the gradient
  is linear in the rates);
- the spring rate: exact, with the spring's sizing quantity of the model file held fixed
  (its design load, preload or free length; with a design load or a preload the free
  length moves with the rate, ``L0 = L_design + S / k``);
- hardpoint coordinates, bushing orientation angles and the wheel radius change the model's
  frame placements: those partials are a central difference of the residual at FIXED
  ``q`` and ``lambda`` on the model rebuilt from its hardpoint table with the value moved
  by +/- ``h`` and +/- ``h/2``, Richardson-extrapolated (four variants per parameter, no
  re-solve; ``h`` = ``GEOMETRY_STEP`` = 50 um or 50 urad; with two or more such parameters
  the variants are one built model varied in place, a third of a rebuild each). A plain central difference is
  not enough: where a link is held in torsion by a soft bushing the residual bends on a
  millimetre scale, and its O(h^2) error (1e-6 of a partial at 10 um on the integral link)
  reaches 2e-5 of a small output derivative after the cancellation in the KKT solve; a
  smaller step instead drowns the soft torsion mode in the residual's round-off.

Output derivatives ``dO/dp = O_q dq/dp + O_lambda dlam/dp + dO/dp|state``:

- toe, camber, wheel centre, contact point, spring length and force, hardpoints: ``O_q``
  exact (point Jacobians, the toe and camber gradients of the linearisation);
- bushing deflections, rotations, forces and moments and the chassis reactions: the state
  part is a central difference of the output along ``(dq/dp, dlam/dp)`` (a directional
  derivative of a smooth function; steps that move no point by more than ``STATE_STEP`` =
  0.1 mm and half that, rotations counted at 0.3 m, Richardson-extrapolated), exact to about
  1e-9 relative (a reaction moment's round-off, ~1e-12 N*m, is what limits the step);
- the explicit part (a bushing's force on its own rate, a hardpoint's position on its own
  coordinate, the spring force on the rate): exact for rates on geometric outputs (only the
  spring force depends on a rate at fixed state), otherwise a central difference at fixed
  state on the varied model (rates: +/- 0.1 %; stops and tables: +/- 1e-5 relative and half
  that, extrapolated; geometry: the rebuilt models);
- compliance metrics (``metrics=True``): rates of the linearised equilibrium; their
  derivative is a central difference of the metric through the exact tangent assembled at
  the moved state (METRIC_STATE_STEP = 10 um, and no multiplier moved by more than 1e-5 of
  the largest) plus one on the varied model at fixed state, both at two steps and
  Richardson-extrapolated (a metric is not linear in a rate: a compliance is an inverse).

The tests check every parameter kind and output kind, on every shipped model in both modes
and on both sides, against finite differences of full re-solves (relative error <= 1e-5 where
an entry is not negligible; docs/sensitivity.md says how that is judged).

Global axes (ISO 8855: x forward, y left, z up); outputs and parameters in engineering
units (mm, N, N*m, deg, N/mm, N*mm/rad); derivatives in output unit per parameter unit;
normalised derivatives are ``derivative * parameter value / 100``: the change of the
output for +1 % of the parameter, in the output's unit.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .errors import InputError, KcsuspError
from .solve import Equilibrium, _Problem
from .variants import (KINDS, Parameter, _AXES, _design_spring_length, model_spec, parameters,  # noqa: F401
                       spring_scale_free_length_rate, spring_sizing, variant, with_geometry, with_rates)

RATE_STEP = 1e-3  # relative step of the explicit partials of rates at fixed state
#: [m] or [rad] step h of the geometric partials at fixed state (h and h/2, extrapolated): a
#: smaller step drowns in the residual's round-off (1e-12 N of 1e4 N bushing forces), which the
#: KKT solve amplifies along a link's soft torsion; a larger one in the O(h^4) truncation
GEOMETRY_STEP = 5e-5
NONLINEAR_STEP = 1e-5  # relative step of the explicit partials of stop and table parameters
#: [m] largest point motion (rotations x 0.3 m) of an output's directional derivative (steps
#: tau and tau/2, Richardson-extrapolated): a reaction moment about its mount is a difference
#: of moments about the origin with ~1e-12 N*m of round-off, so a smaller step drowns in it
STATE_STEP = 1e-4
#: [m] the same for the metrics' directional derivative through the tangent (one step)
METRIC_STATE_STEP = 1e-5


# ---------------------------------------------------------------------- outputs

class _Probe(Equilibrium):
    """An equilibrium's state (or a nearby one) read through the result's own output
    methods, with one kinematics snapshot and one problem per probe."""

    def kinematics(self):
        kin = self.__dict__.get("_kin")
        if kin is None:
            kin = self.suspension.kinematics(self.q)
            object.__setattr__(self, "_kin", kin)
        return kin

    def _problem(self):
        prob = self.__dict__.get("_prob")
        if prob is None:
            prob = _Problem(self.suspension, self.inputs)
            object.__setattr__(self, "_prob", prob)
        return prob


def _probe(eq, **changes) -> _Probe:
    values = {f.name: getattr(eq, f.name) for f in dataclasses.fields(Equilibrium)}
    values.update(changes)
    return _Probe(**values)


def output_catalogue(susp) -> list:
    """``[(name, unit), ...]`` of every output of a single-corner model, in table order."""
    out = [("toe_deg", "deg"), ("camber_deg", "deg")]
    out += [(f"wheel_centre_mm.{a}", "mm") for a in _AXES]
    out += [(f"contact_point_mm.{a}", "mm") for a in _AXES]
    out += [("spring_length_mm", "mm"), ("spring_force_N", "N")]
    for name in susp.hardpoints:
        out += [(f"hardpoints_mm.{name}.{a}", "mm") for a in _AXES]
    for b in susp.bushings:
        for what, unit in (("force_N", "N"), ("moment_Nm", "N*m"), ("deflection_mm", "mm"),
                           ("rotation_deg", "deg")):
            out += [(f"bushings.{b.name}.{what}.{a}", unit) for a in _AXES]
    return out


def _reaction_names(eq) -> list:
    out = []
    for r in eq.chassis_reactions():
        out += [(f"chassis_reactions.{r['joint']}.force_N.{a}", "N") for a in _AXES]
        out += [(f"chassis_reactions.{r['joint']}.moment_Nm.{a}", "N*m") for a in _AXES]
    return out


def evaluate_outputs(eq, names) -> np.ndarray:
    """Values of the named outputs at ``eq`` (an Equilibrium or a probe) [their units]."""
    groups = {n.split(".")[0] for n in names}
    vals = {}
    cr = eq._view()
    if groups & {"toe_deg", "camber_deg"}:
        vals["toe_deg"] = math.degrees(cr.toe)
        vals["camber_deg"] = math.degrees(cr.camber)
    if "wheel_centre_mm" in groups:
        for a, x in zip(_AXES, cr.wheel_centre):
            vals[f"wheel_centre_mm.{a}"] = x * 1e3
    if "contact_point_mm" in groups:
        for a, x in zip(_AXES, cr.contact_point):
            vals[f"contact_point_mm.{a}"] = x * 1e3
    if "spring_length_mm" in groups:
        vals["spring_length_mm"] = cr.spring_length * 1e3
    if "spring_force_N" in groups:
        vals["spring_force_N"] = cr.spring_force
    if "hardpoints_mm" in groups:
        kin = eq.kinematics()
        for n, f in eq.suspension.hardpoints.items():
            for a, x in zip(_AXES, kin.oMf[f].translation):
                vals[f"hardpoints_mm.{n}.{a}"] = x * 1e3
    if "bushings" in groups:
        kin = eq.kinematics()
        for b in eq.suspension.bushings:
            rep = b.report(kin)
            for what in ("force_N", "moment_Nm", "deflection_mm", "rotation_deg"):
                for a, x in zip(_AXES, rep[what]):
                    vals[f"bushings.{b.name}.{what}.{a}"] = x
    if "chassis_reactions" in groups:
        for r in eq.chassis_reactions():
            for what, v in (("force_N", r["force"]), ("moment_Nm", r["moment"])):
                for a, x in zip(_AXES, v):
                    vals[f"chassis_reactions.{r['joint']}.{what}.{a}"] = x
    try:
        return np.array([vals[n] for n in names], float)
    except KeyError as exc:
        raise InputError(f"unknown output {exc.args[0]!r}") from None


def select_outputs(eq, patterns=None) -> list:
    """``[(name, unit)]`` of the outputs of ``eq`` matching any of ``patterns`` (fnmatch;
    None: all)."""
    pats = None if patterns is None else ([patterns] if isinstance(patterns, str) else list(patterns))
    # the reactions' names need the reactions: only when a pattern can match one
    reactions = pats is None or any(fnmatch.fnmatchcase("chassis_reactions.", p.split(".")[0] + ".")
                                    or p[:1] in "*?[" for p in pats)
    cat = output_catalogue(eq.suspension) + (_reaction_names(eq) if reactions else [])
    if pats is None:
        return cat
    wild = [p for p in pats if any(c in p for c in "*?[")]
    exact = {p for p in pats if p not in wild}
    out = [(n, u) for n, u in cat if n in exact or any(fnmatch.fnmatchcase(n, p) for p in wild)]
    names = {n for n, _ in cat}
    missing = [p for p in pats if (p not in names if p in exact else not any(fnmatch.fnmatchcase(n, p) for n in names))]
    if missing:
        raise InputError(f"no output matches {', '.join(repr(p) for p in missing)} "
                         f"(outputs: toe_deg, camber_deg, wheel_centre_mm.x|y|z, contact_point_mm.x|y|z, "
                         "spring_length_mm, spring_force_N, hardpoints_mm.<name>.x|y|z, "
                         "bushings.<name>.force_N|moment_Nm|deflection_mm|rotation_deg.x|y|z, "
                         "chassis_reactions.<joint>.force_N|moment_Nm.x|y|z)")
    return out


#: outputs that depend on q only through frame placements: exact Jacobians below
_GEOMETRIC = ("toe_deg", "camber_deg", "wheel_centre_mm", "contact_point_mm", "spring_length_mm",
              "spring_force_N", "hardpoints_mm")


def _is_geometric(name) -> bool:
    return name.split(".")[0] in _GEOMETRIC


def geometric_jacobian(eq, names) -> np.ndarray:
    """Exact ``d output / dv`` [output unit per tangent unit, nv columns] of geometric
    outputs (toe, camber, wheel centre, contact point, spring, hardpoints) at ``eq``."""
    from .linearize import Linearization
    from .kinematics import point_jacobian

    susp = eq.suspension
    lin = Linearization(eq)
    kin = lin.kin
    U, W = kin.body(lin.wheel.joint)
    sp = susp.spring
    rows = {}
    rows["toe_deg"] = np.degrees(lin.toe_gradient() @ W)
    rows["camber_deg"] = np.degrees(lin.camber_gradient() @ W)
    Jwc = point_jacobian(U, W, lin.wc) * 1e3
    Jcp = lin.contact_point_jacobian() * 1e3
    dL = np.zeros(susp.nv)
    rk = kin.restricted(sp.support_joints())
    dL[rk.idx] = sp.length_gradient(rk)
    rows["spring_length_mm"] = dL * 1e3
    # the spring's local rate (a table spring's slope at its compression)
    rate = sp.rate if getattr(sp, "curve", None) is None else sp.curve.value(
        sp.free_length - sp.length(kin))[1]
    rows["spring_force_N"] = -rate * dL
    out = np.zeros((len(names), susp.nv))
    for i, n in enumerate(names):
        head, *rest = n.split(".")
        if head in rows:
            out[i] = rows[head]
        elif head == "wheel_centre_mm":
            out[i] = Jwc[_AXES.index(rest[0])]
        elif head == "contact_point_mm":
            out[i] = Jcp[_AXES.index(rest[0])]
        elif head == "hardpoints_mm":
            f = susp.hardpoints[rest[0]]
            Uh, Wh = kin.body(susp.model.frames[f].parentJoint)
            out[i] = point_jacobian(Uh, Wh, kin.oMf[f].translation)[_AXES.index(rest[1])] * 1e3
        else:
            raise InputError(f"{n} is not a geometric output")
    return out


def _explicit_rate_term(eq, name, p) -> float:
    """``d output / d p`` at fixed state of a geometric output [output unit per SI unit]:
    only the spring force depends on the spring rate."""
    if name != "spring_force_N" or p.kind not in ("spring", "nonlinear"):
        return 0.0
    sp = eq.suspension.spring
    if p.kind == "nonlinear":
        if p.target[0] != sp.name:
            return 0.0
        # F = s F1(L0(s) - L): dF/ds = F1 + F1' dL0/ds at s = 1
        F, dF, _ = sp.curve.value(sp.free_length - eq._view().spring_length)
        return F + dF * spring_scale_free_length_rate(eq.suspension, sp)
    L = eq._view().spring_length
    # F = k (L0(k) - L); with the design force held k L0 = k L_d + S, so dF/dk = L_d - L
    ref = sp.free_length if "free_length" in sp.sizing else _design_spring_length(eq.suspension, sp)
    return ref - L


# ---------------------------------------------------------------------- the KKT system

def _constraint_rows(eq):
    """``A`` = constraint Jacobian plus the active rack stops; and the multiplier vector."""
    H, J = eq.tangent
    nv = H.shape[0]
    rows = [J]
    for (iq, iv, lo, hi) in eq.active_bounds:
        e = np.zeros((1, nv))
        e[0, iv] = 1.0
        rows.append(e)
    return H, np.vstack(rows)


def residual(susp, eq, q=None, lam=None) -> np.ndarray:
    """``[r; phi]`` of ``susp`` at ``eq``'s inputs and state (or ``q``, ``lam``), SI
    (forces [N], moments [N*m], constraint rows [m]); active stops contribute their force."""
    q = eq.q if q is None else q
    lam = eq.multipliers if lam is None else lam
    prob = _Problem(susp, eq.inputs)
    kin = susp.kinematics(q)
    _, g, _, phi, J = prob.assemble(kin, lam, hessian=False)
    r = g + J.T @ lam
    for (iq, iv, lo, hi), mu in zip(eq.active_bounds, eq.bound_multipliers):
        r[iv] += mu
    return np.concatenate([r, phi, np.zeros(len(eq.active_bounds))])


def _rate_partials(eq, params) -> np.ndarray:
    """Exact ``d[r; phi]/dp`` [SI per SI unit] of rate parameters at ``eq``."""
    susp = eq.suspension
    H, A = _constraint_rows(eq)
    nv = H.shape[0]
    kin = eq.kinematics()
    out = np.zeros((nv + A.shape[0], len(params)))
    by_name = {b.name: b for b in susp.bushings}
    cache = {}
    for j, p in enumerate(params):
        if p.kind == "bushings":
            name, what, i = p.target
            if name not in cache:
                cache[name] = by_name[name].gradient_parameter_jacobian(kin)
            out[:nv, j] = cache[name][:, i + (3 if what == "k_rot" else 0)]
        elif p.kind == "spring":
            sp = susp.spring
            # grad = k (L - L0(k)) dL/dv; with the design force S = k (L0 - L_d) held,
            # d grad / dk = (L - L_d) dL/dv; with the free length held, (L - L0) dL/dv
            ref = sp.free_length if "free_length" in sp.sizing else _design_spring_length(susp, sp)
            out[:nv, j] = (sp.length(kin) - ref) * sp.length_gradient(kin)
        elif p.kind == "nonlinear":
            name, col = p.target
            e = next(el for el in susp.elements if el.name == name)
            # the gradient is linear in a table factor and smooth in a gap: the element's own
            # exact columns; a table spring sized by its design force also moves its free
            # length with the factor: grad = -s F(L0(s) - L) dL/dv
            out[:nv, j] = e.gradient_parameter_jacobian(kin)[:, col]
            if hasattr(e, "with_scale") and not hasattr(e, "with_scales"):
                dL0 = spring_scale_free_length_rate(susp, e)
                if dL0:
                    dF = e.curve.value(e.free_length - e.length(kin))[1]
                    out[:nv, j] += -dF * dL0 * e.length_gradient(kin)
    return out


def _geometry_partials(eq, params, spec, rebuild=None):
    """Central differences of ``[r; phi]`` at fixed ``(q, lambda)`` on rebuilt models at
    +/- ``h`` and +/- ``h/2``, Richardson-extrapolated (truncation O(h^4)); returns the
    partials and, per parameter, the models of both steps (kept for the output derivatives).
    ``rebuild(p, value_si)``: the model with ``p`` at ``value_si`` (default: rebuilt from
    ``spec``)."""
    if rebuild is None:
        rebuild = _in_place_builder(eq.suspension, spec, params) \
            or (lambda p, v: with_geometry(eq.suspension, spec, p, v))
        _check_spec_is_the_model(eq, rebuild(params[0], params[0].si_value)) if params else None
    H, A = _constraint_rows(eq)
    out = np.zeros((H.shape[0] + A.shape[0], len(params)))
    models = []
    for j, p in enumerate(params):
        levels = []
        for h in (GEOMETRY_STEP, GEOMETRY_STEP / 2):
            plus = rebuild(p, p.si_value + h)
            minus = rebuild(p, p.si_value - h)
            _check_same_layout(eq.suspension, plus, p)
            levels.append((plus, minus, h))
        out[:, j] = _richardson([(residual(a, eq) - residual(b, eq)) / (2 * h) for a, b, h in levels])
        models.append(levels)
    return out, models


#: geometric parameters from this many on are taken on one model varied in place (building
#: it costs about two rebuilds; each variant then costs a third of a rebuild)
IN_PLACE_FROM = 2


def _in_place_builder(susp, spec, params):
    """``rebuild(p, value_si)`` on one built model varied in place
    (:class:`kcsusp.study_model.VariantModel`: the frames, bushing axes, spring sizing and
    wheel of a model built from the varied hardpoint table), each result with its own copy
    of the Pinocchio model, so the models kept for the output derivatives stay apart. None
    for a single parameter or a layout that cannot be varied in place (stops, tables, an
    anti-roll bar, an axle): those are rebuilt from the table."""
    if len(params) < IN_PLACE_FROM or susp.is_axle:
        return None
    from .study_model import VariantModel

    try:
        vm = VariantModel(spec, modes=(susp.mode,))
    except KcsuspError:
        return None
    if not vm.in_place:
        return None

    def rebuild(p, value_si):
        with vm.lock:
            out = vm.apply([p], [value_si / p.si_per_unit])[susp.mode]
            return dataclasses.replace(out, model=out.model.copy(), _support_cache={})

    return rebuild


def _check_spec_is_the_model(eq, rebuilt):
    """The model rebuilt from the hardpoint table at the parameters' own values must be the
    equilibrium's model (same residual at its state, to round-off): a variant with other
    rates, stops or tables than its file (``with_rates``, ``variant``) would otherwise have
    its geometric partials taken on the file's model."""
    r0, r1 = residual(eq.suspension, eq), residual(rebuilt, eq)
    scale = max(1.0, float(np.max(np.abs(eq.multipliers), initial=0.0)))
    if rebuilt.model.nv != eq.suspension.model.nv or float(np.max(np.abs(r1 - r0), initial=0.0)) > 1e-8 * scale:
        raise InputError(f"model '{eq.suspension.name}' differs from its hardpoint table in more than the geometry "
                         "(other rates, stops or tables): hardpoint, orientation and wheel-radius sensitivities "
                         "need its own spec (spec=), or a model loaded from the file")


def _richardson(diffs):
    """Central differences at steps h and h/2 combined to O(h^4); one step: itself."""
    return diffs[0] if len(diffs) == 1 else (4.0 * diffs[1] - diffs[0]) / 3.0


def _check_same_layout(susp, other, p):
    if other.model.nv != susp.model.nv or list(other.model.names) != list(susp.model.names):
        raise InputError(f"{p.name}: moving it changes the model's joints; no derivative")


# ---------------------------------------------------------------------- front door

@dataclass(frozen=True, eq=False)
class Sensitivity:
    """Derivatives of equilibrium outputs w.r.t. parameters at one equilibrium.

    ``derivatives[i, j]`` = d output i / d parameter j [output unit per parameter unit];
    ``normalised[i, j]`` = ``derivatives[i, j] * value_j / 100`` [output unit per +1 %].
    ``dq`` [nv, n_params] and ``dlam`` are the state derivatives (SI per SI unit).
    """

    equilibrium: Equilibrium
    outputs: list  # [(name, unit)]
    values: np.ndarray  # output values [their units]
    parameters: list  # [Parameter]
    derivatives: np.ndarray
    dq: np.ndarray = field(repr=False)
    dlam: np.ndarray = field(repr=False)
    spring_sizing: str = ""

    def select(self, patterns) -> "Sensitivity":
        """The rows of the outputs whose names match any of the fnmatch ``patterns``."""
        keep = [i for i, (n, _) in enumerate(self.outputs) if any(fnmatch.fnmatchcase(n, p) for p in patterns)]
        return dataclasses.replace(self, outputs=[self.outputs[i] for i in keep], values=self.values[keep],
                                   derivatives=self.derivatives[keep])

    @property
    def normalised(self) -> np.ndarray:
        """Derivatives per +1 % of each parameter: output change in the output's unit (outputs x parameters)."""
        return self.derivatives * np.array([p.value for p in self.parameters])[None, :] / 100.0

    def table(self, *, normalised: bool = False):
        """DataFrame: one row per output (index ``output``), one column per parameter."""
        import pandas as pd

        data = self.normalised if normalised else self.derivatives
        return pd.DataFrame(data, index=pd.Index([n for n, _ in self.outputs], name="output"),
                            columns=[p.name for p in self.parameters])

    def outputs_table(self):
        """DataFrame of the outputs: ``output``, ``unit`` (in its name too), ``value`` at the equilibrium."""
        import pandas as pd

        return pd.DataFrame({"output": [n for n, _ in self.outputs], "unit": [u for _, u in self.outputs],
                             "value": self.values})

    def parameters_table(self):
        """DataFrame of the parameters: ``parameter``, ``kind``, ``unit``, ``value`` in that unit."""
        import pandas as pd

        return pd.DataFrame({"parameter": [p.name for p in self.parameters], "kind": [p.kind for p in self.parameters],
                             "unit": [p.unit for p in self.parameters], "value": [p.value for p in self.parameters]})

    def ranked(self, output: str | None = None):
        """Tidy DataFrame ranked per output by ``|normalised|`` (rank 1 = matters most):
        output, output_unit, parameter, parameter_unit, parameter_value, derivative,
        derivative_unit, normalised, rank. ``output``: just that one."""
        import pandas as pd

        names = [n for n, _ in self.outputs]
        rows = range(len(names)) if output is None else [self._index(output)]
        norm = self.normalised
        frames = []
        for i in rows:
            order = np.argsort(-np.abs(norm[i]), kind="stable")
            n, u = self.outputs[i]
            frames.append(pd.DataFrame({
                "output": n, "output_unit": u,
                "parameter": [self.parameters[j].name for j in order],
                "parameter_unit": [self.parameters[j].unit for j in order],
                "parameter_value": [self.parameters[j].value for j in order],
                "derivative": self.derivatives[i, order],
                "derivative_unit": [f"{u}/({self.parameters[j].unit})" for j in order],
                "normalised": norm[i, order],
                "rank": np.arange(1, len(order) + 1)}))
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()

    def _index(self, output):
        for i, (n, _) in enumerate(self.outputs):
            if n == output:
                return i
        raise InputError(f"no output '{output}' in this sensitivity table")

    def derivative(self, output: str, parameter: str) -> float:
        """d ``output`` / d ``parameter``, in the output's unit per the parameter's unit."""
        for j, p in enumerate(self.parameters):
            if p.name == parameter:
                return float(self.derivatives[self._index(output), j])
        raise InputError(f"no parameter '{parameter}' in this sensitivity table")

    def to_dict(self) -> dict:
        """The JSON object of ``kcsusp sensitivity --json``."""
        eq = self.equilibrium
        return {"converged": bool(eq.converged), "mode": eq.suspension.mode, "spring_sizing": self.spring_sizing,
                "outputs": [{"name": n, "unit": u, "value": float(v)} for (n, u), v in zip(self.outputs, self.values)],
                "parameters": [{"name": p.name, "unit": p.unit, "value": p.value} for p in self.parameters],
                "derivatives": self.derivatives.tolist(), "normalised": self.normalised.tolist()}


METRIC_SETS = ("compliance", "bounce")


def _metric_values(probe, which: str = "compliance", names=None) -> tuple:
    """(names, units, values) of the metrics at ``probe`` (its own tangent): ``compliance``,
    those of :func:`~kcsusp.rig.compliance_metrics_at` (the free corner); ``bounce``, the
    bounce test's metrics at this point of it (the rig holds the wheel centre height): bump
    steer, camber gain, motion ratio, wheel rate along the test, roll centre height and the
    steer axis, as :func:`~kcsusp.rig.bounce_metrics` reports them. ``names``: keep these,
    in this order (nan where one is not available at ``probe``)."""
    from . import rig

    if which == "compliance":
        ms, _ = rig.compliance_metrics_at(probe, mode=probe.suspension.mode)
    else:
        # the metrics of this point of the bounce test, from its own state and tangent (the
        # second derivatives of the path, which solve neighbours, are not differentiated)
        ms = rig.reference_metrics(probe.suspension, mode=probe.suspension.mode, ref=probe,
                                   second_derivatives=False)
    if names is not None:
        by = {m.name: m for m in ms}
        values = np.array([by[n].value if n in by else math.nan for n in names])
        return list(names), [by[n].unit if n in by else "" for n in names], values
    return [m.name for m in ms], [m.unit for m in ms], np.array([m.value for m in ms])


def _tangent_probe(eq, susp, q, lam, mu):
    """A probe at ``(q, lam)`` of ``susp`` carrying the exact tangent assembled there."""
    prob = _Problem(susp, eq.inputs)
    _, _, H, _, J = prob.assemble(susp.kinematics(q), lam)
    return _probe(eq, suspension=susp, q=q, multipliers=lam, bound_multipliers=tuple(mu), tangent=(H, J))


def sensitivity(eq: Equilibrium, *, params=KINDS, outputs=None, spec=None, metrics: bool | str = False,
                rebuild=None) -> Sensitivity:
    """Derivatives of the outputs of the converged equilibrium ``eq`` w.r.t. its model's
    parameters, from the KKT system of ``eq`` (no re-solve).

    ``params``: parameter kinds (``bushings``, ``spring``, ``orientation``, ``hardpoints``,
    ``wheel``) or a list of :class:`Parameter`; ``outputs``: fnmatch patterns over output
    names (None: every output; ``[]``: none). ``metrics=True`` adds the compliance metrics
    of ``metrics.csv`` (lateral force steer, wheel rate, ...) evaluated at ``eq``;
    ``metrics="bounce"`` the bounce test's metrics (bump steer, camber gain, motion ratio,
    wheel rate, track change rate, roll centre height, steer axis; not roll centre migration,
    a second derivative of the path) at ``eq``, which must be a point of the
    bounce test (solved with ``wheel_travel``: the rig holds the wheel centre; 0 is the
    reference state). Both are rates of the linearised equilibrium, whose derivatives need the derivative of the tangent along
    ``dq/dp``; that is a central difference of the exact tangent (assembled at the moved
    state, METRIC_STATE_STEP, and on the moved model at fixed state, the parameter steps). Each
    derivative holds every other parameter of the model file fixed, the spring's sizing
    quantity included (``Sensitivity.spring_sizing``).

    ``rebuild(parameter, value_si)``: the model with one geometric parameter (hardpoint
    coordinate, orientation angle, wheel radius) set to ``value_si`` [m, rad]; by default it
    is rebuilt from ``spec`` (the model file's hardpoint table), which holds the file's
    rates, stops and tables: a caller whose model differs from its spec in more than that
    (the optimiser's stop gaps and table factors) passes the builder of its own variants."""
    if not isinstance(eq, Equilibrium) or not eq.converged or eq.tangent is None:
        raise InputError("sensitivities need a converged equilibrium"
                         + (f": {eq.message}" if isinstance(eq, Equilibrium) else ""))
    which = "compliance" if metrics is True else (metrics or None)
    if which is not None and which not in METRIC_SETS:
        raise InputError(f"unknown metric set {metrics!r}: expected one of {', '.join(METRIC_SETS)}")
    if which == "bounce" and eq.inputs.wheel_travel is None:
        raise InputError("the bounce metrics are rates along the bounce test: solve with wheel_travel "
                         "(the rig holding the wheel centre; 0 mm is the reference state)")
    susp = eq.suspension
    if params and all(isinstance(p, Parameter) for p in params):
        plist = list(params)
    else:
        kinds = [params] if isinstance(params, str) else list(params)
        needs_spec = any(k in kinds for k in ("orientation", "hardpoints", "wheel"))
        spec = spec if spec is not None or not needs_spec else model_spec(susp)
        plist = parameters(susp, kinds=kinds, spec=spec)
    if any(p.kind in ("orientation", "hardpoints", "wheel") for p in plist) and spec is None:
        spec = model_spec(susp)
    base = _probe(eq)  # one kinematics snapshot and problem for every read of the equilibrium
    outs = select_outputs(base, outputs) if outputs != [] else []
    names = [n for n, _ in outs]
    values = evaluate_outputs(base, names) if names else np.zeros(0)
    state = _state_derivatives(eq, base, plist, spec, rebuild)
    D = _output_derivatives(eq, base, plist, names, state)
    if which is not None:
        m_names, m_units, m_values = _metric_values(base, which)
        D = np.vstack([D, _metric_derivatives(eq, plist, m_names, state, which)])
        outs = outs + list(zip(m_names, m_units))
        values = np.concatenate([values, m_values])
    D *= np.array([p.si_per_unit for p in plist])[None, :]
    dq, dlam_all, _ = state
    return Sensitivity(eq, outs, values, plist, D, dq, dlam_all[:len(eq.multipliers)], spring_sizing(susp))


def _state_derivatives(eq, base, plist, spec, rebuild=None):
    """``(dq/dp [nv, n], dlambda/dp [m, n] incl. active stops, {j: (model+, model-, step)})``
    from one solve of the KKT system; the rebuilt models of geometric parameters are kept
    for the output derivatives."""
    H, A = _constraint_rows(eq)
    nv, m = H.shape[0], A.shape[0]
    n = len(plist)
    rates = [j for j, p in enumerate(plist) if p.kind in ("bushings", "spring", "nonlinear")]
    geo = [j for j, p in enumerate(plist) if p.kind not in ("bushings", "spring", "nonlinear")]
    rhs = np.zeros((nv + m, n))
    if rates:
        rhs[:, rates] = _rate_partials(base, [plist[j] for j in rates])
    models = {}
    if geo:
        part, mods = _geometry_partials(eq, [plist[j] for j in geo], spec, rebuild)
        rhs[:, geo] = part
        models = dict(zip(geo, mods))
    K = np.zeros((nv + m, nv + m))
    K[:nv, :nv] = H
    K[:nv, nv:] = A.T
    K[nv:, :nv] = A
    sol = np.linalg.solve(K, -rhs) if n else np.zeros((nv + m, 0))  # LAPACK gesv, all parameters at once
    return sol[:nv], sol[nv:], models


def _moved(eq, dq, dlam, s, **changes):
    """A probe at ``q (+) s dq``, ``lambda + s dlam`` (the active stops' multipliers last)."""
    n_eq = len(eq.multipliers)
    mu0 = np.asarray(eq.bound_multipliers, float)
    return _probe(eq, q=pin.integrate(eq.suspension.model, eq.q, s * dq),
                  multipliers=eq.multipliers + s * dlam[:n_eq], bound_multipliers=tuple(mu0 + s * dlam[n_eq:]),
                  **changes)


def _state_step(eq, dq, dlam) -> float:
    """The step along ``(dq, dlam)`` of the outputs' directional derivative: it moves no
    point by more than STATE_STEP (the outputs are linear in the multipliers)."""
    size = float(np.max(np.abs(dq * eq.suspension.coordinate_scale), initial=0.0))
    size = max(size, float(np.max(np.abs(dlam), initial=0.0)) * 1e-9, 1e-300)
    return STATE_STEP / size


def _metric_state_step(eq, dq, dlam) -> float:
    """The step along ``(dq, dlam)`` of the metrics' directional derivative: it moves no
    point by more than METRIC_STATE_STEP [m] and no multiplier by more than that fraction of
    the largest one (at least 1 kN). The tangent, and so every metric, depends on the
    multipliers too (the constraint rows' curvature times the joint forces), nonlinearly
    through its inverse; in kinematic mode a hardpoint moves them far more than the state."""
    size = float(np.max(np.abs(dq * eq.suspension.coordinate_scale), initial=0.0))
    lam = np.concatenate([np.asarray(eq.multipliers, float), np.asarray(eq.bound_multipliers, float)])
    lam_ref = max(1e3, float(np.max(np.abs(lam), initial=0.0)))
    size = max(size, float(np.max(np.abs(dlam), initial=0.0)) / lam_ref, 1e-300)
    return METRIC_STATE_STEP / size


def _pair(eq, plist, j, models, two_steps=False):
    """``[(model at p_j + t, model at p_j - t, t), ...]`` (SI): one step for a rate (the
    outputs' explicit parts are linear in it; ``two_steps`` for the metrics, which are not),
    two Richardson steps for a geometric or nonlinear one."""
    if j in models:
        return models[j]
    p = plist[j]
    # a stop's force is not linear in its gap (nor a design-sized table spring's in its
    # factor): a smaller step there; a gap of 0 steps by a fraction of its unit
    # and bends sharply inside the stop's blend: there two steps, Richardson-extrapolated
    rel = NONLINEAR_STEP if p.kind == "nonlinear" else RATE_STEP
    t0 = rel * (p.si_value or p.si_per_unit)
    steps = (t0, t0 / 2) if p.kind == "nonlinear" or two_steps else (t0,)
    return [(variant(eq.suspension, p, p.si_value + t), variant(eq.suspension, p, p.si_value - t), t) for t in steps]


def _explicit(levels, read):
    """The explicit derivative ``d read(model) / dp`` at fixed state over the models of
    :func:`_pair` (Richardson-extrapolated when there are two steps)."""
    return _richardson([(read(plus) - read(minus)) / (2 * t) for plus, minus, t in levels])


def _output_derivatives(eq, base, plist, names, state) -> np.ndarray:
    """``d output / d p`` [output unit per SI unit]: state part (exact for geometric outputs,
    a directional difference otherwise) plus the explicit part at fixed state."""
    dq, dlam, models = state
    D = np.zeros((len(names), len(plist)))
    geometric = [i for i, nm in enumerate(names) if _is_geometric(nm)]
    others = [i for i, nm in enumerate(names) if not _is_geometric(nm)]
    other_names = [names[i] for i in others]
    if geometric and plist:
        D[geometric] = geometric_jacobian(base, [names[i] for i in geometric]) @ dq
    for j, p in enumerate(plist):
        if others:
            tau = _state_step(eq, dq[:, j], dlam[:, j])
            diffs = []
            for t in (tau, tau / 2):
                vp, vm = (evaluate_outputs(_moved(eq, dq[:, j], dlam[:, j], s), other_names) for s in (t, -t))
                diffs.append((vp - vm) / (2 * t))
            D[others, j] += _richardson(diffs)
        if j in models:  # geometry: every output may depend on it explicitly
            rows, sub = list(range(len(names))), names
        else:  # rates: exact for geometric outputs, differences at fixed state for the others
            D[geometric, j] += [_explicit_rate_term(base, names[i], p) for i in geometric]
            if not others:
                continue
            rows, sub = others, other_names
        D[rows, j] += _explicit(_pair(eq, plist, j, models),
                                lambda model: evaluate_outputs(_probe(eq, suspension=model), sub))
    return D


def _metric_derivatives(eq, plist, names, state, which="compliance") -> np.ndarray:
    """``d metric / d p`` [metric unit per SI unit]: the metric through the exact tangent at
    the moved state, and on the moved model at fixed state."""
    dq, dlam, models = state
    susp = eq.suspension
    mu0 = np.asarray(eq.bound_multipliers, float)
    n_eq = len(eq.multipliers)
    DM = np.zeros((len(names), len(plist)))
    for j in range(len(plist)):
        tau = _metric_state_step(eq, dq[:, j], dlam[:, j])
        diffs = []
        for t in (tau, tau / 2):  # Richardson-extrapolated, as every part below
            vals = [_metric_values(_tangent_probe(eq, susp, pin.integrate(susp.model, eq.q, s * dq[:, j]),
                                                  eq.multipliers + s * dlam[:n_eq, j], mu0 + s * dlam[n_eq:, j]),
                                   which, names)[2]
                    for s in (t, -t)]
            diffs.append((vals[0] - vals[1]) / (2 * t))
        DM[:, j] = _richardson(diffs)
        DM[:, j] += _explicit(_pair(eq, plist, j, models, two_steps=True), lambda model: _metric_values(
            _tangent_probe(eq, model, eq.q, eq.multipliers, mu0), which, names)[2])
    return DM


#: the public API of this module (docs/python-api.md)
__all__ = [
    "sensitivity", "Sensitivity", "output_catalogue"
]
