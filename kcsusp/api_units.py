"""The unit rule of the public Python API, in one place.

Every length or angle a public function takes or a public result gives is named with its
unit, ``_mm`` or ``_deg`` (``travels_mm``, ``link_radius_mm``, ``toe_deg``); SI inside. An
older name without the engineering unit stays only where shipped code, notebooks or tests
call it: it is a **deprecated alias** in its stated SI unit (m, rad), documented as such;
giving both names is an error, and an alias value implausible in SI (a length of a metre or
more where a suspension has centimetres) is refused with the unit-named keyword suggested,
as ``solve(wheel_travel=40.0)`` is. ``docs/python-api.md`` lists every name with its unit.
"""

from __future__ import annotations

import math

from .errors import InputError

_SCALE = {"mm": 1e-3, "deg": math.pi / 180.0}
_SI_UNIT = {"mm": "metres", "deg": "radians"}


def _values(v):
    if v is None:
        return []
    if isinstance(v, dict):
        return [x for x in v.values() if x is not None]
    if isinstance(v, (str, bytes)):
        return [v]
    try:
        return [x for x in v]
    except TypeError:
        return [v]


def _convert(v, scale):
    if v is None:
        return None
    if isinstance(v, dict):
        return {k: None if x is None else float(x) * scale for k, x in v.items()}
    if isinstance(v, (int, float)):
        return float(v) * scale
    return [float(x) * scale for x in v]


def si_input(si_name: str, si_value, eng_value, *, unit: str = "mm", si_default=None, limit: float = 1.0):
    """The SI value of an input given by its unit-named keyword (``<si_name>_<unit>``, in
    ``unit``) or by its deprecated SI alias ``si_name``: scalars, sequences and dicts keyed by
    corner alike. Both given: :class:`InputError`. An alias whose value's magnitude reaches
    ``limit`` (in SI) is refused as a unit mistake, naming the unit-named keyword."""
    eng_name = f"{si_name}_{unit}" if not si_name.endswith("_m") else f"{si_name[:-2]}_{unit}"
    scale = _SCALE[unit]
    given_si = si_value is not None and not _same(si_value, si_default)
    if eng_value is not None:
        if given_si:
            raise InputError(f"give {si_name} [{'m' if unit == 'mm' else 'rad'}] or {eng_name} [{unit}], not both")
        return _convert(eng_value, scale)
    for x in _values(si_value):
        try:
            big = abs(float(x)) >= limit
        except (TypeError, ValueError):
            continue  # not a number: the function it is passed to says why
        if big:
            raise InputError(f"{si_name}={float(x):g} is in {_SI_UNIT[unit]} (deprecated; {float(x):g} is not a "
                             f"suspension's): for {'millimetres' if unit == 'mm' else 'degrees'}, use "
                             f"{eng_name}={float(x):g}")
    return si_value


def _same(a, b) -> bool:
    try:
        return bool(a == b)
    except Exception:  # arrays: compare element-wise
        return False
