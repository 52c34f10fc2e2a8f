"""Model-file blocks of the nonlinear elements: reading them from a hardpoint file (TOML),
writing them into the URDF's kcsusp extension, building the elements from the URDF.

Hardpoint file (units of ``[model].units``; tables as ``[[x, y], ...]`` rows)::

    [[stops]]
    name = "bump_stop"            # optional; default "<kind>_stop"
    kind = "bump"                 # bump: closes as the points approach; rebound: as they part
    between = "spring"            # "spring", "damper", or "points" with points = ["a", "b"]
    gap = 45.0                    # [length] free travel from the design position
    table = [[0, 0], [5, 400], [10, 1500], [15, 4000], [20, 9000]]  # [length, force]
    blend = 1.0                   # [length] optional engagement blend width (default 1 mm)

The keys are declared in :mod:`kcsusp.schema` (which checks them and converts the numbers
with one unit); the tables' two columns are converted here.

    [damper]                      # the damper as geometry (no static force)
    upper = "damper_upper"        # hardpoints; default damper_upper / damper_lower
    lower = "damper_lower"

    [bushings.<name>]             # any linear bushing, plus per-direction tables
    table_z  = [[-4, -2000], [0, 0], [2, 500], [4, 2500]]   # [length, force]
    table_rx = [[0, 0], [10, 8000], [20, 30000]]             # [angle, moment]
    radial_axis = "z"             # optional: one curve of the radial deflection magnitude
    table_radial = [[0, 0], [1, 500], [3, 2500]]             # [length, force] across z

    [spring]                      # the coil spring, plus optional
    table = [[0, 0], [40, 1200], [80, 3000]]  # [length, force]: force against compression
    spacer = 10.0                 # [length] preload spacer under the spring seat
    helper_rate = 20.0            # [force/length] helper spring in series ...
    helper_travel = 15.0          # [length] ... that goes solid after this travel

Moments are in the moment unit of ``rotational_stiffness`` (N*mm for "N*mm/rad"). A
direction with a table ignores its linear rate. A bushing table whose first column has no
negative entry is taken as symmetric (``F(-x) = -F(x)``). Every table passes through
``[0, 0]`` and its force never decreases.
In the URDF every table is an attribute of SI numbers ``"x1 y1 x2 y2 ..."``.
"""

from __future__ import annotations

import numpy as np

from .curves import DEFAULT_BLEND, HermiteCurve, check_table, stop_curve
from .errors import ModelFileError
from .urdf import attr_float, attr_str, extension_elements

BUSHING_DIRECTIONS = ("x", "y", "z", "rx", "ry", "rz")
#: stop kinds: sign of the length change that closes the stop's gap (bump: the points approach)
STOP_KINDS = {"bump": 1.0, "rebound": -1.0}

#: extra keys a [bushings.<name>] table may hold
BUSHING_TABLE_KEYS = tuple(f"table_{d}" for d in BUSHING_DIRECTIONS) + ("radial_axis", "table_radial")
AXES = ("x", "y", "z")
#: directions whose deflection changes sign in a bushing frame mirrored to the right side
#: (translation along y; rotations about x and z, a rotation vector being a pseudovector)
MIRROR_FLIPPED = {"y", "rx", "rz"}
SPRING_KEYS = ("table", "spacer", "helper_rate", "helper_travel")


# ------------------------------------------------------------------ hardpoint file

def _table(raw, what, x_unit, y_unit, source):
    try:
        x, y = check_table(raw, what=what)
    except ValueError as exc:
        raise ModelFileError(str(exc), source=source) from None
    return x * x_unit, y * y_unit


