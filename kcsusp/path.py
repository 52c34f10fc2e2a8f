"""Path following: the answer to a solve is the equilibrium connected to the design state.

The definition (``docs/solver.md``): start from the design state of the mode, then move
the inputs along a straight line to the requested ones, following the equilibrium with a
predictor-corrector whose steps are limited in configuration change (no hardpoint moves
more than ``path_step_mm`` and no body turns more than ``path_step_deg`` per step). Every
accepted point is converged, stable, not locked up and on the design assembly branch
(:func:`kcsusp.stability.assembly_sign`). Where the path cannot go on:

- **fold**: the load along the path reaches a maximum (a turning point): every input
  beyond it is a fold, even where an equilibrium exists elsewhere (past a snap-through);
  the limit is bracketed by bisection to ``limit_tolerance``;
- **lock-up**: the constraint rows lose rank (a dead centre, the linkage at its end of
  travel);
- **unstable**: another motion than the path's loses its stiffness (a bifurcation, or a
  design state that is itself unstable), named by body and kind of motion.

Design state: the design pose under the inputs that hold it (each free corner's design
load at its contact point, each rig-held corner at design height with no load, rack
centred). In kinematic mode the design pose is an exact equilibrium of those inputs. In
compliant mode it is not (the bushings carry the joint loads); the compliant design state
is reached from the design pose by a homotopy that fades out the residual force of the
design pose, ``r(q, lambda) = (1 - t) r0``, t from 0 to 1, followed like any other path.

Global axes, SI (path steps in mm and deg are options at the edge).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin

from . import stability
from .batched import kernels
from .loads import WheelLoad
from .solve import (Equilibrium, Inputs, SolveOptions, _constraint_rows, _describe_inputs, _design_spring_length,
                    _finish, _Iterate, _input_vector, _kkt_step, _lockup_text, _newton, _Problem,
                    _start_multipliers, _stiffness_text)

#: input-vector floors for relative brackets: rack [m]; per corner Fx, Fy, Fz [N], Mx, My,
#: Mz [N*m], traction [N], wheel travel [m], dead force at WC Fx, Fy, Fz [N]
_FLOOR_CORNER = np.array([100.0, 100.0, 100.0, 10.0, 10.0, 10.0, 100.0, 1e-3, 100.0, 100.0, 100.0])


def start_inputs(susp, target: Inputs) -> Inputs:
    """The design-state inputs for ``target``: a free corner under its design load at its
    contact point, a rig-held corner at design height with no load, rack centred; the
    target's load points."""
    loads, wts = [], []
    for c, ld, wt in zip(susp.corners, target.loads, target.wheel_travels):
        if wt is None:
            loads.append(WheelLoad(np.array([0.0, 0.0, c.design_load]), np.zeros(3), 0.0, ld.load_point))
        else:
            loads.append(WheelLoad(load_point=ld.load_point))
        wts.append(None if wt is None else 0.0)
    return Inputs(tuple(loads), 0.0, tuple(wts))


class _Path:
    """Inputs ``start -> target`` on a line in ``s`` from 0 to 1. With ``preload_ramp``
    the springs' design preload comes on with ``s`` as well (the design-state homotopy:
    at ``s = 0`` the unloaded design pose is an exact equilibrium)."""

    def __init__(self, susp, start: Inputs, target: Inputs, *, preload_ramp: bool = False):
        self.susp = susp
        self.start, self.target = start, target
        self.preload_ramp = preload_ramp
        self._ends = (_Problem(susp, start), _Problem(susp, target))
        iv0, iv1 = _input_vector(start), _input_vector(target)
        self._iv0, self._iv1, self._div = iv0, iv1, iv1 - iv0
        self._floor = np.concatenate([[1e-3]] + [_FLOOR_CORNER] * len(start.loads))

    @property
    def moves(self) -> bool:
        return self.preload_ramp or bool(np.any(self._div))

    def inputs(self, s: float) -> Inputs:
        if s >= 1.0:
            return self.target
        return self.start.blend(self.target, s)

    def problem(self, s: float) -> _Problem:
        if not self.preload_ramp and s >= 1.0:
            return self._ends[1]
        return _Problem(self.susp, self.inputs(s), preload=s if self.preload_ramp else 1.0)

    def rates(self, kin, s: float):
        """``d r / d s`` [nv] and ``d phi / d s`` [m] at a configuration and ``s`` (exact for
        the inputs, which the residual is linear in; the springs' free-length ramp by a
        central difference of each spring's gradient, exact for a linear spring)."""
        a, b = self._ends
        ga, pa = a.input_residual(kin)
        gb, pb = b.input_residual(kin)
        dg = gb - ga
        if self.preload_ramp:
            h = 1e-6  # [m] of free length
            for c in self.susp.corners:
                sp = c.spring
                L_d = _design_spring_length(self.susp, sp)
                L0 = L_d + s * (sp.free_length - L_d)
                plus = sp.with_free_length(L0 + h).evaluate(kin, hessian=False)[1]
                minus = sp.with_free_length(L0 - h).evaluate(kin, hessian=False)[1]
                dg += (plus - minus) / (2 * h) * (sp.free_length - L_d)
        return dg, pb - pa

    def relative_width(self, s: float, ds: float) -> float:
        """A step ``ds`` at ``s`` as a fraction of the inputs there (each input against its own
        size, with a floor): how well a limit at ``s`` is known."""
        if self.preload_ramp:
            return ds
        here = np.abs(self._iv0 + s * self._div)
        return float(np.max(np.abs(ds * self._div) / np.maximum(here, self._floor), initial=0.0))


