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
  by +/- ``h`` (two rebuilds per parameter, no re-solve; ``h`` = ``GEOMETRY_STEP`` = 1e-5 m
  or 1e-5 rad; measured truncation error ~1e-9 relative).

Output derivatives ``dO/dp = O_q dq/dp + O_lambda dlam/dp + dO/dp|state``:

- toe, camber, wheel centre, contact point, spring length and force, hardpoints: ``O_q``
  exact (point Jacobians, the toe and camber gradients of the linearisation);
- bushing deflections, rotations, forces and moments and the chassis reactions: the state
  part is a central difference of the output along ``(dq/dp, dlam/dp)`` (a directional
  derivative of a smooth function; the step moves no point by more than ``STATE_STEP`` =
  10 um, rotations counted at 0.3 m), exact to about 1e-8 relative;
- the explicit part (a bushing's force on its own rate, a hardpoint's position on its own
  coordinate, the spring force on the rate) is exact for geometric outputs and a central
  difference at fixed state on the varied model otherwise (rates: +/- 0.1 %).

The tests check every parameter kind and output kind against finite differences of full
re-solves (relative error <= 1e-5; reaction moments, whose round-off is larger, 1e-4).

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

from .elements import Bushing, CoilSpring
from .errors import InputError
from .solve import Equilibrium, _Problem

#: parameter kinds, in table order
KINDS = ("bushings", "spring", "orientation", "hardpoints", "wheel")
RATE_STEP = 1e-3  # relative step of the directional derivative for rates
GEOMETRY_STEP = 1e-5  # [m] or [rad] step of the geometric partials at fixed state
STATE_STEP = 1e-5  # [m] largest point motion (rotations x 0.3 m) of a directional derivative
_AXES = ("x", "y", "z")


@dataclass(frozen=True)
class Parameter:
    """One model parameter: name, engineering unit, value in that unit, its kind and the
    SI value of one engineering unit (``si_per_unit``)."""

    name: str
    unit: str
    value: float
    kind: str
    si_per_unit: float
    #: what it acts on: (bushing name, "k_trans"|"k_rot", axis) | (hardpoint, axis) | ...
    target: tuple = ()

    @property
    def si_value(self) -> float:
        return self.value * self.si_per_unit


# ---------------------------------------------------------------------- parameters

def parameters(susp, *, kinds=KINDS, spec=None) -> list:
    """The parameters of ``susp`` of the given kinds (``bushings``: each bushing's six
    rates; ``spring``: the coil spring rate; ``orientation``: each bushing's ZYX angles;
    ``hardpoints``: every hardpoint coordinate; ``wheel``: the wheel radius). The geometric
    kinds need the model's hardpoint table (``spec``, read from ``susp.source`` by default)."""
    unknown = [k for k in kinds if k not in KINDS]
    if unknown:
        raise InputError(f"unknown parameter kind(s) {', '.join(unknown)} (known: {', '.join(KINDS)})")
    if susp.is_axle:
        raise InputError(f"sensitivities are computed per corner; model '{susp.name}' is an axle")
    out = []
    if "bushings" in kinds:
        for b in susp.bushings:
            for what, unit, si in (("k_trans", "N/mm", 1e3), ("k_rot", "N*mm/rad", 1e-3)):
                for i, ax in enumerate(_AXES):
                    k = getattr(b, what)[i]
                    out.append(Parameter(f"bushings.{b.name}.{what}.{ax}", unit, k / si, "bushings", si,
                                         (b.name, what, i)))
    if "spring" in kinds:
        sp = susp.spring
        out.append(Parameter("spring.rate", "N/mm", sp.rate / 1e3, "spring", 1e3, (sp.name,)))
    geometric = [k for k in ("orientation", "hardpoints", "wheel") if k in kinds]
    if geometric:
        spec = spec if spec is not None else model_spec(susp)
        if "orientation" in kinds:
            for name, bs in spec.bushings.items():
                angles = _zyx_angles(_file_rotation(bs.rotation, spec.side))
                for i, ax in enumerate(("z", "y", "x")):
                    out.append(Parameter(f"bushings.{name}.orientation_zyx.{ax}", "deg", math.degrees(angles[i]),
                                         "orientation", math.pi / 180.0, (name, i)))
        if "hardpoints" in kinds:
            for name, p in spec.hardpoints.items():
                for i, ax in enumerate(_AXES):
                    out.append(Parameter(f"hardpoints.{name}.{ax}", "mm", p[i] * 1e3, "hardpoints", 1e-3, (name, i)))
        if "wheel" in kinds:
            out.append(Parameter("wheel.radius", "mm", spec.wheel.radius * 1e3, "wheel", 1e-3, ()))
    return out