def bushing_tables(name: str, raw: dict, units, *, mirror: bool, source) -> dict:
    """Direction -> ``(x, y)`` SI table of a checked ``[bushings.<name>]`` block (``units``:
    the file's :class:`kcsusp.schema.Units`), mirrored for the right side: the directions in
    :data:`MIRROR_FLIPPED` see their deflection reversed."""
    where = f"[bushings.{name}]"
    out = {}
    for d in BUSHING_DIRECTIONS:
        key = f"table_{d}"
        if key not in raw:
            continue
        rot = d.startswith("r")
        x, y = _table(raw[key], f"bushing '{name}' {key}",
                      units.factor("angle" if rot else "length", f"{where}.{key}"),
                      _moment_unit(units, f"{where}.{key}") if rot else units.factor("force", f"{where}.{key}"),
                      source)
        if not np.any(x < 0):
            if x[0] != 0.0:
                raise ModelFileError(f"bushing '{name}' {key}: a symmetric table must start at [0, 0]",
                                     source=source)
            x, y = np.r_[-x[:0:-1], x], np.r_[-y[:0:-1], y]
        if not np.any(x == 0.0) or y[np.flatnonzero(x == 0.0)[0]] != 0.0:
            raise ModelFileError(f"bushing '{name}' {key}: the table must pass through [0, 0] (an "
                                 "unloaded bushing at design)", source=source)
        if mirror and d in MIRROR_FLIPPED:
            x, y = -x[::-1], -y[::-1]
        out[d] = (x, y)
    if ("radial_axis" in raw) != ("table_radial" in raw):
        raise ModelFileError(f"bushing '{name}': give radial_axis and table_radial together", source=source)
    if "radial_axis" in raw:
        axis = raw["radial_axis"]
        across = [a for a in AXES if a != axis]
        if any(a in out for a in across):
            raise ModelFileError(f"bushing '{name}': table_radial replaces table_{across[0]} and "
                                 f"table_{across[1]} (the directions across its axis): give one or the other",
                                 source=source)
        x, y = _table(raw["table_radial"], f"bushing '{name}' table_radial",
                      units.factor("length", f"{where}.table_radial"),
                      units.factor("force", f"{where}.table_radial"), source)
        if x[0] != 0.0 or y[0] != 0.0:
            raise ModelFileError(f"bushing '{name}' table_radial: the table of the radial deflection must "
                                 "start at [0, 0]", source=source)
        out["radial"] = (x, y)  # a magnitude: the same on both sides
        out["radial_axis"] = axis
    return out


def _moment_unit(units, where) -> float:
    """Factor to N*m of the moment unit of the file's rotational stiffness (N*mm for
    "N*mm/rad" or "N*mm/deg", N*m for "N*m/rad" or "N*m/deg")."""
    from .units import ANGLE

    return units.factor("rot_stiffness", where) * ANGLE[units.names["rotational_stiffness"].split("/")[-1]]


def parse(f: dict, *, source) -> dict:
    """The ``[[stops]]``, ``[damper]`` and spring-curve entries of a checked model file
    (:func:`kcsusp.schema.check_file`), in SI, for :attr:`kcsusp.spec.SuspensionSpec.extra`
    (empty entries left out)."""
    units = f["units"]
    out = {}
    if "stops" in f:
        out["stops"] = [_stop(s, i, units, source) for i, s in enumerate(f["stops"])]
        names = [s["name"] for s in out["stops"]]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ModelFileError(f"[[stops]]: names {dup} are used twice (give each stop a name)", source=source)
    if "damper" in f:
        out["damper"] = {"upper": f["damper"]["upper"], "lower": f["damper"]["lower"]}
    spring = f["spring"]
    if any(k in spring for k in SPRING_KEYS):
        out["spring_curve"] = _spring_curve(spring, units, source)
    return out


def _stop(s, i, units, source) -> dict:
    kind = s["kind"]
    name = s.get("name", f"{kind}_stop")
    where = f"[[stops]] entry {i + 1} '{name}'"
    between = s["between"]
    if between == "points":
        if "points" not in s or s["points"][0] == s["points"][1]:
            raise ModelFileError(f"{where}: between = \"points\" needs points = two different hardpoint "
                                 "names", source=source)
        between = tuple(s["points"])
    elif "points" in s:
        raise ModelFileError(f"{where}: points are for between = \"points\" (it says {between!r})", source=source)
    x, y = _table(s["table"], f"stop '{name}' table", units.factor("length", f"{where}: table"),
                  units.factor("force", f"{where}: table"), source)
    try:
        stop_curve(x, y, blend=s["blend"], what=f"stop '{name}'")
    except ValueError as exc:
        raise ModelFileError(str(exc), source=source) from None
    return {"name": name, "kind": kind, "between": between, "gap": s["gap"], "table": (x, y), "blend": s["blend"]}


def _spring_curve(sp, units, source) -> dict:
    out = {}
    if "table" in sp:
        x, y = _table(sp["table"], "[spring].table", units.factor("length", "[spring].table"),
                      units.factor("force", "[spring].table"), source)
        if x[0] != 0.0 or y[0] != 0.0:
            raise ModelFileError("[spring].table must start at [0, 0] (free length, no force)", source=source)
        out["table"] = (x, y)
    if "spacer" in sp:
        out["spacer"] = sp["spacer"]
    if ("helper_rate" in sp) != ("helper_travel" in sp):
        raise ModelFileError("[spring]: give helper_rate and helper_travel together", source=source)
    if "helper_rate" in sp:
        out["helper_rate"], out["helper_travel"] = sp["helper_rate"], sp["helper_travel"]
    return out


