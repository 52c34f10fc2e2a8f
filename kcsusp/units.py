"""Unit conversion at the edges of kcsusp.

Inside kcsusp everything is SI (m, N, N*m, rad, N/m, N*m/rad). Model files, CLI flags
and reports use engineering units (mm, N, N*m, deg, N/mm, N*mm/rad); this module is
the one place that converts between the two. A quantity whose unit is not known is an
error, never a guess.
"""

from __future__ import annotations

import math

from .errors import UnitsError

LENGTH = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "in": 0.0254}
FORCE = {"N": 1.0, "kN": 1e3, "lbf": 4.4482216152605}
ANGLE = {"rad": 1.0, "deg": math.pi / 180.0}
# rotational stiffness: moment per radian
ROT_STIFFNESS = {
    "N*m/rad": 1.0,
    "N*mm/rad": 1e-3,
    "N*m/deg": 180.0 / math.pi,
    "N*mm/deg": 1e-3 * 180.0 / math.pi,
}

#: unit systems a model file may declare, with the quantity kinds they must name
REQUIRED_UNIT_KEYS = ("length", "force", "angle", "rotational_stiffness")

MM = 1e-3
DEG = math.pi / 180.0


class UnitSystem:
    """The units a model file declares once at its top, as factors to SI."""

    def __init__(self, spec: dict, *, source: str | None = None):
        if not isinstance(spec, dict):
            raise UnitsError(
                "[model].units must be a table such as "
                '{ length = "mm", force = "N", angle = "deg", rotational_stiffness = "N*mm/rad" }',
                source=source,
            )
        missing = [k for k in REQUIRED_UNIT_KEYS if k not in spec]
        if missing:
            raise UnitsError(
                f"[model].units does not state the unit of: {', '.join(missing)} "
                "(a number without a known unit is an error)",
                source=source,
            )
        self.names = dict(spec)
        self.length = _lookup(LENGTH, spec["length"], "length", source)
        self.force = _lookup(FORCE, spec["force"], "force", source)
        self.angle = _lookup(ANGLE, spec["angle"], "angle", source)
        self.rot_stiffness = _lookup(
            ROT_STIFFNESS, spec["rotational_stiffness"], "rotational_stiffness", source
        )

    @property
    def stiffness(self) -> float:
        """Translational stiffness factor to N/m (force unit per length unit)."""
        return self.force / self.length


def _lookup(table: dict, name, kind: str, source):
    try:
        return table[name]
    except (KeyError, TypeError):
        raise UnitsError(
            f"unknown {kind} unit {name!r} (known: {', '.join(table)})", source=source
        ) from None
