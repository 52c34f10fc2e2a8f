"""Hardpoint tables in and out: Adams/Car-style subsystem (``.sub``) hardpoint blocks and
plain CSV tables.

Inside kcsusp hardpoints are the **left** corner in the ISO 8855 vehicle frame (x forward,
y left, z up), in metres. The two exchange formats and their conversions:

- **Adams/Car subsystem** (``.sub``, the TeimOrbit text layout): a ``[UNITS]`` block
  (``LENGTH = 'mm'``, ``'cm'``, ``'meter'`` or ``'inch'``) and a hardpoint table whose
  header is ``{hardpoint_name symmetry x_value y_value z_value}`` (``symmetry`` is
  ``'left/right'`` or ``'single'``; a ``left/right`` row is the left point, as Adams/Car
  stores it). Names may carry the Adams/Car prefixes ``hpl_`` (left), ``hpr_`` (right) or
  ``hps_`` (single); ``hpr_`` rows are the mirror of ``hpl_`` rows and are skipped. The
  Adams/Car vehicle frame is x rearward, y right, z up, so ``x_iso = -x``, ``y_iso = -y``,
  ``z_iso = z`` (``frame="adams_car"``, the default); ``frame="iso"`` reads the numbers as
  ISO. The reader refuses a file without a length unit, and a left point whose y is on
  the right in the stated frame (the frame cannot be what was stated).
- **CSV**: a header ``name,x_<unit>,y_<unit>,z_<unit>`` (unit ``mm``, ``cm``, ``m`` or
  ``in``, the same for all three) or ``name,x,y,z`` with ``length_unit`` given; rows are
  the left corner in the ISO frame.

Writers emit the same layouts (CSV with the unit in the header, ``.sub`` with its
``[UNITS]`` block and ``hpl_`` names), so a table read, written and read again is the same.
"""

from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path

import numpy as np

from .errors import ModelFileError

#: Adams length unit names -> metres
ADAMS_LENGTH = {"mm": 1e-3, "millimeter": 1e-3, "cm": 1e-2, "centimeter": 1e-2, "meter": 1.0, "m": 1.0,
                "km": 1e3, "inch": 0.0254, "in": 0.0254, "foot": 0.3048, "ft": 0.3048}
CSV_LENGTH = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254}
FRAMES = ("adams_car", "iso")
#: ISO -> Adams/Car vehicle frame (its own inverse): x rearward, y right, z up
ADAMS_FROM_ISO = np.diag([-1.0, -1.0, 1.0])
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,63}\Z")


def _frame_matrix(frame: str, source) -> np.ndarray:
    if frame not in FRAMES:
        raise ModelFileError(f"frame must be one of {', '.join(FRAMES)}, got {frame!r}", source=source)
    return ADAMS_FROM_ISO if frame == "adams_car" else np.eye(3)


def _read_text(path) -> str:
    from .files import read_utf8

    return read_utf8(path, what="a hardpoint table")


def _finite(text: str, where: str, source) -> float:
    try:
        x = float(text)
    except ValueError:
        raise ModelFileError(f"{where}: {text!r} is not a number", source=source) from None
    if not math.isfinite(x):
        raise ModelFileError(f"{where}: {text!r} is not finite", source=source)
    return x


def _check_name(name: str, where: str, source) -> str:
    if not _NAME.match(name):
        raise ModelFileError(f"{where}: {name!r} is not a valid hardpoint name (letters, digits and _)",
                             source=source)
    return name


# ---------------------------------------------------------------------------- Adams .sub