# ------------------------------------------------------------------ URDF writing

def _flat(x, y):
    return np.column_stack([x, y]).reshape(-1)


def bushing_attrs(tables: dict) -> dict:
    """Extension attributes of a bushing's tables (``table_<dir>``, ``radial_axis`` and
    ``table_radial``, SI)."""
    out = {f"table_{d}": _flat(*tables[d]) for d in BUSHING_DIRECTIONS if d in tables}
    if "radial" in tables:
        out["radial_axis"] = tables["radial_axis"]
        out["table_radial"] = _flat(*tables["radial"])
    return out


def spring_attrs(curve: dict | None) -> dict:
    if not curve:
        return {}
    out = {}
    if "table" in curve:
        out["table"] = _flat(*curve["table"])
    for key in ("spacer", "helper_rate", "helper_travel"):
        if key in curve:
            out[key] = curve[key]
    return out


def add_extensions(b, spec):
    """Write the file's stops and damper into the URDF builder ``b`` (after the spring)."""
    frames = {attrs["name"]: attrs["frame"] for tag, attrs in b.extensions if tag == "hardpoint"}

    def pair(names, what):
        for n in names:
            if n not in frames:
                raise ModelFileError(f"{what}: hardpoint '{n}' is not a point of this suspension "
                                     f"(hardpoints: {', '.join(sorted(frames))})", source=spec.source)
        return frames[names[0]], frames[names[1]]

    damper = spec.extra.get("damper")
    if damper is not None:
        f1, f2 = pair((damper["upper"], damper["lower"]), "[damper]")
        b.extension("damper", name="damper", frame1=f1, frame2=f2)
    for s in spec.extra.get("stops", ()):
        what = f"stop '{s['name']}'"
        if s["between"] == "spring":
            f1, f2 = "spring_upper", "spring_lower"
        elif s["between"] == "damper":
            if damper is None:
                raise ModelFileError(f"{what}: between = \"damper\" needs a [damper] block", source=spec.source)
            f1, f2 = pair((damper["upper"], damper["lower"]), what)
        else:
            f1, f2 = pair(s["between"], what)
        b.extension("stop", name=s["name"], kind=s["kind"],
                    between=s["between"] if isinstance(s["between"], str) else "points",
                    frame1=f1, frame2=f2, gap=s["gap"], blend=s["blend"], table=_flat(*s["table"]))


# ------------------------------------------------------------------ URDF reading

def _attr_table(el, key, source):
    raw = el.get(key)
    try:
        v = np.array([float(t) for t in raw.split()])
    except (AttributeError, ValueError):
        v = np.zeros(1)
    if v.size < 4 or v.size % 2:
        raise ModelFileError(f"<{el.tag.split('}')[-1]} name='{el.get('name')}'>: attribute {key} must be "
                             f"pairs of numbers x1 y1 x2 y2 ..., got {raw!r}", source=source)
    rows = v.reshape(-1, 2)
    try:
        return check_table(rows.tolist(), what=f"'{el.get('name')}' {key}")
    except ValueError as exc:
        raise ModelFileError(str(exc), source=source) from None


def _bushing_curves(el, source) -> tuple | None:
    """The six direction curves of a bushing extension element (None for a linear direction)."""
    curves = []
    for d in BUSHING_DIRECTIONS:
        if el.get(f"table_{d}") is None:
            curves.append(None)
            continue
        x, y = _attr_table(el, f"table_{d}", source)
        zero = np.flatnonzero(x == 0.0)
        if not zero.size or y[zero[0]] != 0.0:
            raise ModelFileError(f"bushing '{el.get('name')}' table_{d} must pass through [0, 0]", source=source)
        curves.append(HermiteCurve.pchip(x, y, x_ref=0.0))
    return tuple(curves)