def _pose(susp, kin):
    """Hardpoint positions [n, 3] and body rotations [njoints - 1, 3, 3] of a configuration (copies)."""
    frames = susp._support_cache.get("hardpoint_frames")
    if frames is None:
        frames = susp._support_cache["hardpoint_frames"] = np.array(list(susp.hardpoints.values()), dtype=np.intp)
    # from the joint placements in one batch (Pinocchio's frame placements to round-off; the
    # step limits read the positions from here)
    return kin.frame_points(frames), kin.placements()[0][1:].copy()


def _pose_of(eq, kin):
    """The pose of an equilibrium (kept with it: a warm start's is computed once)."""
    key = ("pose", eq.q.tobytes())
    pose = eq._memo.get(key)
    if pose is None:
        pose = eq._memo[key] = _pose(eq.suspension, kin)
    return pose


def _motion(pose_a, pose_b):
    """(largest hardpoint displacement [m], largest body rotation [rad]) between two poses."""
    dp = pose_a[0] - pose_b[0]
    d = math.sqrt(float((dp * dp).sum(axis=1).max(initial=0.0)))
    # trace(Ra^T Rb) = 1 + 2 cos(angle) per body; the smallest cosine
    c = (float((pose_a[1] * pose_b[1]).sum(axis=(1, 2)).min(initial=3.0)) - 1.0) * 0.5
    return d, math.acos(min(1.0, max(-1.0, c)))


def _hardpoint_joints(susp):
    """(joint index - 1 per hardpoint frame, hardpoint frame ids, their rows in a pose) of
    the hardpoints on moving bodies."""
    cache = susp._support_cache
    if "hardpoint_joints" not in cache:
        every = list(susp.hardpoints.values())
        rows = [k for k, f in enumerate(every) if susp.model.frames[f].parentJoint != 0]
        frames = [every[k] for k in rows]
        cache["hardpoint_joints"] = (np.array([susp.model.frames[f].parentJoint - 1 for f in frames], int), frames,
                                     np.array(rows, dtype=np.intp))
    return cache["hardpoint_joints"]


def _rate_limits(susp, kin, tv, pose=None):
    """(largest hardpoint speed [m per unit s], largest body angular speed [rad per unit s])
    along a tangent ``tv``; ``pose``: the configuration's :func:`_pose`, when at hand (its
    hardpoint positions are read from it)."""
    K = kernels()
    if K is not None and pose is not None:  # compiled (the numpy lines below are the reference)
        idx, frames, rows = _hardpoint_joints(susp)
        v, w = K.rate_limits(kin._J, np.ascontiguousarray(tv, dtype=float), idx, pose[0][rows])
        return (float(v) if len(frames) else 0.0), float(w)
    tw = kin._J[1:] @ tv  # [njoints - 1, 6]: WORLD velocity of the origin point, angular velocity
    u, w = tw[:, :3], tw[:, 3:]
    wmax = float(np.sqrt(np.max(np.einsum("ij,ij->i", w, w), initial=0.0)))
    idx, frames, rows = _hardpoint_joints(susp)
    if not frames:
        return 0.0, wmax
    p = pose[0][rows] if pose is not None else np.array([kin.oMf[f].translation for f in frames])
    wi = w[idx]
    v = u[idx] + np.column_stack([wi[:, 1] * p[:, 2] - wi[:, 2] * p[:, 1], wi[:, 2] * p[:, 0] - wi[:, 0] * p[:, 2],
                                  wi[:, 0] * p[:, 1] - wi[:, 1] * p[:, 0]])  # u + w x p
    return float(np.sqrt(np.max(np.einsum("ij,ij->i", v, v)))), wmax


def _tangent(path: _Path, prob: _Problem, kin, diag):
    """The path tangent ``(dq/ds, dlambda/ds)`` at a converged point: one solve with the
    exact KKT matrix (active bounds held)."""
    H, J = diag["H"], diag["J"]
    rows = _constraint_rows(prob, diag)
    nv, m, mr = H.shape[0], J.shape[0], rows.shape[0]
    dg, dphi = path.rates(kin, prob.preload if path.preload_ramp else 1.0)
    K = np.zeros((nv + mr, nv + mr))
    K[:nv, :nv] = H
    K[:nv, nv:] = rows.T
    K[nv:, :nv] = rows
    rhs = np.concatenate([-dg, -dphi, np.zeros(mr - m)])
    try:
        sol = np.linalg.solve(K, rhs)
    except np.linalg.LinAlgError:
        return None, None
    if not np.all(np.isfinite(sol)):
        return None, None
    return sol[:nv], sol[nv:nv + m]


