"""URDF with the kcsusp extension: writing (templates) and reading (loader).

The tree is plain URDF that Pinocchio, yourdfpy and any URDF viewer load: the chassis is
the root link, every body hangs on the joint at its chassis mount, and each hardpoint is
a massless link on a fixed joint (a Pinocchio frame). What URDF cannot say (loop-closing
ball joints, bushing rates and frames, springs, the wheel, the rack, the mounts) goes in
elements of the ``urn:kcsusp:urdf:1`` namespace inside ``<robot>``. All numbers in a URDF
are SI (m, N, N/m, N*m/rad, rad) and all placements are relative to the parent body, as
the URDF specification says. Files are parsed with defusedxml (no external entities, no
entity expansion).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from .errors import ModelFileError

NS = "urn:kcsusp:urdf:1"
PREFIX = "kcsusp"


def fmt(x: float) -> str:
    """Shortest text that reads back to the same float (``repr``), with -0 folded to 0."""
    x = float(x)
    if x == 0.0:
        return "0"
    return repr(x)


def fmt_vec(v) -> str:
    return " ".join(fmt(x) for x in v)


def matrix_to_rpy(rot: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw of a rotation (``R = Rz(yaw) Ry(pitch) Rx(roll)``)."""
    pitch = math.atan2(-rot[2, 0], math.hypot(rot[0, 0], rot[1, 0]))
    if abs(math.cos(pitch)) > 1e-12:
        roll = math.atan2(rot[2, 1], rot[2, 2])
        yaw = math.atan2(rot[1, 0], rot[0, 0])
    else:  # gimbal lock: put everything in yaw
        roll = 0.0
        yaw = math.atan2(-rot[0, 1], rot[1, 1])
    return np.array([roll, pitch, yaw])


@dataclass
class _Body:
    name: str
    rotation: np.ndarray  # world rotation of the body frame at design
    position: np.ndarray  # world position of the body frame at design


@dataclass
class UrdfBuilder:
    """Collects bodies, joints, frames and extension elements at their design placements
    (world frame, SI) and writes them as a URDF whose origins are parent-relative."""

    name: str
    root: str = "chassis"
    bodies: dict = field(default_factory=dict)
    joints: list = field(default_factory=list)
    extensions: list = field(default_factory=list)
    #: inner hardpoints whose universal-joint axes the file set ([universal_joints])
    universal_set: set = field(default_factory=set)

    def __post_init__(self):
        self.bodies[self.root] = _Body(self.root, np.eye(3), np.zeros(3))

    def _relative(self, parent: str, rotation, position):
        pb = self.bodies[parent]
        return pb.rotation.T @ rotation, pb.rotation.T @ (np.asarray(position) - pb.position)

    def add_body(self, name: str, *, parent: str, joint: str, joint_type: str,
                 position, rotation=None, axis_world=None, limit=None):
        """Add body ``name`` on a joint whose frame sits at ``position``/``rotation`` (world,
        design); the body frame coincides with the joint frame at q = 0."""
        if name in self.bodies:
            raise ModelFileError(f"body '{name}' defined twice")
        rotation = np.eye(3) if rotation is None else np.asarray(rotation, float)
        rel_r, rel_p = self._relative(parent, rotation, position)
        axis = None if axis_world is None else rotation.T @ np.asarray(axis_world, float)
        self.bodies[name] = _Body(name, rotation, np.asarray(position, float))
        self.joints.append(dict(name=joint, type=joint_type, parent=parent, child=name,
                                xyz=rel_p, rpy=matrix_to_rpy(rel_r), axis=axis, limit=limit))

    def add_frame(self, name: str, *, body: str, position, rotation=None):
        """A hardpoint frame: a massless link on a fixed joint of ``body``."""
        self.add_body(name, parent=body, joint=f"{name}_fixed", joint_type="fixed",
                      position=position, rotation=rotation)

    def rotation_of(self, body: str) -> np.ndarray:
        return self.bodies[body].rotation

    def extension(self, tag: str, **attrs):
        self.extensions.append((tag, attrs))

    def to_xml(self, *, comment: str | None = None) -> str:
        """The URDF text, written by an XML writer: names and text are escaped by
        construction, so no name can break the document or add markup to it."""
        import xml.etree.ElementTree as ET

        robot = ET.Element("robot", {"name": self.name, f"xmlns:{PREFIX}": NS})
        robot.text = "\n  "
        items = []
        for body in self.bodies:
            items.append(ET.Element("link", {"name": body}))
        for j in self.joints:
            el = ET.Element("joint", {"name": j["name"], "type": j["type"]})
            ET.SubElement(el, "parent", {"link": j["parent"]})
            ET.SubElement(el, "child", {"link": j["child"]})
            ET.SubElement(el, "origin", {"xyz": fmt_vec(j["xyz"]), "rpy": fmt_vec(j["rpy"])})
            if j["axis"] is not None:
                ET.SubElement(el, "axis", {"xyz": fmt_vec(j["axis"])})
            if j["type"] in ("revolute", "prismatic"):
                lo, hi = j["limit"] if j["limit"] is not None else (-math.pi, math.pi)
                ET.SubElement(el, "limit", {"lower": fmt(lo), "upper": fmt(hi), "effort": "0", "velocity": "0"})
            items.append(el)
        for tag, attrs in self.extensions:
            items.append(ET.Element(f"{PREFIX}:{tag}", {k: _attr(v) for k, v in attrs.items() if v is not None}))
        robot.extend(items)
        ET.indent(robot, space="  ")
        # ElementTree writes empty elements as "<a />"; attribute values never hold a raw ">"
        body = ET.tostring(robot, encoding="unicode").replace(" />", "/>")
        head = '<?xml version="1.0"?>\n'
        if comment:
            head += f"<!-- {comment_text(comment)} -->\n"
        return head + body + "\n"