def make_bushing(el, source, **kw):
    """The bushing of a ``<kcsusp:bushing>`` element: the linear
    :class:`~kcsusp.elements.Bushing`, or a :class:`~kcsusp.nonlinear.TableBushing` when it
    has direction tables or a radial table."""
    from .elements import Bushing
    from .nonlinear import TableBushing

    has_tables = any(el.get(f"table_{d}") is not None for d in BUSHING_DIRECTIONS)
    if not has_tables and el.get("table_radial") is None:
        return Bushing(**kw)
    curves = _bushing_curves(el, source)
    radial = None
    if el.get("table_radial") is not None:
        axis = el.get("radial_axis")
        if axis not in AXES:
            raise ModelFileError(f"bushing '{el.get('name')}': radial_axis must be one of x, y, z, got {axis!r}",
                                 source=source)
        x, y = _attr_table(el, "table_radial", source)
        if x[0] != 0.0 or y[0] != 0.0:
            raise ModelFileError(f"bushing '{el.get('name')}' table_radial must start at [0, 0]", source=source)
        radial = (AXES.index(axis), HermiteCurve.pchip(x, y, x_ref=0.0))
    try:
        return TableBushing(curves=curves, radial=radial, **kw)
    except ValueError as exc:
        raise ModelFileError(str(exc), source=source) from None


def elements_from_urdf(root, model, frame, joint_of, source) -> list:
    """The stops and the damper of a URDF's extension (both modes)."""
    import pinocchio as pin

    from .nonlinear import Damper, Stop

    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))

    def design_length(f1, f2):
        return float(np.linalg.norm(data.oMf[f2].translation - data.oMf[f1].translation))

    out = []
    for el in extension_elements(root, "damper"):
        name = attr_str(el, "name", source=source)
        f1, f2 = frame(attr_str(el, "frame1", source=source), name), frame(attr_str(el, "frame2", source=source), name)
        ja, jb = joint_of(f1), joint_of(f2)
        if ja == jb:
            raise ModelFileError(f"damper '{name}': both ends are on one body", source=source)
        out.append(Damper(name, frame1=f1, frame2=f2, joint_a=ja, joint_b=jb, design_length=design_length(f1, f2)))
    for el in extension_elements(root, "stop"):
        name = attr_str(el, "name", source=source)
        kind = attr_str(el, "kind", source=source)
        if kind not in STOP_KINDS:
            raise ModelFileError(f"stop '{name}': kind must be one of {', '.join(STOP_KINDS)}, got {kind!r}",
                                 source=source)
        f1 = frame(attr_str(el, "frame1", source=source), f"stop '{name}'")
        f2 = frame(attr_str(el, "frame2", source=source), f"stop '{name}'")
        ja, jb = joint_of(f1), joint_of(f2)
        if ja == jb:
            raise ModelFileError(f"stop '{name}': both points are on one body, so it never closes", source=source)
        L0 = design_length(f1, f2)
        if L0 < 1e-6:
            raise ModelFileError(f"stop '{name}': its two points coincide at design", source=source)
        gap = attr_float(el, "gap", source=source)
        if not (np.isfinite(gap) and gap >= 0.0):
            raise ModelFileError(f"stop '{name}': gap must be >= 0, got {gap}", source=source)
        x, y = _attr_table(el, "table", source)
        try:
            curve = stop_curve(x, y, blend=attr_float(el, "blend", source=source, default=DEFAULT_BLEND),
                               what=f"stop '{name}'")
        except ValueError as exc:
            raise ModelFileError(str(exc), source=source) from None
        if kind == "bump" and gap >= L0:
            raise ModelFileError(f"stop '{name}': a bump-stop gap of {gap * 1e3:.4g} mm is more than the "
                                 f"points' design distance ({L0 * 1e3:.4g} mm)", source=source)
        mount = model.frames[f1].name if ja == 0 else (model.frames[f2].name if jb == 0 else None)
        out.append(Stop(name, kind=kind, frame1=f1, frame2=f2, joint_a=ja, joint_b=jb, design_length=L0,
                        gap=gap, curve=curve, mount=mount, axis=el.get("between", "points")))
    return out


def stops_report(eq) -> list:
    """``stops`` of :meth:`kcsusp.solve.Equilibrium.to_dict`: each stop's engagement,
    compression beyond contact [mm] and force [N] (engineering units)."""
    from .nonlinear import Stop

    stops = [e for e in eq.suspension.elements if isinstance(e, Stop)]
    if not stops:
        return []
    kin = eq.kinematics()
    return [s.report(kin) for s in stops]


