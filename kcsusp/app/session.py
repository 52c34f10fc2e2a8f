"""One open model of the workbench, without any web framework: the model file's tables in
the file's own units, edits checked by the loader, undo, the Suspension in each mode, the
equilibrium under the current inputs, the compliance metrics, and the model file written
back from the tables.

Global ISO 8855 frame (x forward, y left, z up). The tables hold the numbers as the model
file gives them ([model].units: mm, N, deg, N/mm, N*mm/rad for the shipped models); the
solve inputs are in N, N*m and mm as on the command line; everything handed to the solver
is SI, converted by the loader. An edit is refused, and the model left as it was, when the
loader (:func:`kcsusp.spec.spec_from_dict`) or the model build refuses the edited tables;
the refusal is the loader's own one-line message.

A rate edit (a bushing's ``k_trans`` / ``k_rot``, the spring rate) swaps the elements of the
built model (:func:`kcsusp.variants.with_rates`, no rebuild); every other edit rebuilds the
model from its tables, as loading the written file would.
"""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import KcsuspError

#: the solve inputs: name -> (unit, meaning)
INPUTS = {
    "fx": ("N", "longitudinal force at the contact point"),
    "fy": ("N", "lateral force at the contact point"),
    "fz": ("N", "vertical force at the contact point (> 0 pushes the wheel up)"),
    "mx": ("N*m", "moment about x"),
    "my": ("N*m", "moment about y"),
    "mz": ("N*m", "moment about z (aligning torque)"),
    "traction": ("N", "traction force +x at the wheel centre"),
    "rack": ("mm", "rack travel along the rack axis"),
    "wheel_travel": ("mm", "rig holds the wheel centre this far above design (blank: no rig)"),
}
RATE_KEYS = ("k_trans", "k_rot")
MAX_UNDO = 200


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def parse_entry(text):
    """A table entry as typed: a number when it reads as one, else the text itself (so that
    the loader names what is wrong with it)."""
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        return float(text)
    s = str(text).strip()
    try:
        return float(s)
    except ValueError:
        return s


def format_number(v) -> str:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return str(v)
    return f"{float(v):.10g}"


def _get(raw, path):
    node = raw
    for p in path:
        node = node[p]
    return node


def _set(raw, path, value):
    node = raw
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value


@dataclass
class _State:
    raw: dict
    disabled: dict  # bushing name -> its table, switched off (the mount is its rigid joint)
    spec: object
    susp: dict = field(default_factory=dict)  # mode -> Suspension


