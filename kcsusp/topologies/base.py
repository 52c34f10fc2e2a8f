"""Building blocks shared by the templates: two-point links with their mounts, the
knuckle with its wheel, the rack, the coil spring. Global frame, SI, design placements.
"""

from __future__ import annotations

import numpy as np

from .. import nonlinear_io
from ..conventions import Z, spin_axis_from_angles
from ..errors import GeometryError, ModelFileError
from ..urdf import UrdfBuilder

KNUCKLE = "knuckle"
CHASSIS = "chassis"
RACK = "rack"


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


#: a given first cross axis must be at least this far from the link's own axis [rad]
MIN_CROSS_ANGLE = np.radians(10.0)


def universal_axes(inner: np.ndarray, outer: np.ndarray, first=None, *, where: str = "", source=None):
    """Cross axes of a rigid universal joint at ``inner`` for a link toward ``outer`` [world].

    ``a1`` is fixed in the parent, ``a2 = normalize(e x a1)`` in the link, both
    perpendicular to the link axis ``e``, so the joint locks the link's spin about its own
    axis and passes no torque about the two cross axes. ``a1`` is ``first`` (a direction)
    with its part along ``e`` removed, or by default ``normalize(e x z)`` (``e x x`` for a
    vertical link). A ``first`` within :data:`MIN_CROSS_ANGLE` of ``e`` is refused (``where``
    names the file entry in the message).
    """
    e = unit(outer - inner)
    if first is not None:
        f = unit(np.asarray(first, float))
        c = f - (f @ e) * e
        if np.linalg.norm(c) < np.sin(MIN_CROSS_ANGLE):
            angle = np.degrees(np.arccos(min(1.0, abs(float(f @ e)))))
            raise GeometryError(f"{where}: the cross axis is {angle:.3g} deg from the link's own axis; a "
                                f"universal joint's axes run across the link (at least "
                                f"{np.degrees(MIN_CROSS_ANGLE):g} deg from it)", source=source)
    else:
        c = np.cross(e, Z)
        if np.linalg.norm(c) < 1e-6:  # vertical link
            c = np.cross(e, np.array([1.0, 0.0, 0.0]))
    a1 = unit(c)
    a2 = unit(np.cross(e, a1))
    return a1, a2


def check_known_hardpoints(spec, required, errors_module):
    hp = spec.hardpoints
    unknown = [n for n in hp if n not in required]
    for name in required:
        if name not in hp:
            raise errors_module.MissingHardpoint(name, hp, template=spec.template, source=spec.source,
                                                 unknown=unknown)
    for name in hp:
        if name not in required:
            raise errors_module.UnknownHardpoint(name, required, template=spec.template, source=spec.source)


def add_knuckle(b: UrdfBuilder, spec, *, pivot=None):
    """The knuckle (wheel carrier), its frame at the wheel centre: on a floating joint (held
    by links and arms), or, with ``pivot = (front, rear)``, itself an arm pivoting on the
    chassis (a trailing or semi-trailing arm: revolute axis in kinematic mode, bushings at
    both pivots in compliant mode)."""
    wc = spec.hardpoints["wheel_centre"]
    if pivot is None:
        b.add_body(KNUCKLE, parent=CHASSIS, joint="knuckle_free", joint_type="floating", position=wc)
    else:
        add_arm(b, spec, KNUCKLE, pivot[0], pivot[1], None)
    b.add_frame("wheel_centre", body=KNUCKLE, position=wc)
    b.extension("hardpoint", name="wheel_centre", frame="wheel_centre")
    # the spin axis in the knuckle's body frame (rotated when the knuckle hangs on a bushing)
    axis = b.rotation_of(KNUCKLE).T @ spin_axis_from_angles(spec.wheel.toe, spec.wheel.camber, spec.s)
    b.extension("wheel", name="wheel", body=KNUCKLE, centre_frame="wheel_centre",
                radius=spec.wheel.radius, spin_axis=axis, tyre_rate=spec.wheel.tyre_rate)


def add_rack(b: UrdfBuilder, spec, at_hardpoint: str):
    """The steering rack: a body on a prismatic joint along ``[rack].axis`` (default global
    y) at ``at_hardpoint``. Rack travel [m] is the rack's displacement along that axis
    (to the left for +travel)."""
    p = spec.hardpoints[at_hardpoint]
    lim = spec.rack.travel_limit
    b.add_body(RACK, parent=CHASSIS, joint="rack_travel", joint_type="prismatic", position=p,
               axis_world=np.array(spec.rack.axis), limit=(-lim, lim))
    b.extension("rack", name="rack", joint="rack_travel", body=RACK, travel_limit=lim,
                stiffness=spec.rack.stiffness)
    b.extension("mount", name="rack", body=RACK, point=p)


def bushing_attrs(bs):
    return dict(k_trans=bs.k_trans, k_rot=bs.k_rot, **nonlinear_io.bushing_attrs(bs.tables))