def model_spec(susp):
    """The hardpoint spec ``susp`` was built from (its ``.toml`` source, same side)."""
    from .spec import load_spec

    src = susp.source
    if not src or not str(src).lower().endswith(".toml"):
        raise InputError(f"model '{susp.name}' was not built from a hardpoint file (.toml): hardpoint, "
                         "orientation and wheel-radius sensitivities need one")
    return load_spec(src, side=susp.side)


def spring_sizing(susp) -> str:
    """Which spring sizing quantity the derivatives hold fixed, in words."""
    sizing = susp.spring.sizing
    if "design_load" in sizing:
        return f"design_load = {sizing['design_load']:.6g} N held fixed (the free length follows the rate)"
    if "preload" in sizing:
        return f"preload = {sizing['preload']:.6g} N held fixed (the free length follows the rate)"
    return f"free_length = {sizing['free_length'] * 1e3:.6g} mm held fixed"


def _file_rotation(R, side):
    # the file gives left-side orientations; a right-side model holds their mirror S R S
    if side == "right":
        S = np.diag([1.0, -1.0, 1.0])
        return S @ R @ S
    return R


def _zyx_angles(R) -> np.ndarray:
    """``[z, y, x]`` [rad] with ``R = Rz(z) Ry(y) Rx(x)`` (inverse of ``rotation_zyx``)."""
    return np.array([math.atan2(R[1, 0], R[0, 0]), -math.asin(max(-1.0, min(1.0, R[2, 0]))),
                     math.atan2(R[2, 1], R[2, 2])])


def with_rates(susp, changes: dict):
    """A copy of ``susp`` with new rates: ``changes`` maps bushing name -> ``{"k_trans":
    [N/m] x3, "k_rot": [N*m/rad] x3}`` (either key optional) and ``"spring"`` -> rate [N/m].
    The spring keeps the model file's sizing quantity (design load, preload or free length).
    No file is read; the Pinocchio model is shared."""
    elements = list(susp.elements)
    corners = list(susp.corners)
    known = {b.name for b in susp.bushings}
    for key in changes:
        if key != "spring" and key not in known:
            raise InputError(f"model '{susp.name}' has no bushing '{key}' (bushings: {', '.join(sorted(known))})")
    for i, e in enumerate(elements):
        if isinstance(e, Bushing) and e.name in changes:
            c = changes[e.name]
            kt = np.asarray(c.get("k_trans", e.k_trans), float)
            kr = np.asarray(c.get("k_rot", e.k_rot), float)
            for what, k in (("k_trans", kt), ("k_rot", kr)):
                if k.shape != (3,) or not (np.all(np.isfinite(k)) and np.all(k > 0)):
                    raise InputError(f"bushing '{e.name}': {what} must be 3 finite positive rates, got {k.tolist()}")
            elements[i] = Bushing(e.name, frame_i=e.frame_i, frame_j=e.frame_j, joint_a=e.joint_a,
                                  joint_b=e.joint_b, k_trans=kt, k_rot=kr, mount=e.mount)
    if "spring" in changes:
        k_new = float(changes["spring"])
        if not (math.isfinite(k_new) and k_new > 0):
            raise InputError(f"spring rate must be finite and positive, got {k_new}")
        corner = susp._single()
        sp = corner.spring
        L0 = _free_length_for_rate(susp, sp, k_new)
        new = CoilSpring(sp.name, frame1=sp.frame1, frame2=sp.frame2, joint_a=sp.joint_a, joint_b=sp.joint_b,
                         rate=k_new, free_length=L0, mount=sp.mount, sizing=sp.sizing)
        elements = [new if e is sp else e for e in elements]
        corners = [dataclasses.replace(corner, spring=new)]
    # the variant shares the model, so it shares the geometric caches (support indices, design
    # wheel centre, scratch data) but not the batch evaluators, which hold their members' rates
    cache = {k: v for k, v in susp._support_cache.items() if not (isinstance(k, tuple) and k and k[0] == "batch")}
    return dataclasses.replace(susp, elements=tuple(elements), corners=tuple(corners), _support_cache=cache)


