"""Bushing rates and curves in and out of Adams-style bushing property files (``.bus``).

The layout read and written is the TeimOrbit text of an Adams/Car bushing property file as
far as statics needs it:

- ``$`` and ``!`` start comment lines; ``[BLOCK]`` opens a block; ``KEY = value`` lines;
- ``[UNITS]``: ``LENGTH`` (``'mm'``, ``'cm'``, ``'meter'``, ``'inch'``, ...), ``FORCE``
  (``'newton'``, ``'kilo_newton'``, ``'pound_force'``, ...) and ``ANGLE`` (``'degrees'`` or
  ``'radians'``); all three are required when a curve of their kind is given;
- six curves ``[FX_CURVE] [FY_CURVE] [FZ_CURVE]`` (force against deflection along the
  bushing frame's x, y, z) and ``[TX_CURVE] [TY_CURVE] [TZ_CURVE]`` (torque against rotation
  about them), each an optional ``{ x y }`` header line and rows of two numbers; torques are
  in the file's FORCE x LENGTH (N*mm for ``newton`` and ``mm``);
- other blocks (``[MDI_HEADER]``, ``[DAMPING]``, ``[SHAPE]``, ...) are skipped: damping and
  geometry do not enter a static equilibrium.

Directions are those of the bushing frame, which a kcsusp model gives by its bushing's
orientation (``orientation_zyx`` or axis vectors), so ``FX_CURVE`` becomes ``table_x`` and so on.
A curve must pass through (0, 0) (a bushing unloaded at design) and never fall; its rate at
zero deflection is the slope there of the monotone cubic (PCHIP) kcsusp puts through a
bushing table, which is the linear rate (``k_trans``, ``k_rot``) of the block written. :func:`bushing_toml` writes a ``[bushings.<name>]`` block for a model
file in mm, N, deg and N*mm/rad; :func:`adams_bushing_text` writes a property file from SI
rates or curves, which reads back to the same numbers.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from .curves import pchip_slopes
from .errors import ModelFileError
from .interchange import ADAMS_LENGTH

#: Adams force unit names -> newtons
ADAMS_FORCE = {"newton": 1.0, "n": 1.0, "kilo_newton": 1e3, "kn": 1e3, "pound_force": 4.4482216152605,
               "lbf": 4.4482216152605, "kilogram_force": 9.80665, "kgf": 9.80665, "ounce_force": 0.27801385095378,
               "dyne": 1e-5, "millinewton": 1e-3}
#: Adams angle unit names -> radians
ADAMS_ANGLE = {"degrees": math.pi / 180.0, "degree": math.pi / 180.0, "deg": math.pi / 180.0,
               "radians": 1.0, "radian": 1.0, "rad": 1.0}
CURVES = {"FX_CURVE": "x", "FY_CURVE": "y", "FZ_CURVE": "z", "TX_CURVE": "rx", "TY_CURVE": "ry", "TZ_CURVE": "rz"}
DIRECTIONS = ("x", "y", "z", "rx", "ry", "rz")
MAX_ROWS = 10000


@dataclass
class AdamsBushing:
    """What a bushing property file says, in SI: per direction (``x, y, z, rx, ry, rz``) the
    curve ``(deflection [m or rad], force [N or N*m])`` and the rate at zero deflection
    [N/m or N*m/rad]. ``units``: the file's unit names."""

    curves: dict = field(default_factory=dict)
    rates: dict = field(default_factory=dict)
    units: dict = field(default_factory=dict)
    source: str = ""

    @property
    def k_trans(self) -> np.ndarray:
        """Translational rates at zero deflection [N/m], bushing frame x, y, z."""
        return np.array([self.rates[d] for d in ("x", "y", "z")])

    @property
    def k_rot(self) -> np.ndarray:
        """Rotational rates at zero rotation [N*m/rad], about bushing frame x, y, z."""
        return np.array([self.rates[d] for d in ("rx", "ry", "rz")])

    def is_linear(self, rel: float = 1e-9) -> bool:
        """True when every curve is a straight line through the origin (to ``rel``)."""
        for d, (x, y) in self.curves.items():
            k = self.rates[d]
            if np.max(np.abs(y - k * x)) > rel * max(float(np.max(np.abs(y))), 1e-300):
                return False
        return True


def _unit(table: dict, kind: str, name: str, lineno: int, source) -> float:
    key = name.strip().lower()
    if key not in table:
        raise ModelFileError(f"line {lineno}: [UNITS] {kind} = '{name}' is not a known unit (known: "
                             f"{', '.join(table)})", source=source)
    return table[key]