class _Point:
    """An accepted point of a path: its parameter, equilibrium, diagnostics and pose."""

    __slots__ = ("s", "eq", "diag", "pose", "prob")

    def __init__(self, s, eq, diag, pose, prob):
        self.s, self.eq, self.diag, self.pose, self.prob = s, eq, diag, pose, prob


def design_sign(susp) -> int:
    """The assembly sign of the design pose (cached on the suspension)."""
    cache = susp._support_cache
    if "design_sign" not in cache:
        kin = susp.kinematics(susp.neutral())
        nclos = sum(c.size for c in susp.closures)
        rows = np.vstack([c.evaluate(kin)[1] for c in susp.closures]) if nclos else np.zeros((0, susp.nv))
        cache["design_sign"] = stability.assembly_sign(susp, kin, rows)
    return cache["design_sign"]


def _sign_of(susp, kin, prob, J) -> int:
    hit = susp._support_cache.get("closure_rows")  # (the closures, their row count)
    if hit is None or hit[0] is not susp.closures:
        hit = susp._support_cache["closure_rows"] = (susp.closures, sum(c.size for c in susp.closures))
    return stability.assembly_sign(susp, kin, J[:hit[1]])


def design_state(susp, start: Inputs, opts: SolveOptions) -> Equilibrium:
    """The equilibrium of the design state for the inputs ``start`` (cached per rig pattern
    and load point on the suspension). The key holds the identity of the suspension's
    element, closure and corner tuples, and a hit must be an equilibrium of a suspension
    with those very tuples: a copy made with ``dataclasses.replace`` that shares the cache
    dictionary but carries other rates or springs computes its own design state."""
    key = ("design_state", tuple(w is None for w in start.wheel_travels),
           tuple(ld.load_point for ld in start.loads), opts,
           id(susp.elements), id(susp.closures), id(susp.corners))
    cache = susp._support_cache
    hit = cache.get(key)
    if hit is not None and _same_model(hit.suspension, susp):
        return hit
    prob = _Problem(susp, start)
    q0 = susp.neutral()
    lam0 = _start_multipliers(prob, q0)
    kin = susp.kinematics(q0, susp.scratch_data())
    _, g, _, _, J = prob.assemble(kin, lam0, hessian=False)
    r0 = g + J.T @ lam0
    exact = float(np.max(np.abs(r0 * prob.r_weight), initial=0.0)) < opts.tolerance
    if exact:  # kinematic mode: the design pose holds the design inputs
        ok, msg, it, diag = _newton(prob, _Iterate(q0, lam0), opts)
        res = _finish(prob, start, it, ok, msg, diag, opts)
    else:  # compliant: the preload and the design loads come on together from the unloaded pose
        unstable = _design_pose_instability(susp, prob, q0, lam0, opts)
        if unstable is not None:
            cache[key] = unstable
            return unstable
        unloaded = Inputs(tuple(WheelLoad(load_point=ld.load_point) for ld in start.loads), 0.0,
                          start.wheel_travels)
        path = _Path(susp, unloaded, start, preload_ramp=True)
        res = _follow(path, 0.0, None, opts, origin="the unloaded design pose",
                      first=(q0, np.zeros(prob.m)))
        if res.converged:
            res = replace(res, message="converged (design state)")
    if not res.converged and res.status != "no-convergence":
        res = replace(res, message=f"the design state of the {susp.mode} model cannot be reached: {res.message}")
    cache[key] = res
    return res


def _same_model(a, b) -> bool:
    """Whether two suspensions hold the same element, closure and corner tuples (the
    objects, not equal copies)."""
    return a is b or (a.elements is b.elements and a.closures is b.closures and a.corners is b.corners
                      and a.model is b.model)


def _design_pose_instability(susp, prob, q0, lam0, opts) -> Equilibrium | None:
    """The design pose's stiffness under its design inputs (the joint loads of the
    kinematic design state, ``lam0``): a negative reduced stiffness there means a motion
    the design load drives away from the design pose (a link's torsion bushing against a
    spring seat off the link's axis): the design cannot hold its own load. Returns that
    ``unstable`` result, or None."""
    kin = susp.kinematics(q0)
    V, g, H, phi, J = prob.assemble(kin, lam0)
    red = stability.reduced_tangent(H, J, susp.coordinate_scale)
    if not stability.is_unstable(red, opts.stability_tolerance):
        return None
    text, stiff = _stiffness_text(susp, kin, red, 0)
    n_neg = int(np.sum(red.eigenvalues < 0))
    r = g + J.T @ lam0
    res = Equilibrium(susp, prob.inputs, q0.copy(), lam0.copy(), False, "unstable",
                      f"unstable: the design pose cannot hold its own design load in {susp.mode} mode: {text} "
                      f"with a negative stiffness of {stiff} ({n_neg} unstable motion{'s' if n_neg > 1 else ''}); "
                      "the design pose is returned", 0, float("nan"),
                      float(np.max(np.abs(r / susp.coordinate_scale), initial=0.0)),
                      float(np.max(np.abs(phi), initial=0.0)), None, None,
                      tangent=(H, J), reached_fraction=0.0, free_motions=red.free_motions, _reduced=red,
                      limit={"kind": "unstable", "fraction": 0.0, "bracket": (0.0, 0.0), "inputs": prob.inputs,
                             "mode": text})
    return res


