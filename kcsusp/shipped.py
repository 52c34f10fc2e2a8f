"""The shipped sample models and annotated starter files (``kcsusp models``, ``kcsusp new``).

The sample models are one set of files: the repository's ``models/`` folder, installed
as the package data ``kcsusp/models/`` (``pyproject.toml`` maps the one onto the other),
so a checkout and an installed wheel find the same files. Targets files for the optimiser
(``<model>_targets.toml``) sit beside the models; :func:`model_files` tells them apart.
"""

from __future__ import annotations

import json
import math
import textwrap
from pathlib import Path

from .errors import InputError

#: the starter file of each template: the shipped model it is written from
STARTERS = {"five_link": "five_link", "four_link": "four_link", "integral_link": "integral_link",
            "double_wishbone": "double_wishbone", "macpherson": "macpherson", "generic": "generic_double_pivot"}
DEFAULT_MODEL = "five_link"


def models_dir() -> Path | None:
    """The folder of the shipped models: ``kcsusp/models`` of an installed package, or the
    ``models/`` folder beside the package in a source checkout; None when neither exists."""
    import kcsusp

    pkg = Path(kcsusp.__file__).resolve().parent
    for folder in (pkg / "models", pkg.parent / "models"):
        if (folder / f"{DEFAULT_MODEL}.toml").is_file():
            return folder
    return None


def is_targets_file(path) -> bool:
    """Whether the ``.toml`` file ``path`` is a targets file (:mod:`kcsusp.targets`) rather
    than a model file: its top level has ``[[target]]`` entries and no ``[model]`` block.
    A file that does not parse as TOML counts as a model file, so that loading it as one
    names its error."""
    import tomllib

    try:
        raw = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
        return False
    return isinstance(raw.get("target"), list) and "model" not in raw


def model_files(folder=None) -> list:
    """The model files of ``folder`` (default: the shipped models' folder), sorted: its
    ``*.toml`` files except the targets files that sit beside them (:func:`is_targets_file`).
    Every listing of the shipped models goes through here."""
    folder = models_dir() if folder is None else Path(folder)
    if folder is None:
        return []
    return [p for p in sorted(folder.glob("*.toml")) if not is_targets_file(p)]


def targets_files(folder=None) -> list:
    """The targets files beside the model files of ``folder`` (default: the shipped
    models' folder), sorted."""
    folder = models_dir() if folder is None else Path(folder)
    if folder is None:
        return []
    return [p for p in sorted(folder.glob("*.toml")) if is_targets_file(p)]


def shipped_models() -> dict:
    """Shipped model name (file stem) -> path of its hardpoint file."""
    return {p.stem: p for p in model_files()}


def model_path(name: str = DEFAULT_MODEL) -> Path:
    """The hardpoint file of the shipped model ``name`` (raises naming the known ones)."""
    models = shipped_models()
    if not models:
        import kcsusp

        pkg = Path(kcsusp.__file__).resolve().parent
        raise InputError(f"the shipped models (five_link.toml and others) were not found (looked in "
                         f"{pkg / 'models'} and {pkg.parent / 'models'}); give the model file explicitly: "
                         "kcsusp kc MODEL")
    if name not in models:
        raise InputError(f"no shipped model '{name}' (shipped: {', '.join(models)})")
    return models[name]


def describe_models() -> list:
    """(name, template, model name, path) of every shipped model."""
    from .spec import load_spec

    out = []
    for stem, path in shipped_models().items():
        spec = load_spec(path)
        out.append((stem, spec.template, spec.name, path))
    return out


# ---------------------------------------------------------------------------- starter files

def starter_text(template: str) -> str:
    """An annotated model file for ``template`` (or a shipped model's name): the shipped
    sample of that template with every block and key explained, and the optional keys it
    does not use listed as comments. It loads and solves as written."""
    from . import schema
    from .spec import read_toml

    stem = STARTERS.get(template, template)
    known = sorted(set(STARTERS) | set(shipped_models()))
    if stem not in shipped_models():
        raise InputError(f"no starter for '{template}' (templates: {', '.join(STARTERS)}; shipped models: "
                         f"{', '.join(m for m in known if m not in STARTERS)})")
    path = model_path(stem)
    raw = read_toml(path)
    units = raw["model"]["units"]
    lines = [f"# kcsusp model file: template '{raw['model']['template']}', from the shipped sample "
             f"'{stem}'.",
             "# Written by `kcsusp new`; every key is described in docs/model-file.md. Numbers are in the",
             "# units of [model].units; hardpoints are the left corner in the ISO vehicle frame",
             "# (x forward, y left, z up). Optional keys this file does not use are listed as comments.", "#"]
    for line in path.read_text().splitlines():
        if not line.startswith("#"):
            break
        if "models/" not in line:
            lines.append(line)
    for block in schema.BLOCKS:
        if block.name not in raw:
            lines += [""] + _wrap(f"[{block.name}] (optional): {block.meaning}")
            continue
        lines += [""] + _block_lines(block, raw[block.name], units)
    return "\n".join(lines) + "\n"


def _unit_name(kind, units: dict) -> str:
    return {"length": units.get("length"), "force": units.get("force"), "angle": units.get("angle"),
            "stiffness": f"{units.get('force')}/{units.get('length')}",
            "rot_stiffness": units.get("rotational_stiffness"),
            "length_per_angle": f"{units.get('length')} per rad"}.get(kind) or ""


def _comment(key, units) -> str:
    unit = _unit_name(key.unit, units) if key.unit else ""
    return f"  # {key.meaning}" + (f" [{unit}]" if unit else "")


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(v)
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(type(v))


def _table_lines(block, table: dict, units: dict, header: str) -> list:
    lines = [header]
    subs = []
    for key in block.keys:
        if key.kind == "block" and key.name == "units" and key.name in table:
            lines.append(f"units = {_toml_value(table['units'])}  # {key.meaning.split(',')[0]}")
            continue
        if key.kind == "block":
            if key.name in table:
                subs.append((key.block, table[key.name]))
            continue
        if key.name in table:
            lines.append(f"{key.name} = {_toml_value(table[key.name])}{_comment(key, units)}")
        elif not block.one_of or key.name not in block.one_of:
            default = f" (default {key.default_text})" if key.default_text else ""
            lines += _wrap(f"{key.name}: {key.meaning}{default}")
    if block.one_of:
        lines.append(f"# give exactly one of {', '.join(block.one_of)}")
    for sub, value in subs:
        if sub.form == "array":
            for item in value:
                lines += [""] + _table_lines(sub, item, units, f"[[{sub.name}]]")
        else:
            lines += [""] + _table_lines(sub, value, units, f"[{sub.name}]")
    return lines


def _block_lines(block, value, units: dict) -> list:
    head = _wrap(block.meaning) + (_wrap(f"Frame: {block.frame}.") if block.frame else [])
    if block.form == "points":
        width = max(len(n) for n in value)
        return head + [f"[{block.name}]  # [{units.get('length')}]"] + \
            [f"{n:<{width}} = {_toml_value(v)}" for n, v in value.items()]
    if block.form == "named":
        lines = head
        for n, table in value.items():
            lines += _table_lines(block, table, units, f"[{block.name}.{n}]")
        return lines
    return head + _table_lines(block, value, units, f"[{block.name}]")


def _wrap(text: str) -> list:
    """``text`` as comment lines of at most 96 characters."""
    return ["# " + line for line in textwrap.wrap(text, 94)]