def read_adams_bushing(path=None, *, text: str | None = None) -> AdamsBushing:
    """The curves and zero-deflection rates of a bushing property file (module docstring),
    in SI. Give ``path`` or ``text``. Refused with a one-line
    :class:`~kcsusp.errors.ModelFileError`: no curve, a curve without the units it needs, a
    row that is not two finite numbers, a curve that does not pass through (0, 0) or falls."""
    from .files import read_utf8

    source = str(path) if path is not None else "<.bus text>"
    if text is None:
        text = read_utf8(path, what="a bushing property file")
    names = {}
    where = {}
    block = None
    rows = {}
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line[0] in "$!":
            continue
        m = re.fullmatch(r"\[\s*([A-Za-z_0-9]+)\s*\]", line)
        if m:
            block = m.group(1).upper()
            if block in CURVES:
                if CURVES[block] in rows:
                    raise ModelFileError(f"line {lineno}: [{block}] given twice", source=source)
                rows[CURVES[block]] = []
                where[CURVES[block]] = (block, lineno)
            continue
        if block == "UNITS":
            m = re.fullmatch(r"([A-Za-z_]+)\s*=\s*'([^']*)'", line)
            if m:
                names[m.group(1).upper()] = (m.group(2), lineno)
            continue
        if block in CURVES:
            if line.startswith("{"):
                continue
            parts = line.split()
            if len(parts) != 2:
                raise ModelFileError(f"line {lineno}: [{block}] rows are two numbers (deflection, force), got "
                                     f"{line[:60]!r}", source=source)
            try:
                x, y = float(parts[0]), float(parts[1])
            except ValueError:
                raise ModelFileError(f"line {lineno}: [{block}] row {line[:60]!r} is not two numbers",
                                     source=source) from None
            if not (math.isfinite(x) and math.isfinite(y)):
                raise ModelFileError(f"line {lineno}: [{block}] row {line[:60]!r} is not finite", source=source)
            rows[CURVES[block]].append((x, y))
            if len(rows[CURVES[block]]) > MAX_ROWS:
                raise ModelFileError(f"[{block}]: more than {MAX_ROWS} rows", source=source)
    if not rows:
        raise ModelFileError("no curve found: a bushing property file gives [FX_CURVE] ... [TZ_CURVE] "
                             "(deflection, force) tables", source=source)

    def factor(key, table, kind):
        if key not in names:
            raise ModelFileError(f"no [UNITS] {key}: the unit of the {kind} cannot be determined", source=source)
        return _unit(table, key, names[key][0], names[key][1], source)

    out = AdamsBushing(units={k: v for k, (v, _) in names.items()}, source=source)
    for d in DIRECTIONS:
        if d not in rows:
            continue
        block, lineno = where[d]
        if len(rows[d]) < 2:
            raise ModelFileError(f"[{block}] (line {lineno}) needs at least two rows", source=source)
        rot = d.startswith("r")
        fx = factor("ANGLE", ADAMS_ANGLE, "rotations") if rot else factor("LENGTH", ADAMS_LENGTH, "deflections")
        fy = factor("FORCE", ADAMS_FORCE, "forces") * (factor("LENGTH", ADAMS_LENGTH, "torques") if rot else 1.0)
        a = np.array(rows[d], float)
        order = np.argsort(a[:, 0], kind="stable")
        x, y = a[order, 0], a[order, 1]
        if np.any(np.diff(x) <= 0.0):
            raise ModelFileError(f"[{block}] (line {lineno}): two rows at the same deflection", source=source)
        if np.any(np.diff(y) < 0.0):
            raise ModelFileError(f"[{block}] (line {lineno}): the force falls with deflection (a bushing's curve "
                                 "never falls)", source=source)
        if not (x[0] <= 0.0 <= x[-1]):
            raise ModelFileError(f"[{block}] (line {lineno}): the curve must cover zero deflection", source=source)
        y0 = float(np.interp(0.0, x, y))
        if abs(y0) > 1e-9 * max(float(np.max(np.abs(y))), 1e-300):
            raise ModelFileError(f"[{block}] (line {lineno}): the curve gives {y0:g} at zero deflection; it must "
                                 "pass through (0, 0) (a bushing unloaded at design; a preload is not read)",
                                 source=source)
        if not np.any(x == 0.0):  # the origin as a row, so the table passes through it exactly
            k = int(np.searchsorted(x, 0.0))
            x, y = np.insert(x, k, 0.0), np.insert(y, k, 0.0)
        else:
            y = np.where(x == 0.0, 0.0, y)
        i = int(np.flatnonzero(x == 0.0)[0])
        out.curves[d] = (x * fx, y * fy)
        out.rates[d] = float(pchip_slopes(x, y)[i]) * fy / fx
    missing = [d for d in DIRECTIONS if d not in out.rates]
    if missing:
        raise ModelFileError(f"no curve for {', '.join(missing)} "
                             f"({', '.join(k for k, v in CURVES.items() if v in missing)}): a bushing needs all six "
                             "rates", source=source)
    return out