def comment_text(text: str) -> str:
    """``text`` made safe inside an XML comment: one line, no markup characters, no ``--``
    and no trailing ``-`` (which the XML rules forbid there), so that it cannot end the
    comment or look like markup."""
    text = re.sub(r"[<>&]", "_", " ".join(str(text).split()))
    text = re.sub(r"-(?=-)", "- ", text)
    return text + " " if text.endswith("-") else text


def _attr(v) -> str:
    if isinstance(v, str):
        return v
    if isinstance(v, (list, tuple, np.ndarray)):
        return fmt_vec(v)
    return fmt(v)


# ---------------------------------------------------------------------------- reading

def parse_urdf(text: str, *, source: str | None = None):
    """Parse URDF text safely; return the root element (``<robot>``)."""
    import defusedxml.ElementTree as SafeET
    from defusedxml import DefusedXmlException

    try:
        root = SafeET.fromstring(text)
    except DefusedXmlException as exc:
        raise ModelFileError(f"refused unsafe XML ({exc.__class__.__name__})", source=source) from None
    except SafeET.ParseError as exc:
        raise ModelFileError(f"not valid XML: {exc}", source=source) from None
    if root.tag != "robot":
        raise ModelFileError(f"root element is <{root.tag}>, expected <robot>", source=source)
    return root


def extension_elements(root, tag: str):
    return root.findall(f"{{{NS}}}{tag}")


def attr_vec(el, key: str, n: int = 3, *, source=None) -> np.ndarray:
    raw = el.get(key)
    try:
        v = np.array([float(x) for x in raw.split()])
    except (AttributeError, ValueError):
        raise ModelFileError(f"<{_local(el.tag)} name='{el.get('name')}'>: attribute {key} must be "
                             f"{n} numbers, got {raw!r}", source=source) from None
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise ModelFileError(f"<{_local(el.tag)} name='{el.get('name')}'>: attribute {key} must be "
                             f"{n} finite numbers, got {raw!r}", source=source)
    return v


def attr_float(el, key: str, *, source=None, default=None):
    raw = el.get(key)
    if raw is None:
        if default is not None:
            return default
        raise ModelFileError(f"<{_local(el.tag)} name='{el.get('name')}'>: attribute {key} is missing",
                             source=source)
    try:
        x = float(raw)
    except ValueError:
        x = math.nan
    if not math.isfinite(x):
        raise ModelFileError(f"<{_local(el.tag)} name='{el.get('name')}'>: attribute {key} must be a "
                             f"finite number, got {raw!r}", source=source)
    return x