def _on_segment(start: Inputs, target: Inputs, other: Inputs, *, ends=None):
    """``sigma`` in [0, 1] when ``other`` lies on the segment from ``start`` to ``target``
    (same rig pattern and load points), else None. ``ends``: the input vectors of ``start``
    and ``target`` when at hand."""
    if tuple(w is None for w in other.wheel_travels) != tuple(w is None for w in target.wheel_travels):
        return None
    if tuple(ld.load_point for ld in other.loads) != tuple(ld.load_point for ld in target.loads):
        return None
    a, b = ends if ends is not None else (_input_vector(start), _input_vector(target))
    w = _input_vector(other)
    d = b - a
    scale = max(float(np.max(np.abs(a), initial=0.0)), float(np.max(np.abs(b), initial=0.0)), 1e-3)
    nd = float(d @ d)
    if nd == 0.0:
        return 0.0 if float(np.max(np.abs(w - a), initial=0.0)) <= 1e-12 * scale else None
    sigma = float((w - a) @ d) / nd
    if sigma < -1e-12 or sigma > 1.0 + 1e-12:
        return None
    if float(np.max(np.abs(w - (a + sigma * d)), initial=0.0)) > 1e-12 * scale:
        return None
    return min(max(sigma, 0.0), 1.0)


def solve_path(susp, inputs: Inputs, warm_start: Equilibrium | None, opts: SolveOptions) -> Equilibrium:
    """The equilibrium of ``inputs`` on the path from the design state (module docstring).
    A converged ``warm_start`` is the path's start when its inputs lie on the segment from
    the design state to ``inputs`` (it is then a point of that same path); otherwise the
    path starts at the design state."""
    start = start_inputs(susp, inputs)
    path = _Path(susp, start, inputs)
    if (warm_start is not None and warm_start.suspension is susp and warm_start.converged
            and len(warm_start.multipliers) == path._ends[1].m):
        sigma = _on_segment(start, inputs, warm_start.inputs, ends=(path._iv0, path._iv1))
        if sigma is not None:
            if sigma >= 1.0:  # the warm start's inputs are these: check it, polished, and keep it
                point = _Point(1.0, warm_start, warm_start._diag, None, path.problem(1.0))
                res, iters = _polish(path, point, opts)
                return replace(res, iterations=iters, message="converged (at the warm start)")
            return _follow(path, sigma, warm_start, opts, origin="the warm start",
                           behind=_points_behind(path, sigma, warm_start))
    ds = design_state(susp, start, opts)
    if not ds.converged:
        return replace(ds, inputs=inputs, converged=False, last_equilibrium=ds.last_equilibrium or None,
                       reached_fraction=0.0)
    if not path.moves:
        return ds
    return _follow(path, 0.0, ds, opts, origin="the design state")