def _design_spring_length(susp, sp) -> float:
    key = ("sensitivity.design_spring_length", sp.frame1, sp.frame2)
    cache = susp._support_cache
    if key not in cache:
        cache[key] = sp.length(susp.kinematics(susp.neutral()))
    return cache[key]


def _free_length_for_rate(susp, sp, k_new) -> float:
    if "free_length" in sp.sizing:
        return sp.free_length
    L_d = _design_spring_length(susp, sp)
    return L_d + sp.rate * (sp.free_length - L_d) / k_new  # design compression force held


def with_geometry(susp, spec, param: Parameter, value_si: float):
    """``susp`` rebuilt from ``spec`` with one geometric parameter set to ``value_si``
    [m or rad] (hardpoint coordinate, bushing ZYX angle, wheel radius)."""
    from .conventions import mirror_rotation, rotation_zyx
    from .model import suspension_from_urdf
    from .topologies import build_urdf

    if param.kind == "hardpoints":
        name, i = param.target
        hp = dict(spec.hardpoints)
        p = hp[name].copy()
        p[i] = value_si
        hp[name] = p
        new = dataclasses.replace(spec, hardpoints=hp)
    elif param.kind == "orientation":
        name, i = param.target
        bs = spec.bushings[name]
        angles = _zyx_angles(_file_rotation(bs.rotation, spec.side))
        angles[i] = value_si
        R = rotation_zyx(angles)
        R = mirror_rotation(R) if spec.side == "right" else R
        bushings = dict(spec.bushings)
        bushings[name] = dataclasses.replace(bs, rotation=R)
        new = dataclasses.replace(spec, bushings=bushings)
    elif param.kind == "wheel":
        new = dataclasses.replace(spec, wheel=dataclasses.replace(spec.wheel, radius=value_si))
    else:
        raise InputError(f"{param.name} is not a geometric parameter")
    return suspension_from_urdf(build_urdf(new), mode=susp.mode, source=susp.source)


def variant(susp, param: Parameter, value_si: float, *, spec=None):
    """``susp`` with ``param`` set to ``value_si`` (SI)."""
    if param.kind == "bushings":
        name, what, i = param.target
        b = next(e for e in susp.bushings if e.name == name)
        k = getattr(b, what).copy()
        k[i] = value_si
        return with_rates(susp, {name: {what: k}})
    if param.kind == "spring":
        return with_rates(susp, {"spring": value_si})
    return with_geometry(susp, spec if spec is not None else model_spec(susp), param, value_si)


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
    rows["spring_force_N"] = -sp.rate * dL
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
    if name != "spring_force_N" or p.kind != "spring":
        return 0.0
    sp = eq.suspension.spring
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
    return out


