"""Model variants with one parameter changed: the parameters of a corner model (bushing
rates, spring rate, bushing orientation angles, hardpoint coordinates, wheel radius), and the
Suspension with a new value of one of them.

Rates change by replacing elements (``with_rates``: no file is read, the Pinocchio model is
shared); geometric parameters move frames the tree is built from, so they rebuild the model
from its hardpoint spec (``with_geometry``). The spring keeps the model file's sizing quantity
(design load, preload or free length). SI inside; each :class:`Parameter` carries its
engineering unit (N/mm, N*mm/rad, deg, mm) and value.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .elements import Bushing, CoilSpring
from .errors import InputError

#: parameter kinds, in table order
KINDS = ("bushings", "spring", "orientation", "hardpoints", "wheel", "nonlinear")
#: the directions of a bushing's tables, as its parameters name them
_DIRECTIONS = ("x", "y", "z", "rx", "ry", "rz")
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
    #: what it acts on: (bushing name, "k_trans"|"k_rot", axis) | (hardpoint, axis) | ...;
    #: a nonlinear element's: (element name, column of its ``parameter_names()``)
    target: tuple = ()

    @property
    def si_value(self) -> float:
        """``value`` converted to SI (``value * si_per_unit``)."""
        return self.value * self.si_per_unit


def parameters(susp, *, kinds=KINDS, spec=None) -> list:
    """The parameters of ``susp`` of the given kinds (``bushings``: each bushing's six
    rates; ``spring``: the coil spring rate; ``orientation``: each bushing's ZYX angles;
    ``hardpoints``: every hardpoint coordinate; ``wheel``: the wheel radius; ``nonlinear``:
    each stop's table factor ``stops.<name>.factor`` and free gap ``stops.<name>.gap`` [mm],
    each bushing table's ordinate factor ``bushings.<name>.scale_<dir>`` (and
    ``scale_radial``), a table spring's ``spring.scale``; factors are 1 as the file gives
    them). The geometric kinds need the model's hardpoint table (``spec``, read from
    ``susp.source`` by default)."""
    unknown = [k for k in kinds if k not in KINDS]
    if unknown:
        raise InputError(f"unknown parameter kind(s) {', '.join(unknown)} (known: {', '.join(KINDS)})")
    if susp.is_axle:
        raise InputError(f"sensitivities are computed per corner; model '{susp.name}' is an axle")
    out = []
    if "bushings" in kinds:
        for b in susp.bushings:
            linear = _linear_directions(b)
            for what, unit, si in (("k_trans", "N/mm", 1e3), ("k_rot", "N*mm/rad", 1e-3)):
                for i, ax in enumerate(_AXES):
                    if not linear[i + (3 if what == "k_rot" else 0)]:
                        continue  # a table direction: its linear rate does not act
                    k = getattr(b, what)[i]
                    out.append(Parameter(f"bushings.{b.name}.{what}.{ax}", unit, k / si, "bushings", si,
                                         (b.name, what, i)))
    if "spring" in kinds and _is_linear_spring(susp.spring):
        sp = susp.spring
        out.append(Parameter("spring.rate", "N/mm", sp.rate / 1e3, "spring", 1e3, (sp.name,)))
    if "nonlinear" in kinds:
        out += _nonlinear_parameters(susp)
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


def _nonlinear_parameters(susp) -> list:
    out = []
    for e in susp.elements:
        if hasattr(e, "with_parameters"):  # a stop: table factor and free gap
            out.append(Parameter(f"stops.{e.name}.factor", "-", e.factor, "nonlinear", 1.0, (e.name, 0)))
            out.append(Parameter(f"stops.{e.name}.gap", "mm", e.gap * 1e3, "nonlinear", 1e-3, (e.name, 1)))
        elif hasattr(e, "with_scales"):  # a table bushing: one factor per table (and radial pair)
            for i, c in enumerate(e.curves):
                if c is not None:
                    out.append(Parameter(f"bushings.{e.name}.scale_{_DIRECTIONS[i]}", "-", 1.0, "nonlinear", 1.0,
                                         (e.name, i)))
            if e.radial is not None:
                out.append(Parameter(f"bushings.{e.name}.scale_radial", "-", 1.0, "nonlinear", 1.0, (e.name, 6)))
        elif hasattr(e, "with_scale"):  # a table spring
            out.append(Parameter("spring.scale", "-", 1.0, "nonlinear", 1.0, (e.name, 0)))
    return out


def _scaled_spring(susp, sp, s: float):
    """The table spring ``sp`` with its ordinates times ``s``, keeping the file's sizing
    quantity: its free length, or (design load, preload) the force at the design length."""
    if "free_length" in sp.sizing:
        return sp.with_scale(s)
    L_d = _design_spring_length(susp, sp)
    force = sp.curve.value(sp.free_length - L_d)[0]
    return sp.with_free_length(L_d + sp.deflection_at(force / s)).with_scale(s)


def spring_scale_free_length_rate(susp, sp) -> float:
    """``d L0 / d scale`` [m] of a table spring at scale 1 (0 when its free length is held):
    ``F(x_d) + F'(x_d) dx_d/ds = 0`` with ``x_d = L0 - L_design``."""
    if "free_length" in sp.sizing:
        return 0.0
    F, dF, _ = sp.curve.value(sp.free_length - _design_spring_length(susp, sp))
    return -F / dF


