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
import scipy.linalg as sla

from .constraints import BallJoint, JointDriver, WheelCentreHeight
from .conventions import camber as camber_of, contact_point, toe as toe_of
from .elements import JointSpring
from .nonlinear_io import stops_report
from .errors import InputError, NoEquilibrium
from .kinematics import cross3
from .loads import WheelLoad, generalized_force, load_wrench
from .model import L_REF, Suspension

F_REF_MIN = 1000.0  # [N] residual force scale floor


@dataclass(frozen=True)
class SolveOptions:
    """Newton-KKT settings. ``tolerance`` is relative to the force scale of the problem."""

    max_iterations: int = 40
    tolerance: float = 1e-10
    min_step: float = 2.0 ** -12
    continuation: bool = True
    max_continuation_steps: int = 200
    min_continuation_step: float = 2.0 ** -14
    stability_tolerance: float = 1e-7  # relative to the largest reduced stiffness
    lockup_tolerance: float = 1e-8  # smallest / largest singular value of J
    max_rotation_step: float = 0.2  # [rad] per Newton step
    max_translation_step: float = 0.05  # [m] per Newton step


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
        if len(self.loads) != 1:
            raise InputError("this is an axle: use inputs.loads")
        return self.loads[0]

    @property
    def wheel_travel(self):
        if len(self.wheel_travels) != 1:
            raise InputError("this is an axle: use inputs.wheel_travels")
        return self.wheel_travels[0]

    def blend(self, other: "Inputs", s: float) -> "Inputs":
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


def _grouped(items, batched: bool, cache: dict | None = None):
    """Items to evaluate: single items, or one batch object per (class, batch_key) group of
    two or more (any class may offer ``batch_key()`` and ``batch(items)``). Returns
    [(evaluator, member positions)]. Batch objects are kept in ``cache`` (the suspension's)
    keyed by their members, which are the suspension's own immutable elements."""
    out, groups = [], {}
    for i, it in enumerate(items):
        key = it.batch_key() if batched and hasattr(it, "batch_key") else None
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


