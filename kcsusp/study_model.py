"""A corner model built once and varied in place: the workhorse of a design study.

A study's worker builds the Pinocchio model of each mode (kinematic, compliant) once from
the hardpoint spec. Each variant then writes its numbers into that model: the template
lays the varied hardpoint table out as bodies, joints and frames at their design
placements (:func:`kcsusp.topologies.build_layout`, no XML is written or read), and the
joint placements, joint axes and frame placements of the existing model are set from it;
bushing and spring rates replace the elements' numbers; the spring's free length and the
design load follow from the file's sizing quantity, as loading the file would. The result
is a fresh :class:`~kcsusp.model.Suspension` on the shared, updated Pinocchio model; its
caches start empty except for what depends on the topology alone.

Models whose elements hold geometry of their own beyond frames (stops, dampers, table
bushings, anti-roll bars) are rebuilt from the template instead (``in_place = False``).
Global ISO frame (x forward, y left, z up), SI inside; parameter values in their
engineering units at the edges (mm, deg, N/mm, N*mm/rad).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import threading

import numpy as np
import pinocchio as pin

from .constraints import AxisAlignment, AxisPerpendicular, BallJoint, DistanceLink, PointOnLine
from .conventions import mirror_rotation, rotation_zyx
from .elements import Bushing, CoilSpring, JointSpring
from .errors import GeometryError, InputError, ModelFileError
from .variants import _file_rotation, _zyx_angles, parameters

#: element and constraint classes whose geometry lives in frame placements only
_FRAME_ONLY_ELEMENTS = (Bushing, CoilSpring, JointSpring)
_FRAME_ONLY_CLOSURES = (BallJoint, PointOnLine, AxisAlignment, AxisPerpendicular, DistanceLink)
GEOMETRIC_KINDS = ("hardpoints", "orientation", "wheel")


def varied_spec(spec, params, values_si):
    """``spec`` with each parameter set to its SI value (hardpoint coordinates [m], ZYX
    bushing angles [rad], wheel radius [m], bushing rates [N/m, N*m/rad], spring rate [N/m])."""
    hp = {k: v.copy() for k, v in spec.hardpoints.items()}
    bushings = dict(spec.bushings)
    angles = {}
    k = {}
    wheel, spring = spec.wheel, spec.spring
    for p, v in zip(params, values_si):
        v = float(v)
        if p.kind == "hardpoints":
            name, i = p.target
            hp[name][i] = v
        elif p.kind == "orientation":
            name, i = p.target
            if name not in angles:
                angles[name] = _zyx_angles(_file_rotation(spec.bushings[name].rotation, spec.side))
            angles[name][i] = v
        elif p.kind == "wheel":
            wheel = dataclasses.replace(wheel, radius=v)
        elif p.kind == "bushings":
            name, what, i = p.target
            bs = bushings[name]
            kk = k.setdefault(name, {"k_trans": bs.k_trans.copy(), "k_rot": bs.k_rot.copy()})
            kk[what][i] = v
        elif p.kind == "spring":
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"spring rate must be finite and positive, got {v * 1e-3:.6g} N/mm")
            spring = dataclasses.replace(spring, rate=v)
        else:
            raise InputError(f"{p.name}: unknown parameter kind {p.kind!r}")
    for name, a in angles.items():
        R = rotation_zyx(a)
        bushings[name] = dataclasses.replace(bushings[name], rotation=mirror_rotation(R) if spec.side == "right" else R)
    for name, kk in k.items():
        for what, rates in kk.items():
            if not (np.all(np.isfinite(rates)) and np.all(rates > 0)):
                raise InputError(f"bushing '{name}': {what} must be finite and positive, got {rates.tolist()} (SI)")
        bushings[name] = dataclasses.replace(bushings[name], k_trans=kk["k_trans"], k_rot=kk["k_rot"])
    return dataclasses.replace(spec, hardpoints=hp, bushings=bushings, wheel=wheel, spring=spring)


class VariantModel:
    """The corner model of one hardpoint spec in the given modes, built once; :meth:`apply`
    returns the Suspension of each mode for a variant (the Pinocchio models are shared and
    updated in place, so a VariantModel serves one variant at a time: hold :attr:`lock`)."""

    def __init__(self, spec, *, modes=("kinematic", "compliant")):
        from .model import suspension_from_urdf
        from .topologies import build_urdf

        self.spec = spec
        self.modes = tuple(modes)
        text = build_urdf(spec)
        # the kinematic model sizes the spring of every mode; it is always built
        self.base = {m: suspension_from_urdf(text, mode=m, source=spec.source)
                     for m in dict.fromkeys(("kinematic",) + self.modes)}
        self.lock = threading.Lock()
        self.in_place = all(self._frame_only(s) for s in self.base.values())
        self._kept = {m: {k: v for k, v in s._support_cache.items() if _topological_key(k)}
                      for m, s in self.base.items()}

    @staticmethod
    def model_parameters(spec) -> list:
        """Every parameter of the corner model of ``spec`` (:func:`kcsusp.variants.parameters`
        of its compliant model: rates, orientations, hardpoints, wheel radius)."""
        from .model import suspension_from_urdf
        from .topologies import build_urdf

        return parameters(suspension_from_urdf(build_urdf(spec), mode="compliant", source=spec.source), spec=spec)

    @staticmethod
    def _frame_only(susp) -> bool:
        return (not susp.is_axle and all(type(e) in _FRAME_ONLY_ELEMENTS for e in susp.elements)
                and all(type(c) in _FRAME_ONLY_CLOSURES for c in susp.closures))

    def apply(self, params, values) -> dict:
        """``{mode: Suspension}`` with ``params`` set to ``values`` [their engineering units]
        and every other parameter at its nominal value. Raises a KcsuspError when the variant
        cannot be built (coincident link points, a closure that cannot close at design, a
        spring that cannot hold the design load)."""
        values_si = [float(v) * p.si_per_unit for p, v in zip(params, values)]
        spec = varied_spec(self.spec, params, values_si)
        if not self.in_place:
            from .model import suspension_from_urdf
            from .topologies import build_urdf

            text = build_urdf(spec)
            return {m: suspension_from_urdf(text, mode=m, source=self.spec.source) for m in self.modes}
        from .topologies import build_layout

        builder = build_layout(spec)
        ext = _extensions(builder)
        kin = self._update("kinematic", builder, ext, spec)
        from .model import _check_closures_at_design, _resolve_springs

        _check_closures_at_design(kin, spec.source)
        free_length, design_load = _resolve_springs(kin, spec.source)
        out = {}
        for m in self.modes:
            s = kin if m == "kinematic" else self._update(m, builder, ext, spec)
            if m != "kinematic":
                _check_closures_at_design(s, spec.source)
            out[m] = _with_springs(s, free_length, design_load)
        return out

    def _update(self, mode, builder, ext, spec):
        """The Suspension of ``mode`` with the placements and numbers of ``builder``."""
        base = self.base[mode]
        model = base.model
        _set_placements(model, builder, ext, spec)
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        elements = []
        bushing_ext = {a["name"]: a for t, a in ext if t == "bushing"}
        rack = base.rack
        if rack is not None:
            from .model import _prismatic_axis

            rack = dataclasses.replace(rack, axis_world=data.oMi[rack.joint].rotation @ _prismatic_axis(model, rack.joint))
        for e in base.elements:
            if isinstance(e, Bushing):
                b = copy.copy(e)
                bs = spec.bushings[e.name]
                b.k_trans, b.k_rot = np.asarray(bs.k_trans, float).copy(), np.asarray(bs.k_rot, float).copy()
                a = bushing_ext[e.name]
                b.kinematic_axes = tuple(np.asarray(a[k], float) for k in ("axis1", "axis2") if a.get(k) is not None)
                elements.append(b)
            elif isinstance(e, JointSpring):
                elements.append(JointSpring(e.name, joint=e.joint, idx_q=e.idx_q, idx_v=e.idx_v,
                                            axis_world=rack.axis_world, rate=e.rate, mount=e.mount))
            elif isinstance(e, CoilSpring):
                rate = spec.spring.rate if spec.spring.rate is not None else e.rate
                elements.append(CoilSpring(e.name, frame1=e.frame1, frame2=e.frame2, joint_a=e.joint_a,
                                           joint_b=e.joint_b, rate=rate, free_length=math.nan, mount=e.mount,
                                           sizing=e.sizing))
            else:  # pragma: no cover - excluded by _frame_only
                raise InputError(f"element '{e.name}' cannot be varied in place")
        closures = []
        lengths = {a["name"]: float(a["length"]) for t, a in ext if t == "distance"}
        for c in base.closures:
            if isinstance(c, DistanceLink):
                c = copy.copy(c)
                c.length = lengths[c.name]
            closures.append(c)
        wheel_ext = {a.get("corner", spec.side): a for t, a in ext if t == "wheel"}
        corners = []
        spring_of = {e.name: e for e in elements if isinstance(e, CoilSpring)}
        from .conventions import contact_point

        for c in base.corners:
            w = wheel_ext.get(c.name, next(iter(wheel_ext.values())))
            radius = float(w["radius"])
            if not radius > 0:
                raise GeometryError(f"wheel radius must be positive, got {radius * 1e3:.6g} mm", source=spec.source)
            axis = np.asarray(w["spin_axis"], float)
            axis = axis / np.linalg.norm(axis)
            oMk = data.oMi[c.wheel.joint]
            pin.updateFramePlacements(model, data)
            cp = contact_point(data.oMf[c.wheel.centre_frame].translation, oMk.rotation @ axis, radius)
            wheel = dataclasses.replace(c.wheel, radius=radius, spin_axis_local=axis,
                                        design_contact_local=oMk.actInv(cp))
            corners.append(dataclasses.replace(c, wheel=wheel, spring=spring_of[c.spring.name]))
        mount_ext = {a["name"]: np.asarray(a["point"], float) for t, a in ext if t == "mount"}
        mounts = tuple(dataclasses.replace(m, point=mount_ext.get(m.name, m.point)) for m in base.mounts)
        return dataclasses.replace(base, elements=tuple(elements), closures=tuple(closures), corners=tuple(corners),
                                   rack=rack, mounts=mounts, urdf="", _support_cache=dict(self._kept[mode]))


def _set_placements(model, builder, ext, spec):
    """Joint placements, joint axes and frame placements of ``model`` set, in place, to the
    design placements the template laid out in ``builder``."""
    world = _world_placements(builder)
    joint_world = [pin.SE3.Identity()]
    for j in range(1, model.njoints):
        name = model.names[j]
        M = world.get(("joint", name))
        if M is None:
            raise ModelFileError(f"joint '{name}' of the model is not in the template's layout", source=spec.source)
        joint_world.append(M)
        model.jointPlacements[j] = joint_world[model.parents[j]].actInv(M)
        axis = _joint_axis(builder, ext, name)
        if axis is not None:
            _set_axis(model, j, axis)
    for fid in range(len(model.frames)):
        fr = model.frames[fid]
        if fr.type not in (pin.FrameType.BODY, pin.FrameType.FIXED_JOINT):
            continue
        M = world.get(("frame", fr.name))
        if M is None:
            continue  # a substitute's cross link: on its joint's frame by construction
        fr.placement = joint_world[fr.parentJoint].actInv(M)
        model.frames[fid] = fr


def _with_springs(susp, free_length, design_load):
    """``susp`` with each corner's spring at its resolved free length [m] and design load [N]."""
    elements = list(susp.elements)
    corners = []
    for c, L0, fz in zip(susp.corners, free_length, design_load):
        new = c.spring.with_free_length(L0)
        elements = [new if e is c.spring else e for e in elements]
        corners.append(dataclasses.replace(c, spring=new, design_load=fz))
    return dataclasses.replace(susp, elements=tuple(elements), corners=tuple(corners))