def _follow(path: _Path, s0: float, start_eq: Equilibrium | None, opts: SolveOptions, *, origin: str,
            first=None, behind=None) -> Equilibrium:
    """Follow ``path`` from ``s0`` (where ``start_eq`` is its equilibrium; or ``first = (q,
    lambda)``, an exact solution at ``s0``) to 1. ``behind``: ``[(s, q, lambda), ...]``,
    up to two equilibria of this path before ``s0``, nearest first (the points a warm start
    was reached from along a sweep), for the higher-order predictor of the first steps."""
    susp = path.susp
    data = susp.scratch_data()
    step_m, step_rad = opts.path_step_mm * 1e-3, math.radians(opts.path_step_deg)
    corrector = replace(opts, max_iterations=opts.corrector_iterations)
    prob = path.problem(s0)
    if start_eq is not None and start_eq._diag is not None:
        eq, diag, total_iters = start_eq, start_eq._diag, 0
    else:
        q, lam = (start_eq.q, start_eq.multipliers) if start_eq is not None else first
        ok, msg, it, diag = _newton(prob, _Iterate(q.copy(), lam.copy()), opts)
        total_iters = it.iterations
        if not ok:
            res = _finish(prob, path.inputs(s0), it, ok, msg, diag, opts)
            return replace(res, inputs=path.target, message=f"could not start the path at {origin}: {msg}",
                           reached_fraction=s0)
        eq = _finish(prob, path.inputs(s0), it, ok, msg, diag, opts)
    kin = susp.kinematics(eq.q, data)
    sign0 = design_sign(susp)
    if eq.status != "ok":
        return _stall_result(path, [_Point(s0, eq, diag, _pose(susp, kin), prob)], s0, 0.0,
                             [eq.status], opts, total_iters, 0, origin=origin)
    points = [_Point(s0, eq, diag, _pose_of(eq, kin), prob)]
    trail = list(behind or ())  # accepted points before the current one, nearest first: (s, q, lambda)
    history = []  # (s, path-mode stiffness, other softest stiffness, rank margin)
    s, ds = s0, 1.0 - s0
    reasons, trust_steps = [], []
    steps = attempts = 0
    tried_trust_region = False
    kin_start = kin  # the start point's kinematics, still those of ``data``
    while s < 1.0:
        cur = points[-1]
        if kin_start is not None:
            kin, kin_start = kin_start, None
        else:
            kin = susp.kinematics(cur.eq.q, data)
        tv, tl = _tangent(path, cur.prob, kin, cur.diag)
        if tv is None:
            reasons.append("singular")
            return _stall_result(path, points, s, ds, reasons, opts, total_iters, steps, origin=origin)
        if not history or history[-1][0] != s:
            history.append(_indicators(susp, cur, tv))
        vmax, wmax = _rate_limits(susp, kin, tv, cur.pose)
        ds_cfg = min(step_m / vmax if vmax > 0 else math.inf, step_rad / wmax if wmax > 0 else math.inf)
        while True:
            attempts += 1
            if attempts > opts.max_continuation_steps:
                reasons.append("steps")
                return _stall_result(path, points, s, ds, reasons, opts, total_iters, steps, origin=origin)
            ds_try = min(ds, ds_cfg, 1.0 - s)
            s_new = 1.0 if 1.0 - (s + ds_try) < 1e-12 else s + ds_try
            prob_new = path.problem(s_new)
            q_pred = pin.integrate(susp.model, cur.eq.q, (s_new - s) * tv)
            lam_pred = cur.eq.multipliers + (s_new - s) * tl
            curved = _extrapolated(susp, cur, trail, s_new - s, tv, tl)
            if curved is not None:  # the step from the curve through the points behind
                ok, msg, it, diag = _newton(prob_new, _Iterate(*curved), corrector)
                total_iters += it.iterations
                why, new = _accept(path, cur, s_new, prob_new, ok, msg, it, diag, opts, sign0, data)
            if curved is None or new is None:  # the tangent's own (first-order) predictor
                ok, msg, it, diag = _newton(prob_new, _Iterate(q_pred, lam_pred), corrector)
                total_iters += it.iterations
                why, new = _accept(path, cur, s_new, prob_new, ok, msg, it, diag, opts, sign0, data)
            stalling = path.relative_width(s, 0.5 * ds_try) < 0.5 * opts.limit_tolerance or ds_try < 2e-10
            if new is None and why == "newton" and stalling and not tried_trust_region \
                    and _classify(reasons + [why], history) == "no-convergence":
                # Newton from the predictor keeps failing where nothing says fold, lock-up or
                # instability: one try with a trust-region corrector on the merit
                tried_trust_region = True
                ok, msg, it, diag = _trust_region(prob_new, q_pred, lam_pred, opts)
                total_iters += it.iterations
                why, new = _accept(path, cur, s_new, prob_new, ok, msg, it, diag, opts, sign0, data)
                if new is not None:
                    trust_steps.append(s_new)
            if new is not None:
                trail = [(cur.s, cur.eq.q, cur.eq.multipliers)] + trail[:1]
                points.append(new)
                points = points[-3:]
                steps += 1
                s = s_new
                ds = min(2.0 * ds_try, 1.0)
                reasons = []
                tried_trust_region = False
                break
            reasons.append(why)
            ds = 0.5 * ds_try
            if path.relative_width(s, ds) < 0.5 * opts.limit_tolerance or ds < 1e-10:
                res = _stall_result(path, points, s, 2.0 * ds, reasons, opts, total_iters, steps, origin=origin,
                                    history=history, tangent=tv)
                return replace(res, notes=_trust_notes(trust_steps)) if trust_steps else res
    last = points[-1]
    polished, iters = _polish(path, last, opts)
    message = "converged" if steps <= 1 else f"converged (path of {steps} steps from {origin})"
    notes = _trust_notes(trust_steps)
    if notes:
        message += "; " + "; ".join(notes)
    res = replace(polished, iterations=total_iters + iters, message=message, path_steps=steps,
                  notes=tuple(notes))
    if trail and not path.preload_ramp:  # for a warm start from this result: the points before it
        res._memo["behind"] = [(path.inputs(sb), qb, lb) for sb, qb, lb in trail]
    return res


def _points_behind(path: _Path, sigma: float, warm: Equilibrium):
    """``[(s, q, lambda), ...]`` on ``path`` of the points the warm start was reached from,
    nearest first, as long as they lie on this path before the warm start, each before the
    one in front of it (a sweep's last points); [] when there are none."""
    out = []
    front = sigma
    for inputs, q, lam in warm._memo.get("behind", ()):
        if len(lam) != len(warm.multipliers):
            break
        s_b = _on_segment(path.start, path.target, inputs, ends=(path._iv0, path._iv1))
        if s_b is None or not s_b < front:
            break
        out.append((s_b, q, lam))
        front = s_b
    return out