def read_adams_sub(path=None, *, text: str | None = None, frame: str = "adams_car") -> dict:
    """Hardpoints of an Adams/Car subsystem file: name -> [x, y, z] [m], left corner, ISO frame.

    The ``hpl_`` / ``hpr_`` / ``hps_`` prefix is dropped from the names. Give ``path`` or
    ``text``."""
    source = str(path) if path is not None else "<.sub text>"
    if text is None:
        text = _read_text(path)
    M = _frame_matrix(frame, source)
    unit = None
    block = None
    header = None
    rows = {}
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("$") or line.startswith("!"):
            continue
        m = re.fullmatch(r"\[([A-Za-z_0-9]+)\]", line)
        if m:
            block, header = m.group(1).upper(), None
            continue
        if block == "UNITS":
            m = re.fullmatch(r"([A-Za-z_]+)\s*=\s*'([^']*)'", line)
            if m and m.group(1).upper() == "LENGTH":
                name = m.group(2).strip().lower()
                if name not in ADAMS_LENGTH:
                    raise ModelFileError(f"line {lineno}: [UNITS] LENGTH = '{m.group(2)}' is not a known unit "
                                         f"(known: {', '.join(ADAMS_LENGTH)})", source=source)
                unit = ADAMS_LENGTH[name]
            continue
        if line.startswith("{"):
            header = line.strip("{} ").lower().split()
            continue
        if header and "hardpoint_name" in header:
            _sub_row(line, lineno, header, rows, source)
    if not rows:
        raise ModelFileError("no hardpoint table found (a header {hardpoint_name symmetry x_value y_value "
                             "z_value} followed by rows)", source=source)
    if unit is None:
        raise ModelFileError("no [UNITS] block with LENGTH: the unit of the hardpoints cannot be determined",
                             source=source)
    out = {}
    for name, (sym, xyz, lineno) in rows.items():
        p = M @ (np.array(xyz) * unit)
        if sym == "left" and p[1] < 0.0:
            raise ModelFileError(f"line {lineno}: left hardpoint '{name}' has y = {xyz[1]:g} on the right side in "
                                 f"the {frame} frame: the file's frame cannot be the one stated (frame="
                                 f"{'iso' if frame == 'adams_car' else 'adams_car'}?)", source=source)
        out[name] = p
    return out


def _sub_row(line, lineno, header, rows, source):
    cells = [c for c in re.findall(r"'([^']*)'|(\S+)", line)]
    values = [a if a else b for a, b in cells]
    if len(values) != len(header):
        raise ModelFileError(f"line {lineno}: {len(values)} fields, the table header names {len(header)}",
                             source=source)
    row = dict(zip(header, values))
    for key in ("x_value", "y_value", "z_value"):
        if key not in row:
            raise ModelFileError(f"line {lineno}: the hardpoint table has no {key} column", source=source)
    name = row["hardpoint_name"]
    sym = row.get("symmetry", "").lower()
    prefix = name[:4].lower()
    if prefix == "hpr_":
        return  # the mirror of its hpl_ row
    if prefix in ("hpl_", "hps_"):
        sym = "left" if prefix == "hpl_" else "single"
        name = name[4:]
    elif sym in ("left/right", "left", ""):
        sym = "left"
    elif sym != "single":
        raise ModelFileError(f"line {lineno}: symmetry '{row['symmetry']}' is not 'left/right' or 'single'",
                             source=source)
    name = _check_name(name, f"line {lineno}", source)
    if name in rows:
        raise ModelFileError(f"line {lineno}: hardpoint '{name}' given twice", source=source)
    xyz = [_finite(row[k], f"line {lineno} {k}", source) for k in ("x_value", "y_value", "z_value")]
    rows[name] = (sym, xyz, lineno)


def adams_sub_text(hardpoints: dict, *, length_unit: str = "mm", title: str = "kcsusp hardpoints") -> str:
    """An Adams/Car-style subsystem hardpoint block: ``[UNITS]`` and a left/right table in the
    Adams/Car frame (x rearward, y right, z up) of ``hardpoints`` (name -> [m], left, ISO)."""
    scale = {"mm": 1e-3, "meter": 1.0, "cm": 1e-2, "inch": 0.0254}[length_unit]
    lines = ["$" + "-" * 62 + "MDI_HEADER", "[MDI_HEADER]", " FILE_TYPE  =  'sub'", " FILE_VERSION  =  5.0",
             " FILE_FORMAT  =  'ASCII'", " (COMMENTS)", " {comment_string}", f" '{title}'",
             "$" + "-" * 67 + "UNITS", "[UNITS]", f" LENGTH  =  '{length_unit}'", " ANGLE  =  'degrees'",
             " FORCE  =  'newton'", " MASS  =  'kg'", " TIME  =  'second'",
             "$" + "-" * 63 + "HARDPOINT", "[HARDPOINT]",
             " {hardpoint_name                symmetry        x_value         y_value         z_value}"]
    for name, p in hardpoints.items():
        q = ADAMS_FROM_ISO @ np.asarray(p, float) / scale
        lines.append(f" {chr(39) + name + chr(39):<30} 'left/right'  " +
                     "  ".join(f"{_num(x):>14}" for x in q))
    return "\n".join(lines) + "\n"


