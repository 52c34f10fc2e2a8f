"""The rigid bodies of a :class:`~kcsusp.model.Suspension` as point sets, for drawing and
clearance: which hardpoint frames each body carries and the segments that give it a shape.

Global frame ISO 8855 (x forward, y left, z up), SI. Built generically from the model's
frames, never from a topology's names: every BODY frame belongs to the body of its
``parentJoint``; coincident frames on one body (a link's origin at its inner hardpoint, the
``<hardpoint>@<body>`` copy of a joint point) count once. A body's shape is a set of
segments between its points: the knuckle (the wheel's body) is a star from the wheel centre
to each of its points, every other body the minimum spanning tree of its points (an A-arm
becomes its two arms, a link with a spring seat on it a chain through the seat). A body with
fewer than two distinct points (a universal joint's cross, a rack with one tie-rod point)
has no segments.

Two bodies are *joined* when they share a point at design (a ball joint, a bushing, a tree
joint or a spring seat sits there): clearance checks skip such pairs, since they touch by
construction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

#: two frames closer than this at design are the same point [m]
COINCIDENT = 1e-6

CHASSIS, KNUCKLE, MOVING = "chassis", "knuckle", "moving"


@dataclass(frozen=True, eq=False)
class Body:
    """One rigid body of the tree: the chassis (joint 0), the knuckle or another moving body.

    ``point_frames[i]`` is a frame at point ``i`` (the hardpoint's reporting frame where
    there is one); ``points_local[i]`` its position in the body's joint frame [m];
    ``segments`` index pairs into the points.
    """

    name: str
    joint: int
    kind: str
    point_frames: tuple
    point_names: tuple
    points_local: np.ndarray
    segments: tuple

    def points_world(self, kin) -> np.ndarray:
        """The body's points [n, 3] at a configuration (a :class:`~kcsusp.model.Kinematics`)."""
        return np.array([kin.oMf[f].translation for f in self.point_frames]).reshape(-1, 3)

    def segment_frames(self) -> tuple:
        """Segments as pairs of frame ids."""
        return tuple((self.point_frames[i], self.point_frames[k]) for i, k in self.segments)


@dataclass(frozen=True)
class CornerParts:
    """One wheel of a model: the names the viewer and clearance give its tyre and spring."""

    name: str
    wheel: object  # kcsusp.model.Wheel
    spring: object  # kcsusp.elements.CoilSpring
    tyre_name: str
    spring_name: str


def corner_parts(susp) -> tuple:
    """The wheels and springs of ``susp``: one for a corner model, one per wheel for an axle
    (``susp.corners`` where the model has them). ``spring`` may be None (no coil spring)."""
    corners = getattr(susp, "corners", None)
    if not corners:
        spring = getattr(susp, "spring", None)
        return (CornerParts("", susp.wheel, spring, "tyre", spring.name if spring is not None else "spring"),)
    many = len(corners) > 1
    names = [c.spring.name for c in corners if c.spring is not None]
    out = []
    for c in corners:
        sname = "spring" if c.spring is None else c.spring.name
        if many and names.count(sname) > 1:
            sname = f"{sname}_{c.name}"
        out.append(CornerParts(c.name, c.wheel, c.spring, f"{c.name}.tyre" if many else "tyre", sname))
    return tuple(out)


def suspension_bodies(susp) -> dict:
    """Every body of ``susp`` with at least one frame: name -> :class:`Body`, in joint order
    (the chassis first)."""
    model = susp.model
    data = model.createData()
    q0 = susp.neutral()
    pin.framesForwardKinematics(model, data, q0)
    hardpoint_of = {f: n for n, f in susp.hardpoints.items()}
    wheel_of_joint = {c.wheel.joint: c.wheel for c in corner_parts(susp)}
    by_joint: dict = {}
    for fid, fr in enumerate(model.frames):
        if fr.type == pin.FrameType.BODY:
            by_joint.setdefault(fr.parentJoint, []).append(fid)
    out = {}
    for j in sorted(by_joint):
        # hardpoint frames first, so each point is named after its hardpoint where it has one
        fids = sorted(by_joint[j], key=lambda f: (f not in hardpoint_of, f))
        oMi_inv = data.oMi[j].inverse()
        frames, names, pts = [], [], []
        for f in fids:
            p = data.oMf[f].translation
            if any(np.linalg.norm(p - data.oMf[g].translation) < COINCIDENT for g in frames):
                continue
            frames.append(f)
            names.append(hardpoint_of.get(f, model.frames[f].name))
            pts.append(oMi_inv.act(p))
        pts = np.array(pts).reshape(-1, 3)
        if j == 0:
            kind = CHASSIS
        elif j in wheel_of_joint:
            kind = KNUCKLE
        else:
            kind = MOVING
        if kind == KNUCKLE:
            centre = wheel_of_joint[j].centre_frame
            wc = data.oMf[centre].translation
            i0 = next((i for i, f in enumerate(frames)
                       if np.linalg.norm(data.oMf[f].translation - wc) < COINCIDENT), None)
            if i0 is None:
                frames.insert(0, centre)
                names.insert(0, hardpoint_of.get(centre, model.frames[centre].name))
                pts = np.vstack([oMi_inv.act(wc), pts])
                i0 = 0
            segments = tuple((i0, i) for i in range(len(frames)) if i != i0)
        elif kind == CHASSIS:
            segments = ()
        else:
            segments = minimum_spanning_tree(pts)
        out[susp.body_names.get(j, model.names[j])] = Body(
            name=susp.body_names.get(j, model.names[j]), joint=j, kind=kind, point_frames=tuple(frames),
            point_names=tuple(names), points_local=pts, segments=segments)
    return out


def minimum_spanning_tree(points) -> tuple:
    """Edges ``(i, k)`` of the Euclidean minimum spanning tree of ``points`` [n, 3] (Prim)."""
    pts = np.asarray(points, float)
    n = len(pts)
    if n < 2:
        return ()
    inside = [0]
    edges = []
    best = np.linalg.norm(pts - pts[0], axis=1)
    parent = np.zeros(n, dtype=int)
    best[0] = np.inf
    done = np.zeros(n, dtype=bool)
    done[0] = True
    for _ in range(n - 1):
        cand = np.where(done, np.inf, best)
        k = int(np.argmin(cand))
        edges.append((int(parent[k]), k))
        done[k] = True
        inside.append(k)
        d = np.linalg.norm(pts - pts[k], axis=1)
        closer = (~done) & (d < best)
        best[closer] = d[closer]
        parent[closer] = k
    return tuple(edges)


def design_points_world(susp, body: Body) -> np.ndarray:
    """The body's points at design [n, 3] (global)."""
    return body.points_world(susp.kinematics(susp.neutral()))


def share_a_point(points_a, points_b, tol: float = COINCIDENT) -> bool:
    """Whether two point sets [n, 3] (design, global) have a point in common."""
    a, b = np.asarray(points_a).reshape(-1, 3), np.asarray(points_b).reshape(-1, 3)
    if not len(a) or not len(b):
        return False
    return bool(np.min(np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)) < tol)