def make_spring(el, source, *, name, **kw):
    """The coil spring of a ``<kcsusp:spring>`` element: the linear
    :class:`~kcsusp.elements.CoilSpring` (``rate``), or a
    :class:`~kcsusp.nonlinear.TableSpring` when it has a ``table``, a ``spacer`` or a helper."""
    from .elements import CoilSpring

    options = {k: el.get(k) for k in SPRING_KEYS if el.get(k) is not None}
    rate = None
    if el.get("rate") is not None or "table" not in options:
        rate = attr_float(el, "rate", source=source)
        if not (np.isfinite(rate) and rate > 0):
            raise ModelFileError(f"spring '{name}': rate must be finite and positive, got {rate}", source=source)
    if not options:
        return CoilSpring(name, rate=rate, **kw)
    from .nonlinear import TableSpring, spring_curve

    if rate is not None and "table" in options:
        raise ModelFileError(f"spring '{name}': give a rate or a table, not both", source=source)
    table = _attr_table(el, "table", source) if "table" in options else None
    if table is not None and (table[0][0] != 0.0 or table[1][0] != 0.0):
        raise ModelFileError(f"spring '{name}': the table must start at [0, 0] (free length, no force)",
                             source=source)
    helper = {k: attr_float(el, k, source=source) for k in ("helper_rate", "helper_travel") if k in options}
    if len(helper) == 1 or any(not (np.isfinite(v) and v > 0) for v in helper.values()):
        raise ModelFileError(f"spring '{name}': give helper_rate and helper_travel together, both positive",
                             source=source)
    spacer = attr_float(el, "spacer", source=source, default=0.0) if "spacer" in options else 0.0
    if not (np.isfinite(spacer) and spacer >= 0.0):
        raise ModelFileError(f"spring '{name}': spacer must be >= 0, got {spacer}", source=source)
    try:
        curve = spring_curve(rate=rate, table=table, **helper)
    except ValueError as exc:
        raise ModelFileError(f"spring '{name}': {exc}", source=source) from None
    sizing = dict(kw.pop("sizing"))
    if "free_length" in sizing:  # the spacer lengthens the effective free length
        sizing["free_length"] += spacer
    return TableSpring(name, curve=curve, spacer=spacer, options=options, sizing=sizing, **kw)


def _of_corner(res, corner, cls):
    items = [e for e in res.suspension.elements if isinstance(e, cls)]
    if res.suspension.is_axle:
        items = [e for e in items if e.name.startswith(f"{corner.name}.")]
    return items


def stop_columns(res, corner) -> dict:
    """K&C table columns of one corner's stops and damper: ``bump_stop_force_N`` and
    ``rebound_stop_force_N`` (sum of the forces [N] of the stops of each kind, >= 0),
    ``damper_length_mm`` and ``damper_compression_mm`` (from design, + in compression);
    absent for a corner without them. An axle's elements are named ``<corner>.<name>``."""
    from .nonlinear import Damper, Stop

    stops, dampers = _of_corner(res, corner, Stop), _of_corner(res, corner, Damper)
    if not stops and not dampers:
        return {}
    kin = res.kinematics()
    out = {}
    if stops:
        out = {"bump_stop_force_N": 0.0, "rebound_stop_force_N": 0.0}
        for s in stops:
            out[f"{s.kind}_stop_force_N"] += s.force(kin)
    for d in dampers[:1]:
        rep = d.report(kin)
        out["damper_length_mm"], out["damper_compression_mm"] = rep["length_mm"], rep["compression_mm"]
    return out


def travel_columns(res, corner, lin, dv) -> dict:
    """Wheel-travel columns from the linearisation ``lin`` and the response ``dv`` to a unit
    wheel-centre rise: ``damper_motion_ratio`` = d (damper compression) / d z_wc [-], and
    each stop kind's share of the wheel rate, ``<kind>_stop_wheel_rate_N_per_mm`` = the stop's
    rate times its motion ratio squared (``k MR^2``, the force-derivative part; the change of
    its lever ``F dMR/dz`` is left out). Empty when the corner has neither."""
    from .nonlinear import Damper, Stop

    out = {}
    kin = res.kinematics()

    def ratio(e):
        rk = lin.kin.restricted(e.support_joints())
        return -float(e.length_gradient(rk) @ dv[rk.idx])

    dampers = _of_corner(res, corner, Damper)
    if dampers:
        out["damper_motion_ratio"] = ratio(dampers[0])
    stops = _of_corner(res, corner, Stop)
    if stops:
        out["bump_stop_wheel_rate_N_per_mm"] = out["rebound_stop_wheel_rate_N_per_mm"] = 0.0
        for s in stops:
            rate = s.curve.value(s.compression(kin))[1] * s.factor  # [N/m]
            out[f"{s.kind}_stop_wheel_rate_N_per_mm"] += rate * ratio(s) ** 2 * 1e-3
    return out