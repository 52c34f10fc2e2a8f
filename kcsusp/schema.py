"""The model file (TOML), declared once: every block, key, type, unit, default, meaning
and plausible range. The loader (:mod:`kcsusp.spec`) validates and converts a file with
:func:`check_file`, and the reference page ``docs/model-file.md`` is generated from the same
declarations (:func:`reference_markdown`, ``python -m kcsusp.schema``), so the two cannot
drift.

Numbers in a file are in the units its ``[model].units`` table declares; :func:`check_file`
returns them in SI (m, N, rad, N/m, N*m/rad). Every problem is a
:class:`~kcsusp.errors.ModelFileError` whose one-line message names the file, the block and
key, and what was expected; an unknown key names the nearest known one.

Adding a key is one :class:`Key` line in its block; adding a block is one :class:`Block`
and one entry in :data:`BLOCKS`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from .errors import ModelFileError, UnitsError, did_you_mean
from .units import ANGLE, FORCE, LENGTH, ROT_STIFFNESS

REQUIRED = "required"

#: hardpoint and body names: they become URDF frame names and CSV column parts
NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,63}\Z")
MAX_TEXT = 200

#: quantity kind -> (unit table key, SI unit, how to build the factor)
QUANTITIES = {
    "length": "m",
    "force": "N",
    "angle": "rad",
    "stiffness": "N/m",
    "rot_stiffness": "N*m/rad",
    "length_per_angle": "m/rad",
}


@dataclass(frozen=True)
class Limits:
    """A plausible range ``lo <= x <= hi`` in SI, with the reason shown when it is left."""

    lo: float
    hi: float
    reason: str
    shown: str  # the range as the docs and messages print it


@dataclass(frozen=True)
class Key:
    """One key of a block.

    ``kind``: ``number``, ``vector`` (``size`` numbers), ``text`` (free text), ``name`` (an
    identifier: a hardpoint or body), ``names`` (a list of identifiers, ``size`` of them if
    set), ``choice`` (one of ``choices``) or ``block`` (a sub-table or array of tables,
    ``block``). ``unit`` is a quantity kind of :data:`QUANTITIES` (or None: dimensionless).
    ``default`` is :data:`REQUIRED`, None (optional, absent when not given) or the value used
    when the key is absent, in SI; ``default_text`` is how the docs show it.
    """

    name: str
    kind: str
    meaning: str
    unit: str | None = None
    default: object = None
    default_text: str = ""
    choices: tuple = ()
    size: int | None = None
    positive: bool = False
    limits: Limits | None = None
    block: "Block | None" = None


@dataclass(frozen=True)
class Block:
    """A table of the file: ``form`` is ``table`` (``[name]``), ``named`` (``[name.<id>]``,
    a table of tables keyed by an identifier), ``points`` (``[name]`` of identifier =
    [x, y, z]) or ``array`` (``[[name]]``, an array of tables)."""

    name: str
    form: str
    meaning: str
    keys: tuple = ()
    required: bool = False
    frame: str = ""
    one_of: tuple = ()  # exactly one of these keys must be given
    notes: tuple = field(default=())

    def key(self, name: str) -> Key:
        return next(k for k in self.keys if k.name == name)


def _deg(lo, hi, reason):
    return Limits(math.radians(lo), math.radians(hi), reason, f"{lo:g} to {hi:g} deg")


def _mm(lo, hi, reason):
    return Limits(lo * 1e-3, hi * 1e-3, reason, f"{lo:g} to {hi:g} mm")


def _units_choice(name, table, meaning, required=True):
    return Key(name, "choice", meaning, choices=tuple(table), default=REQUIRED if required else None)


UNITS = Block("model.units", "table", "The unit system of every number in the file, stated once.", keys=(
    _units_choice("length", LENGTH, "unit of lengths and hardpoint coordinates"),
    _units_choice("force", FORCE, "unit of forces; translational rates are force per length"),
    _units_choice("angle", ANGLE, "unit of angles (toe, camber, bushing orientation); needed when an "
                  "angle is given", required=False),
    _units_choice("rotational_stiffness", ROT_STIFFNESS, "unit of rotational rates (bushing k_rot, "
                  "anti-roll bar rate); needed when one is given", required=False),
))

MODEL = Block("model", "table", "What the file describes.", required=True, keys=(
    Key("template", "name", "suspension template: five_link, four_link, integral_link, double_wishbone, "
        "macpherson, or generic (reads the [layout] block)", default=REQUIRED),
    Key("name", "text", "model name (free text, shown in reports; file names use a safe form of it)",
        default_text="the template name"),
    Key("side", "choice", "the side the hardpoints describe; 'right' is built as the mirror y -> -y of "
        "the hardpoints as given (which are always the left side)", default="left", default_text="left",
        choices=("left", "right")),
    Key("units", "block", "unit system, e.g. { length = \"mm\", force = \"N\", angle = \"deg\", "
        "rotational_stiffness = \"N*mm/rad\" }", default=REQUIRED, block=UNITS),
))

HARDPOINTS = Block(
    "hardpoints", "points", "Hardpoint coordinates [x, y, z] of the left-side corner at design "
    "position. The names each template needs are listed in docs/model-file.md (Templates); a generic "
    "layout needs the names it uses.", required=True,
    frame="global ISO 8855 vehicle frame: x forward, y left, z up; origin anywhere on the vehicle "
          "(coordinates within 10 m of it; one corner's points within 3 m of each other)",
    keys=(Key("<name>", "vector", "a hardpoint: x, y, z", unit="length", size=3,
              limits=Limits(-10.0, 10.0, "a coordinate this large is not a vehicle's (is "
                            "[model].units.length right?)", "-10 to 10 m")),))

WHEEL = Block("wheel", "table", "The wheel on the knuckle, its centre at hardpoint wheel_centre.",
              required=True, frame="toe and camber of the spin axis at design", keys=(
    Key("radius", "number", "loaded radius: the contact point is this far below the wheel centre, "
        "in the wheel plane", unit="length", default=REQUIRED, positive=True,
        limits=_mm(100, 1500, "a road wheel's loaded radius (is [model].units.length right?)")),
    Key("toe", "number", "static toe, positive toe-in", unit="angle", default=0.0, default_text="0",
        limits=_deg(-10, 10, "a static toe beyond 10 deg is not an alignment setting "
                    "(is [model].units.angle right?)")),
    Key("camber", "number", "static camber, positive top outboard", unit="angle", default=0.0,
        default_text="0", limits=_deg(-10, 10, "a static camber beyond 10 deg is not an alignment "
                                      "setting (is [model].units.angle right?)")),
    Key("tyre_rate", "number", "vertical tyre rate (for the ride rate metric)", unit="stiffness",
        positive=True, default_text="none (no ride rate)"),
))

SPRING = Block("spring", "table", "The coil spring between hardpoint spring_upper (on the chassis, or "
               "[layout].spring_upper_body) and hardpoint spring_lower (on body).", required=True,
               one_of=("design_load", "free_length", "preload"), keys=(
    Key("body", "name", "the moving body spring_lower is on (e.g. lower_rear, lca, knuckle); a spring_lower "
        "farther than seat_offset + 1 mm from this body's points (the convex hull of its other hardpoints and "
        "the axes of its sliding joints) is a model warning", default=REQUIRED),
    Key("seat_offset", "number", "the spring seat's intended distance from its body's points, for a seat pan "
        "off a link's axis; a seat farther than seat_offset + 1 mm from them warns", unit="length",
        default=0.0, default_text="0",
        limits=_mm(0, 1000, "a seat pan's offset from its body beyond 1 m is not on that body")),
    Key("rate", "number", "spring rate along its axis (give rate or table)", unit="stiffness", positive=True),
    Key("table", "table", "progressive spring: [length, force] rows of the compression force against the "
        "compression from the free length, from [0, 0], instead of rate (docs/nonlinear.md)"),
    Key("spacer", "number", "preload spacer under the seat: lengthens the effective free length",
        unit="length", limits=_mm(0, 200, "a preload spacer's thickness")),
    Key("helper_rate", "number", "helper spring in series with a linear main spring (with helper_travel)",
        unit="stiffness", positive=True),
    Key("helper_travel", "number", "the helper spring's own travel until it is solid", unit="length",
        positive=True, limits=_mm(0.1, 300, "a helper spring's travel")),
    Key("design_load", "number", "vertical force at the contact point that holds the design position "
        "(the spring's free length follows)", unit="force", positive=True,
        limits=Limits(1.0, 1e5, "a corner's design load is between 1 N and 100 kN", "1 N to 100 kN")),
    Key("free_length", "number", "unloaded spring length", unit="length", positive=True,
        limits=_mm(1, 3000, "a coil spring's free length")),
    Key("preload", "number", "spring compression force at the design position", unit="force",
        limits=Limits(-1e5, 1e5, "a spring force beyond 100 kN is not a road vehicle's", "-100 to 100 kN")),
))

RACK = Block("rack", "table", "The steering rack (templates and layouts with a tie rod on the rack). "
             "Rack travel is the rack's displacement along axis (+y unless axis is given; positive to the "
             "left).", keys=(
    Key("travel_limit", "number", "travel each way from centre; a solve beyond it is refused",
        unit="length", default=0.1, default_text="100 mm", positive=True,
        limits=_mm(1, 500, "a steering rack's travel each way")),
    Key("stiffness", "number", "steering system stiffness holding the rack about its commanded travel "
        "(compliant mode); rigidly driven when absent", unit="stiffness", positive=True),
    Key("axis", "vector", "direction the rack slides along, global axes (any length, pointing left: its y "
        "part positive and the largest); rack travel is the displacement along it. An axle uses the "
        "left corner's axis for its one rack", size=3, default_text="[0, 1, 0]"),
))

BUSHINGS = Block("bushings", "named", "[bushings.<hardpoint>]: a linear 6-DoF bushing at that joint "
                 "hardpoint (instead of the rigid joint there), used in compliant mode; kinematic mode "
                 "uses the rigid joint.",
                 frame="bushing frame I: global axes turned by orientation_zyx, or the axes z_axis and x_axis give",
                 keys=(
    Key("k_trans", "vector", "translational rates along the bushing frame's x, y, z", unit="stiffness",
        size=3, default=REQUIRED, positive=True),
    Key("k_rot", "vector", "rotational rates about the bushing frame's x, y, z", unit="rot_stiffness",
        size=3, default=REQUIRED, positive=True),
    Key("orientation_zyx", "vector", "bushing frame relative to global: yaw about z, then pitch about the "
        "new y, then roll about the new x (or give z_axis and x_axis instead)", unit="angle", size=3,
        default_text="[0, 0, 0] (global axes)", limits=_deg(-360, 360, "an angle beyond one turn")),
    Key("z_axis", "vector", "the bushing frame's z axis in global axes (any length; e.g. along the bushing's "
        "sleeve), instead of orientation_zyx", size=3),
    Key("x_axis", "vector", "with z_axis: a direction the bushing frame's x axis lies towards (its part "
        "normal to z_axis is used)", size=3, default_text="global x (global y when z_axis is along x)"),
    Key("table_x", "table", "force-deflection table along"
        " the bushing frame's x axis, [length, force] rows through [0, 0] (no negative "
        "entry: symmetric); replaces that direction's rate (docs/nonlinear.md)"),
    Key("table_y", "table", "force-deflection table along"
        " the bushing frame's y axis, [length, force] rows through [0, 0] (no negative "
        "entry: symmetric); replaces that direction's rate (docs/nonlinear.md)"),
    Key("table_z", "table", "force-deflection table along"
        " the bushing frame's z axis, [length, force] rows through [0, 0] (no negative "
        "entry: symmetric); replaces that direction's rate (docs/nonlinear.md)"),
    Key("table_rx", "table", "moment-rotation table about"
        " the bushing frame's x axis, [angle, moment] rows through [0, 0] (no negative "
        "entry: symmetric); replaces that direction's rate (docs/nonlinear.md)"),
    Key("table_ry", "table", "moment-rotation table about"
        " the bushing frame's y axis, [angle, moment] rows through [0, 0] (no negative "
        "entry: symmetric); replaces that direction's rate (docs/nonlinear.md)"),
    Key("table_rz", "table", "moment-rotation table about"
        " the bushing frame's z axis, [angle, moment] rows through [0, 0] (no negative "
        "entry: symmetric); replaces that direction's rate (docs/nonlinear.md)"),
    Key("radial_axis", "choice", "radial coupling: the bushing's axis; the two directions across it share "
        "table_radial", choices=("x", "y", "z")),
    Key("table_radial", "table", "with radial_axis: [length, force] rows of the force against the radial "
        "deflection magnitude, from [0, 0]"),
))

ANTI_ROLL_BAR = Block("anti_roll_bar", "table", "An anti-roll bar between the left and right corners "
                      "(axle tests: roll).", keys=(
    Key("rate", "number", "torsional rate of the bar", unit="rot_stiffness", default=REQUIRED, positive=True),
    Key("lever", "number", "bar arm length to the drop link", unit="length", default=REQUIRED, positive=True,
        limits=_mm(10, 1000, "an anti-roll bar lever")),
    Key("point", "name", "hardpoint the drop link acts on, on each side", default="spring_lower",
        default_text="spring_lower"),
))


STOPS = Block("stops", "array", "[[stops]]: a bump or rebound stop: free over its gap from the design "
              "position, then a force-compression table made C1 (docs/nonlinear.md).", keys=(
    Key("name", "name", "stop name in reports (unique)", default_text="<kind>_stop"),
    Key("kind", "choice", "bump: closes as its two points approach; rebound: as they part", default=REQUIRED,
        choices=("bump", "rebound")),
    Key("between", "choice", "on the spring axis, the damper axis ([damper]) or between two hardpoints "
        "(points)", default="spring", default_text="spring", choices=("spring", "damper", "points")),
    Key("points", "names", "between = \"points\": the two hardpoints, on two different bodies", size=2),
    Key("gap", "number", "free travel from the design position to contact", unit="length", default=REQUIRED,
        limits=_mm(0, 500, "a stop's free travel")),
    Key("table", "table", "[length, force] rows of the force against the compression beyond contact, from "
        "[0, 0]", default=REQUIRED),
    Key("blend", "number", "engagement blend width (inside the first table interval)", unit="length",
        default=1e-3, default_text="1 mm", positive=True, limits=_mm(0.001, 50, "an engagement blend")),
))

DAMPER = Block("damper", "table", "The damper as geometry (no static force): its length and motion ratio "
               "over travel; the axis of stops with between = \"damper\".", keys=(
    Key("upper", "name", "hardpoint of the upper end", default="damper_upper", default_text="damper_upper"),
    Key("lower", "name", "hardpoint of the lower end", default="damper_lower", default_text="damper_lower"),
))


def _rev(lo, hi):
    return Limits(lo * 1e-3 / (2 * math.pi), hi * 1e-3 / (2 * math.pi),
                  "a steering rack moves 20 to 200 mm per turn of the handwheel (the value is length "
                  "per radian of handwheel)", f"{lo:g} to {hi:g} mm per handwheel turn")


VEHICLE = Block("vehicle", "table", "Vehicle data for the K&C report's force tests and metrics.", keys=(
    Key("axle", "choice", "which axle this corner is on", choices=("front", "rear"), default="front",
        default_text="front"),
    Key("wheelbase", "number", "wheelbase", unit="length", positive=True,
        limits=_mm(500, 10000, "a road vehicle's wheelbase")),
    Key("cg_height", "number", "height of the centre of gravity", unit="length", positive=True,
        limits=_mm(50, 3000, "a road vehicle's centre of gravity height")),
    Key("track", "number", "track width of this axle", unit="length", positive=True,
        limits=_mm(500, 4000, "a road vehicle's track")),
    Key("brake_fraction", "number", "share of the braking force on this axle [-]",
        limits=Limits(0.0, 1.0, "a share", "0 to 1")),
    Key("drive_fraction", "number", "share of the drive force on this axle [-]",
        limits=Limits(0.0, 1.0, "a share", "0 to 1")),
    Key("drive", "choice", "drive torque reacted by the chassis (inboard final drive) or the hub "
        "(hub motor)", choices=("chassis", "hub"), default="chassis", default_text="chassis"),
    Key("rack_ratio", "number", "rack travel per radian of handwheel (adds handwheel angle to the "
        "steer test)", unit="length_per_angle", positive=True, limits=_rev(20, 200)),
))

HARDPOINT_BODIES = Block(
    "hardpoint_bodies", "points", "Extra hardpoints carried on a body: <hardpoint> = \"<body>\" for a "
    "hardpoint in [hardpoints] the template or layout does not use (a damper mount, a sensor point, a "
    "point for clearance checks). Bodies: chassis, knuckle, rack and the template's or layout's bodies.",
    keys=(Key("<name>", "name", "the body the hardpoint is on"),))

UNIVERSAL_JOINTS = Block(
    "universal_joints", "points", "The cross axes of a rigid universal joint at a two-point link's inner end: "
    "<inner hardpoint> = [x, y, z], the first cross axis (fixed in the parent body; any length, global axes, "
    "as given for the left side). Its part across the link is used; the second axis is perpendicular to "
    "both. The axes set how the link turns about its own axis as the suspension moves, which moves "
    "anything the link carries (a spring seat, a stop). Without an entry the first axis is the link axis "
    "crossed with z (with x for a vertical link). A bushing at that end keeps the axes for its kinematic "
    "mode.", keys=(Key("<name>", "vector", "first cross axis: x, y, z (direction only)", size=3),))

LINK = Block("layout.links", "array", "A two-point link from inner (on parent) to outer (on to): a "
             "universal joint or bushing inside, a ball joint or bushing outside.", keys=(
    Key("body", "name", "the link's body name", default=REQUIRED),
    Key("inner", "name", "hardpoint of the inner end", default=REQUIRED),
    Key("outer", "name", "hardpoint of the outer end", default=REQUIRED),
    Key("parent", "name", "body of the inner end: chassis, rack or a body defined in the layout",
        default="chassis", default_text="chassis"),
    Key("to", "name", "body of the outer end", default="knuckle", default_text="knuckle"),
    Key("points", "names", "extra hardpoints on this body", default=(), default_text="[]"),
))

ARM = Block("layout.arms", "array", "An A-arm (or platform) pivoting on two points of parent, with a "
            "ball joint or bushing at outer on to.", keys=(
    Key("body", "name", "the arm's body name", default=REQUIRED),
    Key("front", "name", "first pivot hardpoint", default=REQUIRED),
    Key("rear", "name", "second pivot hardpoint", default=REQUIRED),
    Key("outer", "name", "hardpoint of the outer ball joint (none: the arm joins nothing else)"),
    Key("parent", "name", "body the arm pivots on", default="chassis", default_text="chassis"),
    Key("to", "name", "body of the outer joint", default="knuckle", default_text="knuckle"),
    Key("points", "names", "extra hardpoints on this body", default=(), default_text="[]"),
))

JOINT = Block("layout.joints", "array", "A loop-closing joint between two bodies (body1 may be the "
              "chassis).", keys=(
    Key("type", "choice", "ball, revolute, cylindrical or universal at hardpoint at; distance: a massless "
        "link from at (on body1) to to (on body2)", default=REQUIRED,
        choices=("ball", "revolute", "cylindrical", "universal", "distance")),
    Key("body1", "name", "first body", default=REQUIRED),
    Key("body2", "name", "second body", default=REQUIRED),
    Key("at", "name", "hardpoint of the joint (distance: the end on body1)", default=REQUIRED),
    Key("to", "name", "distance link: the end on body2"),
    Key("axis", "names", "revolute / cylindrical: two hardpoints, the axis runs from the first to the "
        "second", size=2),
    Key("axis1", "vector", "universal: the cross axis fixed in body1, x, y, z (direction only, global axes, "
        "as given for the left side)", size=3),
    Key("axis2", "vector", "universal: the cross axis fixed in body2 (its part across axis1 is used; at "
        "least 10 deg from axis1)", size=3),
    Key("name", "name", "joint name in reports", default_text="<type>_<at>"),
))

STRUT = Block("layout.strut", "table", "A MacPherson strut: the axis lower -> top is fixed in the "
              "knuckle and slides and turns through the top mount at top.", keys=(
    Key("top", "name", "top mount hardpoint (a bushing may sit there)", default=REQUIRED),
    Key("lower", "name", "a point on the strut axis on the knuckle", default=REQUIRED),
))

LAYOUT = Block("layout", "table", "template = \"generic\": the bodies and how they join (the templates "
               "are fixed layouts of the same kind).", keys=(
    Key("links", "block", "two-point links", block=LINK),
    Key("arms", "block", "arms", block=ARM),
    Key("joints", "block", "general joints", block=JOINT),
    Key("strut", "block", "a MacPherson strut", block=STRUT),
    Key("knuckle_points", "names", "extra hardpoints on the knuckle", default=(), default_text="[]"),
    Key("chassis_points", "names", "extra hardpoints on the chassis", default=(), default_text="[]"),
    Key("knuckle_pivot", "names", "two chassis hardpoints the knuckle itself pivots on (a trailing or "
        "semi-trailing arm)", size=2),
    Key("rack_at", "name", "hardpoint where the steering rack sits (its prismatic joint runs along y)"),
    Key("spring_upper_body", "name", "body carrying spring_upper", default="chassis", default_text="chassis"),
))

#: the top-level blocks, in the order the reference page and starter files show them
BLOCKS = (MODEL, HARDPOINTS, HARDPOINT_BODIES, WHEEL, SPRING, RACK, BUSHINGS, UNIVERSAL_JOINTS, STOPS, DAMPER,
          ANTI_ROLL_BAR, VEHICLE, LAYOUT)
BY_NAME = {b.name: b for b in BLOCKS}


# ---------------------------------------------------------------------------- checking

suggest = did_you_mean


def _unknown(what: str, name, known, source):
    known = list(known)
    raise ModelFileError(f"{what}: unknown key '{name}'{suggest(name, known)} (known: {', '.join(known)})",
                         source=source)


class Units:
    """Factors to SI of the quantity kinds, from a checked ``[model].units`` table."""

    def __init__(self, names: dict, source):
        self.names = names
        self.source = source

    def factor(self, kind: str | None, where: str) -> float:
        if kind is None:
            return 1.0
        n = self.names

        def need(k):
            if n.get(k) is None:
                raise UnitsError(f"{where} is a {k.replace('_', ' ')}, but [model].units does not state the "
                                 f"unit of {k} (a number without a known unit is an error)", source=self.source)
            return n[k]

        if kind == "length":
            return LENGTH[need("length")]
        if kind == "force":
            return FORCE[need("force")]
        if kind == "angle":
            return ANGLE[need("angle")]
        if kind == "stiffness":
            return FORCE[need("force")] / LENGTH[need("length")]
        if kind == "rot_stiffness":
            return ROT_STIFFNESS[need("rotational_stiffness")]
        if kind == "length_per_angle":
            return LENGTH[need("length")]  # per radian of handwheel
        raise KeyError(kind)

    def label(self, kind: str | None) -> str:
        """The file's unit of a quantity kind, for messages."""
        n = self.names
        return {"length": n.get("length"), "force": n.get("force"), "angle": n.get("angle"),
                "stiffness": f"{n.get('force')}/{n.get('length')}",
                "rot_stiffness": n.get("rotational_stiffness"),
                "length_per_angle": f"{n.get('length')}/rad"}.get(kind) or ""