def _geometry_partials(eq, params, spec):
    """Central differences of ``[r; phi]`` at fixed ``(q, lambda)`` on rebuilt models;
    returns the partials and the +/- models (kept for the output derivatives)."""
    H, A = _constraint_rows(eq)
    out = np.zeros((H.shape[0] + A.shape[0], len(params)))
    models = []
    for j, p in enumerate(params):
        h = GEOMETRY_STEP
        plus = with_geometry(eq.suspension, spec, p, p.si_value + h)
        minus = with_geometry(eq.suspension, spec, p, p.si_value - h)
        _check_same_layout(eq.suspension, plus, p)
        out[:, j] = (residual(plus, eq) - residual(minus, eq)) / (2 * h)
        models.append((plus, minus, h))
    return out, models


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

    @property
    def normalised(self) -> np.ndarray:
        return self.derivatives * np.array([p.value for p in self.parameters])[None, :] / 100.0

    def table(self, *, normalised: bool = False):
        """DataFrame: one row per output (index ``output``), one column per parameter."""
        import pandas as pd

        data = self.normalised if normalised else self.derivatives
        return pd.DataFrame(data, index=pd.Index([n for n, _ in self.outputs], name="output"),
                            columns=[p.name for p in self.parameters])

    def outputs_table(self):
        import pandas as pd

        return pd.DataFrame({"output": [n for n, _ in self.outputs], "unit": [u for _, u in self.outputs],
                             "value": self.values})

    def parameters_table(self):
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


def _metric_values(probe) -> tuple:
    """(names, units, values) of the compliance metrics at ``probe`` (its own tangent)."""
    from .rig import compliance_metrics_at

    ms, _ = compliance_metrics_at(probe, mode=probe.suspension.mode)
    return [m.name for m in ms], [m.unit for m in ms], np.array([m.value for m in ms])


def _tangent_probe(eq, susp, q, lam, mu):
    """A probe at ``(q, lam)`` of ``susp`` carrying the exact tangent assembled there."""
    prob = _Problem(susp, eq.inputs)
    _, _, H, _, J = prob.assemble(susp.kinematics(q), lam)
    return _probe(eq, suspension=susp, q=q, multipliers=lam, bound_multipliers=tuple(mu), tangent=(H, J))