class _Problem:
    """The elements, constraint rows and bounds of one solve."""

    def __init__(self, susp: Suspension, inputs: Inputs, *, batched: bool = True):
        self.susp = susp
        self.inputs = inputs
        rack = susp.rack
        if rack is None and inputs.rack_travel != 0.0:
            raise InputError(f"model '{susp.name}' has no steering rack: rack travel must be 0")
        if rack is not None and abs(inputs.rack_travel) > rack.travel_limit * (1 + 1e-12):
            raise InputError(f"rack travel {inputs.rack_travel * 1e3:.4g} mm is beyond the rack's travel "
                             f"limit of +/-{rack.travel_limit * 1e3:.4g} mm")
        elements = []
        for e in susp.elements:
            elements.append(e.with_reference(inputs.rack_travel) if isinstance(e, JointSpring) else e)
        self.elements = elements
        cons = list(susp.closures)
        self.bounds = []
        if rack is None:
            pass
        elif rack.stiffness is None:
            cons.append(JointDriver("rack", joint=rack.joint, idx_q=rack.idx_q, idx_v=rack.idx_v,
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
                cons.append(rig)
                self.rigs.append(rig)
        self.rig = self.rigs[0] if len(self.rigs) == 1 and len(susp.corners) == 1 else None
        self.constraints = cons
        self.sizes = [c.size for c in cons]
        self.m = sum(self.sizes)
        self.f_ref = max([F_REF_MIN] + [ld.scale for ld in inputs.loads])
        offsets = np.cumsum([0] + self.sizes)
        cache = susp._support_cache
        self._element_eval = [e for e, _ in _grouped(self.elements, batched, cache)]
        self._constraint_eval = []
        for c, idx in _grouped(cons, batched, cache):
            rows = np.concatenate([np.arange(offsets[i], offsets[i + 1]) for i in idx]) if idx else np.zeros(0, int)
            self._constraint_eval.append((c, rows))
        scale = susp.coordinate_scale
        self.r_weight = 1.0 / (self.f_ref * scale)
        self.phi_weight = 1.0 / L_REF
        self.rotational = scale != 1.0

    def assemble(self, kin, lam, *, hessian=True):
        nv = kin.nv
        g = np.zeros(nv)
        H = np.zeros((nv, nv)) if hessian else None
        Hf = H.reshape(-1) if hessian else None
        V = 0.0
        for e in self._element_eval:
            sj = e.support_joints() if hasattr(e, "support_joints") else None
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
        for corner, load in zip(self.susp.corners, self.inputs.loads):
            rk = kin.restricted((corner.wheel.joint,))
            Q, dQ = generalized_force(self.susp, rk, load, hessian=hessian, wheel=corner.wheel)
            g[rk.idx] -= Q
            if hessian:
                Hf[rk.flat] -= dQ.reshape(-1)
        phi = np.empty(self.m)
        J = np.zeros((self.m, nv))
        for c, rows in self._constraint_eval:
            sj = c.support_joints() if hasattr(c, "support_joints") else None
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

    def merit(self, r, phi, bound_violation=0.0):
        rw = r * self.r_weight
        pw = phi * self.phi_weight
        return math.sqrt(float(rw @ rw + pw @ pw) + (bound_violation * self.phi_weight) ** 2)


@dataclass(frozen=True, eq=False)
class Equilibrium:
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
    stiffness_margin: float  # smallest eigenvalue of the scaled reduced tangent [N/m]
    rank_margin: float  # smallest / largest singular value of the scaled constraint Jacobian
    active_bounds: tuple = ()
    bound_multipliers: tuple = ()
    #: (H, J): exact tangent [nv, nv] and constraint Jacobian [m, nv] at the converged point,
    #: the linearised governing equations (see kcsusp.linearize)
    tangent: tuple | None = field(default=None, repr=False)
    last_equilibrium: "Equilibrium | None" = field(default=None, repr=False)
    reached_fraction: float = 1.0

    # ------------------------------------------------------------------ geometry
    def kinematics(self):
        return self.suspension.kinematics(self.q)

    def corner(self, name: str) -> "CornerResult":
        """The results of one corner (``left``/``right`` of an axle)."""
        return CornerResult(self, self.suspension.corner(name))

    def corners(self) -> list:
        return [CornerResult(self, c) for c in self.suspension.corners]

    def _view(self) -> "CornerResult":
        return CornerResult(self, self.suspension._single())

    @property
    def wheel_centre(self) -> np.ndarray:
        """Wheel centre [m], global (single-corner model)."""
        return self._view().wheel_centre

    @property
    def spin_axis(self) -> np.ndarray:
        return self._view().spin_axis

    @property
    def contact_point(self) -> np.ndarray:
        """Contact point [m] of the current pose (CONVENTIONS.md)."""
        return self._view().contact_point

    @property
    def toe(self) -> float:
        """Toe [rad], positive toe-in."""
        return self._view().toe

    @property
    def camber(self) -> float:
        """Camber [rad], positive top outboard."""
        return self._view().camber

    @property
    def spring_length(self) -> float:
        return self._view().spring_length

    @property
    def spring_force(self) -> float:
        """Spring compression force [N], positive when compressed."""
        return self._view().spring_force

    @property
    def rig_force(self) -> float | None:
        """Vertical force [N] the rig applies at the wheel centre (None when no rig)."""
        return self._view().rig_force

    def hardpoints(self) -> dict:
        kin = self.kinematics()
        return {n: kin.oMf[f].translation.copy() for n, f in self.suspension.hardpoints.items()}

    # ------------------------------------------------------------------ forces
    def _problem(self):
        return _Problem(self.suspension, self.inputs)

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
        """The load the suspension puts on the chassis at every attachment [N, N*m about the
        attachment point], global axes: each mount (bushing or rigid joint, with every
        element acting there), the spring seat, the rack."""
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
        for link ends), global axes."""
        prob = self._problem()
        kin = self.kinematics()
        out = []
        k = 0
        for c, n in zip(prob.constraints, prob.sizes):
            if isinstance(c, BallJoint):
                p = kin.oMf[c.frame2].translation
                out.append({"joint": c.name, "point": p.copy(), "force": c.force_on_second(self.multipliers[k:k + n])})
            k += n
        return out

    def applied_wrench(self):
        """The applied wheel load as one wrench at the contact point: force [N], moment
        about the load point [N*m], load point [m] (single-corner model)."""
        return self._view().applied_wrench()

    def bushings(self) -> dict:
        kin = self.kinematics()
        return {b.name: b.report(kin) for b in self.suspension.bushings}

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
        d["residuals"] = {"force_N": self.force_residual, "constraint_mm": self.constraint_residual * 1e3,
                          "scaled": self.residual}
        d["stability"] = {"stiffness_margin_N_per_mm": self.stiffness_margin * 1e-3,
                          "constraint_rank_margin": self.rank_margin}
        d["reached_fraction"] = self.reached_fraction
        return d

    def raise_for_status(self) -> "Equilibrium":
        if not self.converged:
            raise NoEquilibrium(self.message, self)
        return self


def _reaction(name, point, f, n_origin):
    return {"joint": name, "point": np.asarray(point, float).copy(), "force": f,
            "moment": n_origin - cross3(point, f)}


def _reaction_eng(r):
    return {"joint": r["joint"], "point_mm": (r["point"] * 1e3).tolist(), "force_N": r["force"].tolist(),
            "moment_Nm": r["moment"].tolist()}


class CornerResult:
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
        return self.eq.inputs.loads[self._i]

    @property
    def wheel_travel(self):
        return self.eq.inputs.wheel_travels[self._i]

    @property
    def wheel_centre(self) -> np.ndarray:
        return self._k().oMf[self.corner.wheel.centre_frame].translation.copy()

    @property
    def design_wheel_centre(self) -> np.ndarray:
        return _design_wheel_centres(self.eq.suspension)[self._i]

    @property
    def spin_axis(self) -> np.ndarray:
        return self._k().oMi[self.corner.wheel.joint].rotation @ self.corner.wheel.spin_axis_local

    @property
    def contact_point(self) -> np.ndarray:
        return contact_point(self.wheel_centre, self.spin_axis, self.corner.wheel.radius)

    @property
    def toe(self) -> float:
        """Toe [rad], positive toe-in."""
        return toe_of(self.spin_axis, self.corner.s)

    @property
    def camber(self) -> float:
        """Camber [rad], positive top outboard."""
        return camber_of(self.spin_axis)

    @property
    def spring_length(self) -> float:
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


def _newton(prob: _Problem, it: _Iterate, opts: SolveOptions):
    """Newton-KKT from ``it``. Returns (converged, message, iterate, diagnostics)."""
    susp = prob.susp
    model = susp.model
    data = susp.scratch_data()
    q, lam = it.q.copy(), it.lam.copy()
    active = []
    mu = np.zeros(0)
    lu = None
    merit0 = None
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
            it = _Iterate(q, lam, it.iterations + k)
            return True, "converged", it, dict(H=H, J=J, r=r, phi=phi, active=active, mu=mu, lu=lu, merit=merit)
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


def _stability(prob: _Problem, diag, opts: SolveOptions):
    """(stiffness margin [N/m], rank margin, status) of a converged point."""
    H, J = diag["H"], diag["J"]
    active = diag["active"]
    scale = prob.susp.coordinate_scale
    rows = [J]
    for (iq, iv, lo, hi), _ in active:
        e = np.zeros((1, H.shape[0]))
        e[0, iv] = 1.0
        rows.append(e)
    A = np.vstack(rows) * scale[None, :]
    Hs = H * scale[:, None] * scale[None, :]
    Hs = 0.5 * (Hs + Hs.T)
    m = A.shape[0]
    if m == 0:
        rank_margin, Z = 1.0, np.eye(H.shape[0])
    else:
        # A^T = Q R: the singular values of R are those of A; Q's last columns span null(A)
        Q, R = sla.qr(A.T, mode="full", check_finite=False)
        sv = np.linalg.svd(R[:m], compute_uv=False)
        rank_margin = float(sv[-1] / sv[0])
        Z = Q[:, m:]
    if rank_margin < opts.lockup_tolerance:
        return float("nan"), rank_margin, "lock-up"
    if Z.shape[1] == 0:
        return float("inf"), rank_margin, "ok"
    ev = np.linalg.eigvalsh(Z.T @ Hs @ Z)
    margin = float(ev[0])
    if margin < -opts.stability_tolerance * max(abs(ev[-1]), 1.0):
        return margin, rank_margin, "unstable"
    return margin, rank_margin, "ok"


def _finish(prob, inputs, it, ok, msg, diag, opts, *, reached=1.0, last=None) -> Equilibrium:
    susp = prob.susp
    if ok:
        margin, rank_margin, status = _stability(prob, diag, opts)
        r, phi = diag["r"], diag["phi"]
        converged = status == "ok"
        if status == "unstable":
            msg = (f"equilibrium found but unstable: the reduced stiffness has a negative eigenvalue "
                   f"({margin * 1e-3:.4g} N/mm), the solve is past a fold")
        elif status == "lock-up":
            msg = (f"mechanism locked up: the constraint Jacobian lost rank (margin {rank_margin:.3g}); "
                   "a link is at a dead point")
        active = tuple(b for b, _ in diag["active"])
        mu = tuple(float(x) for x in diag["mu"])
        return Equilibrium(susp, inputs, it.q, it.lam, converged, status, msg, it.iterations,
                           diag["merit"], float(np.max(np.abs(r / susp.coordinate_scale), initial=0.0)),
                           float(np.max(np.abs(phi), initial=0.0)), margin, rank_margin, active, mu,
                           (diag["H"], diag["J"]), last, reached)
    return Equilibrium(susp, inputs, it.q, it.lam, False, "no-convergence", msg, it.iterations, float("nan"),
                       float("nan"), float("nan"), float("nan"), float("nan"), (), (), None, last, reached)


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
    load at its contact point, rack centred, no rig."""
    loads = []
    for c in susp.corners:
        fz = float(c.spring.sizing.get("design_load", 0.0))
        loads.append(WheelLoad.from_engineering(fz=fz))
    return Inputs(tuple(loads), 0.0, (None,) * len(loads))


def _input_vector(inputs: Inputs) -> np.ndarray:
    parts = [inputs.rack_travel]
    for load, wt in zip(inputs.loads, inputs.wheel_travels):
        parts += list(load.force) + list(load.moment) + [load.traction, 0.0 if wt is None else wt]
    return np.array(parts)


def _secant_start(susp, prob, warm: Equilibrium, previous: Equilibrium, inputs: Inputs):
    """Secant predictor along a path of inputs: when the new inputs continue the step from
    ``previous`` to ``warm`` on a straight line, extrapolate ``q`` and ``lambda`` by the same
    ratio (second-order start instead of first-order). None when it does not apply."""
    if (previous is None or not previous.converged or previous.suspension is not susp
            or len(previous.multipliers) != prob.m or len(warm.multipliers) != prob.m):
        return None
    d0 = _input_vector(warm.inputs) - _input_vector(previous.inputs)
    d1 = _input_vector(inputs) - _input_vector(warm.inputs)
    n0, n1 = np.linalg.norm(d0), np.linalg.norm(d1)
    if n0 == 0.0 or n1 == 0.0 or d0 @ d1 < (1.0 - 1e-9) * n0 * n1:
        return None
    ratio = n1 / n0
    if ratio > 2.0:
        return None
    dq = pin.difference(susp.model, previous.q, warm.q)
    q = pin.integrate(susp.model, warm.q, ratio * dq)
    lam = warm.multipliers + ratio * (warm.multipliers - previous.multipliers)
    return _Iterate(q, lam)


def solve(susp: Suspension, *, load=None, rack_travel: float = 0.0, wheel_travel=None,
          warm_start: Equilibrium | None = None, previous: Equilibrium | None = None,
          options: SolveOptions | None = None) -> Equilibrium:
    """Static equilibrium of ``susp`` under a wheel load, rack travel [m] and (optionally)
    a rig holding the wheel centre ``wheel_travel`` [m] above its design height.

    Starts from ``warm_start`` (an earlier equilibrium of the same suspension) or from the
    design pose. If Newton fails from there, the inputs are continued from the start
    point's inputs; a request past a fold returns ``converged=False``, ``status='fold'``
    and the last equilibrium reached. Never raises for a load without equilibrium: check
    ``result.converged`` or call ``result.raise_for_status()``.

    For an axle, ``load`` and ``wheel_travel`` may be dicts keyed by corner name
    (``{"left": WheelLoad(...), "right": ...}``); a single value applies to every corner.
    ``previous``: the equilibrium before ``warm_start`` on a sweep; when the new inputs
    continue that step on a line, the start is extrapolated (a secant predictor).
    """
    opts = options or SolveOptions()
    inputs = make_inputs(susp, load, rack_travel, wheel_travel)
    prob = _Problem(susp, inputs)
    if warm_start is not None and warm_start.suspension is susp and warm_start.converged:
        start = _Iterate(warm_start.q.copy(), _adapt_multipliers(prob, warm_start))
        start_inputs = warm_start.inputs
        predicted = _secant_start(susp, prob, warm_start, previous, inputs)
        if predicted is not None:
            ok, msg, it, diag = _newton(prob, predicted, opts)
            if ok:
                res = _finish(prob, inputs, it, ok, msg, diag, opts)
                if res.status == "ok":
                    return res
    else:
        q0 = susp.neutral()
        start = _Iterate(q0, _start_multipliers(prob, q0))
        start_inputs = _design_start_inputs(susp, inputs)
    ok, msg, it, diag = _newton(prob, start, opts)
    if ok:
        res = _finish(prob, inputs, it, ok, msg, diag, opts)
        if res.status != "unstable" or not opts.continuation:
            return res
    if not opts.continuation:
        return _finish(prob, inputs, it, ok, msg, diag, opts)
    # continue from where the start point is an equilibrium (warm start) or nearly one
    # (design pose under the design load); its multipliers belong to those inputs
    start_q = susp.neutral() if warm_start is None else warm_start.q.copy()
    start_lam = None if warm_start is None else warm_start.multipliers.copy()
    return _continue(susp, start_inputs, inputs, start_q, start_lam, opts)


def _design_start_inputs(susp, inputs: Inputs) -> Inputs:
    base = design_inputs(susp)
    loads = tuple(WheelLoad(b.force, np.zeros(3), 0.0, t.load_point) for b, t in zip(base.loads, inputs.loads))
    wts = tuple(None if w is None else 0.0 for w in inputs.wheel_travels)
    return Inputs(loads, 0.0, wts)


def _adapt_multipliers(prob: _Problem, warm: Equilibrium) -> np.ndarray:
    if len(warm.multipliers) == prob.m:
        return warm.multipliers.copy()
    return _start_multipliers(prob, warm.q)


def _continue(susp, start_inputs: Inputs, target: Inputs, start_q, start_lam, opts):
    """Adaptive continuation from ``start_inputs`` (where ``start_q`` is an equilibrium or
    close to one) to ``target``."""
    try:
        path = lambda s: start_inputs.blend(target, s)  # noqa: E731
        path(0.5)
    except InputError:
        path = lambda s: target  # noqa: E731
    prob0 = _Problem(susp, path(0.0))
    lam0 = start_lam if start_lam is not None and len(start_lam) == prob0.m else _start_multipliers(prob0, start_q)
    ok, msg, it, diag = _newton(prob0, _Iterate(start_q, lam0), opts)
    if not ok:
        return _finish(_Problem(susp, target), target, it, False,
                       f"could not start the continuation from the design pose: {msg}", None, opts)
    last = _finish(prob0, path(0.0), it, ok, msg, diag, opts)
    s, ds = 0.0, 0.25
    steps = 0
    total_iters = it.iterations
    while s < 1.0 and steps < opts.max_continuation_steps:
        steps += 1
        s_try = min(1.0, s + ds)
        prob = _Problem(susp, path(s_try))
        ok, msg, it_new, diag = _newton(prob, _Iterate(last.q.copy(), last.multipliers.copy()), opts)
        total_iters += it_new.iterations
        if ok:
            res = _finish(prob, path(s_try), it_new, ok, msg, diag, opts)
            if res.status == "ok":
                last, s = res, s_try
                ds = min(ds * 2.0, 0.5)
                continue
        ds *= 0.5
        if ds < opts.min_continuation_step:
            break
    if s >= 1.0:
        return replace(last, iterations=total_iters, message="converged (continuation)")
    reached = _describe_inputs(path(s))
    margin = last.stiffness_margin
    return replace(
        _finish(_Problem(susp, target), target, _Iterate(last.q, last.multipliers, total_iters), False,
                "", None, opts, reached=s, last=last),
        status="fold",
        message=(f"no equilibrium past {100 * s:.1f} % of the way to the requested inputs "
                 f"(reached {reached}); the reduced stiffness there is {margin * 1e-3:.4g} N/mm: "
                 "the load is past the mechanism's travel (a fold) or the mechanism locks up; "
                 "the last equilibrium reached is returned"))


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
        if wt is not None:
            parts.append(f"wheel travel={wt * 1e3:.2f} mm")
    if inp.rack_travel:
        parts.append(f"rack={inp.rack_travel * 1e3:.2f} mm")
    return ", ".join(parts)


def sweep_wheel_travel(susp: Suspension, travels, *, load: WheelLoad | None = None, rack_travel: float = 0.0,
                       options: SolveOptions | None = None) -> list:
    """Bounce sweep: the rig holds the wheel centre at each of ``travels`` [m] (in the order
    given, warm-started from the previous point). A failed point stays in the list with its
    reason; the next point starts again from the last converged one."""
    out = []
    warm = previous = None
    for t in travels:
        res = solve(susp, load=load, rack_travel=rack_travel, wheel_travel=float(t), warm_start=warm,
                    previous=previous, options=options)
        out.append(res)
        if res.converged:
            warm, previous = res, warm
    return out