def _number(value, where: str, source) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ModelFileError(f"{where} must be a number, got {_show(value)}", source=source)
    try:
        x = float(value)
    except OverflowError:
        raise ModelFileError(f"{where} must be a number of plausible size, got an integer of "
                             f"{len(str(abs(value)))} digits", source=source) from None
    if not math.isfinite(x):
        raise ModelFileError(f"{where} must be finite, got {value!r}", source=source)
    return x


def _show(value) -> str:
    """A value as a message shows it: short, one line."""
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"a list of {len(value)}" if value else "an empty list"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _name(value, where, source) -> str:
    if not isinstance(value, str):
        raise ModelFileError(f"{where} must be a name (a string), got {_show(value)}", source=source)
    if not NAME_RE.match(value):
        raise ModelFileError(f"{where} = {_show(value)} is not a valid name: letters, digits and _, starting "
                             "with a letter or _, at most 64 characters", source=source)
    return value


def _check_value(key: Key, value, where: str, units: Units, source):
    kind = key.kind
    if kind == "text":
        if not isinstance(value, str):
            raise ModelFileError(f"{where} must be a string, got {_show(value)}", source=source)
        if len(value) > MAX_TEXT or any(ord(c) < 32 or ord(c) == 127 for c in value):
            raise ModelFileError(f"{where} must be one line of at most {MAX_TEXT} printable characters",
                                 source=source)
        return value
    if kind == "choice":
        if not isinstance(value, str) or value not in key.choices:
            hint = suggest(value, key.choices) if isinstance(value, str) else ""
            raise ModelFileError(f"{where} must be one of {', '.join(key.choices)}, got {_show(value)}{hint}",
                                 source=source)
        return value
    if kind == "name":
        return _name(value, where, source)
    if kind == "names":
        if not isinstance(value, list):
            raise ModelFileError(f"{where} must be a list of names, got {_show(value)}", source=source)
        if key.size is not None and len(value) != key.size:
            raise ModelFileError(f"{where} must be a list of {key.size} names, got {_show(value)}", source=source)
        return tuple(_name(v, f"{where}[{i}]", source) for i, v in enumerate(value))
    if kind == "number":
        x = _number(value, where, source) * units.factor(key.unit, where)
        _range(key, x, value, where, units, source)
        return x
    if kind == "vector":
        if not isinstance(value, list) or len(value) != key.size:
            raise ModelFileError(f"{where} must be a list of {key.size} numbers, got {_show(value)}",
                                 source=source)
        f = units.factor(key.unit, where)
        out = []
        for i, v in enumerate(value):
            x = _number(v, f"{where}[{i}]", source) * f
            _range(key, x, v, f"{where}[{i}]", units, source)
            out.append(x)
        return tuple(out)
    if kind == "block":
        return check_block(key.block, value, units, source, where=where)
    if kind == "table":  # [x, y] rows in the file's units; kcsusp.nonlinear_io converts each column
        if not isinstance(value, list) or len(value) < 2 or not all(
                isinstance(r, list) and len(r) == 2 for r in value):
            raise ModelFileError(f"{where} must be a table of two or more [x, y] rows, got {_show(value)}",
                                 source=source)
        return [(_number(r[0], f"{where}[{i}][0]", source), _number(r[1], f"{where}[{i}][1]", source))
                for i, r in enumerate(value)]
    raise KeyError(kind)