def attr_str(el, key: str, *, source=None) -> str:
    raw = el.get(key)
    if raw is None:
        raise ModelFileError(f"<{_local(el.tag)} name='{el.get('name')}'>: attribute {key} is missing",
                             source=source)
    return raw


def _local(tag: str) -> str:
    return tag.split("}")[-1]


def local_tag(el) -> str:
    """An element's tag without its namespace."""
    return _local(el.tag)


def build_pinocchio_model(xml: str, *, source=None):
    """``pin.buildModelFromXML`` with the URDF parser's own console messages (which it
    writes to the process's stderr) caught and turned into one :class:`ModelFileError` line."""
    import os
    import tempfile

    import pinocchio as pin

    with tempfile.TemporaryFile(mode="w+b") as log:
        try:
            saved = os.dup(2)
        except OSError:  # no stderr to redirect
            saved = None
        try:
            if saved is not None:
                os.dup2(log.fileno(), 2)
            try:
                return pin.buildModelFromXML(xml)
            except (RuntimeError, ValueError) as exc:
                error = str(exc)
        finally:
            if saved is not None:
                os.dup2(saved, 2)
                os.close(saved)
        log.seek(0)
        said = [line.strip() for line in log.read().decode("utf-8", "replace").splitlines()
                if line.strip().startswith("Error:")]
    detail = said[0].removeprefix("Error:").strip() if said else " ".join(error.split())
    raise ModelFileError(f"the URDF tree is not valid: {detail}", source=source)


def substitute_universal(root, joint_name: str, axis1, axis2, *, source=None):
    """Replace the floating joint ``joint_name`` by a universal joint: two revolutes (axes
    ``axis1`` in the joint frame, then ``axis2`` in the child frame) through a massless link.
    Used for kinematic mode, where a bushing becomes its rigid kinematic equivalent."""
    import xml.etree.ElementTree as ET

    joint = next((j for j in root.findall("joint") if j.get("name") == joint_name), None)
    if joint is None:
        raise ModelFileError(f"joint '{joint_name}' named by a bushing is not in the tree", source=source)
    child = joint.find("child").get("link")
    cross = f"{joint_name}_cross"
    joint.set("type", "revolute")
    joint.find("child").set("link", cross)
    axis = joint.find("axis")
    if axis is None:
        axis = ET.SubElement(joint, "axis")
    axis.set("xyz", fmt_vec(axis1))
    ET.SubElement(joint, "limit", lower=fmt(-math.pi), upper=fmt(math.pi), effort="0", velocity="0")
    ET.SubElement(root, "link", name=cross)
    j2 = ET.SubElement(root, "joint", name=f"{joint_name}_2", type="revolute")
    ET.SubElement(j2, "parent", link=cross)
    ET.SubElement(j2, "child", link=child)
    ET.SubElement(j2, "origin", xyz="0 0 0", rpy="0 0 0")
    ET.SubElement(j2, "axis", xyz=fmt_vec(axis2))
    ET.SubElement(j2, "limit", lower=fmt(-math.pi), upper=fmt(math.pi), effort="0", velocity="0")


def substitute_revolute(root, joint_name: str, axis, *, source=None):
    """Replace the floating joint ``joint_name`` by a revolute joint about ``axis`` (in the
    joint frame): an A-arm's two pivot bushings become its rigid pivot axis."""
    import xml.etree.ElementTree as ET

    joint = _find_joint(root, joint_name, source)
    joint.set("type", "revolute")
    el = joint.find("axis")
    if el is None:
        el = ET.SubElement(joint, "axis")
    el.set("xyz", fmt_vec(axis))
    ET.SubElement(joint, "limit", lower=fmt(-math.pi), upper=fmt(math.pi), effort="0", velocity="0")


def substitute_fixed(root, joint_name: str, *, source=None):
    """Replace the floating joint ``joint_name`` by a fixed joint (a rigid top mount)."""
    _find_joint(root, joint_name, source).set("type", "fixed")


def _find_joint(root, joint_name, source):
    joint = next((j for j in root.findall("joint") if j.get("name") == joint_name), None)
    if joint is None:
        raise ModelFileError(f"joint '{joint_name}' named by a bushing is not in the tree", source=source)
    return joint