def _num(v: float) -> str:
    """A number as written: 15 significant digits (unit conversions leave round-off in the
    last place of a double, which 15 digits drop)."""
    v = float(f"{float(v):.15g}")
    return "0.0" if v == 0.0 else repr(v)


def bushing_toml(bushing: AdamsBushing, name: str, *, tables: bool | None = None) -> str:
    """A ``[bushings.<name>]`` block for a model file whose units are mm, N, deg and
    N*mm/rad: ``k_trans`` / ``k_rot`` (the rates at zero deflection) and, unless the file's
    curves are straight lines (or ``tables=False``), a ``table_<dir>`` per direction. The
    orientation is the model's to give (``orientation_zyx`` or axis vectors)."""
    if tables is None:
        tables = not bushing.is_linear()
    kt = bushing.k_trans * 1e-3  # N/m -> N/mm
    kr = bushing.k_rot * 1e3  # N*m/rad -> N*mm/rad
    lines = [f"# from {bushing.source}: rates at zero deflection"
             + ("; the curves as tables" if tables else "") + "; units mm, N, deg, N*mm/rad",
             f"[bushings.{name}]",
             f"k_trans = [{', '.join(_num(v) for v in kt)}]   # N/mm along bushing x, y, z",
             f"k_rot = [{', '.join(_num(v) for v in kr)}]   # N*mm/rad about bushing x, y, z",
             "# orientation_zyx = [0.0, 0.0, 0.0]   # deg: the bushing frame, as the model places it"]
    if tables:
        for d in DIRECTIONS:
            x, y = bushing.curves[d]
            if d.startswith("r"):
                xs, ys = np.degrees(x), y * 1e3  # rad -> deg, N*m -> N*mm
            else:
                xs, ys = x * 1e3, y  # m -> mm
            lines.append(f"table_{d} = [{', '.join(f'[{_num(a)}, {_num(b)}]' for a, b in zip(xs, ys))}]")
    return "\n".join(lines) + "\n"


def adams_bushing_text(k_trans, k_rot, *, curves: dict | None = None, span=(5.0, 10.0),
                       title: str = "kcsusp bushing") -> str:
    """An Adams-style bushing property file (mm, newton, degrees; torques in N*mm) of SI
    rates ``k_trans`` [N/m] and ``k_rot`` [N*m/rad]: straight lines over +/- ``span``
    (deflection [mm], rotation [deg]) in 11 rows, or the given ``curves`` (direction -> SI
    ``(x, y)``) where there are any. Numbers carry 15 significant digits."""
    curves = dict(curves or {})
    rates = dict(zip(("x", "y", "z"), map(float, k_trans))) | dict(zip(("rx", "ry", "rz"), map(float, k_rot)))
    out = ["$" + "-" * 60 + "MDI_HEADER", "[MDI_HEADER]", " FILE_TYPE = 'bus'", " FILE_VERSION = 4.0",
           " FILE_FORMAT = 'ASCII'", f"$ {title}", "$" + "-" * 65 + "UNITS", "[UNITS]", " LENGTH = 'mm'",
           " ANGLE = 'degrees'", " FORCE = 'newton'", " MASS = 'kg'", " TIME = 'second'"]
    for block, d in CURVES.items():
        rot = d.startswith("r")
        if d in curves:
            x, y = (np.asarray(v, float) for v in curves[d])
            xs, ys = (np.degrees(x), y * 1e3) if rot else (x * 1e3, y)
        else:  # in the file's units: mm and N/mm, deg and N*mm/deg
            xs = np.linspace(-1.0, 1.0, 11) * span[1 if rot else 0]
            ys = xs * (rates[d] * 1e3 * math.pi / 180.0 if rot else rates[d] * 1e-3)
        out += ["$" + "-" * 62 + block, f"[{block}]", " { angle torque }" if rot else " { disp force }"]
        out += [f" {_num(a)} {_num(b)}" for a, b in zip(xs, ys)]
    return "\n".join(out) + "\n"