def _range(key: Key, x: float, raw, where, units: Units, source):
    if key.positive and not x > 0.0:
        raise ModelFileError(f"{where} must be positive, got {raw!r}", source=source)
    lim = key.limits
    if lim is not None and not lim.lo <= x <= lim.hi:
        unit = units.label(key.unit)
        raise ModelFileError(f"{where} = {raw!r}{' ' + unit if unit else ''} is outside {lim.shown}: "
                             f"{lim.reason}", source=source)


def check_block(block: Block, raw, units: Units, source, *, where: str | None = None):
    """The checked (typed, SI, defaults filled) content of one block."""
    where = where or f"[{block.name}]"
    if block.form == "array":
        if not isinstance(raw, list):
            raise ModelFileError(f"{where} must be an array of tables ([[{block.name}]]), got {_show(raw)}",
                                 source=source)
        out = []
        for i, item in enumerate(raw):
            label = f"[[{block.name}]] entry {i + 1}"
            if isinstance(item, dict) and isinstance(item.get("body"), str):
                label += f" (body '{item['body'][:64]}')"
            out.append(_check_table(block, item, units, source, label))
        return out
    if block.form == "named":
        if not isinstance(raw, dict):
            raise ModelFileError(f"{where} must be a table of [{block.name}.<name>] tables, got {_show(raw)}",
                                 source=source)
        return {_name(n, f"[{block.name}.{n}]", source): _check_table(block, v, units, source, f"[{block.name}.{n}]")
                for n, v in raw.items()}
    if block.form == "points":
        if not isinstance(raw, dict):
            raise ModelFileError(f"{where} must be a table of name = [x, y, z], got {_show(raw)}", source=source)
        key = block.keys[0]
        what = "hardpoint '{}'" if block is HARDPOINTS else f"[{block.name}].{{}}"
        return {_name(n, f"{where} name '{n}'", source): _check_value(key, v, what.format(n), units, source)
                for n, v in raw.items()}
    return _check_table(block, raw, units, source, where)


