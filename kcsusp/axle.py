"""Axles: the left and right corners of one hardpoint file on one chassis, with one
steering rack common to both and an optional anti-roll bar, as one Pinocchio model.

The corner URDFs (left as given, right mirrored) are merged under the shared chassis with
every other name prefixed ``left.`` / ``right.``; the right tie rod is re-hung on the left
rack body, so the rack is one rigid body on one prismatic joint. Each corner keeps the
spring free length of its own corner model (the anti-roll bar carries no load at design).
Global ISO frame, SI.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .errors import ModelFileError
from .model import Suspension, suspension_from_urdf
from .urdf import NS, PREFIX, fmt, fmt_vec, parse_urdf

CORNERS = ("left", "right")
_REF_ATTRS = ("frame_i", "frame_j", "frame1", "frame2", "frame", "point_frame", "line_frame", "tree_joint",
              "joint", "body", "centre_frame", "mount", "name")
CHASSIS = "chassis"


def axle_urdf(path, *, source: str | None = None) -> str:
    """URDF text of the axle built from a corner hardpoint file."""
    from .spec import read_toml, spec_from_dict
    from .topologies import build_urdf

    path = Path(path)
    source = source or str(path)
    raw = read_toml(path)
    specs = {c: spec_from_dict(raw, source=source, side=c) for c in CORNERS}
    texts = {c: build_urdf(specs[c]) for c in CORNERS}
    free = {c: suspension_from_urdf(texts[c], mode="kinematic", source=source).spring.free_length for c in CORNERS}
    trees = {c: parse_urdf(texts[c], source=source) for c in CORNERS}

    name = specs["left"].name
    robot = ET.Element("robot", {"name": f"{name}_axle"})
    robot.set(f"xmlns:{PREFIX}", NS)
    ET.SubElement(robot, "link", {"name": CHASSIS})
    rack_origin = {}
    for c in CORNERS:
        for j in trees[c].findall("joint"):
            if j.get("name") == "rack_travel":
                rack_origin[c] = np.array([float(x) for x in j.find("origin").get("xyz").split()])
    has_rack = len(rack_origin) == 2

    def rn(c, n):
        if n == CHASSIS:
            return CHASSIS
        if has_rack and n in ("rack", "rack_travel"):
            return n
        return f"{c}.{n}"

    for c in CORNERS:
        tree = trees[c]
        for link in tree.findall("link"):
            if link.get("name") == CHASSIS or (has_rack and c == "right" and link.get("name") == "rack"):
                continue
            ET.SubElement(robot, "link", {"name": rn(c, link.get("name"))})
        for j in tree.findall("joint"):
            if has_rack and c == "right" and j.get("name") == "rack_travel":
                continue
            j.set("name", rn(c, j.get("name")))
            for tag in ("parent", "child"):
                el = j.find(tag)
                el.set("link", rn(c, el.get("link")))
            if has_rack and c == "right" and j.find("parent").get("link") == "rack":
                o = j.find("origin")
                xyz = np.array([float(x) for x in o.get("xyz").split()]) + rack_origin["right"] - rack_origin["left"]
                o.set("xyz", fmt_vec(xyz))
            robot.append(j)
    for c in CORNERS:
        for el in list(trees[c]):
            if not el.tag.startswith("{" + NS):
                continue
            tag = el.tag.split("}")[1]
            if tag == "model" or (has_rack and tag == "rack" and c == "right"):
                continue
            if has_rack and tag == "mount" and el.get("name") == "rack":
                if c == "right":
                    continue
            new = ET.SubElement(robot, f"{{{NS}}}{tag}", dict(el.attrib))
            for key in _REF_ATTRS:
                if key in new.attrib:
                    new.set(key, rn(c, new.get(key)))
            if tag in ("wheel", "spring"):
                new.set("corner", c)
                new.set("side", c)
            if tag == "spring":
                new.set("free_length", fmt(free[c]))
    ET.SubElement(robot, f"{{{NS}}}model", {"name": f"{name}_axle", "template": specs["left"].template,
                                            "side": "left"})
    arb = specs["left"].extra.get("anti_roll_bar")
    if arb is not None:
        point = arb["point"]
        if point not in specs["left"].hardpoints:
            raise ModelFileError(f"[anti_roll_bar].point '{point}' is not a hardpoint of this model",
                                 source=source)
        ET.SubElement(robot, f"{{{NS}}}anti_roll_bar", {
            "name": "anti_roll_bar", "frame_left": f"left.{point}", "frame_right": f"right.{point}",
            "rate": fmt(arb["rate"]), "lever": fmt(arb["lever"])})
    ET.indent(robot)
    text = ET.tostring(robot, encoding="unicode")
    return (f'<?xml version="1.0"?>\n<!-- kcsusp axle of {name} (left + right), generated from {source}; '
            f"SI units -->\n{text}\n")


def load_axle(path, *, mode: str = "compliant") -> Suspension:
    """The axle (left and right corners, common rack, optional anti-roll bar) of a corner
    hardpoint file, as one :class:`~kcsusp.model.Suspension` with two corners."""
    path = Path(path)
    return suspension_from_urdf(axle_urdf(path), mode=mode, source=str(path))


#: the public API of this module (docs/python-api.md)
__all__ = [
    "load_axle"
]