def sensitivity(eq: Equilibrium, *, params=KINDS, outputs=None, spec=None, metrics: bool = False) -> Sensitivity:
    """Derivatives of the outputs of the converged equilibrium ``eq`` w.r.t. its model's
    parameters, from the KKT system of ``eq`` (no re-solve).

    ``params``: parameter kinds (``bushings``, ``spring``, ``orientation``, ``hardpoints``,
    ``wheel``) or a list of :class:`Parameter`; ``outputs``: fnmatch patterns over output
    names (None: every output; ``[]``: none). ``metrics=True`` adds the compliance metrics
    of ``metrics.csv`` (lateral force steer, wheel rate, ...) evaluated at ``eq``: rates of
    the linearised equilibrium, whose derivatives need the derivative of the tangent along
    ``dq/dp``; that is a central difference of the exact tangent (assembled at the moved
    state, STATE_STEP, and on the moved model at fixed state, the parameter steps). Each derivative holds every other parameter of the model
    file fixed, the spring's sizing quantity included (``Sensitivity.spring_sizing``)."""
    if not isinstance(eq, Equilibrium) or not eq.converged or eq.tangent is None:
        raise InputError("sensitivities need a converged equilibrium"
                         + (f": {eq.message}" if isinstance(eq, Equilibrium) else ""))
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
    H, A = _constraint_rows(eq)
    nv, m = H.shape[0], A.shape[0]
    n = len(plist)
    rates = [j for j, p in enumerate(plist) if p.kind in ("bushings", "spring")]
    geo = [j for j, p in enumerate(plist) if p.kind not in ("bushings", "spring")]
    rhs = np.zeros((nv + m, n))
    if rates:
        rhs[:, rates] = _rate_partials(base, [plist[j] for j in rates])
    models = {}
    if geo:
        part, mods = _geometry_partials(eq, [plist[j] for j in geo], spec)
        rhs[:, geo] = part
        models = dict(zip(geo, mods))
    K = np.zeros((nv + m, nv + m))
    K[:nv, :nv] = H
    K[:nv, nv:] = A.T
    K[nv:, :nv] = A
    sol = np.linalg.solve(K, -rhs) if n else np.zeros((nv + m, 0))  # LAPACK gesv, all parameters at once
    dq, dlam_all = sol[:nv], sol[nv:]
    n_eq = len(eq.multipliers)
    D = np.zeros((len(names), n))
    mu0 = np.asarray(eq.bound_multipliers, float)
    geometric = [i for i, nm in enumerate(names) if _is_geometric(nm)]
    others = [i for i, nm in enumerate(names) if not _is_geometric(nm)]
    geo_names = [names[i] for i in geometric]
    other_names = [names[i] for i in others]
    # state part, geometric outputs: exact, O_q dq
    if geometric and n:
        D[geometric] = geometric_jacobian(base, geo_names) @ dq
    scale = susp.coordinate_scale
    for j, p in enumerate(plist):
        # state part, other outputs (bushings, reactions): a directional derivative along
        # (dq, dlam) at the equilibrium's own parameters; the step moves no point of the
        # model by more than STATE_STEP
        if others:
            size = float(np.max(np.abs(dq[:, j] * scale), initial=0.0))
            size = max(size, float(np.max(np.abs(dlam_all[:, j]), initial=0.0)) * 1e-9, 1e-300)
            tau = STATE_STEP / size
            vals = []
            for s in (tau, -tau):
                probe = _probe(eq, q=pin.integrate(susp.model, eq.q, s * dq[:, j]),
                               multipliers=eq.multipliers + s * dlam_all[:n_eq, j],
                               bound_multipliers=tuple(mu0 + s * dlam_all[n_eq:, j]))
                vals.append(evaluate_outputs(probe, other_names))
            D[others, j] += (vals[0] - vals[1]) / (2 * tau)
        # explicit part: the output's own dependence on the parameter at the fixed state
        if j in models:
            plus, minus, t = models[j]
            rows, sub = list(range(len(names))), names
        else:
            if geometric:
                D[geometric, j] += [_explicit_rate_term(base, names[i], p) for i in geometric]
            if not others:
                continue
            t = RATE_STEP * p.si_value
            plus, minus = variant(susp, p, p.si_value + t), variant(susp, p, p.si_value - t)
            rows, sub = others, other_names
        vp = evaluate_outputs(_probe(eq, suspension=plus), sub)
        vm = evaluate_outputs(_probe(eq, suspension=minus), sub)
        D[rows, j] += (vp - vm) / (2 * t)
    if metrics:
        m_names, m_units, m_values = _metric_values(base)
        DM = np.zeros((len(m_names), n))
        for j, p in enumerate(plist):
            size = max(float(np.max(np.abs(dq[:, j] * scale), initial=0.0)), 1e-300)
            tau = STATE_STEP / size
            vals = [_metric_values(_tangent_probe(eq, susp, pin.integrate(susp.model, eq.q, s * dq[:, j]),
                                                  eq.multipliers + s * dlam_all[:n_eq, j],
                                                  mu0 + s * dlam_all[n_eq:, j]))[2] for s in (tau, -tau)]
            DM[:, j] = (vals[0] - vals[1]) / (2 * tau)
            if j in models:
                plus, minus, t = models[j]
            else:
                t = RATE_STEP * p.si_value
                plus, minus = variant(susp, p, p.si_value + t), variant(susp, p, p.si_value - t)
            vals = [_metric_values(_tangent_probe(eq, model, eq.q, eq.multipliers, mu0))[2] for model in (plus, minus)]
            DM[:, j] += (vals[0] - vals[1]) / (2 * t)
        D = np.vstack([D, DM])
        outs = outs + list(zip(m_names, m_units))
        values = np.concatenate([values, m_values])
    D *= np.array([p.si_per_unit for p in plist])[None, :]
    return Sensitivity(eq, outs, values, plist, D, dq, dlam_all[:n_eq], spring_sizing(susp))


# ---------------------------------------------------------------------- report