#: the step ahead of an extrapolated prediction, at most this many times the step behind
EXTRAPOLATION_REACH = 3.0


def _extrapolated(susp, cur: _Point, trail, h: float, tv, tl):
    """The predictor on the polynomial ``x(t) = tv t + a t^2 (+ b t^3)`` in the chart at the
    current point (``x`` the configuration's tangent-space offset from it, ``t`` the path
    parameter from here) that has the exact tangent ``tv`` here and passes through the one
    or two accepted points behind (``trail``, nearest first); the multipliers likewise.
    Along a smooth path its error is of third (fourth) order in the step where the tangent
    predictor's is of second, so the corrector starts closer (one Newton iteration fewer
    per sweep point). Returns ``(q, lambda)``, or None without a point behind or when the
    step would reach further than :data:`EXTRAPOLATION_REACH` times the step behind."""
    if not trail:
        return None
    q0, lam0 = cur.eq.q, cur.eq.multipliers
    s1, q1, lam1 = trail[0]
    h1 = cur.s - s1
    if not h1 > 0.0 or h > EXTRAPOLATION_REACH * h1 or len(lam1) != len(tl):
        return None
    e1 = pin.difference(susp.model, q0, q1) + h1 * tv  # x(-h1) minus its tangent part
    f1 = lam1 - lam0 + h1 * tl
    if len(trail) > 1 and len(trail[1][2]) == len(tl) and trail[1][0] < s1:
        s2, q2, lam2 = trail[1]
        g = cur.s - s2
        e2 = pin.difference(susp.model, q0, q2) + g * tv
        f2 = lam2 - lam0 + g * tl
        # [h1^2, -h1^3; g^2, -g^3] [a; b] = [e1; e2]
        det = h1 * h1 * g * g * (h1 - g)
        a, b = (h1 ** 3 * e2 - g ** 3 * e1) / det, (h1 * h1 * e2 - g * g * e1) / det
        al, bl = (h1 ** 3 * f2 - g ** 3 * f1) / det, (h1 * h1 * f2 - g * g * f1) / det
        x = h * tv + (h * h) * a + h ** 3 * b
        lam = lam0 + h * tl + (h * h) * al + h ** 3 * bl
    else:
        x = h * tv + (h / h1) ** 2 * e1
        lam = lam0 + h * tl + (h / h1) ** 2 * f1
    return pin.integrate(susp.model, q0, x), lam


def _trust_notes(trust_steps) -> tuple:
    if not trust_steps:
        return ()
    return (f"a trust-region corrector carried {len(trust_steps)} path step(s) (first at "
            f"{100 * trust_steps[0]:.2f} % of the way) where Newton from the predictor failed",)


def _accept(path, cur: _Point, s_new, prob_new, ok, msg, it, diag, opts, sign0, data):
    """(reason, None) for a rejected correction, ("", point) for an accepted one: converged,
    stable, full rank, on the design assembly branch, within twice the step limits."""
    if not ok:
        return "newton", None
    susp = path.susp
    new = _finish(prob_new, path.inputs(s_new), it, ok, msg, diag, opts)
    if new.status != "ok":
        return new.status, None
    kin_new = susp.kinematics(new.q, data)
    if sign0 and _sign_of(susp, kin_new, prob_new, diag["J"]) != sign0:
        return "branch", None
    pose = _pose(susp, kin_new)
    new._memo[("pose", new.q.tobytes())] = pose
    moved, turned = _motion(cur.pose, pose)
    if moved > 2e-3 * opts.path_step_mm or turned > 2.0 * math.radians(opts.path_step_deg):
        return "motion", None
    return "", _Point(s_new, new, diag, pose, prob_new)


def _trust_region(prob, q0, lam0, opts):
    """A trust-region (scipy ``least_squares``, 'trf') solve of the scaled residual
    ``[r / (F_ref s); phi / L_REF]`` in the chart at ``q0``, then Newton to verify and polish.
    Returns what :func:`_newton` returns."""
    import scipy.optimize

    susp = prob.susp
    nv, m = susp.nv, prob.m
    data = susp.scratch_data()
    memo = {}

    def evaluate(x):
        key = x.tobytes()
        if key not in memo:
            memo.clear()
            q = pin.integrate(susp.model, q0, x[:nv])
            lam = x[nv:]
            _, g, H, phi, J = prob.assemble(susp.kinematics(q, data), lam)
            memo[key] = (g + J.T @ lam, phi, H, J)
        return memo[key]

    def fun(x):
        r, phi, _, _ = evaluate(x)
        return np.concatenate([r * prob.r_weight, phi * prob.phi_weight])

    def jac(x):
        _, _, H, J = evaluate(x)
        top = np.hstack([H, J.T]) * prob.r_weight[:, None]
        bottom = np.hstack([J, np.zeros((m, m))]) * prob.phi_weight
        return np.vstack([top, bottom])

    try:
        sol = scipy.optimize.least_squares(fun, np.concatenate([np.zeros(nv), lam0]), jac=jac, method="trf",
                                           xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=100)
    except (ValueError, np.linalg.LinAlgError) as exc:
        return False, f"trust region failed: {exc}", _Iterate(q0, lam0), None
    q = pin.integrate(susp.model, q0, sol.x[:nv])
    ok, msg, it, diag = _newton(prob, _Iterate(q, sol.x[nv:].copy()), opts)
    return ok, msg, _Iterate(it.q, it.lam, it.iterations + int(sol.nfev)), diag