def _num(x: float) -> str:
    x = float(x)
    return "0.0" if x == 0.0 else repr(x)


# ---------------------------------------------------------------------------- CSV

def read_csv(path=None, *, text: str | None = None, length_unit: str | None = None) -> dict:
    """Hardpoints of a CSV table ``name,x_<unit>,y_<unit>,z_<unit>`` (or ``name,x,y,z`` with
    ``length_unit``): name -> [x, y, z] [m], left corner, ISO frame."""
    source = str(path) if path is not None else "<csv text>"
    if text is None:
        text = _read_text(path)
    reader = csv.reader(io.StringIO(text))
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise ModelFileError("empty CSV", source=source) from None
    if len(header) != 4 or header[0].lower() != "name":
        raise ModelFileError(f"header must be name,x_<unit>,y_<unit>,z_<unit> (or name,x,y,z), got "
                             f"{','.join(header)}", source=source)
    units = []
    for axis, h in zip("xyz", header[1:]):
        m = re.fullmatch(rf"{axis}(?:_([A-Za-z]+))?", h.lower())
        if not m:
            raise ModelFileError(f"header column {h!r} must be {axis} or {axis}_<unit>", source=source)
        units.append(m.group(1))
    if len(set(units)) != 1:
        raise ModelFileError(f"the columns give different units {units}", source=source)
    unit = units[0] or length_unit
    if unit is None:
        raise ModelFileError("the length unit cannot be determined: name the columns x_mm,y_mm,z_mm (or give "
                             "length_unit)", source=source)
    if units[0] and length_unit and units[0] != length_unit:
        raise ModelFileError(f"the header says {units[0]}, length_unit says {length_unit}", source=source)
    if unit not in CSV_LENGTH:
        raise ModelFileError(f"unknown length unit {unit!r} (known: {', '.join(CSV_LENGTH)})", source=source)
    out = {}
    for lineno, row in enumerate(reader, 2):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != 4:
            raise ModelFileError(f"line {lineno}: {len(row)} fields, expected 4 (name,x,y,z)", source=source)
        name = _check_name(row[0].strip(), f"line {lineno}", source)
        if name in out:
            raise ModelFileError(f"line {lineno}: hardpoint '{name}' given twice", source=source)
        out[name] = np.array([_finite(c.strip(), f"line {lineno} {a}", source) for a, c in zip("xyz", row[1:])]) \
            * CSV_LENGTH[unit]
    if not out:
        raise ModelFileError("no hardpoint rows", source=source)
    return out


def csv_text(hardpoints: dict, *, length_unit: str = "mm") -> str:
    """A CSV table ``name,x_<unit>,y_<unit>,z_<unit>`` of ``hardpoints`` (name -> [m], left, ISO)."""
    scale = CSV_LENGTH[length_unit]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["name", f"x_{length_unit}", f"y_{length_unit}", f"z_{length_unit}"])
    for name, p in hardpoints.items():
        w.writerow([name] + [_num(x) for x in np.asarray(p, float) / scale])
    return buf.getvalue()


def hardpoints_toml(hardpoints: dict, *, length_unit: str = "mm") -> str:
    """A ``[hardpoints]`` block (numbers in ``length_unit``) to paste into a model file."""
    scale = CSV_LENGTH[length_unit]
    width = max(len(n) for n in hardpoints)
    lines = [f"[hardpoints]  # [{length_unit}], left corner, ISO frame (x forward, y left, z up)"]
    for name, p in hardpoints.items():
        lines.append(f"{name:<{width}} = [" + ", ".join(_num(x) for x in np.asarray(p, float) / scale) + "]")
    return "\n".join(lines) + "\n"


def model_hardpoints(path) -> dict:
    """The hardpoints of a model file (left corner, ISO, [m]) for writing out."""
    from .spec import load_spec

    return dict(load_spec(Path(path), side="left").hardpoints)


#: the public API of this module (docs/python-api.md)
__all__ = [
    "read_csv", "read_adams_sub", "csv_text", "adams_sub_text", "hardpoints_toml",
    "model_hardpoints"
]
