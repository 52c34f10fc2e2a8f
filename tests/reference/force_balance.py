"""Independent reference solver for the static equilibrium of a five-link corner.

Written from scratch for the tests; it shares no code with ``kcsusp`` (it does not
import it) and depends only on numpy and the standard library (``tomllib``).

Two entry points:

``reference_equilibrium(toml_path, ...)``
    Full nonlinear static equilibrium in maximal coordinates (see "Formulation").

``thesis_force_balance(hp_mm, ...)``
    The thesis's linear force balance (eqs. 3.17 / 3.18, section 3.3), generalised to
    3D, for the KINEMATIC model at a given pose: an 8x8 linear system.

Frames and units
----------------
Global ISO frame (x forward, y left, z up), chassis fixed, no gravity.  Inputs and
outputs are in mm, N, N*m and deg (the unit is in every key); everything inside is SI
(m, N, N*m, rad, N/m, N*m/rad).

Formulation (``reference_equilibrium``)
---------------------------------------
Six moving rigid bodies: the knuckle and the five links (upper_front, upper_rear,
lower_front, lower_rear, tierod).  Each body ``b`` has a reference point (knuckle: the
wheel centre; link: its inner point) at ``x_b`` and an orientation
``R_b = exp([phi_b]x)`` relative to its design orientation, so a material point with
design position ``P`` sits at ``x_b + R_b (P - X_b)``.  Unknowns: the 36 pose
coordinates ``(x_b, phi_b)`` plus one Lagrange multiplier per scalar joint constraint,
each multiplier being a physical force or torque:

* ball joint link/knuckle at every ``*_outer`` point: constraint
  ``p_link(outer) - p_knuckle(outer) = 0`` (3); multiplier = force the link applies
  to the knuckle (world, N); the link takes the opposite force at the same point.
* universal joint at a link's inner end (kinematic mode, or no bushing in the file):
  ``e = unit(outer - inner)``, ``a1 = unit(e x z)`` fixed in the chassis (or rack),
  ``a2 = unit(e x a1)`` fixed in the link, both at design.  Constraints: inner point
  = chassis point (3; the tierod's chassis point is ``tierod_inner + [0, rack, 0]``)
  and ``a1 . (R_link a2) = 0`` (1).  Multipliers: force chassis->link at the inner
  point (3) and a torque ``mu * n``, ``n = a1 x (R_link a2)``, on the link (1).
* linear 6-DoF bushing (compliant mode and a ``[bushings.<link>_inner]`` block):
  no multiplier; frame I fixed on the chassis (``R_I = Rz Ry Rx`` from
  ``orientation_zyx``), frame J on the link (``R_J = R_link R_I``), ``d = R_I^T (p_J -
  p_I)``, ``theta = log3(R_I^T R_J)``, ``V = 1/2 d.Kt d + 1/2 theta.Kr theta``.  Wrench
  on the link, at ``p_J``: ``f = -R_I Kt d``, ``m = -R_J Jr^-1(theta)^T Kr theta``
  (the exact derivative of V with respect to a small world rotation of the link
  about ``p_J``; ``Jr`` is the right Jacobian of SO(3)).
* coil spring spring_upper (chassis) -> spring_lower (material point of the
  ``[spring].body`` link): compression ``S = k (L0 - L)``; force ``S * unit(lower -
  upper)`` on the link at spring_lower.
* loads on the knuckle: ``F`` at the contact point of the current pose
  (``load_point="moving"``, non-conservative) or at the knuckle-fixed point that was
  the contact point at design (``"fixed"``); moment ``M``; ``traction`` (+x) at WC;
  optional rig ``WC_z = WC_z,design + wheel_travel`` whose multiplier is a vertical
  force on the knuckle at WC (``rig_force_N``, +z = the rig pushes the wheel up).

Equations: for every moving body the force balance (3) and the moment balance about
its current reference point (3), in world axes, plus all constraints.  The square
system is solved by Newton's method on a scaled system (variables in mm, mrad, kN;
residuals in kN, 100 N*m, mm, mrad) with a central finite-difference Jacobian
(evaluated in one vectorised batch) and a backtracking line search, started from the
design pose; if that fails, by continuation from the design load state.  Nothing is
minimised, so the non-conservative moving-point load is handled exactly.

Free length: ``[spring].design_load`` (N) = the vertical load at the design contact
point that holds the design pose in the kinematic model; ``S_design`` from
``thesis_force_balance`` at design, ``L0 = L_design + S_design / k``.  Alternatively
``free_length`` (length unit) or ``preload`` (N, compression at design).

Sides: the hardpoints in the file are for the file's ``[model].side``;
``side_override`` (``"left"``/``"right"``) mirrors ``y -> -y`` when it differs
(bushing frames as ``Rz(-z) Ry(y) Rx(-x)``, ``s = -1`` in the wheel-axis formula).
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np

LINKS = ("upper_front", "upper_rear", "lower_front", "lower_rear", "tierod")
TWO_FORCE_LINKS = ("upper_front", "upper_rear", "lower_front", "tierod")
_Z = np.array([0.0, 0.0, 1.0])
_I3 = np.eye(3)

_LENGTH = {"m": 1.0, "mm": 1e-3, "cm": 1e-2}
_FORCE = {"N": 1.0, "kN": 1e3}
_ANGLE = {"rad": 1.0, "deg": math.pi / 180.0}
_ROT_STIFF = {
    "N*m/rad": 1.0,
    "N*mm/rad": 1e-3,
    "N*m/deg": 180.0 / math.pi,
    "N*mm/deg": 1e-3 * 180.0 / math.pi,
}


# ----------------------------------------------------------------------------- SO(3)
def hat(v):
    """Skew matrix of ``v`` (shape (..., 3) -> (..., 3, 3)): ``hat(a) @ b = a x b``."""
    v = np.asarray(v, dtype=float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1] = -v[..., 2]
    out[..., 0, 2] = v[..., 1]
    out[..., 1, 0] = v[..., 2]
    out[..., 1, 2] = -v[..., 0]
    out[..., 2, 0] = -v[..., 1]
    out[..., 2, 1] = v[..., 0]
    return out


def exp_so3(phi):
    """Rotation matrix of rotation vector ``phi`` (batched, Rodrigues)."""
    phi = np.asarray(phi, dtype=float)
    t2 = np.sum(phi * phi, axis=-1)
    t = np.sqrt(t2)
    small = t < 1e-4
    ts = np.where(small, 1.0, t)
    a = np.where(small, 1.0 - t2 / 6.0 + t2 * t2 / 120.0, np.sin(ts) / ts)
    b = np.where(small, 0.5 - t2 / 24.0 + t2 * t2 / 720.0, 2.0 * np.sin(0.5 * ts) ** 2 / ts**2)
    k = hat(phi)
    return _I3 + a[..., None, None] * k + b[..., None, None] * (k @ k)


def log_so3(r):
    """Rotation vector of rotation matrix ``r`` (batched; angles < pi - 1e-3)."""
    r = np.asarray(r, dtype=float)
    w = 0.5 * np.stack(
        [r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]],
        axis=-1,
    )
    s = np.linalg.norm(w, axis=-1)
    c = 0.5 * (np.trace(r, axis1=-2, axis2=-1) - 1.0)
    if np.any((c < 0) & (s < 1e-3)):
        raise ValueError("log_so3: rotation too close to pi")
    t = np.arctan2(s, c)
    small = s < 1e-4
    ss = np.where(small, 1.0, s)
    f = np.where(small, 1.0 + t * t / 6.0 + 7.0 * t**4 / 360.0, t / ss)
    return f[..., None] * w


def jr_inv(theta):
    """Inverse right Jacobian of SO(3): ``log(exp(theta) exp(d)) ~ theta + Jr^-1 d``.

    ``Jr^-1 = I + 1/2 [theta] + (1/t^2 - (1 + cos t) / (2 t sin t)) [theta]^2``, t = |theta|,
    with its Taylor series ``1/12 + t^2/720 + t^4/30240`` for small t.
    """
    theta = np.asarray(theta, dtype=float)
    t2 = np.sum(theta * theta, axis=-1)
    t = np.sqrt(t2)
    small = t < 1e-3
    ts = np.where(small, 1.0, t)
    c = np.where(
        small,
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0,
        1.0 / ts**2 - (1.0 + np.cos(ts)) / (2.0 * ts * np.sin(ts)),
    )
    k = hat(theta)
    return _I3 + 0.5 * k + c[..., None, None] * (k @ k)


def rot_zyx(z, y, x):
    """``Rz(z) @ Ry(y) @ Rx(x)`` (radians)."""
    cz, sz, cy, sy, cx, sx = math.cos(z), math.sin(z), math.cos(y), math.sin(y), math.cos(x), math.sin(x)
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1.0]])
    ry = np.array([[cy, 0, sy], [0, 1.0, 0], [-sy, 0, cy]])
    rx = np.array([[1.0, 0, 0], [0, cx, -sx], [0, sx, cx]])
    return rz @ ry @ rx


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


# ----------------------------------------------------------------------------- bushing
def bushing_energy(p_i, r_i, kt, kr, p_j, r_j):
    """Potential (J) of a linear 6-DoF bushing; SI inputs, ``kt``/``kr`` diagonals."""
    d = r_i.T @ (np.asarray(p_j) - np.asarray(p_i))
    th = log_so3(r_i.T @ r_j)
    return 0.5 * d @ (np.asarray(kt) * d) + 0.5 * th @ (np.asarray(kr) * th)


def bushing_wrench(p_i, r_i, kt, kr, p_j, r_j):
    """Wrench the bushing applies to body J (batched over leading axes).

    Returns ``(f, m, d, theta)``: force ``f = -R_I Kt d`` (world, acts at ``p_j``),
    moment ``m = -R_J Jr^-1(theta)^T Kr theta`` (world), deflection ``d`` and rotation
    vector ``theta`` (both in frame I, SI).
    """
    p_j = np.asarray(p_j, dtype=float)
    r_j = np.asarray(r_j, dtype=float)
    kt = np.asarray(kt, dtype=float)
    kr = np.asarray(kr, dtype=float)
    d = np.einsum("ji,...j->...i", r_i, p_j - p_i)
    e = np.einsum("ji,...jk->...ik", r_i, r_j)
    th = log_so3(e)
    f = -np.einsum("ij,...j->...i", r_i, kt * d)
    jinv = jr_inv(th)
    m_body = np.einsum("...ji,...j->...i", jinv, kr * th)  # Jr^-T Kr theta
    m = -np.einsum("...ij,...j->...i", r_j, m_body)
    return f, m, d, th


# ----------------------------------------------------------------------------- model
def _wheel_axis(toe, camber, s):
    return np.array([math.cos(camber) * math.sin(toe), s * math.cos(camber) * math.cos(toe), -math.sin(camber)])


def _contact_point(wc, a, radius):
    """``CP = WC - R * unit(z - (z.a) a)`` (batched over leading axes)."""
    v = _Z - a[..., 2:3] * a
    return wc - radius * v / np.linalg.norm(v, axis=-1, keepdims=True)


def universal_axes_design(inner, outer):
    """Design universal-joint axes ``(a1, a2)`` of a link from its design points.

    ``e = unit(outer - inner)``, ``a1 = unit(e x z)`` (fixed in the chassis),
    ``a2 = unit(e x a1)`` (fixed in the link).  Units of the points do not matter.
    """
    e = _unit(np.asarray(outer, float) - np.asarray(inner, float))
    a1 = _unit(np.cross(e, _Z))
    a2 = _unit(np.cross(e, a1))
    return a1, a2


def load_model(toml_path, side_override=None):
    """Read a five_link model file into an SI dictionary (no kcsusp code involved)."""
    with open(toml_path, "rb") as fh:
        data = tomllib.load(fh)
    mdl = data["model"]
    if mdl.get("template") != "five_link":
        raise NotImplementedError(f"reference solver supports five_link only, not {mdl.get('template')!r}")
    units = mdl["units"]
    lu = _LENGTH[units["length"]]
    fu = _FORCE[units["force"]]
    au = _ANGLE[units["angle"]]
    ru = _ROT_STIFF[units["rotational_stiffness"]]
    file_side = mdl.get("side", "left")
    side = side_override or file_side
    if side not in ("left", "right") or file_side not in ("left", "right"):
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    mirror = side != file_side
    s = 1.0 if side == "left" else -1.0
    mir = np.array([1.0, -1.0, 1.0]) if mirror else np.ones(3)

    hp = {k: np.asarray(v, dtype=float) * lu * mir for k, v in data["hardpoints"].items()}
    needed = [f"{l}_{e}" for l in LINKS for e in ("inner", "outer")] + ["spring_upper", "spring_lower", "wheel_centre"]
    missing = [n for n in needed if n not in hp]
    if missing:
        raise ValueError(f"missing hardpoints: {missing}")

    wh = data["wheel"]
    radius = float(wh["radius"]) * lu
    toe = float(wh.get("toe", 0.0)) * au
    camber = float(wh.get("camber", 0.0)) * au
    a0 = _wheel_axis(toe, camber, s)

    sp = data["spring"]
    body = sp.get("body", "lower_rear")
    if body not in LINKS:
        raise NotImplementedError(f"spring body {body!r} not supported (links only)")
    k = float(sp["rate"]) * fu / lu
    given = [key for key in ("design_load", "free_length", "preload") if key in sp]
    if len(given) != 1:
        raise ValueError(f"[spring] needs exactly one of design_load / free_length / preload, got {given}")

    bushings = {}
    for name, blk in data.get("bushings", {}).items():
        if not name.endswith("_inner") or name[: -len("_inner")] not in LINKS:
            raise NotImplementedError(f"bushing {name!r}: only <link>_inner bushings are supported")
        if "orientation_zyx" not in blk and any(key in blk for key in ("x_axis", "z_axis", "axes")):
            raise NotImplementedError(f"bushing {name!r}: axis-vector orientation not supported")
        kt = np.asarray(blk["k_trans"], dtype=float) * fu / lu
        kr = np.asarray(blk["k_rot"], dtype=float) * ru
        if not (np.all(np.isfinite(kt)) and np.all(np.isfinite(kr))):
            raise NotImplementedError(f"bushing {name!r}: infinite rates not supported")
        zyx = np.asarray(blk.get("orientation_zyx", [0.0, 0.0, 0.0]), dtype=float) * au
        if mirror:
            zyx = zyx * np.array([-1.0, 1.0, -1.0])
        bushings[name] = {
            "link": name[: -len("_inner")],
            "kt": kt,
            "kr": kr,
            "R_I": rot_zyx(*zyx),
            "p_I": hp[name].copy(),
        }

    model = {
        "path": str(toml_path),
        "side": side,
        "s": s,
        "hp": hp,
        "radius": radius,
        "a0": a0,
        "cp_design": _contact_point(hp["wheel_centre"], a0, radius),
        "spring_body": body,
        "k_spring": k,
        "bushings": bushings,
        "universal": {l: universal_axes_design(hp[f"{l}_inner"], hp[f"{l}_outer"]) for l in LINKS},
    }
    l_design = float(np.linalg.norm(hp["spring_lower"] - hp["spring_upper"]))
    mm = {n: v * 1e3 for n, v in hp.items()}
    # spring compression per newton of vertical design-contact-point load, at design
    unit_fb = thesis_force_balance(
        mm,
        force_N=(0.0, 0.0, 1.0),
        moment_Nm=(0.0, 0.0, 0.0),
        load_point_mm=model["cp_design"] * 1e3,
        spring_upper_mm=mm["spring_upper"],
        spring_lower_mm=mm["spring_lower"],
        universal_axes=model["universal"][body] if body == "lower_rear" else None,
    )
    s_per_n = unit_fb["spring_force_N"]
    if "design_load" in sp:
        design_load = float(sp["design_load"]) * fu
        s_design = s_per_n * design_load
    elif "preload" in sp:
        s_design = float(sp["preload"]) * fu
        design_load = s_design / s_per_n
    else:
        s_design = k * (float(sp["free_length"]) * lu - l_design)
        design_load = s_design / s_per_n
    model["spring_length_design"] = l_design
    model["spring_force_design"] = s_design
    model["design_load"] = design_load
    model["free_length"] = l_design + s_design / k
    return model


# ----------------------------------------------------------------------------- thesis
def thesis_force_balance(
    hp_mm,
    *,
    force_N,
    moment_Nm,
    load_point_mm,
    spring_upper_mm,
    spring_lower_mm,
    universal_axes=None,
):
    """Linear force balance of the kinematic five-link corner at a GIVEN pose.

    The thesis's eqs. 3.17 (knuckle) and 3.18 (lower control arm), generalised to 3D.

    Parameters
    ----------
    hp_mm : dict
        Hardpoint positions of the pose, mm, global: ``<link>_inner`` and
        ``<link>_outer`` for the five links (``tierod_inner`` already shifted by the
        rack).  ``spring_*`` entries in it are ignored (pass them explicitly).
    force_N, moment_Nm : 3-vectors
        Load on the knuckle (N, N*m, global); the force acts at ``load_point_mm``.
    spring_upper_mm, spring_lower_mm : 3-vectors
        Spring seats at the pose (spring_lower is a point of the lower_rear link).
    universal_axes : (a1, a2) or None
        The lower_rear inner universal joint at the pose: ``a1`` fixed in the chassis
        (its design value), ``a2`` the link-fixed axis rotated into the pose.  The
        joint transmits torque only along ``a1 x a2``.  ``None`` evaluates the design
        definition (``a1 = unit(e x z)``, ``a2 = unit(e x a1)``) on the given points,
        which is exact at the design pose only; for another pose pass
        ``reference_equilibrium(...)["universal_axes"]["lower_rear"]``.

    Unknowns (8): axial forces ``T`` of upper_front, upper_rear, lower_front, tierod
    (tension positive; the link pulls the knuckle with ``-T unit(outer - inner)``),
    the force ``F_lr`` (3) the lower_rear link applies to the knuckle at
    lower_rear_outer, and the spring compression ``S`` (positive = pushes the seats
    apart; the spring pushes the link with ``S unit(lower - upper)``).
    Equations (8): knuckle force balance (3), knuckle moment balance about
    lower_rear_outer (3, as the thesis takes it about P6), and the lower_rear moment
    balance about its inner point projected on ``a1`` and ``a2`` (2).

    Returns a dict: ``axial_forces_N`` {link: T}, ``link_forces_N`` {link: force on
    the knuckle, N, world} (all five links), ``lower_rear_force_N`` (= F_lr),
    ``spring_force_N`` (S), ``universal_torque_Nm`` (torque of the lower_rear
    universal joint on the link, world vector), ``lower_rear_inner_force_N`` (chassis
    on link), ``condition_number`` (2-norm, of the SI matrix: N and N*m rows, m
    levers), ``matrix``, ``rhs``, ``solution``.
    """
    p = {k: np.asarray(v, dtype=float) * 1e-3 for k, v in hp_mm.items()}
    f = np.asarray(force_N, dtype=float)
    mo = np.asarray(moment_Nm, dtype=float)
    pl = np.asarray(load_point_mm, dtype=float) * 1e-3
    su = np.asarray(spring_upper_mm, dtype=float) * 1e-3
    sl = np.asarray(spring_lower_mm, dtype=float) * 1e-3
    lri, lro = p["lower_rear_inner"], p["lower_rear_outer"]
    if universal_axes is None:
        a1, a2 = universal_axes_design(lri, lro)
    else:
        a1, a2 = (np.asarray(v, dtype=float) for v in universal_axes)
    c = lro  # knuckle moment reference point (thesis: P6)
    a = np.zeros((8, 8))
    b = np.zeros(8)
    dirs = {}
    for j, name in enumerate(TWO_FORCE_LINKS):
        e = _unit(p[f"{name}_outer"] - p[f"{name}_inner"])
        dirs[name] = e
        a[0:3, j] = -e
        a[3:6, j] = np.cross(p[f"{name}_outer"] - c, -e)
    a[0:3, 4:7] = _I3
    lever = lro - lri
    u = _unit(sl - su)
    rs = sl - lri
    for row, ax in ((6, a1), (7, a2)):
        a[row, 4:7] = -ax @ hat(lever)  # ax . (lever x (-F_lr))
        a[row, 7] = ax @ np.cross(rs, u)
    b[0:3] = -f
    b[3:6] = -(mo + np.cross(pl - c, f))
    x = np.linalg.solve(a, b)
    f_lr = x[4:7]
    s = x[7]
    n = _unit(np.cross(a1, a2))
    m_other = np.cross(lever, -f_lr) + np.cross(rs, s * u)
    mu = -n @ m_other
    return {
        "axial_forces_N": {name: float(x[j]) for j, name in enumerate(TWO_FORCE_LINKS)},
        "link_forces_N": {
            **{name: -x[j] * dirs[name] for j, name in enumerate(TWO_FORCE_LINKS)},
            "lower_rear": f_lr.copy(),
        },
        "lower_rear_force_N": f_lr.copy(),
        "spring_force_N": float(s),
        "universal_torque_Nm": mu * n,
        "lower_rear_inner_force_N": f_lr - s * u,
        "condition_number": float(np.linalg.cond(a)),
        "matrix": a,
        "rhs": b,
        "solution": x,
    }


# ----------------------------------------------------------------------------- solver
class _Problem:
    """Maximal-coordinate equilibrium equations, vectorised over a batch of states."""

    # scales: SI value = scale * scaled value
    S_POS, S_ROT, S_FORCE, S_TORQUE = 1e-3, 1e-3, 1e3, 1e2
    # residual scales: scaled residual = SI residual / scale
    R_FORCE, R_MOMENT, R_POS, R_ANG = 1e3, 1e2, 1e-3, 1e-3

    def __init__(self, model, mode, rig):
        if mode not in ("compliant", "kinematic"):
            raise ValueError(f"mode must be 'compliant' or 'kinematic', got {mode!r}")
        self.m = model
        self.mode = mode
        self.rig = rig
        hp = model["hp"]
        self.bodies = ("knuckle",) + LINKS
        self.ref = np.array([hp["wheel_centre"]] + [hp[f"{l}_inner"] for l in LINKS])
        self.inner = {}
        for l in LINKS:
            bname = f"{l}_inner"
            if mode == "compliant" and bname in model["bushings"]:
                self.inner[l] = "bushing"
            else:
                self.inner[l] = "universal"
        # unknown layout
        n = 36
        self.i_ball = {}
        for l in LINKS:
            self.i_ball[l] = slice(n, n + 3)
            n += 3
        self.i_uf, self.i_um = {}, {}
        for l in LINKS:
            if self.inner[l] == "universal":
                self.i_uf[l] = slice(n, n + 3)
                self.i_um[l] = n + 3
                n += 4
        self.i_rig = None
        if rig:
            self.i_rig = n
            n += 1
        self.n = n
        zs = np.empty(n)
        zs[:36] = np.tile(np.r_[[self.S_POS] * 3, [self.S_ROT] * 3], 6)
        zs[36:] = self.S_FORCE
        for l, i in self.i_um.items():
            zs[i] = self.S_TORQUE
        self.zscale = zs
        rs = [self.R_FORCE] * 3 + [self.R_MOMENT] * 3
        rscale = rs * 6 + [self.R_POS] * 15
        for l in LINKS:
            if self.inner[l] == "universal":
                rscale += [self.R_POS] * 3 + [self.R_ANG]
        if rig:
            rscale += [self.R_POS]
        self.rscale = np.array(rscale)
        assert len(self.rscale) == n
        self.set_params()

    def set_params(self, force=(0, 0, 0), moment=(0, 0, 0), traction=0.0, rack=0.0, load_point="moving", travel=0.0):
        if load_point not in ("moving", "fixed"):
            raise ValueError(f"load_point must be 'moving' or 'fixed', got {load_point!r}")
        self.F = np.asarray(force, dtype=float)
        self.M = np.asarray(moment, dtype=float)
        self.traction = float(traction)
        self.rack = float(rack)
        self.load_point = load_point
        self.travel = float(travel)

    # -- geometry helpers -----------------------------------------------------------
    def _unpack(self, z):
        x = z[:, :36].reshape(-1, 6, 6)
        pos = x[:, :, 0:3]
        rot = exp_so3(x[:, :, 3:6])
        return pos, rot

    def _point(self, pos, rot, b, p_design):
        return pos[:, b] + np.einsum("bij,j->bi", rot[:, b], p_design - self.ref[b])

    # -- residual ---------------------------------------------------------------------
    def residual_si(self, z, detail=False):
        """SI residuals for a batch ``z`` (B, n) of SI states."""
        m = self.m
        hp = m["hp"]
        bsz = z.shape[0]
        pos, rot = self._unpack(z)
        wc = pos[:, 0]
        rk = rot[:, 0]
        a = np.einsum("bij,j->bi", rk, m["a0"])
        cp = _contact_point(wc, a, m["radius"])
        if self.load_point == "moving":
            p_load = cp
        else:
            p_load = self._point(pos, rot, 0, m["cp_design"])
        fk = np.broadcast_to(self.F, (bsz, 3)) + np.array([self.traction, 0.0, 0.0])
        mk = np.cross(p_load - wc, self.F) + self.M
        rig_f = None
        if self.rig:
            rig_f = z[:, self.i_rig]
            fk = fk + rig_f[:, None] * _Z
        res_bal = []
        res_con = []
        res_uni = []
        det = {"links": {}, "bushings": {}, "wc": wc, "a": a, "cp": cp, "p_load": p_load}
        # spring
        sb = LINKS.index(m["spring_body"]) + 1
        p_sl = self._point(pos, rot, sb, hp["spring_lower"])
        dv = p_sl - hp["spring_upper"]
        length = np.linalg.norm(dv, axis=-1)
        u = dv / length[:, None]
        s_force = m["k_spring"] * (m["free_length"] - length)
        det.update(p_sl=p_sl, spring_length=length, spring_force=s_force, spring_dir=u)
        link_res = []
        for j, l in enumerate(LINKS):
            b = j + 1
            ball = z[:, self.i_ball[l]]
            po_k = self._point(pos, rot, 0, hp[f"{l}_outer"])
            po_l = self._point(pos, rot, b, hp[f"{l}_outer"])
            pi_l = pos[:, b]
            fk = fk + ball
            mk = mk + np.cross(po_k - wc, ball)
            fl = -ball
            ml = np.cross(po_l - pi_l, -ball)
            if self.inner[l] == "universal":
                a1, a2 = m["universal"][l]
                chassis = hp[f"{l}_inner"] + (np.array([0.0, self.rack, 0.0]) if l == "tierod" else 0.0)
                a2c = np.einsum("bij,j->bi", rot[:, b], a2)
                nvec = np.cross(a1, a2c)
                f_in = z[:, self.i_uf[l]]
                m_in = z[:, self.i_um[l]][:, None] * nvec
                res_uni.append(pi_l - chassis)
                res_uni.append((a2c @ a1)[:, None])
                det["links"].setdefault(l, {})["universal_axes"] = (a1.copy(), a2c)
            else:
                bu = m["bushings"][f"{l}_inner"]
                r_j = np.einsum("bij,jk->bik", rot[:, b], bu["R_I"])
                f_in, m_in, d, th = bushing_wrench(bu["p_I"], bu["R_I"], bu["kt"], bu["kr"], pi_l, r_j)
                det["bushings"][f"{l}_inner"] = {"d": d, "theta": th, "f": f_in, "m": m_in}
            fl = fl + f_in
            ml = ml + m_in
            if b == sb:
                fs = s_force[:, None] * u
                fl = fl + fs
                ml = ml + np.cross(p_sl - pi_l, fs)
            link_res.append(np.concatenate([fl, ml], axis=1))
            res_con.append(po_l - po_k)
            det["links"].setdefault(l, {}).update(
                ball=ball, p_outer=po_k, p_inner=pi_l, f_inner=f_in, m_inner=m_in
            )
        res_bal.append(np.concatenate([fk, mk], axis=1))
        res_bal.extend(link_res)
        parts = res_bal + res_con + res_uni
        if self.rig:
            parts.append((wc[:, 2] - (hp["wheel_centre"][2] + self.travel))[:, None])
            det["rig_force"] = rig_f
        r = np.concatenate(parts, axis=1)
        if detail:
            return r, det
        return r

    def potential(self, z):
        """Total potential (J) for a batch of SI states, for CONSERVATIVE load sets only:
        bushings + spring - F . p(fixed load point) - traction * WC_x.  Used by the tests
        to check that the force-balance equations are the gradient of an energy."""
        if self.load_point != "fixed" or np.any(self.M != 0.0) or self.rig:
            raise ValueError("potential() needs load_point='fixed', no moment and no rig")
        m = self.m
        hp = m["hp"]
        pos, rot = self._unpack(z)
        p_load = self._point(pos, rot, 0, m["cp_design"])
        e = -(p_load @ self.F) - self.traction * pos[:, 0, 0]
        sb = LINKS.index(m["spring_body"]) + 1
        length = np.linalg.norm(self._point(pos, rot, sb, hp["spring_lower"]) - hp["spring_upper"], axis=-1)
        e = e + 0.5 * m["k_spring"] * (length - m["free_length"]) ** 2
        for j, l in enumerate(LINKS):
            if self.inner[l] == "bushing":
                bu = m["bushings"][f"{l}_inner"]
                r_j = np.einsum("bij,jk->bik", rot[:, j + 1], bu["R_I"])
                d = np.einsum("ji,bj->bi", bu["R_I"], pos[:, j + 1] - bu["p_I"])
                th = log_so3(np.einsum("ji,bjk->bik", bu["R_I"], r_j))
                e = e + 0.5 * np.sum(bu["kt"] * d * d, axis=-1) + 0.5 * np.sum(bu["kr"] * th * th, axis=-1)
        return e

    def constraints_si(self, z):
        """The joint constraint residuals alone (batched SI states)."""
        r = self.residual_si(z)
        return r[:, 36:]

    def residual_scaled(self, u):
        return self.residual_si(u * self.zscale) / self.rscale

    def jacobian_scaled(self, u, h=1e-6):
        n = self.n
        pert = np.concatenate([u + h * np.eye(n), u - h * np.eye(n)], axis=0)
        r = self.residual_scaled(pert)
        return ((r[:n] - r[n:]) / (2.0 * h)).T


def _newton(prob, u0, tol=1e-13, maxit=60):
    u = u0.copy()
    r = prob.residual_scaled(u[None])[0]
    hist = [float(np.max(np.abs(r)))]
    for _ in range(maxit):
        if hist[-1] < tol:
            break
        jac = prob.jacobian_scaled(u)
        try:
            du = -np.linalg.solve(jac, r)
        except np.linalg.LinAlgError:
            return u, hist, False
        if not np.all(np.isfinite(du)):
            return u, hist, False
        n0 = np.linalg.norm(r)
        alpha = 1.0
        while True:
            un = u + alpha * du
            try:
                rn = prob.residual_scaled(un[None])[0]
                ok = np.all(np.isfinite(rn))
            except ValueError:
                ok = False
            if ok and np.linalg.norm(rn) < (1.0 - 1e-4 * alpha) * n0:
                break
            alpha *= 0.5
            if alpha < 1e-8:
                break
        if alpha < 1e-8:
            # at round-off level a full step cannot decrease the norm any further
            return u, hist, hist[-1] < 1e-10
        u, r = un, rn
        hist.append(float(np.max(np.abs(r))))
        if len(hist) > 3 and hist[-1] < 1e-10 and hist[-1] >= 0.5 * hist[-2]:
            break  # stagnated at round-off
    return u, hist, hist[-1] < 1e-10


def reference_equilibrium(
    toml_path,
    *,
    mode="compliant",
    force_N=(0.0, 0.0, 0.0),
    moment_Nm=(0.0, 0.0, 0.0),
    traction_N=0.0,
    rack_mm=0.0,
    load_point="moving",
    wheel_travel_mm=None,
    side_override=None,
):
    """Static equilibrium of the five-link corner by the independent reference solver.

    Parameters: ``mode`` "compliant" (bushings where the file has them) or
    "kinematic" (all inner joints universal joints); ``force_N`` (Fx, Fy, Fz) and
    ``moment_Nm`` on the knuckle, the force at the contact point (``load_point``
    "moving": the current one; "fixed": the knuckle point that was the CP at design);
    ``traction_N`` +x force at WC; ``rack_mm`` rack +y displacement;
    ``wheel_travel_mm`` prescribed WC z change (rig), None = free;
    ``side_override`` "left"/"right" (mirrors the file's hardpoints if it differs).

    Returns a dict (mm, N, N*m, deg; world axes unless stated):
    ``wheel_centre_mm``, ``contact_point_mm`` (geometric CP of the current pose),
    ``load_point_mm`` (where F acted), ``toe_deg``, ``camber_deg``,
    ``spin_axis`` (unit, outboard), ``spring_length_mm``, ``spring_force_N``
    (compression +), ``free_length_mm``, ``design_load_N``,
    ``hardpoints_mm`` {name: xyz} (``<link>_inner`` = the link's inner end,
    ``<link>_outer`` = the knuckle's point, spring_lower on the link, spring_upper,
    wheel_centre), ``link_forces_N`` {link: force of the link's ball joint ON the
    knuckle}, ``link_tension_N`` {link: ``-link_force . unit(outer - inner)``},
    ``inner_joint_wrenches`` {link: {force_N, moment_Nm, point_mm}: the wrench the
    chassis (rack) applies to the link at its inner end, moment about that point},
    ``spring_force_on_link_N`` (world vector, at spring_lower),
    ``bushings`` {name: {deflection_mm, rotation_deg (rotation vector, frame I),
    force_N, moment_Nm (on the link, in frame I), force_world_N, moment_world_Nm}},
    ``universal_axes`` {link: (a1, a2_current)} for the universal joints,
    ``rig_force_N`` (vertical force of the rig on the knuckle at WC, or None),
    ``residual_norm`` (max abs of the scaled residual: kN, 100 N*m, mm, mrad),
    ``residual_si`` {force_N, moment_Nm, position_mm, angle_rad} (max abs per kind),
    ``converged``, ``iterations``, ``mode``, ``side``.
    """
    prob, model, u, hist, ok, iterations = _solve(
        toml_path, mode=mode, force_N=force_N, moment_Nm=moment_Nm, traction_N=traction_N,
        rack_mm=rack_mm, load_point=load_point, wheel_travel_mm=wheel_travel_mm,
        side_override=side_override,
    )
    return _report(prob, model, u, hist, ok, iterations, mode)


def _solve(toml_path, *, mode, force_N, moment_Nm, traction_N, rack_mm, load_point, wheel_travel_mm,
           side_override):
    """Solve; returns ``(problem, model, scaled state, history, converged, iterations)``."""
    model = load_model(toml_path, side_override=side_override)
    rig = wheel_travel_mm is not None
    prob = _Problem(model, mode, rig)
    target = dict(
        force=tuple(float(v) for v in force_N),
        moment=tuple(float(v) for v in moment_Nm),
        traction=float(traction_N),
        rack=float(rack_mm) * 1e-3,
        load_point=load_point,
        travel=float(wheel_travel_mm) * 1e-3 if rig else 0.0,
    )
    z0 = np.zeros(prob.n)
    z0[:36] = np.concatenate([np.r_[prob.ref[b], 0.0, 0.0, 0.0] for b in range(6)])
    u0 = z0 / prob.zscale
    prob.set_params(**target)
    u, hist, ok = _newton(prob, u0)
    iterations = len(hist) - 1
    if not ok:
        # continuation from the design load state (design pose, Fz = design load)
        base = dict(force=(0.0, 0.0, model["design_load"]), moment=(0, 0, 0), traction=0.0, rack=0.0,
                    load_point=load_point, travel=0.0)
        u = u0.copy()
        t = 0.0
        dt = 0.1
        iterations = 0
        while t < 1.0 and dt > 1e-4:
            tn = min(1.0, t + dt)
            prob.set_params(**_blend(base, target, tn))
            un, hist, ok = _newton(prob, u, maxit=30)
            iterations += len(hist) - 1
            if ok:
                u, t = un, tn
                dt = min(0.25, dt * 1.5)
            else:
                dt *= 0.5
        prob.set_params(**target)
        u, hist, ok = _newton(prob, u)
        iterations += len(hist) - 1
    return prob, model, u, hist, ok, iterations


def _blend(base, target, t):
    out = {}
    for k in base:
        if k == "load_point":
            out[k] = target[k]
        else:
            b = np.asarray(base[k], dtype=float)
            g = np.asarray(target[k], dtype=float)
            v = b + t * (g - b)
            out[k] = tuple(v) if v.ndim else float(v)
    return out


def _report(prob, model, u, hist, ok, iterations, mode):
    z = (u * prob.zscale)[None]
    r_si, det = prob.residual_si(z, detail=True)
    r_si = r_si[0]
    r_sc = r_si / prob.rscale
    hp = model["hp"]
    a = det["a"][0]
    s = model["s"]
    kinds = np.empty(prob.n, dtype=object)
    kinds[:36] = np.tile(["force_N"] * 3 + ["moment_Nm"] * 3, 6)
    kinds[36:] = "position_mm"
    k = 51
    for l in LINKS:
        if prob.inner[l] == "universal":
            k += 3
            kinds[k] = "angle_rad"
            k += 1
    r_rep = r_si.copy()
    r_rep[kinds == "position_mm"] *= 1e3
    residual_si = {kd: float(np.max(np.abs(r_rep[kinds == kd])) if np.any(kinds == kd) else 0.0)
                   for kd in ("force_N", "moment_Nm", "position_mm", "angle_rad")}
    hps = {}
    link_forces, tension, wrenches, uaxes = {}, {}, {}, {}
    for l in LINKS:
        d = det["links"][l]
        hps[f"{l}_inner"] = d["p_inner"][0] * 1e3
        hps[f"{l}_outer"] = d["p_outer"][0] * 1e3
        link_forces[l] = d["ball"][0].copy()
        e = _unit(d["p_outer"][0] - d["p_inner"][0])
        tension[l] = float(-link_forces[l] @ e)
        wrenches[l] = {
            "force_N": np.asarray(d["f_inner"])[0].copy(),
            "moment_Nm": np.asarray(d["m_inner"])[0].copy(),
            "point_mm": d["p_inner"][0] * 1e3,
        }
        if "universal_axes" in d:
            a1, a2c = d["universal_axes"]
            uaxes[l] = (a1, a2c[0].copy())
    hps["spring_lower"] = det["p_sl"][0] * 1e3
    hps["spring_upper"] = hp["spring_upper"] * 1e3
    hps["wheel_centre"] = det["wc"][0] * 1e3
    bush = {}
    for name, b in det["bushings"].items():
        ri = model["bushings"][name]["R_I"]
        bush[name] = {
            "deflection_mm": b["d"][0] * 1e3,
            "rotation_deg": np.degrees(b["theta"][0]),
            "force_N": ri.T @ b["f"][0],
            "moment_Nm": ri.T @ b["m"][0],
            "force_world_N": b["f"][0].copy(),
            "moment_world_Nm": b["m"][0].copy(),
        }
    sf = float(det["spring_force"][0])
    return {
        "mode": mode,
        "side": model["side"],
        "wheel_centre_mm": det["wc"][0] * 1e3,
        "contact_point_mm": det["cp"][0] * 1e3,
        "load_point_mm": det["p_load"][0] * 1e3,
        "spin_axis": a.copy(),
        "toe_deg": math.degrees(math.atan2(a[0], s * a[1])),
        "camber_deg": math.degrees(-math.asin(a[2])),
        "spring_length_mm": float(det["spring_length"][0]) * 1e3,
        "spring_force_N": sf,
        "spring_force_on_link_N": sf * det["spring_dir"][0],
        "free_length_mm": model["free_length"] * 1e3,
        "design_load_N": model["design_load"],
        "hardpoints_mm": hps,
        "link_forces_N": link_forces,
        "link_tension_N": tension,
        "inner_joint_wrenches": wrenches,
        "bushings": bush,
        "universal_axes": uaxes,
        "rig_force_N": float(det["rig_force"][0]) if prob.rig else None,
        "residual_norm": float(np.max(np.abs(r_sc))),
        "residual_si": residual_si,
        "residual_history": hist,
        "converged": bool(ok),
        "iterations": int(iterations),
    }