def with_nonlinear(susp, param: Parameter, value: float):
    """A copy of ``susp`` with one nonlinear element's parameter (stop factor or gap [m],
    table factor) set to ``value``; the Pinocchio model is shared."""
    name, col = param.target
    elements = list(susp.elements)
    corners = list(susp.corners)
    k = next((i for i, e in enumerate(elements) if e.name == name), None)
    if k is None:
        raise InputError(f"model '{susp.name}' has no element '{name}'")
    e = elements[k]
    if not (math.isfinite(value) and (value >= 0 if param.name.endswith(".gap") else value > 0)):
        raise InputError(f"{param.name} must be finite and {'>= 0' if param.name.endswith('.gap') else '> 0'}, "
                         f"got {value}")
    if hasattr(e, "with_parameters"):
        new = e.with_parameters(**({"factor": value} if col == 0 else {"gap": value}))
    elif hasattr(e, "with_scales"):
        scales = [1.0] * 6
        if col < 6:
            scales[col] = value
        scaled = e.with_scales(scales, radial_scale=value if col == 6 else 1.0)
        new = copy.copy(e)  # keeps everything else the bushing carries (its kinematic equivalent)
        new.curves, new.radial = scaled.curves, scaled.radial
    else:
        corner = susp._single()
        new = _scaled_spring(susp, e, value)
        fz = corner.design_load * (value if "free_length" in e.sizing else 1.0)
        corners = [dataclasses.replace(corner, spring=new, design_load=fz)]
    elements[k] = new
    cache = {key: v for key, v in susp._support_cache.items() if _geometric_cache_key(key)}
    return dataclasses.replace(susp, elements=tuple(elements), corners=tuple(corners), _support_cache=cache)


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
            unused = [f"{what}[{i}]" for what, k, j0 in (("k_trans", kt, 0), ("k_rot", kr, 3)) for i in range(3)
                      if not _linear_directions(e)[j0 + i] and k[i] != getattr(e, what)[i]]
            if unused:
                raise InputError(f"bushing '{e.name}': {', '.join(unused)} follow a table, not a linear rate")
            b = copy.copy(e)  # keeps everything else the bushing carries (its kinematic equivalent)
            b.k_trans, b.k_rot = kt, kr
            elements[i] = b
    if "spring" in changes:
        k_new = float(changes["spring"])
        if not (math.isfinite(k_new) and k_new > 0):
            raise InputError(f"spring rate must be finite and positive, got {k_new}")
        corner = susp._single()
        sp = corner.spring
        if not _is_linear_spring(sp):
            raise InputError(f"spring '{sp.name}' follows a force-deflection curve: its rate is not a parameter")
        L0 = _free_length_for_rate(susp, sp, k_new)
        new = CoilSpring(sp.name, frame1=sp.frame1, frame2=sp.frame2, joint_a=sp.joint_a, joint_b=sp.joint_b,
                         rate=k_new, free_length=L0, mount=sp.mount, sizing=sp.sizing)
        elements = [new if e is sp else e for e in elements]
        # a spring given by free length carries a design load that scales with its rate; by
        # design load or preload, the design compression force (and so the load) is held
        fz = corner.design_load * (k_new / sp.rate if "free_length" in sp.sizing else 1.0)
        corners = [dataclasses.replace(corner, spring=new, design_load=fz)]
    # the variant shares the model, so it shares the caches that depend on the geometry only
    # (support indices, scratch data, design wheel centre and contact point); anything else
    # (the batch evaluators hold their members' rates) is rebuilt for the variant
    cache = {k: v for k, v in susp._support_cache.items() if _geometric_cache_key(k)}
    return dataclasses.replace(susp, elements=tuple(elements), corners=tuple(corners), _support_cache=cache)


def _linear_directions(bushing) -> tuple:
    """Per direction (x, y, z, rx, ry, rz): whether a linear rate acts there (a table
    bushing's table directions do not have one; kcsusp.nonlinear)."""
    return bushing.linear_directions() if hasattr(bushing, "linear_directions") else (True,) * 6


def _is_linear_spring(spring) -> bool:
    """A linear coil spring (not one with a force-deflection curve, kcsusp.nonlinear)."""
    return getattr(spring, "curve", None) is None


def _geometric_cache_key(key) -> bool:
    if isinstance(key, bytes) or key in ("__data__", "design_wc"):
        return True
    if isinstance(key, tuple) and key:
        return all(isinstance(k, (int, np.integer)) for k in key) or key[0] in (
            "design_cp", "sensitivity.design_spring_length")
    return False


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
    if param.kind == "nonlinear":
        return with_nonlinear(susp, param, value_si)
    return with_geometry(susp, spec if spec is not None else model_spec(susp), param, value_si)


#: the public API of this module (docs/python-api.md)
__all__ = [
    "parameters", "variant", "with_rates", "Parameter"
]
