"""Wheel loads: force and moment at the contact point, traction force at the wheel centre.

Global axes, SI. ``force`` [N] and ``moment`` [N*m] act on the knuckle at the contact
point; ``Fz > 0`` pushes the wheel up (bump). ``traction`` [N] is a +x force at the wheel
centre; ``wc_force`` [N] is a dead force (fixed direction, global axes) at the wheel
centre, as a rig that held the wheel centre applied it (the reference state's vertical
load of a K&C force test). ``load_point = "moving"`` applies the force at the contact point of the current
pose (it slides over the knuckle as camber and toe change, as a rig's wheel pad does);
``"fixed"`` at the knuckle-fixed point that was the contact point at design (a hub-marker
load). A moving load is not conservative: its stiffness is not symmetric.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .conventions import contact_point, contact_point_jacobian
from .errors import InputError
from .kinematics import cross3, angular_column_derivative, column_derivative, point_hessian, point_jacobian, skew

LOAD_POINTS = ("moving", "fixed")
EX = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True)
class WheelLoad:
    """Total (not incremental) wheel load; SI, global axes."""

    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    moment: np.ndarray = field(default_factory=lambda: np.zeros(3))
    traction: float = 0.0
    load_point: str = "moving"
    #: dead force [N] at the wheel centre, global axes (the rig's force kept as a load)
    wc_force: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        object.__setattr__(self, "force", _finite_vec(self.force, "force"))
        object.__setattr__(self, "moment", _finite_vec(self.moment, "moment"))
        object.__setattr__(self, "wc_force", _finite_vec(self.wc_force, "wc_force"))
        if not np.isfinite(self.traction):
            raise InputError(f"traction must be finite, got {self.traction!r}")
        if self.load_point not in LOAD_POINTS:
            raise InputError(f"load_point must be one of {LOAD_POINTS}, got {self.load_point!r}")

    @classmethod
    def from_engineering(cls, *, fx=0.0, fy=0.0, fz=0.0, mx=0.0, my=0.0, mz=0.0, traction=0.0,
                         load_point="moving", wc_fz=0.0):
        """From N and N*m (these are already SI); ``wc_fz`` [N]: a vertical dead force at
        the wheel centre (+ up)."""
        return cls(np.array([fx, fy, fz], float), np.array([mx, my, mz], float), float(traction),
                   load_point, np.array([0.0, 0.0, wc_fz], float))

    def scaled(self, s: float) -> "WheelLoad":
        """This load times ``s`` (every force, moment and the traction), same load point."""
        return WheelLoad(self.force * s, self.moment * s, self.traction * s, self.load_point, self.wc_force * s)

    def blend(self, other: "WheelLoad", s: float) -> "WheelLoad":
        """``(1 - s) self + s other`` (continuation between two loads)."""
        force = (1 - s) * self.force + s * other.force
        moment = (1 - s) * self.moment + s * other.moment
        traction = (1 - s) * self.traction + s * other.traction
        wc_force = (1 - s) * self.wc_force + s * other.wc_force
        # both ends were checked on construction: only the blend's finiteness is left to check
        # (a path calls this at every step, where the full check costs more than the blend)
        if not (math.isfinite(traction) and np.isfinite(force).all() and np.isfinite(moment).all()
                and np.isfinite(wc_force).all()):
            return WheelLoad(force, moment, traction, other.load_point, wc_force)  # raises, naming the field
        out = object.__new__(WheelLoad)
        for name, value in (("force", force), ("moment", moment), ("traction", traction),
                            ("load_point", other.load_point), ("wc_force", wc_force)):
            object.__setattr__(out, name, value)
        return out

    @property
    def wc_total(self) -> np.ndarray:
        """Every force at the wheel centre [N]: traction (+x) and the dead force."""
        return self.traction * EX + self.wc_force

    @property
    def scale(self) -> float:
        """A force scale [N] for residual tolerances."""
        return float(max(np.linalg.norm(self.force), np.linalg.norm(self.wc_total), np.linalg.norm(self.moment) / 0.3))

    def to_dict(self) -> dict:
        """JSON-ready: ``force_N`` and ``moment_Nm`` at the contact point (global axes, on the
        wheel; ``fz > 0`` pushes it up), ``traction_N`` (+x at the wheel centre), ``load_point``,
        and ``wc_force_N`` when a force acts at the wheel centre."""
        d = {"force_N": self.force.tolist(), "moment_Nm": self.moment.tolist(),
             "traction_N": self.traction, "load_point": self.load_point}
        if np.any(self.wc_force):
            d["wc_force_N"] = self.wc_force.tolist()
        return d


def _finite_vec(v, what):
    a = np.asarray(v, float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError(f"{what} must be 3 finite numbers, got {v!r}")
    return a


def load_application_point(susp, kin, load: WheelLoad, *, wheel=None):
    """Where the contact-patch force acts [m, world] and the wheel spin axis."""
    wheel = wheel or susp.wheel
    oMk = kin.oMi[wheel.joint]
    a = oMk.rotation @ wheel.spin_axis_local
    if load.load_point == "fixed":
        return oMk.act(wheel.design_contact_local), a
    wc = kin.oMf[wheel.centre_frame].translation
    return contact_point(wc, a, wheel.radius), a


_batched = None  # kcsusp.batched, imported on first use (it imports this module)


def _kernels():
    """The compiled kernels (numba) when they are there and switched on, else None."""
    global _batched
    if _batched is None:
        from . import batched

        _batched = batched
    return _batched.kernels()


def generalized_force(susp, kin, load: WheelLoad, *, hessian=True, wheel=None):
    """Generalised force ``Q`` [nv] of the load on ``wheel`` (default: the model's only
    wheel) and its derivative ``dQ/dv`` [nv, nv]."""
    wheel = wheel or susp.wheel
    U, W = kin.body(wheel.joint)
    wc = kin.oMf[wheel.centre_frame].translation
    c, a = load_application_point(susp, kin, load, wheel=wheel)
    kernels = _kernels()
    if kernels is not None:
        Q, dQ = kernels.wheel_load(np.ascontiguousarray(U), np.ascontiguousarray(W), wc, c, a, load.force,
                                   load.moment, load.wc_total, wheel.radius, load.load_point == "moving",
                                   np.ascontiguousarray(kin.O), hessian)
        return Q, (dQ if hessian else None)
    Jc = point_jacobian(U, W, c)
    Jwc = point_jacobian(U, W, wc)
    ft = load.wc_total
    Q = Jc.T @ load.force + W.T @ load.moment + Jwc.T @ ft
    if not hessian:
        return Q, None
    if load.load_point == "fixed":
        Vc = Jc
    else:
        Vc = Jwc + contact_point_jacobian(a, wheel.radius) @ (-skew(a) @ W)
    dQ = column_derivative(U, W, c, Vc, load.force, kin.O) + angular_column_derivative(W, load.moment, kin.O)
    if np.any(ft):
        dQ += point_hessian(U, W, wc, ft, kin.O)
    return Q, dQ


def load_wrench(susp, kin, load: WheelLoad, *, wheel=None):
    """The load as one wrench on the knuckle: force [N], moment about origin [N*m], point."""
    wheel = wheel or susp.wheel
    c, _ = load_application_point(susp, kin, load, wheel=wheel)
    wc = kin.oMf[wheel.centre_frame].translation
    ft = load.wc_total
    f = load.force + ft
    m = load.moment + cross3(c, load.force) + cross3(wc, ft)
    return f, m, c


#: the public API of this module (docs/python-api.md)
__all__ = [
    "WheelLoad"
]