class ModelSession:
    """An open model: ``raw`` tables (file units), undo history, built models, solve inputs.

    ``edit(path, text)`` changes one entry (``path`` a tuple such as ``("bushings",
    "lower_rear_inner", "k_trans", 1)``) and returns None, or the loader's message when the
    edit is refused (the model unchanged)."""

    def __init__(self, raw: dict, *, source: str, path: Path | None = None):
        from ..spec import spec_from_dict

        self.source = source
        self.path = path
        raw = copy.deepcopy(raw)
        self._state = _State(raw, {}, spec_from_dict(raw, source=source))
        self._undo: list = []
        self.mode = "compliant"
        self.load_point = "moving"
        self.inputs = {k: 0.0 for k in INPUTS}
        self.inputs["wheel_travel"] = None
        self.revision = 0
        self.inputs["fz"] = round(self.design_load(), 1)

    # ------------------------------------------------------------------ opening, saving

    @classmethod
    def open(cls, path) -> "ModelSession":
        """Open a hardpoint file (.toml)."""
        from ..errors import InputError
        from ..spec import read_toml

        path = Path(path)
        if path.suffix.lower() != ".toml":
            raise InputError(f"{path}: the workbench edits hardpoint files (.toml)")
        return cls(read_toml(path), source=str(path), path=path)

    @property
    def raw(self) -> dict:
        return self._state.raw

    @property
    def spec(self):
        return self._state.spec

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def disabled(self) -> dict:
        return self._state.disabled

    def text(self) -> str:
        """The model file of the current tables (see :func:`model_text`)."""
        return model_text(self.raw, disabled=self.disabled)

    def save(self, path) -> Path:
        """Write the model file and check it by loading it back."""
        from ..spec import load_spec

        path = Path(path)
        path.write_text(self.text())
        load_spec(path)
        self.path = path
        return path

    # ------------------------------------------------------------------ models

    def suspension(self, mode: str | None = None):
        """The Suspension of the current tables in ``mode`` (default the session's mode)."""
        mode = mode or self.mode
        st = self._state
        if mode not in st.susp:
            st.susp[mode] = _build(st.spec, mode, self.source)
        return st.susp[mode]

    def design_load(self) -> float:
        """The design vertical load [N] of the compliant model (the kinematic model's design load)."""
        from ..rig import design_load

        return float(design_load(self.suspension("compliant")))

    # ------------------------------------------------------------------ edits

    def edit(self, path: tuple, text) -> str | None:
        """Set one table entry; None when accepted, else the loader's one-line message."""
        raw = copy.deepcopy(self.raw)
        try:
            _get(raw, path[:-1])[path[-1]]
        except (KeyError, IndexError, TypeError):
            return f"no entry {'.'.join(map(str, path))} in this model"
        _set(raw, path, parse_entry(text))
        rate = (len(path) == 4 and path[0] == "bushings" and path[2] in RATE_KEYS) or tuple(path) == ("spring", "rate")
        return self._commit(raw, dict(self.disabled), rates_only=rate)

    def set_bushing(self, name: str, on: bool) -> str | None:
        """Switch the bushing at mount ``name`` on or off (off: the mount is its rigid joint)."""
        raw = copy.deepcopy(self.raw)
        disabled = dict(self.disabled)
        if on:
            if name not in disabled:
                return None
            raw.setdefault("bushings", {})[name] = disabled.pop(name)
        else:
            if name not in raw.get("bushings", {}):
                return None
            disabled[name] = raw["bushings"].pop(name)
            if not raw["bushings"]:
                del raw["bushings"]
        return self._commit(raw, disabled, rates_only=False)

    def apply_rates(self, rates: dict) -> str | None:
        """Write rates in SI (bushing name -> {"k_trans", "k_rot"} [N/m, N*m/rad], "spring"
        -> [N/m], as :class:`~kcsusp.optimize.OptimisationResult` gives them) into the tables."""
        from ..units import UnitSystem

        raw = copy.deepcopy(self.raw)
        u = UnitSystem(raw["model"]["units"], source=self.source)
        for name, r in rates.items():
            if name == "spring":
                raw["spring"]["rate"] = float(r) / u.stiffness
                continue
            b = raw["bushings"][name]
            b["k_trans"] = [float(v) / u.stiffness for v in r["k_trans"]]
            b["k_rot"] = [float(v) / u.rot_stiffness for v in r["k_rot"]]
        return self._commit(raw, dict(self.disabled), rates_only=True)

    def _commit(self, raw, disabled, *, rates_only: bool) -> str | None:
        from ..spec import spec_from_dict
        from ..variants import with_rates

        try:
            spec = spec_from_dict(raw, source=self.source)
            new = _State(raw, disabled, spec)
            built = self._state.susp.get("compliant")
            if rates_only and built is not None:
                changes = {n: {"k_trans": b.k_trans, "k_rot": b.k_rot} for n, b in spec.bushings.items()}
                if spec.spring.rate is not None:
                    changes["spring"] = spec.spring.rate
                new.susp["compliant"] = with_rates(built, changes)
            else:  # the build's own checks (geometry, mobility) refuse what the loader would
                new.susp["compliant"] = _build(spec, "compliant", self.source)
        except KcsuspError as exc:
            return _one_line(exc)
        self._undo.append(self._state)
        del self._undo[:-MAX_UNDO]
        self._state = new
        self.revision += 1
        return None

    def can_undo(self) -> bool:
        return bool(self._undo)

    def undo(self) -> bool:
        if not self._undo:
            return False
        self._state = self._undo.pop()
        self.revision += 1
        return True

    # ------------------------------------------------------------------ solving

    def set_input(self, name: str, text) -> str | None:
        """Set a solve input (N, N*m, mm; wheel_travel blank for no rig); None or the message."""
        if name not in INPUTS:
            return f"unknown input {name}"
        s = str(text).strip() if text is not None else ""
        if name == "wheel_travel" and s == "":
            self.inputs[name] = None
            return None
        try:
            v = float(s)
        except ValueError:
            return f"{name} must be a number in {INPUTS[name][0]}, got {s!r}"
        if not math.isfinite(v):
            return f"{name} must be finite, got {s!r}"
        self.inputs[name] = v
        return None

    def solve(self):
        """The equilibrium under the current inputs, mode and load point (an Equilibrium,
        converged or not; a refused input raises :class:`~kcsusp.errors.KcsuspError`)."""
        from ..loads import WheelLoad
        from ..solve import solve

        i = self.inputs
        load = WheelLoad.from_engineering(fx=i["fx"], fy=i["fy"], fz=i["fz"], mx=i["mx"], my=i["my"], mz=i["mz"],
                                          traction=i["traction"], load_point=self.load_point)
        wt = i["wheel_travel"]
        return solve(self.suspension(), load=load, rack_travel_mm=i["rack"], wheel_travel_mm=wt)

    def metrics(self) -> list:
        """The compliance metrics (:func:`kcsusp.rig.compliance_metrics`) of the current model
        in its mode, at the design load."""
        from ..rig import compliance_metrics

        return compliance_metrics(self.suspension(), mode=self.mode)[0]

    def susp_by_mode(self, modes) -> dict:
        return {m: self.suspension(m) for m in modes}


