"""Hardpoint files (TOML): reading, unit conversion and validation.

A hardpoint file states its unit system once in ``[model].units``; every number in it is
converted to SI here and nowhere else. Hardpoints are given in the global ISO frame
(x forward, y left, z up) for the **left** side; ``side = "right"`` builds the mirror
``y -> -y``. The result is a :class:`SuspensionSpec` that a template turns into a URDF.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import nonlinear_io
from .conventions import MIRROR, SIDES, mirror_rotation, rotation_zyx
from .errors import GeometryError, ModelFileError
from .units import UnitSystem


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


def _number(value, where: str, source, *, positive=False, finite=True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ModelFileError(f"{where} must be a number, got {value!r}", source=source)
    x = float(value)
    if finite and not math.isfinite(x):
        raise ModelFileError(f"{where} must be finite, got {value!r}", source=source)
    if positive and not x > 0.0:
        raise ModelFileError(f"{where} must be positive, got {value!r}", source=source)
    return x


def _vector(value, where: str, source, *, positive=False) -> np.ndarray:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ModelFileError(f"{where} must be a list of 3 numbers, got {value!r}", source=source)
    return np.array([_number(v, f"{where}[{i}]", source, positive=positive) for i, v in enumerate(value)])


def load_spec(path, *, side: str | None = None) -> SuspensionSpec:
    """Read and validate a hardpoint file; ``side`` overrides ``[model].side``."""
    path = Path(path)
    source = str(path)
    try:
        raw = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ModelFileError("file not found", source=source) from None
    except tomllib.TOMLDecodeError as exc:
        raise ModelFileError(f"not valid TOML: {exc}", source=source) from None
    return spec_from_dict(raw, source=source, side=side)


def spec_from_dict(raw: dict, *, source: str | None = None, side: str | None = None) -> SuspensionSpec:
    model = raw.get("model")
    if not isinstance(model, dict):
        raise ModelFileError("the file has no [model] table", source=source)
    template = model.get("template")
    if not isinstance(template, str):
        raise ModelFileError("[model].template is missing (e.g. template = \"five_link\")", source=source)
    if "units" not in model:
        raise ModelFileError(
            "[model].units is missing: state the unit system once, e.g. units = { length = \"mm\", "
            "force = \"N\", angle = \"deg\", rotational_stiffness = \"N*mm/rad\" }",
            source=source,
        )
    units = UnitSystem(model["units"], source=source)
    side = side or model.get("side", "left")
    if side not in SIDES:
        raise ModelFileError(f"[model].side must be 'left' or 'right', got {side!r}", source=source)
    mirror = side == "right"

    hp_raw = raw.get("hardpoints")
    if not isinstance(hp_raw, dict) or not hp_raw:
        raise ModelFileError("the file has no [hardpoints] table", source=source)
    hardpoints = {}
    for name, value in hp_raw.items():
        p = _vector(value, f"hardpoint '{name}'", source) * units.length
        hardpoints[name] = MIRROR @ p if mirror else p

    w = raw.get("wheel")
    if not isinstance(w, dict):
        raise ModelFileError("the file has no [wheel] table (radius, toe, camber)", source=source)
    if "radius" not in w:
        raise ModelFileError("[wheel].radius is missing", source=source)
    wheel = WheelSpec(
        radius=_number(w["radius"], "[wheel].radius", source, positive=True) * units.length,
        toe=_number(w.get("toe", 0.0), "[wheel].toe", source) * units.angle,
        camber=_number(w.get("camber", 0.0), "[wheel].camber", source) * units.angle,
        tyre_rate=_number(w["tyre_rate"], "[wheel].tyre_rate", source, positive=True) * units.stiffness
        if "tyre_rate" in w else None,
    )
    for key in w:
        if key not in ("radius", "toe", "camber", "tyre_rate"):
            raise ModelFileError(f"[wheel]: unknown key '{key}' (known: radius, toe, camber, tyre_rate)",
                                 source=source)

    sp = raw.get("spring")
    if not isinstance(sp, dict):
        raise ModelFileError("the file has no [spring] table (body, rate, design_load)", source=source)
    for key in ("body",) + (() if "table" in sp else ("rate",)):  # a table replaces the rate
        if key not in sp:
            raise ModelFileError(f"[spring].{key} is missing", source=source)
    if "table" in sp and "rate" in sp:
        raise ModelFileError("[spring]: give rate or table, not both", source=source)
    given = [k for k in ("design_load", "free_length", "preload") if k in sp]
    if len(given) != 1:
        raise ModelFileError(
            "[spring] must give exactly one of design_load [force], free_length [length] or "
            f"preload [force]; it gives {given or 'none'}",
            source=source,
        )
    spring = SpringSpec(
        body=str(sp["body"]),
        rate=_number(sp["rate"], "[spring].rate", source, positive=True) * units.stiffness
        if "rate" in sp else None,
        design_load=_number(sp["design_load"], "[spring].design_load", source) * units.force
        if "design_load" in sp else None,
        free_length=_number(sp["free_length"], "[spring].free_length", source, positive=True) * units.length
        if "free_length" in sp else None,
        preload=_number(sp["preload"], "[spring].preload", source) * units.force if "preload" in sp else None,
    )

    bushings = {}
    for name, b in (raw.get("bushings") or {}).items():
        if not isinstance(b, dict):
            raise ModelFileError(f"[bushings.{name}] must be a table", source=source)
        for key in ("k_trans", "k_rot"):
            if key not in b:
                raise ModelFileError(f"bushing '{name}': {key} is missing", source=source)
        for key in b:
            if key not in ("k_trans", "k_rot", "orientation_zyx") + nonlinear_io.BUSHING_TABLE_KEYS:
                raise ModelFileError(
                    f"bushing '{name}': unknown key '{key}' (known: k_trans, k_rot, orientation_zyx, "
                    f"{', '.join(nonlinear_io.BUSHING_TABLE_KEYS)})",
                    source=source,
                )
        kt = _vector(b["k_trans"], f"bushing '{name}' k_trans", source, positive=True) * units.stiffness
        kr = _vector(b["k_rot"], f"bushing '{name}' k_rot", source, positive=True) * units.rot_stiffness
        rot = rotation_zyx(_vector(b.get("orientation_zyx", [0.0, 0.0, 0.0]),
                                   f"bushing '{name}' orientation_zyx", source) * units.angle)
        bushings[name] = BushingSpec(name, kt, kr, mirror_rotation(rot) if mirror else rot,
                                     nonlinear_io.bushing_tables(name, b, units, mirror=mirror, source=source))

    rk = raw.get("rack") or {}
    rack = RackSpec(
        travel_limit=_number(rk.get("travel_limit", 100.0), "[rack].travel_limit", source, positive=True)
        * units.length,
        stiffness=_number(rk["stiffness"], "[rack].stiffness", source, positive=True) * units.stiffness
        if "stiffness" in rk else None,
    )
    known_tables = {"model", "hardpoints", "wheel", "spring", "bushings", "rack", "layout", "vehicle",
                    "anti_roll_bar", "stops", "damper"}
    for key in raw:
        if key not in known_tables:
            raise ModelFileError(f"unknown table [{key}] (known: {', '.join(sorted(known_tables))})",
                                 source=source)
    extra = {k: raw[k] for k in ("layout",) if k in raw}
    extra.update(nonlinear_io.parse(raw, units, source=source))
    if "anti_roll_bar" in raw:
        extra["anti_roll_bar"] = _anti_roll_bar(raw["anti_roll_bar"], units, source)
    if "vehicle" in raw:
        extra["vehicle"] = _vehicle(raw["vehicle"], units, source)
    return SuspensionSpec(
        template=template, name=str(model.get("name", template)), side=side, hardpoints=hardpoints,
        wheel=wheel, spring=spring, bushings=bushings, rack=rack, source=source, extra=extra,
    )


def _anti_roll_bar(raw, units, source) -> dict:
    """[anti_roll_bar]: rate [rotational stiffness unit], lever [length], point (hardpoint on
    the body the drop link acts on; default spring_lower)."""
    if not isinstance(raw, dict):
        raise ModelFileError("[anti_roll_bar] must be a table (rate, lever, point)", source=source)
    for key in raw:
        if key not in ("rate", "lever", "point"):
            raise ModelFileError(f"[anti_roll_bar]: unknown key '{key}' (known: rate, lever, point)", source=source)
    for key in ("rate", "lever"):
        if key not in raw:
            raise ModelFileError(f"[anti_roll_bar].{key} is missing", source=source)
    return {"rate": _number(raw["rate"], "[anti_roll_bar].rate", source, positive=True) * units.rot_stiffness,
            "lever": _number(raw["lever"], "[anti_roll_bar].lever", source, positive=True) * units.length,
            "point": str(raw.get("point", "spring_lower"))}


VEHICLE_KEYS = {"wheelbase": "length", "cg_height": "length", "track": "length",
                "brake_fraction": None, "drive_fraction": None, "axle": "name", "drive": "name",
                "rack_ratio": "length"}


def _vehicle(raw, units, source) -> dict:
    """[vehicle]: wheelbase, cg_height [length]; brake_fraction, drive_fraction [-] of this
    axle; axle = "front" | "rear"; drive = "chassis" | "hub"; rack_ratio [length per rad of
    handwheel, optional]."""
    if not isinstance(raw, dict):
        raise ModelFileError("[vehicle] must be a table", source=source)
    out = {}
    for key, value in raw.items():
        if key not in VEHICLE_KEYS:
            raise ModelFileError(f"[vehicle]: unknown key '{key}' (known: {', '.join(sorted(VEHICLE_KEYS))})",
                                 source=source)
        kind = VEHICLE_KEYS[key]
        if kind == "name":
            out[key] = str(value)
        elif kind == "length":
            out[key] = _number(value, f"[vehicle].{key}", source, positive=True) * units.length
        else:
            out[key] = _number(value, f"[vehicle].{key}", source)
    if out.get("axle", "front") not in ("front", "rear"):
        raise ModelFileError(f"[vehicle].axle must be 'front' or 'rear', got {out['axle']!r}", source=source)
    if out.get("drive", "chassis") not in ("chassis", "hub"):
        raise ModelFileError(f"[vehicle].drive must be 'chassis' or 'hub', got {out['drive']!r}", source=source)
    return out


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
