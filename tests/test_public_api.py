"""The public Python API keeps its rule (kcsusp.api_units, docs/python-api.md): a walk over
every name in the ``__all__`` of each public module, and over every public class's methods,
properties and fields, fails when one has no docstring, or when a length or angle parameter
or attribute has no unit in its name. Exceptions are listed below, each with its reason; a
deprecated SI alias must have its unit-named twin beside it."""

import dataclasses
import importlib
import inspect
import re

import pytest

PUBLIC_MODULES = ("kcsusp", "kcsusp.model", "kcsusp.loads", "kcsusp.solve", "kcsusp.axle", "kcsusp.rig",
                  "kcsusp.kc", "kcsusp.linearize", "kcsusp.sensitivity", "kcsusp.optimize", "kcsusp.variants",
                  "kcsusp.study", "kcsusp.clearance", "kcsusp.interchange", "kcsusp.viz")

#: words that make a name a length or an angle
LENGTH_OR_ANGLE = {"travel", "travels", "length", "radius", "width", "height", "offset", "gap", "distance",
                   "toe", "camber", "caster", "kingpin", "angle", "angles", "rotation", "deflection", "position",
                   "point", "points", "centre", "center", "displacement", "span", "stroke", "step", "limit",
                   "racks", "rack", "clearance", "x0", "pitch"}
#: a unit in the name: millimetres or degrees (also inside a rate, ``_deg_per_m``)
UNIT_TOKENS = {"mm", "deg"}

#: deprecated SI aliases kept for shipped code, notebooks and tests: (owner, name) -> its unit-named twin
SI_ALIASES = {
    ("kcsusp.solve.solve", "rack_travel"): "rack_travel_mm",
    ("kcsusp.solve.solve", "wheel_travel"): "wheel_travel_mm",
    ("kcsusp.solve.sweep_wheel_travel", "travels"): "travels_mm",
    ("kcsusp.solve.sweep_wheel_travel", "rack_travel"): "rack_travel_mm",
    ("kcsusp.clearance.sweep", "travels_m"): "travels_mm",
    ("kcsusp.clearance.sweep", "racks_m"): "racks_mm",
    ("kcsusp.kc.run_kc", "travel"): "travel_mm",
    ("kcsusp.kc.run_kc", "toe_link"): "toe_link_mm",
    **{("kcsusp.clearance.sweep", n): f"{n}_mm" for n in ("link_radius", "knuckle_radius", "tyre_width",
                                                             "spring_radius")},
    **{("kcsusp.clearance.collision_bodies", n): f"{n}_mm" for n in ("link_radius", "knuckle_radius",
                                                                        "tyre_width", "spring_radius")},
    **{("kcsusp.viz.build_view", n): f"{n}_mm" for n in ("link_radius", "knuckle_radius", "tyre_width",
                                                            "spring_radius")},
    **{(f"kcsusp.solve.{c}", n): f"{n}_{'deg' if n in ('toe', 'camber') else 'mm'}"
       for c in ("Equilibrium", "CornerResult")
       for n in ("toe", "camber", "wheel_centre", "contact_point", "spring_length")},
    ("kcsusp.solve.Equilibrium", "constraint_residual"): "constraint_residual_mm",
    ("kcsusp.solve.CornerResult", "wheel_travel"): "wheel_travel_mm",
    ("kcsusp.solve.CornerResult", "design_wheel_centre"): "design_wheel_centre_mm",
    ("kcsusp.solve.Inputs", "rack_travel"): "rack_travel_mm",
    ("kcsusp.solve.Inputs", "wheel_travel"): "wheel_travel_mm",
    ("kcsusp.solve.Inputs", "wheel_travels"): "wheel_travels_mm",
    ("kcsusp.model.Wheel", "radius"): "radius_mm",
    ("kcsusp.model.Rack", "travel_limit"): "travel_limit_mm",
    ("kcsusp.model.Mount", "point"): "point_mm",
}