def _check_table(block: Block, raw, units: Units, source, where: str) -> dict:
    if not isinstance(raw, dict):
        raise ModelFileError(f"{where} must be a table (keys: {', '.join(k.name for k in block.keys)}), got "
                             f"{_show(raw)}", source=source)
    known = [k.name for k in block.keys]
    for name in raw:
        if name not in known:
            _unknown(where, name, known, source)
    out = {}
    for key in block.keys:
        kwhere = f"{where}: {key.name}" if where.startswith("[[") else f"{where}.{key.name}"
        if key.name in raw:
            out[key.name] = _check_value(key, raw[key.name], kwhere, units, source)
        elif key.default == REQUIRED:
            unit = f" [{key.unit.replace('_', ' ')}]" if key.unit else ""
            raise ModelFileError(f"{kwhere} is missing: {key.meaning}{unit}", source=source)
        elif key.default is not None:
            out[key.name] = key.default
    if block.one_of:
        given = [k for k in block.one_of if k in raw]
        if len(given) != 1:
            raise ModelFileError(f"{where} must give exactly one of {', '.join(block.one_of)}; it gives "
                                 f"{', '.join(given) or 'none'}", source=source)
    return out


def check_file(raw: dict, *, source: str | None = None) -> dict:
    """Check a parsed model file against :data:`BLOCKS`: block -> checked content (SI)."""
    if not isinstance(raw, dict):
        raise ModelFileError("not a TOML table", source=source)
    names = [b.name for b in BLOCKS]
    for name in raw:
        if name not in BY_NAME:
            raise ModelFileError(f"unknown block [{name}]{suggest(name, names)} (known: {', '.join(names)})",
                                 source=source)
    model = raw.get("model")
    if model is None:
        raise ModelFileError("the file has no [model] block (template, name, side, units)", source=source)
    if not isinstance(model, dict):
        raise ModelFileError(f"[model] must be a table, got {_show(model)}", source=source)
    if "units" not in model:
        raise UnitsError("[model].units is missing: state the unit system once, e.g. units = { length = "
                         "\"mm\", force = \"N\", angle = \"deg\", rotational_stiffness = \"N*mm/rad\" }",
                         source=source)
    units_raw = model.get("units")
    if not isinstance(units_raw, dict):
        raise UnitsError("[model].units must be a table such as { length = \"mm\", force = \"N\", angle = "
                         "\"deg\", rotational_stiffness = \"N*mm/rad\" }", source=source)
    units = Units({}, source)
    for key in UNITS.keys:  # unit errors are UnitsError
        if key.name not in units_raw and key.default == REQUIRED:
            raise UnitsError(f"[model].units does not state the unit of: {key.name} (a number without a "
                             "known unit is an error)", source=source)
        v = units_raw.get(key.name)
        if key.name in units_raw and (not isinstance(v, str) or v not in key.choices):
            raise UnitsError(f"unknown {key.name} unit {_show(v)} (known: {', '.join(key.choices)})",
                             source=source)
    units = Units(check_block(UNITS, units_raw, units, source, where="[model].units"), source)
    out = {"units": units}
    for block in BLOCKS:
        if block.name in raw:
            out[block.name] = check_block(block, raw[block.name], units, source)
            if block is HARDPOINTS:  # first: a wrong length unit shows here most plainly
                _check_hardpoints(out["hardpoints"], units, source)
        elif block.required:
            raise ModelFileError(f"the file has no [{block.name}] block ({block.meaning.split('.')[0]})",
                                 source=source)
    return out


