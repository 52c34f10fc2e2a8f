"""Hardpoint files (TOML): reading, unit conversion and validation.

A hardpoint file states its unit system once in ``[model].units``; every number in it is
checked and converted to SI by :func:`kcsusp.schema.check_file` (the one declaration of every
block and key) and nowhere else. Hardpoints are given in the global ISO frame
(x forward, y left, z up) for the **left** side; ``side = "right"`` builds the mirror
``y -> -y``. The result is a :class:`SuspensionSpec` that a template turns into a URDF.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field

import numpy as np

from . import nonlinear_io
from .conventions import MIRROR, SIDES, mirror_rotation, rotation_zyx
from .errors import GeometryError, ModelFileError


@dataclass(frozen=True)
class BushingSpec:
    """A linear 6-DoF bushing at a hardpoint.

    ``k_trans`` [N/m] and ``k_rot`` [N*m/rad] are the diagonal rates in the bushing
    frame ``I``, whose rotation relative to global is ``rotation``.
    """

    name: str
    k_trans: np.ndarray
    k_rot: np.ndarray
    rotation: np.ndarray
    #: direction -> (x, y) SI force-deflection / moment-rotation table (kcsusp.nonlinear_io)
    tables: dict = field(default_factory=dict)


@dataclass(frozen=True)
class SpringSpec:
    """A coil spring between ``spring_upper`` (chassis) and ``spring_lower`` on ``body``.

    Exactly one of ``design_load`` [N, vertical at the design contact point],
    ``free_length`` [m] or ``preload`` [N, compression at design] is set.
    """

    body: str
    rate: float | None  # None: a force-deflection table (kcsusp.nonlinear_io) replaces it
    design_load: float | None = None
    free_length: float | None = None
    preload: float | None = None
    #: [m] the seat's intended distance from its body's points (a seat pan off a link's axis);
    #: the seat check warns beyond ``seat_offset`` + 1 mm (kcsusp.model_checks)
    seat_offset: float = 0.0


@dataclass(frozen=True)
class WheelSpec:
    radius: float  # [m]
    toe: float  # [rad], positive toe-in
    camber: float  # [rad], positive top outboard
    tyre_rate: float | None = None  # [N/m] vertical tyre rate, for the ride rate


@dataclass(frozen=True)
class RackSpec:
    """Steering rack: travel limit [m] each way; optional steering stiffness [N/m].

    With a stiffness the rack is held by a spring about the commanded travel (steering
    system compliance) in compliant mode instead of being rigidly driven.
    """

    travel_limit: float
    stiffness: float | None = None
    #: unit vector the rack slides along (global, this side's corner; y part positive)
    axis: tuple = (0.0, 1.0, 0.0)


@dataclass(frozen=True)
class SuspensionSpec:
    """Everything a hardpoint file says, in SI, already mirrored for the requested side."""

    template: str
    name: str
    side: str
    hardpoints: dict
    wheel: WheelSpec
    spring: SpringSpec
    bushings: dict
    rack: RackSpec
    source: str | None = None
    extra: dict = field(default_factory=dict)

    @property
    def s(self) -> int:
        return SIDES[self.side]


def read_toml(path) -> dict:
    """The parsed TOML of ``path`` (a regular UTF-8 file of bounded size), or a one-line
    :class:`ModelFileError` naming the file."""
    from .files import read_utf8

    source = str(path)
    text = read_utf8(path, what="a TOML model file")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ModelFileError(f"not valid TOML: {exc}", source=source) from None
    except RecursionError:
        raise ModelFileError("not a model file: arrays or tables nested too deeply", source=source) from None


def load_spec(path, *, side: str | None = None) -> SuspensionSpec:
    """Read and validate a hardpoint file; ``side`` overrides ``[model].side``."""
    return spec_from_dict(read_toml(path), source=str(path), side=side)


def spec_from_dict(raw: dict, *, source: str | None = None, side: str | None = None) -> SuspensionSpec:
    """Validate a parsed hardpoint file (:func:`kcsusp.schema.check_file`) and build its spec
    in SI, mirrored when ``side`` (or ``[model].side``) is ``"right"``."""
    from .schema import check_file

    f = check_file(raw, source=source)
    model = f["model"]
    side = side or model["side"]
    if side not in SIDES:
        raise ModelFileError(f"side must be 'left' or 'right', got {side!r}", source=source)
    mirror = side == "right"
    hardpoints = {}
    for name, p in f["hardpoints"].items():
        p = np.array(p)
        hardpoints[name] = MIRROR @ p if mirror else p
    w = f["wheel"]
    wheel = WheelSpec(radius=w["radius"], toe=w["toe"], camber=w["camber"], tyre_rate=w.get("tyre_rate"))
    sp = f["spring"]
    if ("rate" in sp) == ("table" in sp):  # a table replaces the rate
        raise ModelFileError("[spring] must give exactly one of rate or table", source=source)
    spring = SpringSpec(body=sp["body"], rate=sp.get("rate"), design_load=sp.get("design_load"),
                        free_length=sp.get("free_length"), preload=sp.get("preload"),
                        seat_offset=float(sp.get("seat_offset", 0.0)))
    bushings = {}
    for name, b in f.get("bushings", {}).items():
        rot = _bushing_rotation(b, f"[bushings.{name}]", source)
        bushings[name] = BushingSpec(name, np.array(b["k_trans"]), np.array(b["k_rot"]),
                                     mirror_rotation(rot) if mirror else rot,
                                     nonlinear_io.bushing_tables(name, b, f["units"], mirror=mirror, source=source))
    rk = f.get("rack", {"travel_limit": 0.1})
    axis = np.array(rk.get("axis", (0.0, 1.0, 0.0)))
    n = float(np.linalg.norm(axis))
    if not (n > 0 and axis[1] / n > 1 / np.sqrt(2)):
        raise ModelFileError(f"[rack].axis = {list(rk['axis'])} must point left, within 45 deg of +y (a steering "
                             "rack runs across the car)", source=source)
    axis = axis / n
    if mirror:  # the mirror image of the line, turned so that +travel still moves the rack left
        axis = -(MIRROR @ axis)
    rack = RackSpec(travel_limit=rk["travel_limit"], stiffness=rk.get("stiffness"), axis=tuple(axis))
    extra = {"hardpoint_bodies": dict(f.get("hardpoint_bodies", {}))}
    if f.get("universal_joints"):
        axes = {}
        for name, a in f["universal_joints"].items():
            a = np.array(a, float)
            if name not in hardpoints:
                raise ModelFileError(f"[universal_joints].{name}: '{name}' is not in [hardpoints]", source=source)
            if not np.linalg.norm(a) > 0:
                raise ModelFileError(f"[universal_joints].{name} must not be zero", source=source)
            a = a / np.linalg.norm(a)
            axes[name] = MIRROR @ a if mirror else a
        extra["universal_joints"] = axes
    for name in extra["hardpoint_bodies"]:
        if name not in hardpoints:
            raise ModelFileError(f"[hardpoint_bodies].{name}: '{name}' is not in [hardpoints]", source=source)
    if "layout" in f:
        extra["layout"] = f["layout"]
    if "anti_roll_bar" in f:
        extra["anti_roll_bar"] = dict(f["anti_roll_bar"])
    if "vehicle" in f:
        extra["vehicle"] = dict(f["vehicle"])
    extra.update(nonlinear_io.parse(f, source=source))
    return SuspensionSpec(
        template=model["template"], name=model.get("name", model["template"]), side=side,
        hardpoints=hardpoints, wheel=wheel, spring=spring, bushings=bushings, rack=rack, source=source,
        extra=extra,
    )


def _bushing_rotation(b: dict, where: str, source) -> np.ndarray:
    """The rotation (bushing frame I -> global) from orientation_zyx [rad] or from z_axis
    (and optionally x_axis), as the file gives it (left side)."""
    if "z_axis" not in b:
        if "x_axis" in b:
            raise ModelFileError(f"{where}: x_axis needs z_axis", source=source)
        return rotation_zyx(np.array(b.get("orientation_zyx", (0.0, 0.0, 0.0))))
    if "orientation_zyx" in b:
        raise ModelFileError(f"{where}: give orientation_zyx or z_axis (and x_axis), not both", source=source)
    z = np.array(b["z_axis"])
    if np.linalg.norm(z) < 1e-12:
        raise ModelFileError(f"{where}.z_axis must not be zero", source=source)
    z = z / np.linalg.norm(z)
    if "x_axis" in b:
        x = np.array(b["x_axis"])
        x = x - (x @ z) * z
        if np.linalg.norm(x) < 1e-9 * max(1.0, float(np.linalg.norm(b["x_axis"]))):
            raise ModelFileError(f"{where}.x_axis is parallel to z_axis (or zero): the bushing frame is "
                                 "undefined", source=source)
    else:
        ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        x = ref - (ref @ z) * z
    x = x / np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def check_distinct(points: dict, pairs, *, what: str, source, tol=1e-3):
    """Raise :class:`GeometryError` when the two points of a pair coincide (within ``tol`` [m])."""
    for member, a, b in pairs:
        d = float(np.linalg.norm(points[a] - points[b]))
        if d < tol:
            raise GeometryError(
                f"{what} '{member}': hardpoints '{a}' and '{b}' coincide "
                f"({d * 1e3:.3g} mm apart), so its axis is undefined",
                source=source,
            )