def _polish(path, point: _Point, opts):
    """One more Newton step at the end of a path, from the converged point's own tangent,
    kept when it lowers the residual: the answer is then at round-off and does not depend
    on the route (steps, warm starts) that reached it. Nothing to do when the corrector
    already reached round-off."""
    d, prob = point.diag, point.prob
    floor = opts.tolerance * 1e-3
    if (np.max(np.abs(d["r"] * prob.r_weight), initial=0.0) < floor
            and np.max(np.abs(d["phi"]), initial=0.0) * prob.phi_weight < floor):
        return point.eq, 0
    q, lam = point.eq.q, point.eq.multipliers
    if d["active"]:  # a stop is active: the Newton loop keeps its active set
        ok, msg, it, diag = _newton(prob, _Iterate(q.copy(), lam.copy()), replace(opts, max_iterations=2),
                                    polish=1)
    else:
        dv, lam_all, _, _ = _kkt_step(prob, d["H"], d["J"], d["r"] - d["J"].T @ lam, d["phi"], q, [])
        if not np.all(np.isfinite(dv)):
            return point.eq, 0
        trial = _Iterate(pin.integrate(prob.susp.model, q, dv), lam_all[:prob.m].copy())
        ok, msg, it, diag = _newton(prob, trial, replace(opts, max_iterations=0))
        it = _Iterate(it.q, it.lam, 1)
    if not ok or not diag["merit"] < d["merit"]:
        return point.eq, 0
    # a round-off move: the converged point's stability check stands for it
    diag["reduced"] = d["reduced"]
    r, phi = diag["r"], diag["phi"]
    res = replace(point.eq, q=it.q, multipliers=it.lam, residual=diag["merit"],
                  force_residual=float(np.max(np.abs(r / prob.susp.coordinate_scale), initial=0.0)),
                  constraint_residual=float(np.max(np.abs(phi), initial=0.0)), tangent=(diag["H"], diag["J"]),
                  active_bounds=tuple(b for b, _ in diag["active"]),
                  bound_multipliers=tuple(float(x) for x in diag["mu"]), _diag=diag, _memo={})
    return res, it.iterations


class _Indicators:
    """(s, 1 / |tangent|, stiffness along the tangent, softest reduced stiffness, rank
    margin) at a point, in scaled coordinates, read by index. At a turning point of the path
    the tangent grows without bound (``1 / |tangent| -> 0``); at a dead centre the rank
    margin goes to zero as well. The last two come from the point's reduced tangent when
    first read (only a stalled path reads them)."""

    __slots__ = ("_head", "_red")

    def __init__(self, head, red):
        self._head, self._red = head, red

    def __getitem__(self, k):
        if k < 3:
            return self._head[k]
        red = self._red
        if red is None:
            return math.nan
        if k == 3:
            return float(red.eigenvalues[0]) if len(red.eigenvalues) else math.nan
        return red.rank_margin


def _indicators(susp, point: _Point, tv):
    """The :class:`_Indicators` of a point along its path tangent ``tv``."""
    y = tv / susp.coordinate_scale
    ny = float(np.linalg.norm(y))
    H = point.diag["H"]
    Hs = H * susp.coordinate_scale[:, None] * susp.coordinate_scale[None, :]
    kappa = float(y @ (0.5 * (Hs + Hs.T)) @ y) / (ny * ny) if ny > 0 else math.nan
    return _Indicators((point.s, 1.0 / ny if ny > 0 else math.inf, kappa), point.diag.get("reduced"))


def _ratio(history, col):
    vals = [h[col] for h in history if np.isfinite(h[col])]
    if len(vals) < 2 or max(vals) <= 0:
        return math.inf
    return vals[-1] / max(vals)


def _classify(reasons, history) -> str:
    """What stopped the path: ``fold``, ``lock-up``, ``unstable`` or ``no-convergence``.
    A corrector that lands on another assembly branch or loses the constraint rank says
    lock-up; one that lands on an unstable point says unstable; otherwise the trend of the
    last points decides: the rank margin falling toward zero is a dead centre, the tangent
    growing without bound a fold (the load's turning point), the softest stiffness falling
    toward zero an instability."""
    if "lock-up" in reasons or "branch" in reasons:
        return "lock-up"
    if _ratio(history, 4) < 0.3:
        return "lock-up"
    if _ratio(history, 1) < 0.3:
        return "fold"
    if "unstable" in reasons or _ratio(history, 3) < 0.3:
        # the motion losing its stiffness is the path's own (the stiffness along the tangent
        # is the softest one: with one free motion always): the load's turning point, a fold
        return "fold" if _softest_is_the_path(history) else "unstable"
    return "no-convergence"