#: outputs drawn in the heat map and as bar charts (every output is in the tables)
HEADLINE = ("toe_deg", "camber_deg", "wheel_centre_mm.x", "wheel_centre_mm.y", "wheel_centre_mm.z",
            "contact_point_mm.x", "contact_point_mm.y", "contact_point_mm.z", "spring_length_mm", "spring_force_N",
            "lateral_force_steer", "lateral_force_camber", "braking_steer", "traction_steer", "wheel_rate")


def write_report(sens: Sensitivity, out_dir, *, top: int = 12, plots: bool = True) -> list:
    """Write the tables (CSV and Parquet: ``derivatives``, ``normalised`` (outputs x
    parameters), ``ranked`` (tidy, ranked per output), ``outputs``, ``parameters``), a
    heat map of the normalised derivatives of the headline outputs (each row scaled by its
    largest entry) and one ranked bar chart per headline output (its ``top`` parameters).
    Returns the paths written."""
    from pathlib import Path

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    tables = {"derivatives": sens.table().reset_index(), "normalised": sens.table(normalised=True).reset_index(),
              "ranked": sens.ranked(), "outputs": sens.outputs_table(), "parameters": sens.parameters_table()}
    for name, df in tables.items():
        for ext in ("csv", "parquet"):
            path = out / f"{name}.{ext}"
            df.to_csv(path, index=False) if ext == "csv" else df.to_parquet(path, index=False)
            written.append(path)
    if plots:
        written += _plots(sens, out, top)
    return written


def _plots(sens, out, top) -> list:
    from .plots import _figure

    names = [n for n, _ in sens.outputs]
    rows = [names.index(h) for h in HEADLINE if h in names] or list(range(min(len(names), 12)))
    if not rows or not sens.parameters:
        return []
    norm = sens.normalised[rows]
    scale = np.max(np.abs(norm), axis=1, keepdims=True)
    rel = np.divide(norm, scale, out=np.zeros_like(norm), where=scale > 0)
    n_p = len(sens.parameters)
    fig, axes = _figure(1, 1, (max(6.0, 0.18 * n_p + 3.0), 0.35 * len(rows) + 2.8))
    ax = axes[0][0]
    im = ax.imshow(rel, cmap="RdBu_r", vmin=-1.0, vmax=1.0, aspect="auto", interpolation="nearest")
    ax.set_yticks(range(len(rows)), [f"{names[i]} [{sens.outputs[i][1]}]" for i in rows], fontsize=7)
    ax.set_xticks(range(n_p), [p.name for p in sens.parameters], rotation=90, fontsize=5 if n_p > 40 else 7)
    fig.colorbar(im, ax=ax, label="effect of +1 % of the parameter / largest effect on that output")
    ax.set_title(f"{sens.equilibrium.suspension.name} ({sens.equilibrium.suspension.mode}): normalised sensitivities")
    paths = [out / "heatmap.png"]
    fig.savefig(paths[0], dpi=110)
    bars = out / "bars"
    bars.mkdir(exist_ok=True)
    for i in rows:
        r = sens.ranked(names[i]).head(top)
        fig, axes = _figure(1, 1, (7.0, 0.32 * len(r) + 1.6))
        ax = axes[0][0]
        vals = r["normalised"].to_numpy()[::-1]
        ax.barh(range(len(r)), vals, color=["#c0392b" if v > 0 else "#2471a3" for v in vals])
        ax.set_yticks(range(len(r)), list(r["parameter"])[::-1], fontsize=7)
        ax.set_xlabel(f"change of {names[i]} for +1 % of the parameter [{sens.outputs[i][1]}]")
        ax.axvline(0.0, color="k", lw=0.6)
        ax.grid(True, axis="x", alpha=0.3)
        ax.set_title(f"{names[i]}: the {len(r)} parameters that matter most", fontsize=9)
        path = bars / f"{names[i].replace('.', '_')}.png"
        fig.savefig(path, dpi=110)
        paths.append(path)
    return paths