def add_two_point_link(b: UrdfBuilder, spec, link: str, inner: str, outer: str, *,
                       parent: str = CHASSIS, to: str = KNUCKLE):
    """A two-point link from ``inner`` (on ``parent``) to ``outer`` (on ``to``).

    Each end is a bushing when the spec names one at that hardpoint, else rigid: a
    universal joint at the inner end (it locks the link's spin), a ball joint at the
    outer end. A bushing at the inner end is the link's tree joint (floating, so that the
    joint coordinate is the bushing deflection); at the outer end it is a loop element.
    In kinematic mode every bushing becomes the rigid joint of its end.
    """
    hp = spec.hardpoints
    p_in, p_out = hp[inner], hp[outer]
    given = spec.extra.get("universal_joints", {})
    a1, a2 = universal_axes(p_in, p_out, given.get(inner), where=f"[universal_joints].{inner} (link '{link}')",
                            source=spec.source)
    if inner in given:
        b.universal_set.add(inner)
    b_in = spec.bushings.get(inner)
    on_parent = f"{inner}@{parent}"
    if b_in is not None:
        rot = b_in.rotation
        joint = f"{inner}_bushing"
        b.add_body(link, parent=parent, joint=joint, joint_type="floating", position=p_in, rotation=rot)
        b.add_frame(on_parent, body=parent, position=p_in, rotation=rot)
        b.add_frame(inner, body=link, position=p_in, rotation=rot)
        b.extension("bushing", name=inner, frame_i=on_parent, frame_j=inner, tree_joint=joint,
                    kinematic="universal", axis1=rot.T @ a1, axis2=rot.T @ a2, **bushing_attrs(b_in))
    else:
        b.add_body(link, parent=parent, joint=f"{inner}_universal", joint_type="revolute",
                   position=p_in, axis_world=a1)
        # the universal joint's second axis through a massless cross: rewrite the joint above
        _split_universal(b, link, f"{inner}_universal", a1, a2)
        b.add_frame(on_parent, body=parent, position=p_in)
        b.add_frame(inner, body=link, position=p_in)
    if parent == CHASSIS:
        b.extension("mount", name=inner, body=link, point=p_in)
    b.extension("hardpoint", name=inner, frame=inner)
    _add_outer_end(b, spec, link, outer, to)


def _split_universal(b: UrdfBuilder, link: str, joint: str, a1, a2):
    """Turn the revolute ``joint`` (parent -> ``link``, axis ``a1``) into a universal joint:
    parent -revolute a1-> ``<link>_cross`` -revolute a2-> ``link``."""
    j = next(j for j in b.joints if j["name"] == joint)
    cross = f"{link}_cross"
    body = b.bodies.pop(link)
    b.bodies[cross] = body
    j["child"] = cross
    b.bodies[link] = body
    b.joints.append(dict(name=f"{joint}_2", type="revolute", parent=cross, child=link,
                         xyz=np.zeros(3), rpy=np.zeros(3), axis=body.rotation.T @ a2, limit=None))


def add_point(b: UrdfBuilder, name: str, body: str, spec):
    """An extra hardpoint frame (damper mount, spring seat, ...) on ``body``."""
    b.add_frame(name, body=body, position=spec.hardpoints[name])
    b.extension("hardpoint", name=name, frame=name)


def frame_with_z(e: np.ndarray) -> np.ndarray:
    """A rotation whose z axis is ``e`` (x horizontal where possible)."""
    z = unit(e)
    x = np.cross(np.array([0.0, 1.0, 0.0]), z)
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(np.array([1.0, 0.0, 0.0]), z)
    x = unit(x)
    return np.column_stack([x, np.cross(z, x), z])


def add_arm(b: UrdfBuilder, spec, body: str, front: str, rear: str, outer: str | None, *,
            parent: str = CHASSIS, to: str = KNUCKLE):
    """An A-arm (or platform) pivoting on ``front`` and ``rear`` of ``parent``, with a ball
    joint (or bushing) at ``outer`` on ``to``.

    Compliant mode with bushings at both pivots: the arm hangs on a floating joint at the
    front bushing (its coordinate is that bushing's deflection) and the rear bushing is a
    loop element. Kinematic mode, or no bushings: a revolute joint about front -> rear.
    """
    hp = spec.hardpoints
    pf, pr = hp[front], hp[rear]
    e = unit(pr - pf)
    bf, br = spec.bushings.get(front), spec.bushings.get(rear)
    if (bf is None) != (br is None):
        raise ModelFileError(f"arm '{body}': give bushings at both pivots ('{front}' and '{rear}') or at "
                             "neither (one bushing alone leaves the pivot axis undefined)", source=spec.source)
    on_f, on_r = f"{front}@{parent}", f"{rear}@{parent}"
    if bf is not None:
        rot = bf.rotation
        joint = f"{front}_bushing"
        b.add_body(body, parent=parent, joint=joint, joint_type="floating", position=pf, rotation=rot)
        b.add_frame(on_f, body=parent, position=pf, rotation=rot)
        b.add_frame(front, body=body, position=pf, rotation=rot)
        b.extension("bushing", name=front, frame_i=on_f, frame_j=front, tree_joint=joint,
                    kinematic="revolute", axis1=rot.T @ e, **bushing_attrs(bf))
        rr = br.rotation
        b.add_frame(on_r, body=parent, position=pr, rotation=rr)
        b.add_frame(rear, body=body, position=pr, rotation=rr)
        b.extension("bushing", name=rear, frame_i=on_r, frame_j=rear, kinematic="none", **bushing_attrs(br))
    else:
        b.add_body(body, parent=parent, joint=f"{body}_pivot", joint_type="revolute", position=pf, axis_world=e)
        b.add_frame(on_f, body=parent, position=pf)
        b.add_frame(front, body=body, position=pf)
        b.add_frame(on_r, body=parent, position=pr)
        b.add_frame(rear, body=body, position=pr)
    if parent == CHASSIS:
        b.extension("mount", name=front, body=body, point=pf)
    b.extension("hardpoint", name=front, frame=front)
    b.extension("hardpoint", name=rear, frame=rear)
    if outer is not None:
        _add_outer_end(b, spec, body, outer, to)