def _softest_is_the_path(history, rel: float = 0.05) -> bool:
    """True when, at the last point, the stiffness along the path tangent is within ``rel``
    of the softest reduced stiffness (the Rayleigh quotient of the tangent equals the lowest
    eigenvalue only along its eigenvector), both positive."""
    if not history:
        return False
    k_path, k_min = history[-1][2], history[-1][3]
    return bool(np.isfinite(k_path) and np.isfinite(k_min) and 0.0 < k_min and k_path <= (1.0 + rel) * k_min)


def _stall_result(path, points, s, ds_fail, reasons, opts, total_iters, steps, *, origin, history=(),
                  tangent=None) -> Equilibrium:
    """The result where the path stops short of s = 1: the last equilibrium reached, the
    status and the limit there."""
    susp = path.susp
    last = points[-1]
    eq = last.eq
    kind = eq.status if eq.status in ("unstable", "lock-up") else _classify(reasons, list(history))
    target = path.target
    kin = susp.kinematics(eq.q)
    width = path.relative_width(s, ds_fail)
    reached = (_describe_inputs(path.inputs(s)) if not path.preload_ramp
               else f"{100 * s:.1f} % of the spring preload and design load")
    limit = {"kind": kind, "fraction": s, "bracket": (s, min(1.0, s + ds_fail)), "inputs": path.inputs(s)}
    red = last.diag.get("reduced")
    where = f"{100 * s:.2f} % of the way from {origin} to the requested inputs (at {reached})"
    snap = None
    if kind == "fold":
        k_path = history[-1][2] if history else math.nan
        text = f"{k_path * 1e-3:.4g} N/mm" if np.isfinite(k_path) else "unknown"
        snap = _snap_direction(susp, kin, tangent)
        limit["snap"] = snap
        message = (f"fold: no equilibrium on the design branch past {where}; the load along the path reaches "
                   f"its limit there (bracketed to {100 * width:.2g} % of the inputs) with a stiffness along "
                   f"the path of {text}; beyond it the suspension would snap through in {snap}; the last "
                   "equilibrium reached is returned")
    elif kind == "lock-up":
        rm = eq.rank_margin
        detail = _lockup_text(last.prob, red) if red is not None else ""
        message = (f"lock-up: the linkage reaches a dead centre at {where}: the constraint rows lose rank "
                   f"(rank margin {rm:.3g}); {detail}; the last equilibrium reached is returned")
    elif kind == "unstable":
        mode_text = ""
        if red is not None and len(red.eigenvalues):
            text, stiff = _stiffness_text(susp, kin, red, 0)
            mode_text = f"{text}, stiffness {stiff}"
            limit["mode"] = text
        first = " the start of the path is itself unstable:" if s == points[0].s and len(points) == 1 else ""
        message = (f"unstable:{first} the equilibrium loses its stability at {where}: {mode_text}; the last "
                   "equilibrium reached is returned")
    else:
        message = (f"no convergence: the path could not be followed past {where} "
                   f"(last failure: {reasons[-1] if reasons else 'none'}); the last equilibrium reached is returned")
    res = replace(eq, inputs=target, converged=False, status=kind, message=message, iterations=total_iters,
                  last_equilibrium=eq, reached_fraction=s, limit=limit, path_steps=steps)
    if kind == "fold" and opts.snap_through and not path.preload_ramp:
        beyond = _snap_through(path, eq, opts)
        if beyond is not None:
            res = replace(res, snap_through=beyond, message=res.message + "; an equilibrium beyond the "
                          "snap-through exists (snap_through, information only)")
    return res


def _snap_direction(susp, kin, tangent) -> str:
    """``bump`` or ``rebound``: where the wheel centre goes as the path runs into the fold."""
    if tangent is None:
        return "an unknown direction"
    from .kinematics import point_jacobian

    best = 0.0
    for c in susp.corners:
        U, W = kin.body(c.wheel.joint)
        dz = float(point_jacobian(U, W, kin.oMf[c.wheel.centre_frame].translation)[2] @ tangent)
        if abs(dz) > abs(best):
            best = dz
    return "bump" if best > 0 else "rebound"


def _snap_through(path, eq, opts) -> Equilibrium | None:
    """A stable equilibrium of the requested inputs on the design assembly branch beyond
    the fold, by a globalised Newton solve from the fold (information only)."""
    susp = path.susp
    prob = path.problem(1.0)
    ok, msg, it, diag = _newton(prob, _Iterate(eq.q.copy(), eq.multipliers.copy()), opts)
    if not ok:
        return None
    res = _finish(prob, path.target, it, ok, msg, diag, opts)
    if res.status != "ok":
        return None
    kin = susp.kinematics(res.q)
    sign0 = design_sign(susp)
    if sign0 and _sign_of(susp, kin, prob, diag["J"]) != sign0:
        return None
    return replace(res, converged=False, status="snap-through",
                   message="the equilibrium beyond the snap-through (information, not the answer)")


__all__ = ["solve_path", "start_inputs", "design_state", "design_sign"]
