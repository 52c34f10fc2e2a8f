"""Writing an optimised model back into its hardpoint file (:func:`write_model`): the
optimised rates, hardpoints, bushing orientations, wheel radius, stop gaps and scaled tables,
each in the file's own units and layout (comments kept), read back and checked.

The file gives the left corner; a right-side result is mirrored back. Used by
:func:`kcsusp.optimize.run` (``kcsusp optimize``).
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

import numpy as np

from .conventions import MIRROR
from .errors import InputError
from .variants import _file_rotation, _zyx_angles


def write_model(result, model_path, out_path, *, note: str = "") -> Path:
    """The model's hardpoint file with the optimised rates, hardpoints, orientations, wheel
    radius, stops and tables written in (the file's own units, comments kept), checked by
    reading it back. A bushing's orientation is written in the form its file gives it:
    ``orientation_zyx`` angles (added when the file leaves them at their default), or the
    ``z_axis`` and ``x_axis`` of its frame when the file gives ``z_axis``."""
    from .spec import load_spec
    from .units import UnitSystem

    model_path, out_path = Path(model_path), Path(out_path)
    text = model_path.read_text()
    raw = tomllib.loads(text)
    units = UnitSystem(raw["model"]["units"], source=str(model_path))
    lines = text.splitlines()
    section = None
    done = set()
    fmt = lambda v: f"{v:.9g}"  # noqa: E731
    tables = _nonlinear_edits(result.nonlinear)
    stop_index = -1
    stop_names = [s.get("name", f"{s['kind']}_stop") for s in raw.get("stops", [])]
    vectors = _orientation_edits(result, raw, units)  # section -> {key: value text}
    headers = {}  # section -> index of its header line
    for k, line in enumerate(lines):
        if re.match(r"\s*\[\[\s*stops\s*\]\]\s*(#.*)?$", line):
            stop_index += 1
            section = f"stops.{stop_names[stop_index]}"
            continue
        m = re.match(r"\s*\[([^\]]+)\]\s*(#.*)?$", line)
        if m:
            section = m.group(1).strip()
            headers.setdefault(section, k)
            continue
        if section in vectors:
            m = re.match(r"(\s*)(orientation_zyx|z_axis|x_axis)(\s*=\s*)(\[[^\]]*\])(.*)$", line)
            if m and m.group(2) in vectors[section]:
                lines[k] = f"{m.group(1)}{m.group(2)}{m.group(3)}{vectors[section][m.group(2)]}{m.group(5)}"
                done.add((section, m.group(2)))
                continue
        if section == "wheel" and result.wheel_radius_mm is not None:
            m = re.match(r"(\s*)(radius)(\s*=\s*)([-+0-9.eE_]+)(.*)$", line)
            if m:
                lines[k] = f"{m.group(1)}radius{m.group(3)}{result.wheel_radius_mm * 1e-3 / units.length:.12g}{m.group(5)}"
                done.add(("wheel", "radius"))
                continue
        if section is not None and section in tables:
            m = re.match(r"(\s*)([A-Za-z_]+)(\s*=\s*)(.*?)(\s*#.*)?$", line)
            if m and m.group(2) in tables[section]:
                new = _edited_value(m.group(2), m.group(4), tables[section][m.group(2)], units, section)
                if new is not None:
                    lines[k] = f"{m.group(1)}{m.group(2)}{m.group(3)}{new}{m.group(5) or ''}"
                    done.add((section, m.group(2)))
                    continue
        if section == "hardpoints" and result.hardpoints:
            m = re.match(r"(\s*)([A-Za-z0-9_]+)(\s*=\s*)(\[[^\]]*\])(.*)$", line)
            if m and m.group(2) in result.hardpoints:
                c = np.asarray(result.hardpoints[m.group(2)], float)
                c = MIRROR @ c if result.suspension.side == "right" else c  # the file gives the left side
                lines[k] = f"{m.group(1)}{m.group(2)}{m.group(3)}[" + ", ".join(f"{v / units.length:.12g}" for v in c) \
                    + f"]{m.group(5)}"
                done.add(("hardpoints", m.group(2)))
            continue
        m = re.match(r"(\s*)(k_trans|k_rot|rate)(\s*=\s*)(\[[^\]]*\]|[-+0-9.eE]+)(.*)$", line)
        if not m or section is None:
            continue
        key = m.group(2)
        if section == "spring" and key == "rate" and "spring" in result.rates:
            new = fmt(result.rates["spring"] / units.stiffness)
        elif section.startswith("bushings.") and key in ("k_trans", "k_rot") and section[9:] in result.rates:
            si = units.stiffness if key == "k_trans" else units.rot_stiffness
            new = "[" + ", ".join(fmt(v / si) for v in result.rates[section[9:]][key]) + "]"
        else:
            continue
        lines[k] = f"{m.group(1)}{key}{m.group(3)}{new}{m.group(5)}"
        done.add((section, key))
    # an orientation key the file leaves at its default (orientation_zyx, or x_axis beside a
    # z_axis) goes in right under its bushing's header
    for sec in sorted(vectors, key=lambda sec: -headers.get(sec, -1)):
        absent = [key for key in vectors[sec] if (sec, key) not in done and key != "z_axis"]
        if sec in headers and absent:
            lines[headers[sec] + 1:headers[sec] + 1] = [f"{key} = {vectors[sec][key]}" for key in absent]
            done.update((sec, key) for key in absent)
    missing = [f"{sec}.{key}" for sec, keys in tables.items() for key in keys if (sec, key) not in done]
    missing += [f"{sec}.{key}" for sec, keys in vectors.items() for key in keys if (sec, key) not in done]
    if result.wheel_radius_mm is not None and ("wheel", "radius") not in done:
        missing.append("wheel.radius")
    if "spring.table" in missing and "table" not in raw.get("spring", {}):
        raise InputError(f"could not write spring.scale into {out_path}: the spring has no table whose ordinates "
                         "it could scale (a helper spring's curve has no file value for its factor)")
    if missing:
        raise InputError(f"could not write {', '.join(missing)} into {out_path}: the model file gives them in a "
                         "layout this writer does not edit (key = value on one line)")
    what = ", ".join(w for w, on in (("rates", bool(result.rates)), ("hardpoints", bool(result.hardpoints)),
                                     ("bushing orientations", bool(result.orientations)),
                                     ("wheel radius", result.wheel_radius_mm is not None),
                                     ("stops and tables", bool(result.nonlinear))) if on).capitalize() or "Rates"
    header = f"# {what} optimised by kcsusp optimize{(': ' + note) if note else ''}"
    out_path.write_text(header + "\n" + "\n".join(lines) + "\n")
    spec = load_spec(out_path, side=result.suspension.side)
    for name, c in result.hardpoints.items():
        if name not in spec.hardpoints or not np.allclose(spec.hardpoints[name], c, rtol=0, atol=1e-9):
            raise InputError(f"could not write the optimised hardpoint '{name}' into {out_path}: the model file "
                             "gives it in a layout this writer does not edit (name = [x, y, z] on one line)")
    for name, R in result.orientations.items():
        b = spec.bushings.get(name)
        if b is None or not np.allclose(b.rotation, R, rtol=0, atol=1e-10):
            raise InputError(f"could not write the optimised orientation of bushing '{name}' into {out_path}: the "
                             "model file gives it in a layout this writer does not edit (one key = [a, b, c] per line)")
    if result.wheel_radius_mm is not None and not math.isclose(spec.wheel.radius, result.wheel_radius_mm * 1e-3, rel_tol=1e-10):
        raise InputError(f"could not write the optimised wheel radius into {out_path}: the model file gives it in a "
                         "layout this writer does not edit (radius = value on one line)")
    for name, r in result.rates.items():
        if name == "spring":
            ok = math.isclose(spec.spring.rate, r, rel_tol=1e-5)
        else:
            b = spec.bushings.get(name)
            ok = b is not None and np.allclose(b.k_trans, r["k_trans"], rtol=1e-5) and np.allclose(b.k_rot, r["k_rot"], rtol=1e-5)
        if not ok:
            raise InputError(f"could not write the optimised rates of '{name}' into {out_path}: the model file "
                             "gives them in a layout this writer does not edit (one key = value per line)")
    if result.nonlinear:
        _check_nonlinear_written(result, out_path)
    return out_path


def _orientation_edits(result, raw, units) -> dict:
    """``{"bushings.<name>": {key: value text}}`` of the optimised orientations, in the form
    the file gives each (left side, the file's angle unit): ZYX angles, or the frame's z and
    x axes when the file gives ``z_axis``."""
    out = {}
    vec = lambda v: "[" + ", ".join(f"{float(c) + 0.0:.12g}" for c in v) + "]"  # noqa: E731 (+0.0: no "-0")
    for name, R in result.orientations.items():
        R = _file_rotation(np.asarray(R, float), result.suspension.side)
        given = raw.get("bushings", {}).get(name, {})
        if "z_axis" in given:
            out[f"bushings.{name}"] = {"z_axis": vec(R[:, 2]), "x_axis": vec(R[:, 0])}
        else:
            out[f"bushings.{name}"] = {"orientation_zyx": vec(_zyx_angles(R) / units.angle)}
    return out


def _curve_samples(e) -> np.ndarray:
    """Forces [N] (or moments) of a stop, table bushing or table spring at fixed abscissae."""
    x = np.linspace(-0.02, 0.05, 29)
    if hasattr(e, "with_parameters"):  # a stop: factor * F(u), and its gap
        return np.append([e.factor * e.curve.value(u)[0] for u in x], e.gap)
    if hasattr(e, "with_scales"):
        curves = [c for c in e.curves if c is not None] + ([e.radial[1]] if e.radial is not None else [])
        return np.array([c.value(u)[0] for c in curves for u in x * 0.1])
    return np.array([e.curve.value(u)[0] for u in x])


def _check_nonlinear_written(result, out_path):
    """The written file's stops and tables, read back, are those of the optimised model."""
    from .model import load_model

    back = load_model(out_path, mode=result.suspension.mode, side=result.suspension.side)
    names = {n.split(".")[1] if not n.startswith("spring.") else result.suspension.spring.name
             for n in result.nonlinear}
    mine = {e.name: e for e in result.suspension.elements}
    theirs = {e.name: e for e in back.elements}
    for name in names:
        a, b = _curve_samples(mine[name]), _curve_samples(theirs[name]) if name in theirs else None
        if b is None or a.shape != b.shape or not np.allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(a).max()):
            raise InputError(f"could not write the optimised tables of '{name}' into {out_path}: read back, its "
                             "curve differs (a spacer or helper spring, or a layout this writer does not edit)")


def _nonlinear_edits(nonlinear: dict) -> dict:
    """``{section: {key: ("gap", m) | ("scale", factor)}}`` of the optimised nonlinear
    parameters: a stop's gap, its table's ordinates times its factor; a bushing table's and
    a table spring's ordinates times their factors."""
    out = {}
    for name, v in nonlinear.items():
        parts = name.split(".")
        if parts[0] == "stops":
            key = "gap" if parts[2] == "gap" else "table"
            out.setdefault(f"stops.{parts[1]}", {})[key] = ("gap" if key == "gap" else "scale", v)
        elif parts[0] == "bushings":  # bushings.<name>.scale_<dir>
            out.setdefault(f"bushings.{parts[1]}", {})["table_" + parts[2][len("scale_"):]] = ("scale", v)
        elif name == "spring.scale":
            out.setdefault("spring", {})["table"] = ("scale", v)
    return out


def _edited_value(key, text, edit, units, section):
    """The new value text of ``key`` (``text`` as the file gives it), or None when the file's
    value is not a one-line number or table."""
    what, v = edit
    try:
        old = tomllib.loads(f"x = {text}")["x"]
    except tomllib.TOMLDecodeError:
        return None
    if what == "gap":
        return f"{v / units.length:.12g}" if isinstance(old, (int, float)) else None
    if not (isinstance(old, list) and all(isinstance(r, list) and len(r) == 2 for r in old)):
        return None
    return "[" + ", ".join(f"[{float(a):.12g}, {float(b) * v:.12g}]" for a, b in old) + "]"