#: largest distance between two hardpoints of one corner [m]
MAX_SPAN = 3.0
#: smallest such distance span [m] (a corner is larger than a fist)
MIN_SPAN = 0.05


def _check_hardpoints(points: dict, units: Units, source):
    if not points:
        raise ModelFileError("[hardpoints] is empty", source=source)
    xs = list(points.values())
    span = max(max(p[i] for p in xs) - min(p[i] for p in xs) for i in range(3))
    unit = units.names.get("length")
    if span > MAX_SPAN:
        raise ModelFileError(f"the hardpoints span {span:.4g} m (in {unit} as [model].units.length says); a "
                             f"suspension corner spans less than {MAX_SPAN:g} m: are the numbers in another "
                             "unit?", source=source)
    if len(xs) > 2 and span < MIN_SPAN:
        raise ModelFileError(f"the hardpoints span only {span * 1e3:.3g} mm (in {unit} as [model].units.length "
                             f"says); a suspension corner spans more than {MIN_SPAN * 1e3:g} mm: are the "
                             "numbers in another unit?", source=source)


# ---------------------------------------------------------------------------- reference page

def _type_text(key: Key) -> str:
    if key.kind == "vector":
        return f"{key.size} numbers"
    if key.kind == "names":
        return f"list of {key.size} names" if key.size else "list of names"
    if key.kind == "choice":
        return "one of " + ", ".join(f"`{c}`" for c in key.choices)
    if key.kind == "block":
        return "table" if key.block.form == "table" else "array of tables"
    return {"number": "number", "text": "string", "name": "name", "table": "table of [x, y] rows"}[key.kind]


