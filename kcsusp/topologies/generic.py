"""The generic suspension description that every template is a thin layer over.

A layout names the moving bodies and how they join: two-point **links** (a universal joint
or bushing at the inner end, a ball joint or bushing at the outer end), **arms** (A-arms or
platforms pivoting on two chassis points, with a ball joint or bushing at an outer point),
an optional **strut** (MacPherson: a knuckle-fixed axis that slides and turns through a top
mount), the **spring**, the optional steering **rack**, and extra points on any body. The
``generic`` template reads a layout from the model file, so that a topology nobody coded
(a trailing arm, a different multi-link) runs with no Python. Global frame, SI.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import errors, nonlinear_io
from ..errors import GeometryError, ModelFileError
from ..spec import check_distinct
from ..urdf import UrdfBuilder
from . import base


@dataclass(frozen=True)
class Link:
    body: str
    inner: str
    outer: str
    parent: str = base.CHASSIS
    to: str = base.KNUCKLE
    points: tuple = ()


@dataclass(frozen=True)
class Arm:
    body: str
    front: str
    rear: str
    outer: str | None = None
    parent: str = base.CHASSIS
    to: str = base.KNUCKLE
    points: tuple = ()


JOINT_TYPES = ("ball", "revolute", "cylindrical", "universal", "distance")


@dataclass(frozen=True)
class Joint:
    """A loop-closing joint between two existing bodies (``body1`` may be the chassis):
    ``ball`` / ``revolute`` / ``cylindrical`` at hardpoint ``at`` (axis from ``axis[0]`` to
    ``axis[1]``), or a ``distance`` link from ``at`` on body1 to ``to`` on body2."""

    type: str
    body1: str
    body2: str
    at: str
    to: str | None = None
    axis: tuple | None = None
    name: str | None = None
    axis1: tuple | None = None
    axis2: tuple | None = None


@dataclass(frozen=True)
class Strut:
    top: str
    lower: str


@dataclass(frozen=True)
class Layout:
    links: tuple = ()
    arms: tuple = ()
    strut: Strut | None = None
    joints: tuple = ()
    knuckle_points: tuple = ()
    chassis_points: tuple = ()
    #: (front, rear): the knuckle is itself an arm pivoting on the chassis (trailing arm)
    knuckle_pivot: tuple | None = None
    rack_at: str | None = None
    spring_upper_body: str = base.CHASSIS
    hardpoints: tuple = field(default=())
    #: (hardpoint, body) pairs a file may give or leave out (e.g. damper mounts)
    optional_points: tuple = ()

    def required_hardpoints(self) -> tuple:
        names = ["wheel_centre", "spring_upper", "spring_lower"]
        for l in self.links:
            names += [l.inner, l.outer, *l.points]
        for a in self.arms:
            names += [a.front, a.rear, *( [a.outer] if a.outer else []), *a.points]
        if self.strut:
            names += [self.strut.top, self.strut.lower]
        for j in self.joints:
            names += [j.at] + ([j.to] if j.to else []) + list(j.axis or ())
        names += list(self.knuckle_points) + list(self.chassis_points) + list(self.knuckle_pivot or ())
        names += [self.rack_at] if self.rack_at else []
        seen = []
        for n in names:
            if n not in seen:
                seen.append(n)
        return tuple(seen)

    def bodies(self) -> tuple:
        return tuple([l.body for l in self.links] + [a.body for a in self.arms])


def build(spec, layout: Layout, *, template: str) -> str:
    """URDF text of ``spec`` laid out as ``layout``."""
    b = layout_builder(spec, layout, template=template)
    origin = Path(spec.source).name if spec.source else "a hardpoint spec"
    return b.to_xml(comment=f"kcsusp {template} model '{spec.name}' ({spec.side}), generated from {origin}; "
                            "SI units")


def layout_builder(spec, layout: Layout, *, template: str) -> UrdfBuilder:
    """The :class:`~kcsusp.urdf.UrdfBuilder` of ``spec`` laid out as ``layout``: every body,
    joint and frame at its design placement (world, SI), before any XML is written."""
    required = layout.required_hardpoints()
    extra_points = {n: body for n, body in layout.optional_points if n in spec.hardpoints}
    for name, body in spec.extra.get("hardpoint_bodies", {}).items():
        if name in required:
            raise ModelFileError(f"[hardpoint_bodies].{name}: '{name}' is a hardpoint of template '{template}' "
                                 "already (its body is fixed by the template)", source=spec.source)
        extra_points[name] = body
    base.check_known_hardpoints(spec, required + tuple(extra_points), errors)
    _check_bodies(spec, layout)
    sites = set()
    for l in layout.links:
        sites |= {l.inner, l.outer}
    for a in layout.arms:
        sites |= {a.front, a.rear} | ({a.outer} if a.outer else set())
    if layout.strut:
        sites.add(layout.strut.top)
    if layout.knuckle_pivot:
        sites |= set(layout.knuckle_pivot)
    for name in spec.bushings:
        if name not in sites:
            raise ModelFileError(f"bushing '{name}' is not at a joint of template '{template}' "
                                 f"(bushing sites: {', '.join(sorted(sites))})", source=spec.source)
    check_distinct(spec.hardpoints, [(l.body, l.inner, l.outer) for l in layout.links], what="link",
                   source=spec.source)
    for a in layout.arms:
        if _distance(spec, a.front, a.rear) < 1e-3:
            raise GeometryError(f"arm '{a.body}': two coincident chassis points '{a.front}' and '{a.rear}': "
                                "the arm's pivot axis is undefined", source=spec.source)
    check_distinct(spec.hardpoints, [("spring", "spring_upper", "spring_lower")], what="spring",
                   source=spec.source)
    if layout.strut:
        check_distinct(spec.hardpoints, [("strut", layout.strut.top, layout.strut.lower)], what="strut",
                       source=spec.source)

    b = UrdfBuilder(spec.name)
    b.extension("model", name=spec.name, template=template, side=spec.side)
    if layout.knuckle_pivot:
        if len(layout.knuckle_pivot) != 2 or _distance(spec, *layout.knuckle_pivot) < 1e-3:
            raise GeometryError(f"[layout].knuckle_pivot must name two distinct hardpoints, got "
                                f"{list(layout.knuckle_pivot)}", source=spec.source)
    base.add_knuckle(b, spec, pivot=layout.knuckle_pivot)
    for name in layout.knuckle_points:
        base.add_point(b, name, base.KNUCKLE, spec)
    for name in layout.chassis_points:
        base.add_point(b, name, base.CHASSIS, spec)
    if layout.rack_at:
        base.add_rack(b, spec, layout.rack_at)
    pending_links = list(layout.links)
    pending_arms = list(layout.arms)
    # bodies hang on bodies that already exist: chassis, rack, knuckle, then whatever was added
    for _ in range(len(pending_links) + len(pending_arms) + 1):
        for a in list(pending_arms):
            if a.parent in b.bodies and (a.to in b.bodies or a.outer is None):
                base.add_arm(b, spec, a.body, a.front, a.rear, a.outer, parent=a.parent, to=a.to)
                for p in a.points:
                    base.add_point(b, p, a.body, spec)
                pending_arms.remove(a)
        for l in list(pending_links):
            if l.parent in b.bodies and l.to in b.bodies:
                base.add_two_point_link(b, spec, l.body, l.inner, l.outer, parent=l.parent, to=l.to)
                for p in l.points:
                    base.add_point(b, p, l.body, spec)
                pending_links.remove(l)
    if pending_links or pending_arms:
        names = [x.body for x in pending_links + pending_arms]
        raise ModelFileError(f"bodies {names} hang on bodies that do not exist or on each other in a "
                             "loop; every body's parent must be the chassis, the rack or a body "
                             "defined before it", source=spec.source)
    if layout.strut:
        base.add_strut(b, spec, layout.strut.top, layout.strut.lower)
    bodies = [base.CHASSIS, base.KNUCKLE] + ([base.RACK] if layout.rack_at else []) + list(layout.bodies())
    for name, body in extra_points.items():
        if body not in bodies:
            raise ModelFileError(f"[hardpoint_bodies].{name} = '{body}' is not a body of this suspension "
                                 f"(bodies: {', '.join(bodies)})", source=spec.source)
        base.add_point(b, name, body, spec)
    for k, joint in enumerate(layout.joints):
        _add_joint(b, spec, joint, k)
    base.add_spring(b, spec, upper_body=layout.spring_upper_body)
    nonlinear_io.add_extensions(b, spec)
    unused = sorted(set(spec.extra.get("universal_joints", {})) - b.universal_set)
    if unused:
        inner = sorted(l.inner for l in layout.links)
        raise ModelFileError(f"[universal_joints].{unused[0]}: '{unused[0]}' is not the inner end of a two-point "
                             f"link of template '{template}' (inner ends: {', '.join(inner)})", source=spec.source)
    return b


def _add_joint(b: UrdfBuilder, spec, j: Joint, k: int):
    hp = spec.hardpoints
    name = j.name or f"{j.type}_{j.at}"
    where = f"[[layout.joints]] '{name}'"
    if j.type not in JOINT_TYPES:
        raise ModelFileError(f"{where}: type must be one of {', '.join(JOINT_TYPES)}, got {j.type!r}",
                             source=spec.source)
    for body in (j.body1, j.body2):
        if body not in b.bodies:
            raise ModelFileError(f"{where}: body '{body}' is not defined", source=spec.source)
    if j.body1 == j.body2:
        raise ModelFileError(f"{where}: a joint needs two different bodies", source=spec.source)
    if j.type == "universal":
        _add_universal(b, spec, j, name, where)
        return
    if j.axis1 is not None or j.axis2 is not None:
        raise ModelFileError(f"{where}: axis1 and axis2 are for a universal joint", source=spec.source)
    if j.type == "distance":
        if not j.to:
            raise ModelFileError(f"{where}: a distance link needs 'to' (its point on body2)", source=spec.source)
        length = float(np.linalg.norm(hp[j.to] - hp[j.at]))
        if length < 1e-3:
            raise GeometryError(f"{where}: its two points coincide", source=spec.source)
        f1, f2 = f"{name}@{j.body1}", f"{name}@{j.body2}"
        b.add_frame(f1, body=j.body1, position=hp[j.at])
        b.add_frame(f2, body=j.body2, position=hp[j.to])
        b.extension("distance", name=name, frame1=f1, frame2=f2, length=length)
        b.extension("hardpoint", name=j.to, frame=f2)
        return
    rot = None
    if j.type in ("revolute", "cylindrical"):
        if not j.axis or len(j.axis) != 2:
            raise ModelFileError(f"{where}: give axis = [hardpoint, hardpoint] for a {j.type} joint",
                                 source=spec.source)
        d = hp[j.axis[1]] - hp[j.axis[0]]
        if np.linalg.norm(d) < 1e-3:
            raise GeometryError(f"{where}: the axis points coincide: the axis is undefined", source=spec.source)
        rot = base.frame_with_z(d)
    f1, f2 = f"{name}@{j.body1}", f"{name}@{j.body2}"
    b.add_frame(f1, body=j.body1, position=hp[j.at], rotation=rot)
    b.add_frame(f2, body=j.body2, position=hp[j.at], rotation=rot)
    if j.type in ("ball", "revolute"):
        b.extension("ball", name=name, frame1=f1, frame2=f2)
    if j.type == "cylindrical":
        b.extension("point_on_line", name=name, point_frame=f2, line_frame=f1)
    if j.type in ("revolute", "cylindrical"):
        b.extension("axis_alignment", name=f"{name}.axis", frame1=f1, frame2=f2)
    b.extension("hardpoint", name=j.at, frame=f2)


def _add_universal(b: UrdfBuilder, spec, j: Joint, name: str, where: str):
    """A universal joint closing a loop at ``at``: a ball joint and the cross, ``axis1``
    fixed in body1 perpendicular to ``axis2`` fixed in body2 (frame 1's z and frame 2's x)."""
    if j.axis1 is None or j.axis2 is None:
        raise ModelFileError(f"{where}: a universal joint needs axis1 (on body1) and axis2 (on body2), each "
                             "[x, y, z]", source=spec.source)
    if j.axis is not None or j.to is not None:
        raise ModelFileError(f"{where}: a universal joint takes axis1 and axis2, not axis or to", source=spec.source)
    flip = np.diag([1.0, float(spec.s), 1.0])  # the file's axes are the left side's
    a1, a2 = (flip @ np.asarray(a, float) for a in (j.axis1, j.axis2))
    if not (np.linalg.norm(a1) > 0 and np.linalg.norm(a2) > 0):
        raise ModelFileError(f"{where}: axis1 and axis2 must not be zero", source=spec.source)
    a1 = base.unit(a1)
    a2 = base.unit(a2)
    c = a2 - (a2 @ a1) * a1
    if np.linalg.norm(c) < np.sin(base.MIN_CROSS_ANGLE):
        raise GeometryError(f"{where}: axis2 is within {np.degrees(base.MIN_CROSS_ANGLE):g} deg of axis1; a "
                            "universal joint's two cross axes are perpendicular", source=spec.source)
    a2 = base.unit(c)
    p = spec.hardpoints[j.at]
    f1, f2 = f"{name}@{j.body1}", f"{name}@{j.body2}"
    b.add_frame(f1, body=j.body1, position=p, rotation=base.frame_with_z(a1))
    b.add_frame(f2, body=j.body2, position=p, rotation=np.column_stack([a2, np.cross(a1, a2), a1]))
    b.extension("ball", name=name, frame1=f1, frame2=f2)
    b.extension("axis_perpendicular", name=f"{name}.cross", frame1=f1, frame2=f2)
    b.extension("hardpoint", name=j.at, frame=f2)


def _distance(spec, a, b):
    return float(np.linalg.norm(spec.hardpoints[a] - spec.hardpoints[b]))


def _check_bodies(spec, layout):
    names = [base.CHASSIS, base.KNUCKLE] + ([base.RACK] if layout.rack_at else [])
    for body in layout.bodies():
        if body in names:
            raise ModelFileError(f"body '{body}' is defined twice (or reuses a reserved name: "
                                 f"{', '.join(names[:3])})", source=spec.source)
        names.append(body)
    for x in list(layout.links) + list(layout.arms):
        for role in ("parent", "to"):
            other = getattr(x, role)
            if other not in names and not (role == "to" and getattr(x, "outer", True) is None):
                raise ModelFileError(f"body '{x.body}': {role} = '{other}' is not a body "
                                     f"(bodies: {', '.join(names)})", source=spec.source)


# ------------------------------------------------------------------ the generic template

NAME = "generic"


def layout_from_dict(raw: dict, *, source=None) -> Layout:
    """A :class:`Layout` from the ``[layout]`` table of a generic model file."""
    if not isinstance(raw, dict):
        raise ModelFileError("template 'generic' needs a [layout] table (links, arms, strut, rack_at)",
                             source=source)
    known = {"links", "arms", "strut", "joints", "knuckle_points", "chassis_points", "knuckle_pivot", "rack_at",
             "spring_upper_body"}
    for key in raw:
        if key not in known:
            raise ModelFileError(f"[layout]: unknown key '{key}' (known: {', '.join(sorted(known))})",
                                 source=source)

    def make(cls, items, what, required):
        out = []
        for i, item in enumerate(items or []):
            if not isinstance(item, dict):
                raise ModelFileError(f"[[layout.{what}]] entry {i + 1} must be a table", source=source)
            missing = [k for k in required if k not in item]
            if missing:
                raise ModelFileError(f"[[layout.{what}]] entry {i + 1}: missing {', '.join(missing)}",
                                     source=source)
            fields = set(cls.__dataclass_fields__)
            extra = [k for k in item if k not in fields]
            if extra:
                raise ModelFileError(f"[[layout.{what}]] '{item.get('body')}': unknown key(s) {extra} "
                                     f"(known: {', '.join(sorted(fields))})", source=source)
            kw = dict(item)
            for key in ("points", "axis", "axis1", "axis2"):
                if key in kw:
                    kw[key] = tuple(kw[key])
            out.append(cls(**kw))
        return tuple(out)

    strut = raw.get("strut")
    if strut is not None:
        if not isinstance(strut, dict) or set(strut) != {"top", "lower"}:
            raise ModelFileError("[layout.strut] must give exactly top and lower", source=source)
        strut = Strut(strut["top"], strut["lower"])
    return Layout(
        links=make(Link, raw.get("links"), "links", ("body", "inner", "outer")),
        arms=make(Arm, raw.get("arms"), "arms", ("body", "front", "rear")),
        joints=make(Joint, raw.get("joints"), "joints", ("type", "body1", "body2", "at")),
        strut=strut,
        knuckle_points=tuple(raw.get("knuckle_points", ())),
        chassis_points=tuple(raw.get("chassis_points", ())),
        knuckle_pivot=tuple(raw["knuckle_pivot"]) if "knuckle_pivot" in raw else None,
        rack_at=raw.get("rack_at"),
        spring_upper_body=raw.get("spring_upper_body", base.CHASSIS),
    )


def build_generic(spec) -> str:
    return build(spec, layout_from_dict(spec.extra.get("layout"), source=spec.source), template=NAME)