def _add_outer_end(b: UrdfBuilder, spec, body: str, outer: str, to: str):
    p_out = spec.hardpoints[outer]
    on_body = f"{outer}@{body}"
    b_out = spec.bushings.get(outer)
    if b_out is not None:
        rot = b_out.rotation
        b.add_frame(on_body, body=body, position=p_out, rotation=rot)
        b.add_frame(outer, body=to, position=p_out, rotation=rot)
        b.extension("bushing", name=outer, frame_i=on_body, frame_j=outer, kinematic="ball",
                    **bushing_attrs(b_out))
    else:
        b.add_frame(on_body, body=body, position=p_out)
        b.add_frame(outer, body=to, position=p_out)
        b.extension("ball", name=outer, frame1=on_body, frame2=outer)
    b.extension("hardpoint", name=outer, frame=outer)


TOP_MOUNT = "top_mount"


def add_strut(b: UrdfBuilder, spec, top: str, lower: str):
    """MacPherson strut: the strut axis ``lower -> top`` is fixed in the knuckle and slides and
    turns through the top mount at ``top`` (a point-on-line joint). With a bushing at ``top``
    (compliant mode) the top mount is a body on that bushing; kinematic mode fixes it."""
    hp = spec.hardpoints
    pt, pl = hp[top], hp[lower]
    b.add_frame(lower, body=KNUCKLE, position=pl, rotation=frame_with_z(pt - pl))
    bt = spec.bushings.get(top)
    if bt is not None:
        rot = bt.rotation
        joint = f"{top}_bushing"
        b.add_body(TOP_MOUNT, parent=CHASSIS, joint=joint, joint_type="floating", position=pt, rotation=rot)
        b.add_frame(f"{top}@{CHASSIS}", body=CHASSIS, position=pt, rotation=rot)
        b.add_frame(top, body=TOP_MOUNT, position=pt, rotation=rot)
        b.extension("bushing", name=top, frame_i=f"{top}@{CHASSIS}", frame_j=top, tree_joint=joint,
                    kinematic="fixed", **bushing_attrs(bt))
        b.extension("mount", name=top, body=TOP_MOUNT, point=pt)
    else:
        b.add_frame(top, body=CHASSIS, position=pt)
    b.extension("point_on_line", name=top, point_frame=top, line_frame=lower)
    b.extension("hardpoint", name=top, frame=top)
    b.extension("hardpoint", name=lower, frame=lower)


def add_spring(b: UrdfBuilder, spec, *, upper_body: str = CHASSIS):
    hp = spec.hardpoints
    sp = spec.spring
    if sp.body not in b.bodies or sp.body in (CHASSIS,):
        movable = [n for n in b.bodies if "@" not in n and n in _movable_bodies(b)]
        raise ModelFileError(
            f"[spring].body = '{sp.body}' is not a moving body of this suspension "
            f"(bodies: {', '.join(movable)})", source=spec.source)
    if upper_body not in b.bodies:
        upper_body = CHASSIS
    b.add_frame("spring_upper", body=upper_body, position=hp["spring_upper"])
    b.add_frame("spring_lower", body=sp.body, position=hp["spring_lower"])
    b.extension("spring", name="spring", frame1="spring_upper", frame2="spring_lower", rate=sp.rate,
                design_load=sp.design_load, free_length=sp.free_length, preload=sp.preload,
                seat_offset=sp.seat_offset or None, mount="spring_upper", **nonlinear_io.spring_attrs(spec.extra.get("spring_curve")))
    b.extension("hardpoint", name="spring_upper", frame="spring_upper")
    b.extension("hardpoint", name="spring_lower", frame="spring_lower")


def _movable_bodies(b: UrdfBuilder):
    fixed_children = {j["child"] for j in b.joints if j["type"] == "fixed"}
    return [n for n in b.bodies if n != CHASSIS and n not in fixed_children and not n.endswith("_cross")]