def _unit_text(key: Key) -> str:
    return {"length": "length", "force": "force", "angle": "angle", "stiffness": "force/length",
            "rot_stiffness": "rotational stiffness", "length_per_angle": "length per rad"}.get(key.unit, "-")


def _default_text(key: Key) -> str:
    if key.default == REQUIRED:
        return "**required**"
    if key.default_text:
        return key.default_text
    return "none" if key.default is None else str(key.default)


def _table(block: Block, heading: str) -> list:
    lines = [heading, "", block.meaning, ""]
    if block.frame:
        lines += [f"Frame: {block.frame}.", ""]
    if block.one_of:
        lines += [f"Give exactly one of {', '.join(f'`{k}`' for k in block.one_of)}.", ""]
    lines += ["| key | type | unit | default | meaning | plausible range |", "|---|---|---|---|---|---|"]
    for k in block.keys:
        rng = k.limits.shown + " (" + k.limits.reason + ")" if k.limits else ("> 0" if k.positive else "")
        lines.append(f"| `{k.name}` | {_type_text(k)} | {_unit_text(k)} | {_default_text(k)} | {k.meaning} | "
                     f"{rng} |")
    lines.append("")
    return lines


def reference_markdown() -> str:
    """The reference page of the model file (``docs/model-file.md``)."""
    from .topologies import TEMPLATES

    lines = ["# Model file reference", "",
             "<!-- generated by `python -m kcsusp.schema > docs/model-file.md`; edit kcsusp/schema.py -->", "",
             "A model file is TOML. It states its units once in `[model].units`; every number in it is in "
             "those units (kcsusp converts to SI on reading). Hardpoints are the left-side corner in the "
             "global ISO 8855 frame (x forward, y left, z up); `side = \"right\"` builds the mirror. "
             "`kcsusp new TEMPLATE` writes an annotated starter file; `docs/models.md` explains the "
             "templates and layouts.", "",
             "Every key below is checked on reading: a missing required key, a key of the wrong type, a "
             "number that is not finite or outside its plausible range, or an unknown key (the nearest "
             "known key is suggested) is an error whose one-line message names the file, the block and "
             "the key.", "",
             "Names (hardpoints, bodies, bushings) are letters, digits and `_`, starting with a letter or "
             "`_`, at most 64 characters. The hardpoints of one corner must lie within "
             f"{MAX_SPAN:g} m of each other and more than {MIN_SPAN * 1e3:g} mm apart in total: a span "
             "outside that is almost always a length unit that does not match the numbers.", "",
             "Some implausible values are warnings, not errors: the model loads, and each warning is one "
             "line naming the element, the number and why, in `Suspension.warnings`, as `kcsusp: "
             "warning: ...` on stderr of `kcsusp solve`, `sensitivity`, `optimize`, `build` and `kc`, as "
             "`model_warnings` in the `--json` of `solve`, `sensitivity` and `optimize`, and in the K&C "
             "report (`summary.txt`, `metrics.json`'s `model_warnings`, the top of `report.html`). Today one: a spring seat off its body. `spring_lower` must lie on the body `[spring].body` "
             "names: within 1 mm of the convex hull of the body's other hardpoints (its joints and bushings, a "
             "knuckle's wheel centre, damper and extra points) or of the axis of a sliding joint on it (a strut, "
             "a pillar), plus the seat offset the file declares. A seat pan that sits off its body by design "
             "declares its distance as `[spring].seat_offset` (the shipped five-link family: 15 mm, the pan "
             "14.9 mm below the lower link's axis; the semi-trailing arm: 81 mm, the seat 80.7 mm below the "
             "plane of its pivots and wheel centre); a seat farther than `seat_offset` + 1 mm warns with its "
             "distance, the body, the body's nearest point and the declared offset. An axle's two corners "
             "share the one `[spring]` block and each corner's seat is checked on its own body.", "",
             "## Units", ""]
    lines += ["| quantity | units |", "|---|---|"]
    for k in UNITS.keys:
        lines.append(f"| `{k.name}` ({'required' if k.default == REQUIRED else 'when used'}) | "
                     f"{', '.join(f'`{c}`' for c in k.choices)} |")
    lines += ["", "Translational rates are in force/length of the declared units (e.g. `N/mm`).", ""]
    for block in BLOCKS:
        form = {"named": f"[{block.name}.<name>]", "array": f"[[{block.name}]]"}.get(block.form, f"[{block.name}]")
        lines += _table(block, f"## `{form}`" + (" (required)" if block.required else ""))
        for k in block.keys:
            if k.kind == "block":
                sub = k.block
                sform = f"[[{sub.name}]]" if sub.form == "array" else f"[{sub.name}]"
                lines += _table(sub, f"### `{sform}`")
    lines += ["## Templates", "", "The hardpoints each template needs (every name must be given; no "
              "others are accepted):", ""]
    for name, mod in sorted(TEMPLATES.items()):
        optional = [f"`{h}` (on {body})" for h, body in mod.LAYOUT.optional_points]
        lines.append(f"- `{name}`: " + ", ".join(f"`{h}`" for h in mod.HARDPOINTS)
                     + (f"; optional: {', '.join(optional)}" if optional else ""))
    lines += ["- `generic`: the names its `[layout]` uses, plus `wheel_centre`, `spring_upper`, "
              "`spring_lower`.", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    import sys

    sys.stdout.write(reference_markdown())
