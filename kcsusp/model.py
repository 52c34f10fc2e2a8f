"""The suspension model: a frozen :class:`Suspension` built from a URDF with the kcsusp
extension, and the per-configuration :class:`Kinematics` snapshot algorithms use.

Global frame (ISO: x forward, y left, z up), SI units. The Pinocchio tree has the chassis
as root (the universe) and one body per link, arm, rack and knuckle; the design pose is
``q = neutral`` (every body frame sits at its design placement). ``mode="compliant"``
keeps bushings as 6-DoF spring joints and elements; ``mode="kinematic"`` replaces each by
its rigid kinematic equivalent (a universal joint at a link's tree mount, a ball joint in
a loop).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .constraints import AxisAlignment, AxisPerpendicular, BallJoint, DistanceLink, JointDriver, PointOnLine
from . import nonlinear_io
from .conventions import SIDES, contact_point
from .elements import Bushing, CoilSpring, JointSpring
from .errors import GeometryError, ModelFileError
from .kinematics import order_matrix
from .loads import WheelLoad, generalized_force
from .urdf import (attr_float, attr_str, attr_vec, build_pinocchio_model, extension_elements, local_tag,
                   parse_urdf, substitute_fixed, substitute_revolute, substitute_universal)

MODES = ("compliant", "kinematic")
#: what a bushing becomes in kinematic mode: at a tree joint, and in a loop
TREE_SUBSTITUTES = ("universal", "revolute", "fixed")
LOOP_SUBSTITUTES = ("ball", "none")


@dataclass(frozen=True)
class Wheel:
    """A corner's wheel: its knuckle joint and centre frame, ``radius`` [m] (``radius_mm``),
    spin axis (unit, outboard, knuckle frame), design contact point (knuckle frame, [m]) and
    optional vertical tyre rate [N/m]."""

    joint: int  # knuckle joint id
    centre_frame: int
    radius: float  # [m]
    spin_axis_local: np.ndarray  # unit, outboard, in the knuckle body frame
    design_contact_local: np.ndarray  # design contact point in the knuckle body frame [m]
    tyre_rate: float | None = None  # [N/m] vertical tyre rate (None: rigid wheel)

    @property
    def radius_mm(self) -> float:
        """Loaded wheel radius [mm] (``radius`` is the same in m)."""
        return self.radius * 1e3


@dataclass(frozen=True)
class Rack:
    """The steering rack: its prismatic joint, axis (unit, global), ``travel_limit`` [m]
    each way (``travel_limit_mm``) and optional steering stiffness [N/m]."""

    joint: int
    idx_q: int
    idx_v: int
    axis_world: np.ndarray
    travel_limit: float  # [m] each way
    stiffness: float | None  # [N/m]; None: rigidly driven

    @property
    def travel_limit_mm(self) -> float:
        """Rack travel limit [mm] each way (``travel_limit`` is the same in m)."""
        return self.travel_limit * 1e3


@dataclass(frozen=True, eq=False)
class Corner:
    """One wheel of the model: its name (``left``/``right``), side sign, wheel and spring."""

    name: str
    side: str
    wheel: Wheel
    spring: CoilSpring
    #: vertical contact-point load [N] that holds the design pose of the kinematic model:
    #: the file's ``design_load``, or the load that a ``free_length`` / ``preload`` spring implies
    design_load: float = float("nan")

    @property
    def s(self) -> int:
        """Side sign: +1 left, -1 right."""
        return SIDES[self.side]


@dataclass(frozen=True)
class Mount:
    """A chassis attachment: the subtree hanging on ``joint`` and the mount point [m]."""

    name: str
    joint: int
    point: np.ndarray

    @property
    def point_mm(self) -> np.ndarray:
        """Mount point [mm], global (``point`` is the same in m)."""
        return self.point * 1e3



class _SnapshotData:
    """The Data that snapshots are computed in, with its lock. Copied or pickled (a result
    sent to another process, ``copy.deepcopy`` of a report), it starts afresh: a new lock,
    and a Data made on first use."""

    __slots__ = ("lock", "data")

    def __init__(self):
        import threading

        self.lock = threading.Lock()
        self.data = None

    def __getstate__(self):
        return {"fresh": True}  # not None: copy and pickle then call __setstate__

    def __setstate__(self, state):
        self.__init__()


@dataclass(frozen=True, eq=False)
class Suspension:
    """One suspension corner, immutable. Algorithms take ``(suspension, state, ...)``."""

    name: str
    template: str
    side: str
    mode: str
    model: pin.Model
    frames: dict  # frame name -> frame id
    hardpoints: dict  # hardpoint name -> frame id of its reporting frame
    elements: tuple
    closures: tuple
    corners: tuple  # of Corner: one for a corner model, left and right for an axle
    rack: Rack | None  # None: no steering rack (e.g. a trailing arm)
    mounts: tuple
    subtree_of: np.ndarray  # joint id -> id of the chassis-attached joint whose subtree holds it
    order: np.ndarray
    coordinate_scale: np.ndarray  # 1 for translational tangent coordinates, L_REF for rotational [m]
    body_names: dict  # joint id -> body name
    source: str | None = None
    urdf: str = field(default="", repr=False)
    #: model-level warnings, one line each (kcsusp.model_checks), filled at load
    warnings: list = field(default_factory=list, repr=False, compare=False)
    _support_cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def s(self) -> int:
        """Side sign of a single-corner model: +1 left, -1 right."""
        return self._single().s

    @property
    def is_axle(self) -> bool:
        """True for a model of more than one corner (an axle)."""
        return len(self.corners) > 1

    def _single(self) -> Corner:
        if len(self.corners) != 1:
            raise ModelFileError(f"model '{self.name}' has {len(self.corners)} corners "
                                 f"({', '.join(c.name for c in self.corners)}): use suspension.corner(name)")
        return self.corners[0]

    @property
    def wheel(self) -> Wheel:
        """The wheel of a single-corner model."""
        return self._single().wheel

    @property
    def spring(self) -> CoilSpring:
        """The spring of a single-corner model."""
        return self._single().spring

    def corner(self, name: str) -> Corner:
        """The corner called ``name`` (``left``/``right``)."""
        for c in self.corners:
            if c.name == name:
                return c
        raise ModelFileError(f"model '{self.name}' has no corner '{name}' "
                             f"(corners: {', '.join(c.name for c in self.corners)})")

    @property
    def nv(self) -> int:
        """Number of tangent coordinates of the Pinocchio model."""
        return self.model.nv

    def neutral(self) -> np.ndarray:
        """The design configuration ``q`` (Pinocchio's neutral: every joint at its origin)."""
        return pin.neutral(self.model)

    def kinematics(self, q, data=None) -> "Kinematics":
        """Forward kinematics and Jacobians of ``q``. With ``data`` (the solver's scratch
        Data): computed in it, and its placements are views of it, valid until the Data is
        used for another configuration. Without: a snapshot that owns copies of everything
        it holds (computed in a Data kept for snapshots: a Pinocchio Data of a corner is
        about 1.4 MB, too much to keep one per result)."""
        if data is not None:
            return Kinematics(self, q, data)
        snap = self._support_cache.get("__snapshot__")
        if snap is None:
            snap = self._support_cache.setdefault("__snapshot__", _SnapshotData())
        with snap.lock:
            if snap.data is None:
                snap.data = self.model.createData()
            kin = Kinematics(self, q, snap.data)
            kin._detach()
        return kin

    def scratch_data(self):
        """A Pinocchio Data reused by the solver (creating one costs ~0.1 ms). Not for
        concurrent solves on one Suspension in threads; Dask workers get their own copy."""
        data = self._support_cache.get("__data__")
        if data is None:
            data = self._support_cache["__data__"] = self.model.createData()
        return data

    def frame_locals(self):
        """(parent joint [nframes], rotation [nframes, 3, 3], translation [nframes, 3]) of
        every frame's placement on its parent joint (cached)."""
        out = self._support_cache.get("__frame_locals__")
        if out is None:
            frames = self.model.frames
            parent = np.array([f.parentJoint for f in frames], dtype=np.intp)
            M = np.array([f.placement.homogeneous for f in frames])
            out = self._support_cache["__frame_locals__"] = (parent, M[:, :3, :3].copy(), M[:, :3, 3].copy())
        return out

    def fk_tables(self):
        """The joint tables of the compiled forward kinematics (``_kernels.joint_placements``):
        parents, kind codes, first configuration index, unit axes and joint placements; None
        when a joint is of a kind it does not know (cached)."""
        out = self._support_cache.get("__fk__")
        if out is None:
            model = self.model
            nj = model.njoints
            kinds = np.zeros(nj, dtype=np.int64)
            axes = np.zeros((nj, 3))
            out = False
            for i in range(1, nj):
                j = model.joints[i]
                kinds[i] = FK_JOINT_KINDS.get(j.shortname(), -1)
                if kinds[i] < 0:
                    break
                if kinds[i] in (8, 9):
                    axes[i] = np.asarray(j.extract().axis, float)
            else:
                M = np.array([m.homogeneous for m in model.jointPlacements])
                out = (np.array(model.parents, dtype=np.int64), kinds,
                       np.array([max(j.idx_q, 0) for j in model.joints], dtype=np.int64), axes,
                       np.ascontiguousarray(M[:, :3, :3]), np.ascontiguousarray(M[:, :3, 3]))
            self._support_cache["__fk__"] = out
        return out or None

    def support_mask(self) -> np.ndarray:
        """[njoints, 1, nv]: 1 where a tangent coordinate belongs to a joint's ancestors
        (itself included), 0 elsewhere; row 0 (the chassis) is zero (cached)."""
        mask = self._support_cache.get("__support_mask__")
        if mask is None:
            model = self.model
            mask = np.zeros((model.njoints, 1, model.nv))
            for j in range(1, model.njoints):
                for a in model.supports[j]:
                    if a != 0:
                        mask[j, 0, model.idx_vs[a]:model.idx_vs[a] + model.nvs[a]] = 1.0
            self._support_cache["__support_mask__"] = mask
        return mask

    def support_flat(self, idx) -> np.ndarray:
        """Flat indices of the ``idx`` x ``idx`` block of an ``nv`` x ``nv`` matrix (cached)."""
        key = idx.tobytes()
        out = self._support_cache.get(key)
        if out is None:
            out = self._support_cache[key] = (idx[:, None] * self.model.nv + idx[None, :]).ravel()
        return out

    def support(self, joints):
        """Sorted tangent indices of every ancestor joint of ``joints`` and the order matrix
        restricted to them (cached)."""
        key = tuple(sorted(set(joints)))
        cache = self._support_cache
        if key not in cache:
            idx = []
            for j in key:
                if j == 0:
                    continue
                for a in self.model.supports[j]:
                    if a == 0:
                        continue
                    i, n = self.model.idx_vs[a], self.model.nvs[a]
                    idx.extend(range(i, i + n))
            idx = np.array(sorted(set(idx)), dtype=int)
            cache[key] = (idx, self.order[np.ix_(idx, idx)])
        return cache[key]

    def support_plan(self, joints):
        """:meth:`support` of ``joints`` (any order, repeats allowed) and the flat indices of
        its block (:meth:`support_flat`), cached under ``joints`` as given: what a restricted
        view needs, in one dictionary look-up."""
        cache = self._support_cache
        key = ("support_plan", joints)
        out = cache.get(key)
        if out is None:
            idx, O = self.support(joints)
            out = cache[key] = (idx, O, self.support_flat(idx))
        return out

    def frame_id(self, name: str) -> int:
        """The Pinocchio frame id of the frame called ``name``."""
        try:
            return self.frames[name]
        except KeyError:
            raise ModelFileError(f"no frame '{name}' in model '{self.name}' "
                                 f"(frames: {', '.join(sorted(self.frames))})") from None

    @property
    def bushings(self) -> tuple:
        """The model's bushing elements (none in kinematic mode)."""
        return tuple(e for e in self.elements if isinstance(e, Bushing))

    def describe(self) -> str:
        """One line: name, template, side, mode, coordinates, closure rows, bushings, design load [N]."""
        where = f"{self.side} side" if not self.is_axle else f"axle ({', '.join(c.name for c in self.corners)})"
        loads = ", ".join(f"{c.design_load:.1f} N" for c in self.corners)
        return (f"{self.name}: {self.template}, {where}, {self.mode} mode, "
                f"{self.model.nv} coordinates, {sum(c.size for c in self.closures)} closure rows, "
                f"{len(self.bushings)} bushings, design load {loads}")


class Kinematics:
    """Forward kinematics and WORLD joint Jacobians of one configuration."""

    __slots__ = ("q", "data", "oMf", "oMi", "O", "nv", "_J", "_zero", "_susp", "_slices", "_views", "_placements")

    def __init__(self, susp: Suspension, q, data=None):
        model = susp.model
        data = data if data is not None else model.createData()
        self.q = q
        self.data = data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        self.oMf = data.oMf
        self.oMi = data.oMi
        self.O = susp.order
        self.nv = model.nv
        # [njoints, 6, nv] WORLD joint Jacobians: data.J's columns of each joint's ancestors
        # (what pin.getJointJacobian(..., WORLD) copies out one joint at a time); row 0, the
        # chassis, is zero. A copy: the snapshot does not change when ``data`` is reused.
        self._J = np.ascontiguousarray(data.J).reshape(1, 6, model.nv) * susp.support_mask()
        self._zero = np.zeros((3, model.nv))
        self._susp = susp
        self._slices = {}
        self._views = {}
        self._placements = None

    def _detach(self):
        """Own copies of the placements instead of views of the Data (which is let go): one
        C++ copy of each placement vector (the same numbers as copying each SE3, without a
        Python loop over the frames)."""
        self.oMf = pin.StdVec_SE3(self.oMf)
        self.oMi = pin.StdVec_SE3(self.oMi)
        self.data = None

    def placements(self):
        """World placements of every joint as stacked arrays ``(R [njoints, 3, 3], t
        [njoints, 3])``: copies, read from the Data at the first call (make that call before
        the Data is reused for another configuration, as ``oMf`` / ``oMi`` are its views)."""
        if self._placements is None:
            from .batched import kernels

            K = kernels()
            fk = self._susp.fk_tables() if K is not None else None
            if fk is not None:  # the same composition as pinocchio's, compiled (equal to round-off)
                self._placements = K.joint_placements(np.ascontiguousarray(self.q, dtype=float), *fk)
            else:
                M = np.array([m.homogeneous for m in self.oMi])
                self._placements = (M[:, :3, :3], M[:, :3, 3])
        return self._placements

    def frame_points(self, frames) -> np.ndarray:
        """[k, 3] world positions of the frames ``frames`` (an index array), from the joint
        placements and each frame's fixed placement on its joint (equal to ``oMf[f].translation``
        to round-off)."""
        R, t = self.placements()
        parent, _, local_t = self._susp.frame_locals()
        j = parent[frames]
        return t[j] + (R[j] @ local_t[frames][:, :, None])[:, :, 0]

    def frame_rotations(self, frames) -> np.ndarray:
        """[k, 3, 3] world rotations of the frames ``frames`` (as :meth:`frame_points`)."""
        R, _ = self.placements()
        parent, local_R, _ = self._susp.frame_locals()
        return R[parent[frames]] @ local_R[frames]

    def restricted(self, joints) -> "RestrictedKinematics":
        """A view on the tangent coordinates that move ``joints`` (their ancestors) only."""
        view = self._views.get(joints)
        if view is None:
            idx, O, flat = self._susp.support_plan(joints)
            view = self._views[joints] = RestrictedKinematics(self, idx, O, flat)
        return view

    def body(self, joint: int):
        """World twist columns ``(U, W)`` [3, nv] of the body on ``joint`` (0: chassis)."""
        if joint == 0:
            return self._zero, self._zero
        J = self._J[joint]
        return J[:3], J[3:]


class RestrictedKinematics:
    """:class:`Kinematics` seen through a subset ``idx`` of the tangent coordinates: an
    element touching a few bodies computes its gradient and Hessian on those columns only
    (the others are zero), which the assembler scatters back."""

    __slots__ = ("q", "oMf", "oMi", "O", "nv", "idx", "flat", "_full", "_cache")

    def __init__(self, full: Kinematics, idx, O, flat=None):
        self._full = full
        self.q = full.q
        self.oMf = full.oMf
        self.oMi = full.oMi
        self.idx = idx
        self.O = O
        self.nv = len(idx)
        #: flat indices of the (idx, idx) block in a full [nv, nv] matrix, for scattering
        self.flat = full._susp.support_flat(idx) if flat is None else flat
        self._cache = {}

    def body(self, joint: int):
        out = self._cache.get(joint)
        if out is None:
            if joint == 0:
                z = np.zeros((3, self.nv))
                out = (z, z)
            else:
                J = self._full._J[joint][:, self.idx]
                out = (J[:3], J[3:])
            self._cache[joint] = out
        return out


#: pinocchio joint kinds the compiled forward kinematics composes (``_kernels.joint_placements``)
FK_JOINT_KINDS = {"JointModelFreeFlyer": 1, "JointModelRX": 2, "JointModelRY": 3, "JointModelRZ": 4,
                  "JointModelPX": 5, "JointModelPY": 6, "JointModelPZ": 7, "JointModelRevoluteUnaligned": 8,
                  "JointModelPrismaticUnaligned": 9, "JointModelSpherical": 10}

L_REF = 0.3  # [m] length that makes rotational residuals comparable to forces


def load_model(path, *, mode: str = "compliant", side: str | None = None) -> Suspension:
    """Load a model file: a hardpoint table (``.toml``) or a kcsusp URDF (``.urdf``)."""
    path = Path(path)
    if path.suffix.lower() == ".toml":
        from .spec import load_spec
        from .topologies import build_urdf

        spec = load_spec(path, side=side)
        return suspension_from_urdf(build_urdf(spec), mode=mode, source=str(path))
    if side is not None:
        raise ModelFileError("--side applies to hardpoint files; a URDF is already one side",
                             source=str(path))
    from .files import read_xml_text

    return suspension_from_urdf(read_xml_text(path), mode=mode, source=str(path))


def suspension_from_urdf(text: str, *, mode: str = "compliant", source: str | None = None) -> Suspension:
    """Build a :class:`Suspension` from URDF text with the kcsusp extension."""
    if mode not in MODES:
        raise ModelFileError(f"mode must be one of {MODES}, got {mode!r}", source=source)
    root = parse_urdf(text, source=source)
    kin_susp = _build(root, "kinematic", source, text)
    _check_mobility(kin_susp, source)
    free_length, design_load = _resolve_springs(kin_susp, source)
    if mode == "kinematic":
        susp = kin_susp
    else:
        susp = _build(parse_urdf(text, source=source), "compliant", source, text)
    corners, elements = [], list(susp.elements)
    for corner, L0, fz in zip(susp.corners, free_length, design_load):
        sp = corner.spring
        resolved = sp.with_free_length(L0)
        elements = [resolved if e is sp else e for e in elements]
        corners.append(Corner(corner.name, corner.side, corner.wheel, resolved, fz))
    from .model_checks import model_warnings

    return _replace(susp, elements=tuple(elements), corners=tuple(corners),
                    warnings=model_warnings(kin_susp, seat_offsets=_seat_offsets(root, source)))


def _seat_offsets(root, source) -> dict:
    """Spring name -> its declared ``seat_offset`` [m] (0 when the element gives none): the
    seat's intended distance from its body's points, which the seat check allows."""
    out = {}
    for el in extension_elements(root, "spring"):
        name = el.get("name")
        x = attr_float(el, "seat_offset", source=source, default=0.0)
        if not 0.0 <= x <= 1.0:
            raise ModelFileError(f"spring '{name}': seat_offset must be 0 to 1 m (the seat's distance from its body), "
                                 f"got {x!r}", source=source)
        out[name] = x
    return out


def _replace(susp, **changes):
    import dataclasses

    return dataclasses.replace(susp, **changes)


def _one(root, tag, source):
    els = extension_elements(root, tag)
    if len(els) != 1:
        raise ModelFileError(f"the URDF must have exactly one <kcsusp:{tag}> element, it has {len(els)}",
                             source=source)
    return els[0]


def _build(root, mode: str, source, text: str) -> Suspension:
    import xml.etree.ElementTree as ET

    model_el = _one(root, "model", source)
    for el in [model_el] + extension_elements(root, "wheel"):
        for key in ("side", "corner"):
            if el.get(key) is not None and el.get(key) not in SIDES:
                raise ModelFileError(f"<kcsusp:{local_tag(el)}>: {key} must be left or right, got "
                                     f"{el.get(key)!r}", source=source)
    bushing_els = extension_elements(root, "bushing")
    for b in bushing_els:
        kind = b.get("kinematic")
        allowed = TREE_SUBSTITUTES if b.get("tree_joint") else LOOP_SUBSTITUTES
        if kind not in allowed:
            raise ModelFileError(f"bushing '{b.get('name')}': kinematic equivalent {kind!r} is not one of "
                                 f"{', '.join(allowed)} for a {'tree' if b.get('tree_joint') else 'loop'} "
                                 "bushing", source=source)
        if mode == "kinematic" and b.get("tree_joint"):
            joint = b.get("tree_joint")
            if kind == "universal":
                substitute_universal(root, joint, attr_vec(b, "axis1", source=source),
                                     attr_vec(b, "axis2", source=source), source=source)
            elif kind == "revolute":
                substitute_revolute(root, joint, attr_vec(b, "axis1", source=source), source=source)
            else:
                substitute_fixed(root, joint, source=source)
    model = build_pinocchio_model(ET.tostring(root, encoding="unicode"), source=source)
    frames = {}
    for fid, fr in enumerate(model.frames):
        if fr.type == pin.FrameType.BODY:
            frames.setdefault(fr.name, fid)

    def frame(name, owner):
        if name not in frames:
            raise ModelFileError(f"{owner}: frame '{name}' is not a link of the tree", source=source)
        return frames[name]

    def joint_of(fid):
        return model.frames[fid].parentJoint

    elements, closures = [], []
    for b in bushing_els:
        name = attr_str(b, "name", source=source)
        fi, fj = frame(attr_str(b, "frame_i"), f"bushing '{name}'"), frame(attr_str(b, "frame_j"), f"bushing '{name}'")
        kt, kr = attr_vec(b, "k_trans", source=source), attr_vec(b, "k_rot", source=source)
        for what, k in (("k_trans", kt), ("k_rot", kr)):
            if not (np.all(np.isfinite(k)) and np.all(k > 0)):
                raise ModelFileError(f"bushing '{name}': {what} must be finite and positive, got {k.tolist()}",
                                     source=source)
        if mode == "kinematic":
            if not b.get("tree_joint") and b.get("kinematic") == "ball":
                closures.append(BallJoint(name, frame1=fi, frame2=fj, joint_a=joint_of(fi), joint_b=joint_of(fj)))
            continue
        ja = joint_of(fi)
        bushing = nonlinear_io.make_bushing(b, source, name=name, frame_i=fi, frame_j=fj, joint_a=ja,
                                            joint_b=joint_of(fj), k_trans=kt, k_rot=kr,
                                            mount=name if ja == 0 else None)
        # its rigid kinematic equivalent (axes in frame I), for the assembly-branch check
        bushing.kinematic = b.get("kinematic")
        bushing.kinematic_axes = tuple(attr_vec(b, k, source=source) for k in ("axis1", "axis2")
                                       if b.get(k) is not None)
        elements.append(bushing)
    # loop-closing rows between two frames: (tag, class, attribute names of the two frames)
    for tag, cls, (k1, k2) in (("ball", BallJoint, ("frame1", "frame2")),
                               ("point_on_line", PointOnLine, ("point_frame", "line_frame")),
                               ("axis_alignment", AxisAlignment, ("frame1", "frame2")),
                               ("axis_perpendicular", AxisPerpendicular, ("frame1", "frame2")),
                               ("distance", DistanceLink, ("frame1", "frame2"))):
        for el in extension_elements(root, tag):
            name = attr_str(el, "name", source=source)
            f1 = frame(attr_str(el, k1, source=source), f"{tag} '{name}'")
            f2 = frame(attr_str(el, k2, source=source), f"{tag} '{name}'")
            ja, jb = joint_of(f1), joint_of(f2)
            extra = {"length": attr_float(el, "length", source=source)} if cls is DistanceLink else {}
            # a joint with either frame on the chassis is a chassis attachment, named in reactions
            closures.append(cls(name, **{k1: f1, k2: f2}, joint_a=ja, joint_b=jb,
                                mount=name if 0 in (ja, jb) else None, **extra))

    model_side = model_el.get("side", "left")
    springs = {}
    for sp in extension_elements(root, "spring"):
        sname = attr_str(sp, "name", source=source)
        s1, s2 = frame(attr_str(sp, "frame1"), f"spring '{sname}'"), frame(attr_str(sp, "frame2"), f"spring '{sname}'")
        if joint_of(s1) == joint_of(s2):
            raise ModelFileError(f"spring '{sname}': both ends are on the same body", source=source)
        spring = nonlinear_io.make_spring(sp, source, name=sname, frame1=s1, frame2=s2, joint_a=joint_of(s1),
                                          joint_b=joint_of(s2), free_length=float("nan"), mount=sp.get("mount"),
                                          sizing={k: attr_float(sp, k, source=source)
                                                  for k in ("design_load", "free_length", "preload")
                                                  if sp.get(k) is not None})
        springs[sp.get("corner", model_side)] = spring
        elements.append(spring)
    for el in extension_elements(root, "anti_roll_bar"):
        from .elements import AntiRollBar

        name = attr_str(el, "name", source=source)
        fl, fr = frame(attr_str(el, "frame_left"), name), frame(attr_str(el, "frame_right"), name)
        rate, lever = attr_float(el, "rate", source=source), attr_float(el, "lever", source=source)
        if not (rate > 0 and lever > 0 and np.isfinite(rate) and np.isfinite(lever)):
            raise ModelFileError(f"{name}: rate and lever must be positive, got {rate}, {lever}", source=source)
        d0 = model.createData()
        pin.framesForwardKinematics(model, d0, pin.neutral(model))
        elements.append(AntiRollBar(name, frame_left=fl, frame_right=fr, joint_left=joint_of(fl),
                                    joint_right=joint_of(fr), rate=rate, lever=lever,
                                    z0_left=float(d0.oMf[fl].translation[2]),
                                    z0_right=float(d0.oMf[fr].translation[2])))

    elements.extend(nonlinear_io.elements_from_urdf(root, model, frame, joint_of, source))
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    rack_els = extension_elements(root, "rack")
    if len(rack_els) > 1:
        raise ModelFileError("the URDF has more than one <kcsusp:rack>", source=source)
    rack = None
    if rack_els:
        rk = rack_els[0]
        rname = attr_str(rk, "joint", source=source)
        if not model.existJointName(rname):
            raise ModelFileError(f"rack joint '{rname}' is not in the tree", source=source)
        rj = model.getJointId(rname)
        axis_world = data.oMi[rj].rotation @ _prismatic_axis(model, rj)
        stiffness = attr_float(rk, "stiffness", source=source) if rk.get("stiffness") is not None else None
        travel_limit = attr_float(rk, "travel_limit", source=source)
        if not travel_limit > 0 or (stiffness is not None and not stiffness > 0):
            raise ModelFileError("<kcsusp:rack>: travel_limit and stiffness must be positive, got "
                                 f"{travel_limit}, {stiffness}", source=source)
        rack = Rack(rj, model.idx_qs[rj], model.idx_vs[rj], axis_world, travel_limit,
                    stiffness if mode == "compliant" else None)
        if rack.stiffness is not None:
            elements.append(JointSpring("rack", joint=rj, idx_q=rack.idx_q, idx_v=rack.idx_v,
                                        axis_world=axis_world, rate=rack.stiffness, mount="rack"))

    pin.updateFramePlacements(model, data)
    for sp in springs.values():
        if np.linalg.norm(data.oMf[sp.frame1].translation - data.oMf[sp.frame2].translation) < 1e-6:
            raise GeometryError(f"spring '{sp.name}': its two ends coincide at design", source=source)
    corners = []
    wheel_els = extension_elements(root, "wheel")
    if not wheel_els:
        raise ModelFileError("the URDF has no <kcsusp:wheel>", source=source)
    for wh in wheel_els:
        body = attr_str(wh, "body", source=source)
        if not model.existBodyName(body):
            raise ModelFileError(f"wheel body '{body}' is not in the tree", source=source)
        wc = frame(attr_str(wh, "centre_frame"), "wheel")
        kj = joint_of(wc)
        radius = attr_float(wh, "radius", source=source)
        if not radius > 0:
            raise ModelFileError(f"wheel radius must be positive, got {radius}", source=source)
        axis = attr_vec(wh, "spin_axis", source=source)
        axis = axis / np.linalg.norm(axis)
        oMk = data.oMi[kj]
        a_world = oMk.rotation @ axis
        cp = contact_point(data.oMf[wc].translation, a_world, radius)
        cname = wh.get("corner", model_side)
        if cname not in springs:
            raise ModelFileError(f"corner '{cname}' has a wheel but no spring", source=source)
        tyre = attr_float(wh, "tyre_rate", source=source) if wh.get("tyre_rate") is not None else None
        if tyre is not None and not tyre > 0:
            raise ModelFileError(f"<kcsusp:wheel>: tyre_rate must be positive, got {tyre}", source=source)
        corners.append(Corner(cname, wh.get("side", model_side),
                              Wheel(kj, wc, radius, axis, oMk.actInv(cp), tyre),
                              springs[cname]))

    hardpoints = {}
    for el in extension_elements(root, "hardpoint"):
        hardpoints[attr_str(el, "name")] = frame(attr_str(el, "frame"), f"hardpoint '{el.get('name')}'")

    subtree_of = np.zeros(model.njoints, dtype=int)
    for j in range(1, model.njoints):
        p = j
        while model.parents[p] != 0:
            p = model.parents[p]
        subtree_of[j] = p
    mounts = []
    for el in extension_elements(root, "mount"):
        mname, mbody = attr_str(el, "name"), attr_str(el, "body")
        if not model.existBodyName(mbody):
            raise ModelFileError(f"mount '{mname}': body '{mbody}' is not in the tree", source=source)
        mounts.append(Mount(mname, subtree_of[model.frames[model.getBodyId(mbody)].parentJoint],
                            attr_vec(el, "point", source=source)))
    scale = np.ones(model.nv)
    for j in range(1, model.njoints):
        i, n, sn = model.idx_vs[j], model.nvs[j], model.joints[j].shortname()
        if "FreeFlyer" in sn:
            scale[i + 3:i + 6] = L_REF
        elif "Revolute" in sn or "RevoluteUnaligned" in sn:
            scale[i:i + n] = L_REF
    body_names = {}
    for fr in model.frames:
        if fr.type == pin.FrameType.BODY and fr.parentJoint not in body_names and "@" not in fr.name:
            body_names.setdefault(fr.parentJoint, fr.name)
    body_names[0] = "chassis"
    susp = Suspension(
        name=model_el.get("name", model.name), template=model_el.get("template", "urdf"),
        side=model_el.get("side", "left"), mode=mode, model=model, frames=frames, hardpoints=hardpoints,
        elements=tuple(elements), closures=tuple(closures), corners=tuple(corners), rack=rack,
        mounts=tuple(mounts), subtree_of=subtree_of, order=order_matrix(model), coordinate_scale=scale,
        body_names=body_names, source=source, urdf=text)
    _check_closures_at_design(susp, source)
    return susp


def _prismatic_axis(model, jid):
    sn = model.joints[jid].shortname()
    if sn.endswith("PX"):
        return np.array([1.0, 0.0, 0.0])
    if sn.endswith("PY"):
        return np.array([0.0, 1.0, 0.0])
    if sn.endswith("PZ"):
        return np.array([0.0, 0.0, 1.0])
    if "PrismaticUnaligned" in sn:
        return np.asarray(model.joints[jid].extract().axis).copy()
    raise ModelFileError(f"the rack joint must be prismatic, it is {sn}")


def _check_closures_at_design(susp: Suspension, source):
    kin = susp.kinematics(susp.neutral())
    for c in susp.closures:
        phi, _ = c.evaluate(kin)
        gap = float(np.linalg.norm(phi))
        if gap > 1e-9:
            raise GeometryError(f"joint '{c.name}' cannot close at design: its two frames are "
                                f"{gap * 1e3:.4g} mm apart", source=source)
    for e in susp.bushings:
        d, theta = e.deflection(kin)
        if np.linalg.norm(d) > 1e-9 or np.linalg.norm(theta) > 1e-9:
            raise GeometryError(f"bushing '{e.name}' is deflected at design ({np.linalg.norm(d) * 1e3:.4g} mm, "
                                f"{np.degrees(np.linalg.norm(theta)):.4g} deg): frames I and J must coincide",
                                source=source)


def design_constraint_jacobian(susp: Suspension, kin) -> np.ndarray:
    """Closure rows plus the rack driver at a configuration (the kinematic mechanism)."""
    rows = [c.evaluate(kin)[1] for c in susp.closures]
    if susp.rack is not None:
        driver = JointDriver("rack", joint=susp.rack.joint, idx_q=susp.rack.idx_q, idx_v=susp.rack.idx_v,
                             axis_world=susp.rack.axis_world)
        rows.append(driver.evaluate(kin)[1])
    return np.vstack(rows) if rows else np.zeros((0, susp.nv))


def _resolve_springs(kin_susp: Suspension, source) -> tuple:
    """Spring free lengths [m] and design loads [N], one each per corner, from the file's
    ``design_load``, ``free_length`` or ``preload``: the one place the design load comes from.

    One linear statics solve of the kinematic model at design: the spring compression
    forces ``S = M F`` that unit vertical contact-point loads ``F`` imply (``M`` [-], one
    column per corner). A corner sized by its design load gives ``F``; one sized by free
    length or preload gives ``S`` (``rate * (L0 - L)``, or the spring's curve); the other follows
    from ``M``."""
    kin = kin_susp.kinematics(kin_susp.neutral())
    corners = kin_susp.corners
    for corner in corners:
        if not any(k in corner.spring.sizing for k in ("design_load", "free_length", "preload")):
            raise ModelFileError(f"spring '{corner.spring.name}': give one of design_load, free_length or preload",
                                 source=source)
    J = design_constraint_jacobian(kin_susp, kin)
    A = np.hstack([-np.column_stack([c.spring.length_gradient(kin) for c in corners]), J.T])
    if A.shape[0] != A.shape[1] or np.linalg.matrix_rank(A) < A.shape[1]:
        raise GeometryError("the kinematic mechanism at design does not determine the spring force "
                            "(check the topology: each corner must have exactly one free motion, wheel "
                            "travel)", source=source)
    unit = np.column_stack([generalized_force(kin_susp, kin, WheelLoad.from_engineering(fz=1.0), hessian=False,
                                              wheel=c.wheel)[0] for c in corners])
    n = len(corners)
    M = np.linalg.solve(A, unit)[:n]  # spring compression [N] per N of each corner's load
    lengths = np.array([c.spring.length(kin) for c in corners])
    by_load = np.array(["design_load" in c.spring.sizing and "free_length" not in c.spring.sizing
                        and "preload" not in c.spring.sizing for c in corners])
    F = np.zeros(n)
    S = np.zeros(n)
    for i, c in enumerate(corners):
        given = c.spring.sizing
        if by_load[i]:
            F[i] = float(given["design_load"])
        elif "free_length" in given:
            S[i] = -c.spring.tension_at(lengths[i], float(given["free_length"]))
        else:
            S[i] = float(given["preload"])
    k, d = ~by_load, by_load
    if k.any():
        Mkk = M[np.ix_(k, k)]
        if np.linalg.matrix_rank(Mkk) < k.sum():
            raise GeometryError("the vertical wheel load does not move the spring at design: a spring "
                                "given by free length or preload cannot imply a design load", source=source)
        F[k] = np.linalg.solve(Mkk, S[k] - M[np.ix_(k, d)] @ F[d])
    S[d] = M[d] @ F
    free_length, design_load = [], []
    for i, c in enumerate(corners):
        sizing = c.spring.sizing
        L0 = (float(sizing["free_length"]) if "free_length" in sizing
              else float(lengths[i] + c.spring.deflection_at(S[i])))
        if not L0 > 0:
            raise GeometryError(f"spring '{c.spring.name}' free length would be {L0 * 1e3:.4g} mm: "
                                "the design load cannot be held by this spring", source=source)
        free_length.append(L0)
        design_load.append(float(F[i]))
    return free_length, design_load


def mobility(susp: Suspension) -> dict:
    """Degrees of freedom of the kinematic mechanism at design with the rack held.

    Returns ``free`` (free motions), ``rank`` (constraint rank), ``rows`` and, when ``free``
    is not 1, ``problems``: sentences saying what is wrong, body by body."""
    kin = susp.kinematics(susp.neutral())
    J = design_constraint_jacobian(susp, kin) * susp.coordinate_scale
    if J.shape[0]:
        _, sv, Vt = np.linalg.svd(J, full_matrices=True)
        rank = int(np.sum(sv > 1e-9 * sv[0]))
    else:
        Vt, rank = np.eye(susp.nv), 0
    N = Vt[rank:].T
    free = N.shape[1]
    expected = len(susp.corners)
    out = {"free": free, "expected": expected, "rank": rank, "rows": J.shape[0], "coordinates": susp.nv,
           "problems": []}
    if free == expected:
        return out
    if free == 0:
        out["problems"].append("the mechanism cannot move with the rack held (no wheel travel): a link "
                               "or joint is redundant, or two links are aligned")
        return out

    def motion(joint, basis):
        U, W = kin.body(joint)
        M = np.vstack([U, W]) @ (basis / susp.coordinate_scale[:, None])
        sv_m = np.linalg.svd(M, compute_uv=False) if M.size else np.zeros(0)
        return M, int(np.sum(sv_m > 1e-9))

    knuckles = [c.wheel.joint for c in susp.corners]
    Mks = []
    for corner in susp.corners:
        Mk, rk = motion(corner.wheel.joint, N)
        Mks.append(Mk)
        if rk > 1:
            who = "the knuckle" if len(susp.corners) == 1 else f"the {corner.name} knuckle"
            out["problems"].append(f"{who} has {rk} free motions with the rack held (expected 1: wheel "
                                   "travel): a link, the tie rod or a pivot is missing"
                                   + (" (this model has no steering rack: the knuckle has a free steer motion "
                                      "unless a toe link holds it)" if susp.rack is None else ""))
    Mk = np.vstack(Mks)
    # motions that leave the knuckles still: a body spinning on its own
    if Mk.size:
        _, svk, Vk = np.linalg.svd(Mk, full_matrices=True)
        internal = N @ Vk[int(np.sum(svk > 1e-9)):].T
    else:
        internal = N
    if internal.shape[1]:
        for j in range(1, susp.model.njoints):
            name = susp.body_names.get(j, susp.model.names[j])
            if j in knuckles or name.endswith("_cross"):
                continue
            _, r = motion(j, internal)
            if r:
                out["problems"].append(f"body '{name}' has a free motion that does not move the knuckle "
                                       "(a spin about its own axis: give it a universal joint or a bushing "
                                       "at one end)")
    return out


def _check_mobility(kin_susp: Suspension, source):
    info = mobility(kin_susp)
    if info["free"] != info["expected"]:
        raise GeometryError(f"the kinematic mechanism has {info['free']} free motions with the rack held "
                            f"(expected {info['expected']}: wheel travel of each corner): "
                            + "; ".join(info["problems"]), source=source)


#: the public API of this module (docs/python-api.md)
__all__ = [
    "Suspension", "Corner", "Wheel", "Rack", "Mount", "load_model", "suspension_from_urdf",
    "mobility"
]