def warning_lines(session, eq=None) -> list:
    """The lines the page shows above the numbers: the model's warnings (as ``kcsusp solve``
    prints them on stderr) and, for a converged equilibrium ``eq``, its own (bushings
    rotated beyond the small-angle limit, the solver's notes). A model that does not build
    has none: its error is shown instead."""
    try:
        model = list(session.suspension().warnings)
    except KcsuspError:
        model = []
    lines = [f"model warning: {w}" for w in model]
    if eq is not None and not isinstance(eq, KcsuspError) and eq.converged:
        lines += [f"warning: {w}" for w in eq.warnings]
    return lines


def _build(spec, mode: str, source: str):
    from ..model import suspension_from_urdf
    from ..topologies import build_urdf

    return suspension_from_urdf(build_urdf(spec), mode=mode, source=source)


# ---------------------------------------------------------------------- the model file

def model_text(raw: dict, *, disabled: dict | None = None, header: str | None = None) -> str:
    """A model file (TOML) of checked tables ``raw`` (file units), block by block in the
    order of :data:`kcsusp.schema.BLOCKS`, each key with its meaning and unit from the schema
    as a comment. Bushings switched off (``disabled``) are written as comments, so the file
    says which mounts had one."""
    from .. import schema
    from ..shipped import _toml_value

    units = raw["model"]["units"]
    u = schema.Units(units, None)
    lines = [header or "# kcsusp model file, written by the kcsusp workbench; keys: docs/model-file.md"]

    def table(block, value, head):
        out = ["", head]
        subs = []
        for key in block.keys:
            if key.name not in value:
                continue
            v = value[key.name]
            if key.kind == "block" and key.name != "units":
                subs.append((key.block, v))
                continue
            unit = u.label(key.unit) if key.unit else ""
            out.append(f"{key.name} = {_toml_value(v)}  # {key.meaning.split(';')[0][:80]}"
                       + (f" [{unit}]" if unit else ""))
        for sub, v in subs:
            if sub.form == "array":
                for item in v:
                    out += table(sub, item, f"[[{sub.name}]]")
            else:
                out += table(sub, v, f"[{sub.name}]")
        return out

    for block in schema.BLOCKS:
        if block.name not in raw:
            continue
        value = raw[block.name]
        if block.form == "points":
            lines += ["", f"[{block.name}]" + (f"  # [{u.label('length')}]" if block.name == "hardpoints" else "")]
            lines += [f"{n} = {_toml_value(v)}" for n, v in value.items()]
        elif block.form == "named":
            for n, t in value.items():
                lines += table(block, t, f"[{block.name}.{n}]")
        elif block.form == "array":
            for item in value:
                lines += table(block, item, f"[[{block.name}]]")
        else:
            lines += table(block, value, f"[{block.name}]")
    for n, t in (disabled or {}).items():
        lines += ["", f"# bushing at {n} switched off (the mount is its rigid joint):"]
        lines += ["# " + ln for ln in table(schema.BUSHINGS, t, f"[bushings.{n}]")[1:]]
    text = "\n".join(lines) + "\n"
    tomllib.loads(text)  # a writer bug must not reach a file
    return text