#: names that look like a length or an angle but are not one (or are documented otherwise)
NOT_LENGTHS = {
    ("kcsusp.loads.WheelLoad", "load_point"): "a choice, 'moving' or 'fixed'",
    ("kcsusp.loads.WheelLoad.from_engineering", "load_point"): "a choice, 'moving' or 'fixed'",
    ("kcsusp.solve.SolveOptions", "max_rotation_step"): "a Newton step clamp of the corrector in rad, internal "
                                                        "(the path's steps are path_step_deg)",
    ("kcsusp.solve.SolveOptions", "max_translation_step"): "a Newton step clamp of the corrector in m, internal "
                                                           "(the path's steps are path_step_mm)",
    ("kcsusp.solve.SolveOptions", "min_step"): "a line-search fraction, dimensionless",
    ("kcsusp.solve.Equilibrium", "limit"): "a dict: where a path ended (fraction, inputs)",
    ("kcsusp.solve.Equilibrium", "last_equilibrium"): "an Equilibrium",
    ("kcsusp.solve.SolveOptions", "limit_tolerance"): "a relative bracket of a fold's limit, dimensionless",
    ("kcsusp.clearance.ClearanceResult", "points"): "a table of the grid points (columns in mm)",
    **{(f"kcsusp.interchange.{f}", "length_unit"): "the name of a unit ('mm', 'm', ...)"
       for f in ("read_csv", "csv_text", "adams_sub_text", "hardpoints_toml")},
    ("kcsusp.viz.show", "height"): "the notebook frame's height in pixels",
    ("kcsusp.viz.View", "height"): "the notebook frame's height in pixels",
    ("kcsusp.model.Suspension", "rack"): "a Rack (its lengths are unit-named)",
    ("kcsusp.model.Suspension", "coordinate_scale"): "the solver's tangent scaling (1 or L_REF m), internal",
    ("kcsusp.model.Wheel", "centre_frame"): "a frame id",
    ("kcsusp.model.Wheel", "design_contact_local"): "SI in the knuckle frame, the solver's; the contact point "
                                                    "in mm is Equilibrium.contact_point_mm",
    ("kcsusp.model.Rack", "stiffness"): "N/m, not a length",
    ("kcsusp.rig.steer", "n"): "a count",
}


def _public(module):
    mod = importlib.import_module(module)
    assert hasattr(mod, "__all__"), f"{module} has no __all__: its public names are unknown"
    for name in mod.__all__:
        yield name, getattr(mod, name)


def _is_length(name: str) -> bool:
    tokens = name.lower().split("_")
    return bool(LENGTH_OR_ANGLE & set(tokens)) and not (UNIT_TOKENS & set(tokens))


def _members(cls):
    """(name, kind, object) of a class's public methods, properties and dataclass fields."""
    for name, value in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(value, property):
            yield name, "property", value.fget
        elif isinstance(value, (staticmethod, classmethod)):
            yield name, "method", value.__func__
        elif inspect.isfunction(value):
            yield name, "method", value
    if dataclasses.is_dataclass(cls):
        for f in dataclasses.fields(cls):
            if not f.name.startswith("_"):
                yield f.name, "field", None


def _parameters(func):
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return []
    return [p for p in sig.parameters if p not in ("self", "cls") and not p.startswith("_")]


def _walk():
    """(owner, name, kind, object) of everything the rule covers."""
    seen = set()
    for module in PUBLIC_MODULES:
        for name, obj in _public(module):
            if inspect.ismodule(obj):
                continue
            qual = f"{obj.__module__}.{obj.__qualname__}" if hasattr(obj, "__qualname__") else f"{module}.{name}"
            if qual in seen:
                continue
            seen.add(qual)
            if inspect.isclass(obj):
                yield qual, None, "class", obj
                if issubclass(obj, BaseException):
                    continue
                members = list(_members(obj))
                for base in obj.__mro__[1:]:  # an engineering-unit mix-in's properties belong to the class
                    if base.__module__.startswith("kcsusp") and base.__name__.startswith("_"):
                        members += list(_members(base))
                for mname, kind, fn in members:
                    yield qual, mname, kind, fn
                    if kind == "method":
                        for p in _parameters(fn):
                            yield f"{qual}.{mname}", p, "parameter", None
            elif callable(obj):
                yield qual, None, "function", obj
                for p in _parameters(obj):
                    yield qual, p, "parameter", None


def test_every_public_module_lists_its_api():
    names = [n for m in PUBLIC_MODULES for n, _ in _public(m)]
    assert len(names) > 60


def test_every_public_name_has_a_docstring():
    missing = []
    for owner, name, kind, obj in _walk():
        if kind in ("class", "function", "method", "property") and not (inspect.getdoc(obj) or "").strip():
            missing.append(f"{owner}{'.' + name if name else ''} ({kind})")
    assert not missing, "public names without a docstring:\n  " + "\n  ".join(missing)


def test_every_length_and_angle_name_carries_its_unit():
    bad, twins = [], []
    names_of = {}
    for owner, name, kind, _ in _walk():
        if name is not None:
            names_of.setdefault(owner, set()).add(name)
    for owner, name, kind, _ in _walk():
        if name is None or kind == "method" or not _is_length(name):
            continue
        key = (owner, name)
        if key in NOT_LENGTHS:
            continue
        if key in SI_ALIASES:
            if SI_ALIASES[key] not in names_of.get(owner, set()):
                twins.append(f"{owner}: alias {name} has no {SI_ALIASES[key]}")
            continue
        bad.append(f"{owner}: {kind} {name}")
    assert not twins, "\n  ".join(["deprecated aliases without their unit-named twin:"] + twins)
    assert not bad, "\n  ".join(["length/angle names without mm or deg:"] + bad)


def test_the_exception_lists_are_not_stale():
    walked = {(o, n) for o, n, _, _ in _walk() if n is not None}
    stale = [k for k in list(SI_ALIASES) + list(NOT_LENGTHS) if k not in walked]
    assert not stale, f"allow-list entries the API no longer has: {stale}"
