"""Static equilibrium: Newton-KKT on the configuration Lie group.

Unknowns: ``q`` (integrated on the group with Pinocchio) and the constraint multipliers
``lambda``. Equations (tangent space, SI, global axes)::

    r = grad V(q) - Q(q) + J(q)^T lambda = 0       V: bushings, springs; Q: wheel load
    phi(q) = 0                                     closures, rack driver, rig

Each Newton step solves ``[H J^T; J 0] [dv; dlambda] = -[r; phi]`` with the exact tangent
``H`` (element stiffness, geometric stiffness ``sum lambda_i d2 phi_i``, load stiffness),
by dense LU, or as a QP (ProxSuite) when inequality rows exist (rack travel limits of a
compliant steering rack), followed by an exact LU step on the active set. A backtracking
line search on a merit scaled to consistent units (forces [N]; moments / 0.3 m; lengths
/ 0.3 m) globalises it. When a direct solve fails the inputs are continued from the start
point with adaptive steps; a load past the mechanism's travel (a fold) is reported as such
with the last equilibrium reached. Every converged point carries its residuals and a
stability check: the smallest eigenvalue of the reduced tangent on the constraint null
space, and the rank margin of the constraint Jacobian (a lock-up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from .constraints import BallJoint, JointDriver, WheelCentreHeight
from .conventions import camber as camber_of, contact_point, toe as toe_of
from .elements import JointSpring
from .errors import InputError, NoEquilibrium
from .kinematics import cross3
from .loads import WheelLoad, generalized_force, load_wrench
from . import fused, stability
from .model import L_REF, Suspension
from .nonlinear_io import stops_report

F_REF_MIN = 1000.0  # [N] residual force scale floor
BUSHING_ROTATION_LIMIT_DEG = 10.0  # small-angle validity of a linear bushing (as Adams documents its BUSHING)


@dataclass(frozen=True)
class SolveOptions:
    """Solver settings. ``tolerance`` is relative to the force scale of the problem.

    The answer is followed along a path of inputs from the design state (see
    ``docs/solver.md``): each path step moves no hardpoint more than ``path_step_mm`` and
    no body more than ``path_step_deg`` (predicted from the tangent, checked after the
    correction), and a fold's limit is bracketed to ``limit_tolerance`` of the inputs.
    """

    max_iterations: int = 40  # Newton iterations of a free-standing correction
    corrector_iterations: int = 12  # Newton iterations of one path step
    tolerance: float = 1e-10
    min_step: float = 2.0 ** -12  # smallest line-search step
    max_continuation_steps: int = 600
    path_step_mm: float = 10.0  # [mm] at any hardpoint per path step
    path_step_deg: float = 5.0  # [deg] at any body per path step
    limit_tolerance: float = 1e-3  # relative bracket of a fold's limit (0.1 %)
    stability_tolerance: float = 1e-7  # relative to the largest reduced stiffness
    lockup_tolerance: float = 1e-6  # smallest / largest scaled singular value of the constraint rows
    max_rotation_step: float = 0.2  # [rad] per Newton step
    max_translation_step: float = 0.05  # [m] per Newton step
    snap_through: bool = True  # past a fold, look for the equilibrium beyond it (information only)


@dataclass(frozen=True)
class Inputs:
    """What a solve is asked for, per corner (in the model's corner order): the wheel
    loads, the rig wheel travels [m] (None: the wheel is free), and the rack travel [m].
    A single WheelLoad or travel is taken as the one corner's."""

    loads: tuple = (WheelLoad(),)
    rack_travel: float = 0.0
    wheel_travels: tuple = (None,)

    def __post_init__(self):
        loads = self.loads
        if isinstance(loads, WheelLoad):
            loads = (loads,)
        wts = self.wheel_travels
        if wts is None or isinstance(wts, (int, float)):
            wts = (None if wts is None else float(wts),) * len(loads)
        object.__setattr__(self, "loads", tuple(loads))
        object.__setattr__(self, "wheel_travels", tuple(None if w is None else float(w) for w in wts))
        object.__setattr__(self, "rack_travel", float(self.rack_travel))
        if len(self.loads) != len(self.wheel_travels):
            raise InputError("one load and one wheel travel per corner")

    @property
    def load(self) -> WheelLoad:
        """The one corner's wheel load (a corner model; an axle's are ``loads``)."""
        if len(self.loads) != 1:
            raise InputError("this is an axle: use inputs.loads")
        return self.loads[0]

    @property
    def rack_travel_mm(self) -> float:
        """Rack travel [mm] along the rack's axis (``rack_travel`` is the same in m, deprecated)."""
        return self.rack_travel * 1e3

    @property
    def wheel_travels_mm(self) -> tuple:
        """Rig wheel travel [mm] of each corner, + bump (None: the wheel is free)."""
        return tuple(None if w is None else w * 1e3 for w in self.wheel_travels)

    @property
    def wheel_travel_mm(self):
        """The one corner's rig wheel travel [mm], + bump (None: the wheel is free)."""
        w = self.wheel_travel
        return None if w is None else w * 1e3

    @property
    def wheel_travel(self):
        """The one corner's rig wheel travel [m], + bump (deprecated: ``wheel_travel_mm``)."""
        if len(self.wheel_travels) != 1:
            raise InputError("this is an axle: use inputs.wheel_travels")
        return self.wheel_travels[0]

    def blend(self, other: "Inputs", s: float) -> "Inputs":
        """The inputs a fraction ``s`` (0: these, 1: ``other``) of the way to ``other``."""
        wts = []
        for a, b in zip(self.wheel_travels, other.wheel_travels):
            if (a is None) != (b is None):
                raise InputError("cannot continue between a rig-held and a free wheel")
            wts.append(None if b is None else (1 - s) * a + s * b)
        return Inputs(tuple(a.blend(b, s) for a, b in zip(self.loads, other.loads)),
                      (1 - s) * self.rack_travel + s * other.rack_travel, tuple(wts))


def make_inputs(susp: Suspension, load=None, rack_travel=0.0, wheel_travel=None) -> Inputs:
    """Inputs for ``susp`` from a WheelLoad (or a dict corner -> WheelLoad) and a wheel
    travel [m] (or a dict corner -> travel; None: free)."""
    names = [c.name for c in susp.corners]

    def per_corner(value, default, what):
        if isinstance(value, dict):
            unknown = [k for k in value if k not in names]
            if unknown:
                raise InputError(f"{what}: unknown corner(s) {unknown} (corners: {', '.join(names)})")
            return tuple(value.get(n, default) for n in names)
        return (value if value is not None else default,) * len(names) if what == "load" else (value,) * len(names)

    loads = per_corner(load, WheelLoad(), "load")
    if isinstance(wheel_travel, dict):
        wts = per_corner(wheel_travel, None, "wheel_travel")
    else:
        wts = (None if wheel_travel is None else float(wheel_travel),) * len(names)
    return Inputs(loads, float(rack_travel), wts)


def _batch_key(it, batched: bool):
    """``it.batch_key()`` when batching is on and its class offers one, else None."""
    if not batched:
        return None
    bk = getattr(type(it), "batch_key", None)
    return bk(it) if bk is not None else None


def _grouped(items, batched: bool, cache: dict | None = None):
    """Items to evaluate: single items, or one batch object per (class, batch_key) group of
    two or more (any class may offer ``batch_key()`` and ``batch(items)``). Returns
    [(evaluator, member positions)]. Batch objects are kept in ``cache`` (the suspension's)
    keyed by their members, which are the suspension's own immutable elements."""
    out, groups = [], {}
    for i, it in enumerate(items):
        key = _batch_key(it, batched)
        if key is None:
            out.append((it, [i]))
        else:
            groups.setdefault((type(it), key), []).append(i)
    for (cls, _), idx in groups.items():
        if len(idx) == 1:
            out.append((items[idx[0]], idx))
            continue
        members = [items[i] for i in idx]
        key = ("batch", cls, tuple(id(x) for x in members))
        obj = cache.get(key) if cache is not None else None
        if obj is None:
            obj = cls.batch(members)
            if cache is not None:
                cache[key] = (obj, members)  # keep the members alive with their ids
        else:
            obj = obj[0]
        out.append((obj, idx))
    return out


def _support_of(evaluator):
    """The joints an evaluator touches (None: the full tangent; batch objects have none)."""
    sj = getattr(evaluator, "support_joints", None)
    return sj() if sj is not None else None


class _Plan:
    """What every problem of one suspension shares (cached on it, :func:`_plan`): the
    grouping of its own elements and closures into evaluators, with their joints. A
    problem's evaluators are these with its own extra rows (rack driver, rig) and its
    substituted elements (a rack spring's reference, a ramped spring) put in the places
    that :func:`_grouped` gives them, so that the terms add up in the same order."""

    __slots__ = ("elements", "closures", "element_eval", "closure_singles", "closure_batches", "closure_rows",
                 "single_element_slot")

    def __init__(self, susp, batched: bool, cache):
        self.elements, self.closures = susp.elements, susp.closures
        items = list(susp.elements)
        groups = _grouped(items, batched, cache)
        self.element_eval = [(e, _support_of(e)) for e, _ in groups]
        # element position -> its place in ``element_eval``, for the elements evaluated alone
        self.single_element_slot = {idx[0]: k for k, (_, idx) in enumerate(groups)
                                    if len(idx) == 1 and _batch_key(items[idx[0]], batched) is None}
        closures = list(susp.closures)
        sizes = [c.size for c in closures]
        offsets = np.cumsum([0] + sizes)
        singles, batches = [], []
        for c, idx in _grouped(closures, batched, cache):
            rows = np.concatenate([np.arange(offsets[i], offsets[i + 1]) for i in idx]) if idx else np.zeros(0, int)
            # _grouped lists the rows without a batch key first, then the groups (one-member ones too)
            alone = len(idx) == 1 and _batch_key(closures[idx[0]], batched) is None
            (singles if alone else batches).append((c, rows, _support_of(c)))
        self.closure_singles, self.closure_batches = singles, batches
        self.closure_rows = int(offsets[-1])


def _plan(susp: Suspension, batched: bool) -> _Plan:
    """The suspension's :class:`_Plan` (cached on it, keyed by its own element and closure
    tuples: a variant made with ``dataclasses.replace`` that shares the cache dictionary
    but holds other elements gets its own)."""
    cache = susp._support_cache
    key = ("problem_plan", batched, id(susp.elements), id(susp.closures))
    plan = cache.get(key)
    if plan is None or plan.elements is not susp.elements or plan.closures is not susp.closures:
        plan = cache[key] = _Plan(susp, batched, cache)
    return plan


_UNSPLIT = object()  # a problem's fused core before its first assembly


class _Problem:
    """The elements, constraint rows and bounds of one solve."""

    def __init__(self, susp: Suspension, inputs: Inputs, *, batched: bool = True, preload: float = 1.0):
        """``preload`` [-]: the share of each corner spring's design preload applied (its free
        length moved from the design spring length toward its own free length by that
        share); 1 is the model as given (the design-state homotopy uses 0..1)."""
        self.susp = susp
        self.inputs = inputs
        self.preload = preload
        rack = susp.rack
        if rack is None and inputs.rack_travel != 0.0:
            raise InputError(f"model '{susp.name}' has no steering rack: rack travel must be 0")
        if rack is not None and abs(inputs.rack_travel) > rack.travel_limit * (1 + 1e-12):
            raise InputError(f"rack travel {inputs.rack_travel * 1e3:.4g} mm is beyond the rack's travel "
                             f"limit of +/-{rack.travel_limit * 1e3:.4g} mm")
        plan = _plan(susp, batched)
        elements = list(susp.elements)
        springs = {c.spring: c for c in susp.corners} if preload != 1.0 else {}
        changed = []
        for i, e in enumerate(elements):
            if isinstance(e, JointSpring):
                elements[i] = e.with_reference(inputs.rack_travel)
                changed.append(i)
            elif springs and e in springs:
                elements[i] = e.with_free_length(
                    e.free_length + (1.0 - preload) * (_design_spring_length(susp, e) - e.free_length))
                changed.append(i)
        self.elements = elements
        cons = list(susp.closures)
        self.bounds = []
        extra = []
        if rack is None:
            pass
        elif rack.stiffness is None:
            extra.append(JointDriver("rack", joint=rack.joint, idx_q=rack.idx_q, idx_v=rack.idx_v,
                                     axis_world=rack.axis_world, target=inputs.rack_travel, mount="rack"))
        else:
            self.bounds.append((rack.idx_q, rack.idx_v, -rack.travel_limit, rack.travel_limit))
        if len(inputs.loads) != len(susp.corners):
            raise InputError(f"model '{susp.name}' has {len(susp.corners)} corners, the inputs give "
                             f"{len(inputs.loads)} loads")
        self.rigs = []
        for corner, wt, z0 in zip(susp.corners, inputs.wheel_travels, _design_wheel_centres(susp)):
            if wt is not None:
                name = "rig" if len(susp.corners) == 1 else f"rig.{corner.name}"
                rig = WheelCentreHeight(name, frame=corner.wheel.centre_frame, joint=corner.wheel.joint,
                                        target=z0[2] + wt)
                rig.corner = corner.name
                extra.append(rig)
                self.rigs.append(rig)
        self.rig = self.rigs[0] if len(self.rigs) == 1 and len(susp.corners) == 1 else None
        cons += extra
        self.constraints = cons
        self.sizes = [c.size for c in cons]
        self.m = sum(self.sizes)
        self.f_ref = max([F_REF_MIN] + [ld.scale for ld in inputs.loads])
        cache = susp._support_cache
        # the evaluators: the plan's, with this problem's substitutions and extra rows where
        # _grouped would put them (the batches last), so the sums run in the same order
        if all(i in plan.single_element_slot and _batch_key(elements[i], batched) is None for i in changed):
            ev = list(plan.element_eval)
            for i in changed:
                ev[plan.single_element_slot[i]] = (elements[i], _support_of(elements[i]))
            self._element_eval = ev
        else:
            self._element_eval = [(e, _support_of(e)) for e, _ in _grouped(self.elements, batched, cache)]
        if not any(_batch_key(c, batched) is not None for c in extra):
            k = plan.closure_rows
            rows_extra = []
            for c in extra:
                rows_extra.append((c, np.arange(k, k + c.size), _support_of(c)))
                k += c.size
            self._constraint_eval = plan.closure_singles + rows_extra + plan.closure_batches
        else:
            offsets = np.cumsum([0] + self.sizes)
            self._constraint_eval = []
            for c, idx in _grouped(cons, batched, cache):
                rows = (np.concatenate([np.arange(offsets[i], offsets[i + 1]) for i in idx]) if idx
                        else np.zeros(0, int))
                self._constraint_eval.append((c, rows, _support_of(c)))
        self._fused = _UNSPLIT if batched else None  # split at the first assembly (a probe may never assemble)
        scale = susp.coordinate_scale
        self.r_weight = 1.0 / (self.f_ref * scale)
        self.phi_weight = 1.0 / L_REF
        self.rotational = scale != 1.0

    def assemble(self, kin, lam, *, hessian=True):
        """``(V, g, H, phi, J)`` at the snapshot ``kin``: energy, its gradient [nv] and Hessian
        [nv, nv] (with the loads' generalised forces and the constraint rows' curvature under
        ``lam``), the constraint residual [m] and Jacobian [m, nv]. The common elements go
        through one compiled call when it is there (:mod:`kcsusp.fused`), the rest one
        evaluator at a time."""
        core = self.fused_core()
        if core is not None:
            start = core[0].evaluate(kin, lam, hessian)
            if start is not None:
                return self._add_terms(kin, lam, hessian, *start, core[1], core[2], loads=False)
        nv = kin.nv
        return self._add_terms(kin, lam, hessian, 0.0, np.zeros(nv), np.zeros((nv, nv)) if hessian else None,
                               np.empty(self.m), np.zeros((self.m, nv)), self._element_eval,
                               self._constraint_eval, loads=True)

    def fused_core(self):
        """``(FusedCore, other element evaluators, other constraint evaluators)`` of this
        problem (:func:`kcsusp.fused.split`, made at the first call), or None."""
        if self._fused is _UNSPLIT:
            self._fused = fused.split(self)
        return self._fused

    def _add_terms(self, kin, lam, hessian, V, g, H, phi, J, element_eval, constraint_eval, *, loads):
        """Add the terms of ``element_eval`` and ``constraint_eval`` (and the wheel loads
        with ``loads``) to ``V, g, H`` and write their rows of ``phi`` and ``J``."""
        Hf = H.reshape(-1) if hessian else None
        for e, sj in element_eval:
            if sj is None:
                ve, ge, he = e.evaluate(kin, hessian=hessian)
                g += ge
                if hessian:
                    H += he
            else:
                rk = kin.restricted(sj)
                ve, ge, he = e.evaluate(rk, hessian=hessian)
                g[rk.idx] += ge
                if hessian:
                    Hf[rk.flat] += he.reshape(-1)
            V += ve
        for corner, load in zip(self.susp.corners, self.inputs.loads) if loads else ():
            rk = kin.restricted((corner.wheel.joint,))
            Q, dQ = generalized_force(self.susp, rk, load, hessian=hessian, wheel=corner.wheel)
            g[rk.idx] -= Q
            if hessian:
                Hf[rk.flat] -= dQ.reshape(-1)
        for c, rows, sj in constraint_eval:
            if sj is None:
                phi[rows], J[rows] = c.evaluate(kin)
                if hessian:
                    hc = c.hessian(kin, lam[rows])
                    if hc is not None:
                        H += hc
            else:
                rk = kin.restricted(sj)
                phi_c, J_c = c.evaluate(rk)
                phi[rows] = phi_c
                J[np.ix_(rows, rk.idx)] = J_c
                if hessian:
                    hc = c.hessian(rk, lam[rows])
                    if hc is not None:
                        Hf[rk.flat] += hc.reshape(-1)
        return V, g, H, phi, J

    def input_residual(self, kin):
        """The parts of ``r`` [nv] and ``phi`` [m] that the inputs set (both are linear in
        the inputs): wheel loads, the compliant rack's commanded travel, the rig and rack
        driver targets. The difference between two problems' is the path's rate."""
        g = np.zeros(kin.nv)
        for corner, load in zip(self.susp.corners, self.inputs.loads):
            rk = kin.restricted((corner.wheel.joint,))
            g[rk.idx] -= generalized_force(self.susp, rk, load, hessian=False, wheel=corner.wheel)[0]
        for e in self.elements:
            if isinstance(e, JointSpring):
                g[e.idx_v] -= e.rate * e.reference
        phi = np.zeros(self.m)
        k = 0
        for c, n in zip(self.constraints, self.sizes):
            if isinstance(c, (JointDriver, WheelCentreHeight)):
                phi[k] = -c.target
            k += n
        return g, phi

    def merit(self, r, phi, bound_violation=0.0):
        rw = r * self.r_weight
        pw = phi * self.phi_weight
        return math.sqrt(float(rw @ rw + pw @ pw) + (bound_violation * self.phi_weight) ** 2)


class _EngineeringUnits:
    """The engineering-unit views of a result (mm, deg), named with their unit; the plain
    names (``toe``, ``wheel_centre``, ...) stay SI (rad, m)."""

    __slots__ = ()

    @property
    def toe_deg(self) -> float:
        """Toe [deg], positive toe-in."""
        return math.degrees(self.toe)

    @property
    def camber_deg(self) -> float:
        """Camber [deg], positive top outboard."""
        return math.degrees(self.camber)

    @property
    def wheel_centre_mm(self) -> np.ndarray:
        """Wheel centre [mm], global."""
        return self.wheel_centre * 1e3

    @property
    def contact_point_mm(self) -> np.ndarray:
        """Contact point [mm], global (CONVENTIONS.md)."""
        return self.contact_point * 1e3

    @property
    def spring_length_mm(self) -> float:
        """Spring length [mm] between its seats."""
        return self.spring_length * 1e3


@dataclass(frozen=True, eq=False)
class Equilibrium(_EngineeringUnits):
    """Result of a static solve. SI inside; ``to_dict`` gives mm, N, N*m, deg.

    ``converged`` is True only for a converged, stable, non-locked equilibrium of the
    requested inputs. Otherwise ``status`` says why (``no-convergence``, ``fold``,
    ``unstable``, ``lock-up``) and ``last_equilibrium`` holds the last one reached.
    """

    suspension: Suspension
    inputs: Inputs
    q: np.ndarray
    multipliers: np.ndarray
    converged: bool
    status: str
    message: str
    iterations: int
    residual: float  # scaled merit at the end (dimensionless)
    force_residual: float  # [N] (moments / 0.3 m)
    constraint_residual: float  # [m]
    #: read as ``stiffness_margin`` / ``rank_margin``; None: computed from ``_reduced`` when first read
    _stiffness_margin: float | None
    _rank_margin: float | None
    active_bounds: tuple = ()
    bound_multipliers: tuple = ()
    #: (H, J): exact tangent [nv, nv] and constraint Jacobian [m, nv] at the converged point,
    #: the linearised governing equations (see kcsusp.linearize)
    tangent: tuple | None = field(default=None, repr=False)
    last_equilibrium: "Equilibrium | None" = field(default=None, repr=False)
    reached_fraction: float = 1.0
    #: where the path from the design state ends when it cannot reach the inputs (fold,
    #: lock-up, instability): ``fraction`` of the way, the ``inputs`` there, the bracket
    limit: dict | None = field(default=None, repr=False)
    #: past a fold: the equilibrium beyond the snap-through, where one was found (never the answer)
    snap_through: "Equilibrium | None" = field(default=None, repr=False)
    #: how many motions the constraints leave free (0: the rig and rack hold every motion)
    free_motions: int = -1
    #: path steps taken (0: the start point was the answer)
    path_steps: int = 0
    notes: tuple = ()
    #: the converged point's Newton diagnostics (tangent, active bounds, reduced stiffness):
    #: a path continues from here without solving again
    _diag: dict | None = field(default=None, repr=False, compare=False)
    _memo: dict = field(default_factory=dict, repr=False, compare=False)
    #: the reduced tangent of the converged point (:class:`kcsusp.stability.Reduced`), whose
    #: margins are computed only when read
    _reduced: object = field(default=None, repr=False, compare=False)

    @property
    def stiffness_margin(self) -> float:
        """Smallest eigenvalue of the scaled reduced tangent [N/m] (``nan`` when no motion is free)."""
        v = self._stiffness_margin
        if v is None:
            v = stability.stiffness_margin(self._reduced) if self._reduced is not None else float("nan")
            object.__setattr__(self, "_stiffness_margin", v)
        return v

    @property
    def rank_margin(self) -> float:
        """Smallest / largest (at least 1) singular value of the scaled constraint Jacobian."""
        v = self._rank_margin
        if v is None:
            v = self._reduced.rank_margin if self._reduced is not None else float("nan")
            object.__setattr__(self, "_rank_margin", v)
        return v

    # ------------------------------------------------------------------ geometry
    def kinematics(self):
        """The forward kinematics of this equilibrium's configuration (one snapshot with its
        own Pinocchio Data, made once and shared by every output)."""
        key = ("kinematics", self.q.tobytes())
        kin = self._memo.get(key)
        if kin is None:
            kin = self._memo[key] = self.suspension.kinematics(self.q)
        return kin

    def corner(self, name: str) -> "CornerResult":
        """The results of one corner (``left``/``right`` of an axle)."""
        return CornerResult(self, self.suspension.corner(name))

    def corners(self) -> list:
        """The results of every corner, in the model's corner order (one for a corner model)."""
        return [CornerResult(self, c) for c in self.suspension.corners]

    def _view(self) -> "CornerResult":
        return CornerResult(self, self.suspension._single())

    @property
    def wheel_centre(self) -> np.ndarray:
        """Wheel centre [m], global (single-corner model; deprecated: ``wheel_centre_mm``)."""
        return self._view().wheel_centre

    @property
    def spin_axis(self) -> np.ndarray:
        """Unit vector of the wheel's spin axis, outboard, global (single-corner model)."""
        return self._view().spin_axis

    @property
    def contact_point(self) -> np.ndarray:
        """Contact point [m] of the current pose (CONVENTIONS.md; deprecated: ``contact_point_mm``)."""
        return self._view().contact_point

    @property
    def toe(self) -> float:
        """Toe [rad], positive toe-in (deprecated: ``toe_deg``)."""
        return self._view().toe

    @property
    def camber(self) -> float:
        """Camber [rad], positive top outboard (deprecated: ``camber_deg``)."""
        return self._view().camber

    @property
    def spring_length(self) -> float:
        """Spring length [m] between its seats (deprecated: ``spring_length_mm``)."""
        return self._view().spring_length

    @property
    def spring_force(self) -> float:
        """Spring compression force [N], positive when compressed."""
        return self._view().spring_force

    @property
    def rig_force(self) -> float | None:
        """Vertical force [N] the rig applies at the wheel centre (None when no rig)."""
        return self._view().rig_force

    @property
    def constraint_residual_mm(self) -> float:
        """Largest constraint residual [mm] at the end (``constraint_residual`` is the same in m)."""
        return self.constraint_residual * 1e3

    def hardpoints_mm(self) -> dict:
        """Hardpoint name -> position [mm], global, in this pose."""
        return {n: p * 1e3 for n, p in self.hardpoints().items()}

    def hardpoints(self) -> dict:
        """Hardpoint name -> position [m], global, in this pose (``hardpoints_mm`` in mm)."""
        kin = self.kinematics()
        return {n: kin.oMf[f].translation.copy() for n, f in self.suspension.hardpoints.items()}

    # ------------------------------------------------------------------ forces
    def _problem(self):
        """The problem of this result's suspension and inputs (made once: the outputs read
        it row by row; the key and the check are by identity, since a copy made with
        ``dataclasses.replace`` shares this memo but may carry other inputs)."""
        key = ("problem", id(self.suspension), id(self.inputs))
        prob = self._memo.get(key)
        if prob is None or prob.susp is not self.suspension or prob.inputs is not self.inputs:
            prob = self._memo[key] = _Problem(self.suspension, self.inputs)
        return prob

    def _wrench_list(self):
        """Every wrench on every body: (joint, force, moment about origin, source mount)."""
        prob = self._problem()
        kin = self.kinematics()
        out = []
        for e in prob.elements:
            for j, f, m in e.wrenches(kin):
                out.append((j, f, m, e.mount if j == 0 else None))
        k = 0
        for c, n in zip(prob.constraints, prob.sizes):
            for j, f, m in c.wrenches(kin, self.multipliers[k:k + n]):
                out.append((j, f, m, getattr(c, "mount", None) if j == 0 else None))
            k += n
        for corner, load in zip(self.suspension.corners, self.inputs.loads):
            f, m, _ = load_wrench(self.suspension, kin, load, wheel=corner.wheel)
            out.append((corner.wheel.joint, f, m, None))
        rack = self.suspension.rack
        for (iq, iv, lo, hi), mu in zip(self.active_bounds, self.bound_multipliers):
            p = kin.oMi[rack.joint].translation
            fb = -mu * rack.axis_world
            out.append((rack.joint, fb, cross3(p, fb), None))
            out.append((0, -fb, cross3(p, -fb), "rack"))
        return out

    def chassis_reactions(self) -> list:
        """The load the suspension puts on the chassis at every attachment, global axes: each
        mount (bushing or rigid joint, with every element acting there), the spring seat, the
        rack. Each entry: ``joint``, ``point_mm`` [mm] (``point``: the same in m, deprecated),
        ``force`` [N] and ``moment`` [N*m about the attachment point] on the chassis."""
        susp = self.suspension
        wr = self._wrench_list()
        out = []
        for mount in susp.mounts:
            f = np.zeros(3)
            n = np.zeros(3)
            for j, fj, mj, tag in wr:
                if (j != 0 and susp.subtree_of[j] == mount.joint) or (j == 0 and tag == mount.name):
                    f += fj
                    n += mj
            out.append(_reaction(mount.name, mount.point, f, n))
        tagged = {m.name for m in susp.mounts}
        extra = {}
        for j, fj, mj, tag in wr:
            if j == 0 and tag not in tagged:
                acc = extra.setdefault(tag, [np.zeros(3), np.zeros(3)])
                acc[0] += fj
                acc[1] += mj
        kin = self.kinematics()
        for tag, (f, n) in extra.items():
            point = kin.oMf[susp.frames[tag]].translation if tag in susp.frames else np.zeros(3)
            out.append(_reaction(tag, point, f, n))
        return out

    def joint_reactions(self) -> list:
        """Force [N] each loop-closing ball joint applies to its second body (the knuckle
        for link ends), global axes. Each entry: ``joint``, ``point_mm`` [mm] (``point``: the
        same in m, deprecated) and ``force``."""
        prob = self._problem()
        kin = self.kinematics()
        out = []
        k = 0
        for c, n in zip(prob.constraints, prob.sizes):
            if isinstance(c, BallJoint):
                p = kin.oMf[c.frame2].translation
                out.append({"joint": c.name, "point": p.copy(), "point_mm": p * 1e3,
                            "force": c.force_on_second(self.multipliers[k:k + n])})
            k += n
        return out

    def applied_wrench(self):
        """The applied wheel load as one wrench at the contact point: force [N], moment
        about the load point [N*m], load point [m] (single-corner model)."""
        return self._view().applied_wrench()

    def bushings(self) -> dict:
        """Bushing name -> ``deflection_mm``, ``rotation_deg`` (frame J on body B relative to
        frame I on body A, in frame I), ``force_N`` and ``moment_Nm`` (the load the bushing
        applies to body B, usually the link or arm, in frame I, moment about frame J's origin)
        and ``rotation_beyond_10deg``."""
        kin = self.kinematics()
        return {b.name: b.report(kin) for b in self.suspension.bushings}

    @property
    def warnings(self) -> list:
        """What a reader should know before the numbers: each bushing rotated beyond the
        10 deg small-angle limit of a linear bushing, and the solver's own notes."""
        out = list(self.notes)
        kin = self.kinematics()
        for b in self.suspension.bushings:
            _, theta = b.deflection(kin)
            deg = math.degrees(float(np.linalg.norm(theta)))
            if deg > BUSHING_ROTATION_LIMIT_DEG:
                out.append(f"bushing '{b.name}' is rotated {deg:.1f} deg, beyond the "
                           f"{BUSHING_ROTATION_LIMIT_DEG:.0f} deg small-angle limit of a linear bushing")
        return out

    # ------------------------------------------------------------------ output
    def to_dict(self) -> dict:
        """One JSON-ready dict in mm, N, N*m, deg (CONVENTIONS.md). For an axle the
        per-corner outputs sit under ``corners``."""
        susp = self.suspension
        d = {
            "converged": bool(self.converged),
            "status": self.status,
            "message": self.message,
            "iterations": int(self.iterations),
            "model": susp.name,
            "mode": susp.mode,
            "side": susp.side if not susp.is_axle else "axle",
            "rack_mm": self.inputs.rack_travel * 1e3,
        }
        views = self.corners()
        if not susp.is_axle:
            d.update(views[0].to_dict())
        d["hardpoints_mm"] = {k: (v * 1e3).tolist() for k, v in self.hardpoints().items()}
        d["chassis_reactions"] = [_reaction_eng(r) for r in self.chassis_reactions()]
        d["joint_reactions"] = [{"joint": r["joint"], "point_mm": (r["point"] * 1e3).tolist(),
                                 "force_N": r["force"].tolist()} for r in self.joint_reactions()]
        d["bushings"] = self.bushings()
        d["stops"] = stops_report(self)
        if susp.is_axle:
            d["corners"] = {v.corner.name: v.to_dict() for v in views}
        d["warnings"] = self.warnings
        d["model_warnings"] = list(susp.warnings)
        d["residuals"] = {"force_N": self.force_residual, "constraint_mm": self.constraint_residual * 1e3,
                          "scaled": self.residual}
        margin = self.stiffness_margin
        d["stability"] = {"stiffness_margin_N_per_mm": None if not np.isfinite(margin) else margin * 1e-3,
                          "free_motions": self.free_motions,
                          "constraint_rank_margin": self.rank_margin}
        d["reached_fraction"] = self.reached_fraction
        d["path_steps"] = self.path_steps
        if self.limit is not None:
            d["limit"] = _limit_eng(self.limit)
        if self.snap_through is not None:
            st = self.snap_through
            view = {k: v for k, v in st.to_dict().items()
                    if k in ("toe_deg", "camber_deg", "wheel_centre_displacement_mm", "spring_force_N", "corners")}
            d["snap_through"] = {"note": "the equilibrium beyond the snap-through: information, not the answer",
                                 **view}
        return d

    def raise_for_status(self) -> "Equilibrium":
        """This result when it converged; otherwise raises :class:`~kcsusp.NoEquilibrium` with
        the message (and the result)."""
        if not self.converged:
            raise NoEquilibrium(self.message, self)
        return self


def _limit_eng(limit: dict) -> dict:
    out = {"kind": limit["kind"], "fraction": limit["fraction"], "bracket": list(limit["bracket"]),
           "inputs": _inputs_eng(limit["inputs"])}
    if "snap" in limit:
        out["snap_direction"] = limit["snap"]
    if "mode" in limit:
        out["mode"] = limit["mode"]
    return out


def _inputs_eng(inp: "Inputs") -> dict:
    return {"rack_mm": inp.rack_travel * 1e3,
            "corners": [{**ld.to_dict(), "wheel_travel_mm": None if wt is None else wt * 1e3}
                        for ld, wt in zip(inp.loads, inp.wheel_travels)]}


def _reaction(name, point, f, n_origin):
    point = np.asarray(point, float).copy()
    return {"joint": name, "point": point, "point_mm": point * 1e3, "force": f,
            "moment": n_origin - cross3(point, f)}


def _reaction_eng(r):
    return {"joint": r["joint"], "point_mm": (r["point"] * 1e3).tolist(), "force_N": r["force"].tolist(),
            "moment_Nm": r["moment"].tolist()}


class CornerResult(_EngineeringUnits):
    """One corner's view of an :class:`Equilibrium` (SI; ``to_dict`` in mm, N, deg)."""

    def __init__(self, eq: Equilibrium, corner):
        self.eq = eq
        self.corner = corner
        self._i = eq.suspension.corners.index(corner)
        self._kin = None

    def _k(self):
        if self._kin is None:
            self._kin = self.eq.kinematics()
        return self._kin

    @property
    def load(self) -> WheelLoad:
        """This corner's wheel load (the total load, :class:`~kcsusp.WheelLoad`)."""
        return self.eq.inputs.loads[self._i]

    @property
    def wheel_travel(self):
        """Rig wheel travel [m] of this corner, + bump; None: free (deprecated: ``wheel_travel_mm``)."""
        return self.eq.inputs.wheel_travels[self._i]

    @property
    def wheel_travel_mm(self):
        """Rig wheel travel [mm] of this corner, + bump; None when the wheel is free."""
        w = self.wheel_travel
        return None if w is None else w * 1e3

    @property
    def wheel_centre(self) -> np.ndarray:
        """Wheel centre [m], global (deprecated: ``wheel_centre_mm``)."""
        return self._k().oMf[self.corner.wheel.centre_frame].translation.copy()

    @property
    def design_wheel_centre(self) -> np.ndarray:
        """Wheel centre [m] at design, global (deprecated: ``design_wheel_centre_mm``)."""
        return _design_wheel_centres(self.eq.suspension)[self._i]

    @property
    def design_wheel_centre_mm(self) -> np.ndarray:
        """Wheel centre [mm] at design, global."""
        return self.design_wheel_centre * 1e3

    @property
    def spin_axis(self) -> np.ndarray:
        """Unit vector of the wheel's spin axis, outboard, global."""
        return self._k().oMi[self.corner.wheel.joint].rotation @ self.corner.wheel.spin_axis_local

    @property
    def contact_point(self) -> np.ndarray:
        """Contact point [m] of the current pose, global (deprecated: ``contact_point_mm``)."""
        return contact_point(self.wheel_centre, self.spin_axis, self.corner.wheel.radius)

    @property
    def toe(self) -> float:
        """Toe [rad], positive toe-in (deprecated: ``toe_deg``)."""
        return toe_of(self.spin_axis, self.corner.s)

    @property
    def camber(self) -> float:
        """Camber [rad], positive top outboard (deprecated: ``camber_deg``)."""
        return camber_of(self.spin_axis)

    @property
    def spring_length(self) -> float:
        """Spring length [m] between its seats (deprecated: ``spring_length_mm``)."""
        return self.corner.spring.length(self._k())

    @property
    def spring_force(self) -> float:
        """Spring compression force [N], positive when compressed."""
        return self.corner.spring.force(self._k())

    @property
    def rig_force(self):
        """Vertical force [N] the rig applies at this wheel centre (None when no rig)."""
        prob = self.eq._problem()
        k = 0
        for c, n in zip(prob.constraints, prob.sizes):
            if isinstance(c, WheelCentreHeight) and c.frame == self.corner.wheel.centre_frame:
                return -float(self.eq.multipliers[k])
            k += n
        return None

    def applied_wrench(self):
        """This wheel's load as one wrench: force [N], moment about the load point [N*m],
        load point [m]."""
        f, m, c = load_wrench(self.eq.suspension, self._k(), self.load, wheel=self.corner.wheel)
        return f, m - cross3(c, f), c

    def to_dict(self) -> dict:
        """This corner's outputs as a JSON-ready dict in mm, N, N*m, deg."""
        wc = self.wheel_centre
        f, m, c = self.applied_wrench()
        wt = self.wheel_travel
        return {
            "wheel_travel_mm": None if wt is None else wt * 1e3,
            "wheel_centre_mm": (wc * 1e3).tolist(),
            "wheel_centre_displacement_mm": ((wc - self.design_wheel_centre) * 1e3).tolist(),
            "contact_point_mm": (self.contact_point * 1e3).tolist(),
            "toe_deg": math.degrees(self.toe) + 0.0,
            "camber_deg": math.degrees(self.camber) + 0.0,
            "spring_length_mm": self.spring_length * 1e3,
            "spring_force_N": self.spring_force,
            "rig_force_N": self.rig_force,
            "applied_load": {"force_N": f.tolist(), "moment_Nm": m.tolist(), "point_mm": (c * 1e3).tolist(),
                             "load_point": self.load.load_point},
        }


def _design_spring_length(susp: Suspension, spring) -> float:
    """A spring's length [m] at the design pose (cached on the suspension)."""
    cache = susp._support_cache.setdefault("design_spring_length", {})
    if spring.name not in cache:
        cache[spring.name] = spring.length(susp.kinematics(susp.neutral()))
    return cache[spring.name]


def _design_wheel_centres(susp: Suspension) -> list:
    """Design wheel centres [m], one per corner (cached on the suspension)."""
    cache = susp._support_cache
    if "design_wc" not in cache:
        kin = susp.kinematics(susp.neutral())
        cache["design_wc"] = [kin.oMf[c.wheel.centre_frame].translation.copy() for c in susp.corners]
    return cache["design_wc"]


# ---------------------------------------------------------------------- Newton core

@dataclass
class _Iterate:
    q: np.ndarray
    lam: np.ndarray
    iterations: int = 0


def _kkt_step(prob: _Problem, H, J, r, phi, q, active):
    """Newton step on the equality rows plus the active bounds. Returns dv, lam_new
    (constraints), mu (bounds), lu."""
    nv = H.shape[0]
    rows = [J]
    rhs_c = [-phi]
    for (iq, iv, lo, hi), which in active:
        e = np.zeros((1, nv))
        e[0, iv] = 1.0
        rows.append(e)
        rhs_c.append(np.array([(lo if which < 0 else hi) - q[iq]]))
    A = np.vstack(rows)
    m = A.shape[0]
    K = np.zeros((nv + m, nv + m))
    K[:nv, :nv] = H
    K[:nv, nv:] = A.T
    K[nv:, :nv] = A
    rhs = np.concatenate([-r, np.concatenate(rhs_c)])
    try:
        sol = np.linalg.solve(K, rhs)  # LAPACK gesv: LU with partial pivoting
    except np.linalg.LinAlgError:
        sol = np.full(nv + m, np.nan)  # exactly singular: reported by the caller
    return sol[:nv], sol[nv:], None, K


def _qp_active_set(prob: _Problem, H, J, r, phi, q):
    """ProxSuite QP on the symmetric part of the tangent: which bounds the step hits."""
    import proxsuite

    nv = H.shape[0]
    nb = len(prob.bounds)
    C = np.zeros((nb, nv))
    lo = np.zeros(nb)
    hi = np.zeros(nb)
    for k, (iq, iv, blo, bhi) in enumerate(prob.bounds):
        C[k, iv] = 1.0
        lo[k] = blo - q[iq]
        hi[k] = bhi - q[iq]
    Hs = 0.5 * (H + H.T)
    qp = proxsuite.proxqp.dense.QP(nv, J.shape[0], nb)
    qp.settings.eps_abs = 1e-12
    qp.settings.max_iter = 1000
    qp.init(Hs, r, J, -phi, C, lo, hi, compute_preconditioner=False)
    qp.solve()
    x = qp.results.x
    active = []
    for k, b in enumerate(prob.bounds):
        z = qp.results.z[k]
        if x[b[1]] <= lo[k] + 1e-12 and z < 0:
            active.append((b, -1))
        elif x[b[1]] >= hi[k] - 1e-12 and z > 0:
            active.append((b, +1))
    return active


def _newton(prob: _Problem, it: _Iterate, opts: SolveOptions, *, polish: int = 0):
    """Newton-KKT from ``it``. Returns (converged, message, iterate, diagnostics). With
    ``polish``, up to that many more iterations after convergence while each halves the
    residual at least (down to round-off); the best point is returned."""
    susp = prob.susp
    model = susp.model
    data = susp.scratch_data()
    q, lam = it.q.copy(), it.lam.copy()
    active = []
    mu = np.zeros(0)
    lu = None
    merit0 = None
    best = None  # the converged point, while polishing
    cached = None  # the accepted line-search point, assembled with its Hessian
    for k in range(opts.max_iterations + 1):
        if cached is None:
            kin = susp.kinematics(q, data)
            V, g, H, phi, J = prob.assemble(kin, lam)
        else:
            kin, (V, g, H, phi, J) = cached
        r = g + J.T @ lam
        for ((iq, iv, lo, hi), which), m_ in zip(active, mu):
            r[iv] += m_
        bound_viol = _bound_violation(prob, q)
        merit = prob.merit(r, phi, bound_viol)
        if not np.isfinite(merit):
            return False, "residual became non-finite", _Iterate(q, lam, it.iterations + k), None
        if merit0 is None:
            merit0 = merit
        done = (np.max(np.abs(r * prob.r_weight), initial=0.0) < opts.tolerance
                and np.max(np.abs(phi), initial=0.0) * prob.phi_weight < opts.tolerance)
        if done and _multiplier_signs_ok(active, mu):
            point = (True, "converged", _Iterate(q, lam, it.iterations + k),
                     dict(H=H, J=J, r=r, phi=phi, active=active, mu=mu, lu=lu, merit=merit))
            if best is not None and not merit < 0.5 * best[3]["merit"]:
                return best
            best = point
            if polish <= 0 or k == opts.max_iterations:
                return best
            polish -= 1
        elif best is not None:
            return best
        if k == opts.max_iterations:
            break
        g_only = r - (J.T @ lam) - _bound_force(active, mu, H.shape[0])
        if prob.bounds:
            # the active set: ProxSuite's QP on the symmetric tangent predicts it at the first
            # step; after that a primal-dual update keeps it (add a stop the step would cross,
            # drop one whose reaction would pull), each time with an exact LU step
            if k == 0:
                active = _qp_active_set(prob, H, J, r, phi, q)
            old_mu = dict(zip([b for b, _ in active], mu))
            for _ in range(2 * len(prob.bounds) + 2):
                dv, lam_all, lu, _ = _kkt_step(prob, H, J, g_only, phi, q, active)
                mu_new = lam_all[prob.m:]
                keep = [(b, w) for (b, w), m_ in zip(active, mu_new) if (m_ >= 0 if w > 0 else m_ <= 0)]
                add = []
                for b in prob.bounds:
                    if b in [x for x, _ in keep]:
                        continue
                    x = q[b[0]] + dv[b[1]]
                    if x > b[3] + 1e-15:
                        add.append((b, +1))
                    elif x < b[2] - 1e-15:
                        add.append((b, -1))
                new_active = keep + add
                if new_active == active:
                    break
                active = new_active
            mu = np.array([old_mu.get(b, 0.0) for b, _ in active])
            r = g_only + J.T @ lam + _bound_force(active, mu, H.shape[0])
            merit = prob.merit(r, phi, _bound_violation(prob, q))
        else:
            dv, lam_all, lu, _ = _kkt_step(prob, H, J, g_only, phi, q, active)
        # step limiter: a Newton step from far away can swing a softly held link (a bushing's
        # torsion) by radians; cap rotations and translations so the line search starts sane
        rot = prob.rotational
        big = max(np.max(np.abs(dv[rot]), initial=0.0) / opts.max_rotation_step,
                  np.max(np.abs(dv[~rot]), initial=0.0) / opts.max_translation_step)
        alpha0 = 1.0 / big if big > 1.0 else 1.0
        lam_new = lam_all[:prob.m]
        mu_new = lam_all[prob.m:]
        dlam = lam_new - lam
        dmu = mu_new - (mu if len(mu) == len(mu_new) else np.zeros_like(mu_new))
        mu_base = mu if len(mu) == len(mu_new) else np.zeros_like(mu_new)
        alpha = alpha0
        while True:
            q_try = pin.integrate(model, q, alpha * dv)
            lam_try = lam + alpha * dlam
            mu_try = mu_base + alpha * dmu
            kin_t = susp.kinematics(q_try, data)
            asm = prob.assemble(kin_t, lam_try, hessian=alpha == alpha0)  # first trial: usually accepted
            _, g_t, _, phi_t, J_t = asm
            r_t = g_t + J_t.T @ lam_try
            for ((iq, iv, lo, hi), which), m_ in zip(active, mu_try):
                r_t[iv] += m_
            merit_t = prob.merit(r_t, phi_t, _bound_violation(prob, q_try))
            if np.isfinite(merit_t) and merit_t <= (1.0 - 1e-4 * alpha) * merit:
                break
            alpha *= 0.5
            if alpha < opts.min_step:
                if best is not None:  # polishing: round-off stops the descent
                    return best
                return (False, f"line search failed at iteration {k} (scaled residual {merit:.3g})",
                        _Iterate(q, lam, it.iterations + k), None)
        q, lam, mu = q_try, lam_try, mu_try
        cached = (kin_t, asm) if asm[2] is not None else None
    return (False, f"no convergence in {opts.max_iterations} iterations (scaled residual {merit:.3g})",
            _Iterate(q, lam, it.iterations + opts.max_iterations), None)


def _bound_force(active, mu, nv):
    f = np.zeros(nv)
    for ((iq, iv, lo, hi), which), m_ in zip(active, mu):
        f[iv] += m_
    return f


def _bound_violation(prob, q):
    v = 0.0
    for iq, iv, lo, hi in prob.bounds:
        v = max(v, lo - q[iq], q[iq] - hi)
    return max(v, 0.0)


def _multiplier_signs_ok(active, mu):
    # an upper stop can only push down (mu >= 0), a lower stop only up (mu <= 0)
    return all((m_ >= -1e-9 if which > 0 else m_ <= 1e-9) for (_, which), m_ in zip(active, mu))


def _constraint_rows(prob: _Problem, diag) -> np.ndarray:
    """The constraint rows of a converged point: ``J`` and one row per active bound."""
    H, J = diag["H"], diag["J"]
    rows = [J]
    for (iq, iv, lo, hi), _ in diag["active"]:
        e = np.zeros((1, H.shape[0]))
        e[0, iv] = 1.0
        rows.append(e)
    return np.vstack(rows)


def _stability(prob: _Problem, diag, opts: SolveOptions):
    """(status, reduced tangent) of a converged point: ``lock-up`` when the rank margin is
    below the lock-up tolerance, ``unstable`` when the reduced stiffness is negative
    (:class:`kcsusp.stability.Reduced`: decided from the KKT inertia, the margins computed
    only when read), else ``ok``."""
    red = stability.reduced_tangent(diag["H"], _constraint_rows(prob, diag), prob.susp.coordinate_scale)
    diag["reduced"] = red
    if red.locked(opts.lockup_tolerance):
        return "lock-up", red
    if red.unstable(opts.stability_tolerance):
        return "unstable", red
    return "ok", red


def _finish(prob, inputs, it, ok, msg, diag, opts, *, reached=1.0, last=None) -> Equilibrium:
    """The Equilibrium of a Newton result, its status from the stability check."""
    susp = prob.susp
    if ok:
        status, red = _stability(prob, diag, opts)
        r, phi = diag["r"], diag["phi"]
        converged = status == "ok"
        if status == "unstable":
            kin = susp.kinematics(it.q)
            msg = (f"equilibrium found but unstable: {_mode_text(susp, kin, red, 0)}")
        elif status == "lock-up":
            msg = (f"mechanism locked up: the constraint rows lost rank (rank margin {red.rank_margin:.3g}); "
                   f"{_lockup_text(prob, red)}")
        active = tuple(b for b, _ in diag["active"])
        mu = tuple(float(x) for x in diag["mu"])
        return Equilibrium(susp, inputs, it.q, it.lam, converged, status, msg, it.iterations,
                           diag["merit"], float(np.max(np.abs(r / susp.coordinate_scale), initial=0.0)),
                           float(np.max(np.abs(phi), initial=0.0)), None, None, active, mu,
                           (diag["H"], diag["J"]), last, reached, free_motions=red.free_motions,
                           _diag=diag, _reduced=red)
    return Equilibrium(susp, inputs, it.q, it.lam, False, "no-convergence", msg, it.iterations, float("nan"),
                       float("nan"), float("nan"), float("nan"), float("nan"), (), (), None, last, reached)


def _stiffness_text(susp, kin, red, k) -> str:
    """A reduced stiffness in the unit of its motion: N*m/rad for a rotation, N/mm otherwise."""
    value = float(red.eigenvalues[k])
    text, kind = stability.describe_mode(susp, kin, red.modes[:, k])
    if kind == "rotation":
        return text, f"{value / L_REF ** 2:.4g} N*m/rad"
    return text, f"{value * 1e-3:.4g} N/mm"


def _mode_text(susp, kin, red, k) -> str:
    text, stiff = _stiffness_text(susp, kin, red, k)
    return f"{text}, with a negative stiffness of {stiff}"


def _lockup_text(prob: _Problem, red) -> str:
    """The constraints whose rows lose rank together (the links at their dead centre)."""
    w = np.abs(red.left_null)
    names = []
    k = 0
    for c, n in zip(prob.constraints, prob.sizes):
        names += [c.name] * n
        k += n
    names += ["rack travel stop"] * (len(w) - len(names))
    order = np.argsort(-w)
    involved = []
    for i in order:
        if w[i] < 0.2 * w[order[0]]:
            break
        if names[i] not in involved:
            involved.append(names[i])
    return "the rows that lose rank together: " + ", ".join(involved[:6])


def _start_multipliers(prob: _Problem, q) -> np.ndarray:
    """Least-squares multipliers at ``q``: ``J^T lambda ~ -(grad V - Q)``, weighted so that
    moments [N*m] and forces [N] count alike (normal equations; SVD if they are singular)."""
    if prob.m == 0:
        return np.zeros(0)
    kin = prob.susp.kinematics(q, prob.susp.scratch_data())
    _, g, _, _, J = prob.assemble(kin, np.zeros(prob.m), hessian=False)
    w = 1.0 / prob.susp.coordinate_scale
    A = J.T * w[:, None]
    b = -g * w
    try:
        lam = np.linalg.solve(A.T @ A, A.T @ b)
        if np.all(np.isfinite(lam)):
            return lam
    except np.linalg.LinAlgError:
        pass
    lam, *_ = np.linalg.lstsq(A, b, rcond=None)
    return lam


def design_inputs(susp: Suspension) -> Inputs:
    """The inputs that hold the design pose of the kinematic model: each corner's design
    load (:attr:`Corner.design_load`) at its contact point, rack centred, no rig."""
    loads = tuple(WheelLoad.from_engineering(fz=c.design_load) for c in susp.corners)
    return Inputs(loads, 0.0, (None,) * len(loads))


def _input_vector(inputs: Inputs) -> np.ndarray:
    parts = [inputs.rack_travel]
    for load, wt in zip(inputs.loads, inputs.wheel_travels):
        parts += list(load.force) + list(load.moment) + [load.traction, 0.0 if wt is None else wt] + list(load.wc_force)
    return np.array(parts)


def solve(susp: Suspension, *, load=None, rack_travel: float = 0.0, wheel_travel=None,
          warm_start: Equilibrium | None = None, options: SolveOptions | None = None,
          rack_travel_mm: float | None = None, wheel_travel_mm=None) -> Equilibrium:
    """Static equilibrium of ``susp`` under a wheel load, rack travel ``rack_travel_mm``
    [mm] along the rack's axis and (optionally) a rig holding the wheel centre
    ``wheel_travel_mm`` [mm] above its design height (+ bump).

    ``rack_travel`` and ``wheel_travel`` are the same inputs in metres (deprecated; one of
    each pair). A ``wheel_travel`` of a metre or more is refused as a unit mistake, with the
    millimetre keyword suggested.

    The answer is the equilibrium connected to the design state (``docs/solver.md``):
    the inputs are moved on a straight line from the design state to the requested ones
    and the equilibrium is followed with limited configuration steps. When the path cannot
    reach the inputs the result has ``converged=False`` and ``status`` ``fold`` (the load
    passes the path's limit: ``limit`` says where, ``snap_through`` may hold the
    equilibrium beyond it, for information), ``lock-up`` (a dead centre), ``unstable`` (a
    motion loses its stiffness) or ``no-convergence``, with the last equilibrium reached.
    Never raises for a load without equilibrium: check ``result.converged`` or call
    ``result.raise_for_status()``.

    ``warm_start``: an earlier result of the same suspension; it shortens the path when its
    inputs lie on the segment from the design state to the requested inputs (as along a
    sweep outward from design), and is otherwise not used, so the answer never depends on it.

    For an axle, ``load`` and ``wheel_travel`` may be dicts keyed by corner name
    (``{"left": WheelLoad(...), "right": ...}``); a single value applies to every corner.
    """
    from .path import solve_path

    if rack_travel_mm is not None:
        if rack_travel != 0.0:
            raise InputError("give rack_travel [m] or rack_travel_mm [mm], not both")
        rack_travel = float(rack_travel_mm) * 1e-3
    if wheel_travel_mm is not None:
        if wheel_travel is not None:
            raise InputError("give wheel_travel [m] or wheel_travel_mm [mm], not both")
        wheel_travel = ({k: None if v is None else float(v) * 1e-3 for k, v in wheel_travel_mm.items()}
                        if isinstance(wheel_travel_mm, dict) else float(wheel_travel_mm) * 1e-3)
    else:
        for v in (wheel_travel.values() if isinstance(wheel_travel, dict) else [wheel_travel]):
            if v is not None and isinstance(v, (int, float)) and abs(v) >= 1.0:
                raise InputError(f"wheel_travel={v:g} is in metres: {v:g} m is not a suspension's travel (for "
                                 f"millimetres, use wheel_travel_mm={v:g})")
    opts = options or SolveOptions()
    inputs = make_inputs(susp, load, rack_travel, wheel_travel)
    return solve_path(susp, inputs, warm_start, opts)  # refuses inputs the model cannot take


def _describe_inputs(inp: Inputs) -> str:
    parts = []
    several = len(inp.loads) > 1
    for i, (load, wt) in enumerate(zip(inp.loads, inp.wheel_travels)):
        f = load.force
        pre = f"corner {i + 1}: " if several else ""
        parts.append(f"{pre}Fx={f[0]:.0f} N, Fy={f[1]:.0f} N, Fz={f[2]:.0f} N")
        if np.any(load.moment):
            m = load.moment
            parts.append(f"M=({m[0]:.0f}, {m[1]:.0f}, {m[2]:.0f}) N*m")
        if load.traction:
            parts.append(f"traction={load.traction:.0f} N")
        if np.any(load.wc_force):
            parts.append(f"Fz={load.wc_force[2]:.0f} N at WC" if not np.any(load.wc_force[:2]) else
                         "F at WC=({:.0f}, {:.0f}, {:.0f}) N".format(*load.wc_force))
        if wt is not None:
            parts.append(f"wheel travel={wt * 1e3:.2f} mm")
    if inp.rack_travel:
        parts.append(f"rack={inp.rack_travel * 1e3:.2f} mm")
    return ", ".join(parts)


def sweep_wheel_travel(susp: Suspension, travels=None, *, load: WheelLoad | None = None, rack_travel: float = 0.0,
                       options: SolveOptions | None = None, travels_mm=None, rack_travel_mm: float | None = None) -> list:
    """Bounce sweep: the rig holds the wheel centre at each of ``travels_mm`` [mm] (+ bump),
    rack at ``rack_travel_mm`` [mm]. The points are solved outward from the one nearest
    design, each from its inward neighbour (a point of its own path from the design state),
    and returned in the order given. A failed point stays in the list with its reason.

    ``travels`` and ``rack_travel`` are the same in metres (deprecated; a value of a metre or
    more is refused as a unit mistake)."""
    from .api_units import si_input

    travels = si_input("travels", travels, travels_mm)
    rack_travel = si_input("rack_travel", rack_travel, rack_travel_mm, si_default=0.0)
    if travels is None:
        raise InputError("sweep_wheel_travel: give travels_mm [mm]")
    values = [float(t) for t in travels]
    out = [None] * len(values)
    if not values:
        return out
    i0 = int(np.argmin(np.abs(values)))
    for branch in (range(i0, len(values)), range(i0, -1, -1)):
        warm = out[i0]
        for i in branch:
            if out[i] is None:
                out[i] = solve(susp, load=load, rack_travel=rack_travel, wheel_travel=values[i], warm_start=warm,
                               options=options)
            if out[i].converged:
                warm = out[i]
    return out


#: the public API of this module (docs/python-api.md)
__all__ = [
    "solve", "sweep_wheel_travel", "SolveOptions", "Equilibrium", "CornerResult", "Inputs"
]