def _extensions(builder):
    return [(tag, attrs) for tag, attrs in builder.extensions]


def _world_placements(builder) -> dict:
    """Design world placement of each joint (``("joint", name)``: its child body's frame)
    and each frame (``("frame", name)``: a link's BODY frame, a fixed joint's frame)."""
    out = {}
    for name, b in builder.bodies.items():
        out[("frame", name)] = pin.SE3(np.asarray(b.rotation, float), np.asarray(b.position, float))
    for j in builder.joints:
        M = out[("frame", j["child"])]
        out[("joint", j["name"])] = M
        out[("joint", j["name"] + "_2")] = out.get(("joint", j["name"] + "_2"), M)  # a kinematic substitute's second revolute
        out[("frame", j["name"])] = M  # a fixed joint's frame (also a substitute fixed in kinematic mode)
    return out


def _joint_axis(builder, ext, name):
    """The axis [unit, in the joint frame] of joint ``name`` of a model, or None (floating)."""
    for j in builder.joints:
        if j["name"] == name and j["type"] in ("revolute", "prismatic"):
            return np.asarray(j["axis"], float)
    # a bushing's tree joint replaced by its kinematic equivalent (kcsusp.urdf.substitute_*)
    for tag, a in ext:
        if tag == "bushing" and a.get("tree_joint"):
            tj = a["tree_joint"]
            if name == tj and a.get("axis1") is not None:
                return np.asarray(a["axis1"], float)
            if name == tj + "_2" and a.get("axis2") is not None:
                return np.asarray(a["axis2"], float)
    return None


def _set_axis(model, j, axis):
    jm = model.joints[j]
    sn = jm.shortname()
    axis = axis / np.linalg.norm(axis)
    if "Revolute" in sn:
        cls, aligned = pin.JointModelRevoluteUnaligned, "Revolute"
    elif "Prismatic" in sn:
        cls, aligned = pin.JointModelPrismaticUnaligned, "Prismatic"
    else:
        return
    if not sn.endswith("Unaligned"):
        unit = {"X": 0, "Y": 1, "Z": 2}[sn[-1]]
        e = np.zeros(3)
        e[unit] = 1.0
        if np.array_equal(axis, e):
            return
    new = cls(axis)
    new.setIndexes(jm.id, jm.idx_q, jm.idx_v)
    model.joints[j] = new


def _topological_key(key) -> bool:
    """Cache entries of a suspension that depend on its topology only (tangent index sets)."""
    if isinstance(key, bytes) or key == "hardpoint_joints":
        return True
    return isinstance(key, tuple) and bool(key) and all(isinstance(k, (int, np.integer)) for k in key)
