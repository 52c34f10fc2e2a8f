"""The rigid bodies of a :class:`~kcsusp.model.Suspension` as point sets, for drawing and
clearance: which hardpoint frames each body carries and the segments that give it a shape.

Global frame ISO 8855 (x forward, y left, z up), SI. Built generically from the model's
frames, never from a topology's names: every BODY frame belongs to the body of its
``parentJoint``; coincident frames on one body (a link's origin at its inner hardpoint, the
``<hardpoint>@<body>`` copy of a joint point) count once. A body's shape is a set of
segments between its points: the knuckle (the wheel's body) is a star from the wheel centre
to each of its points, every other body the minimum spanning tree of its points in which two
points joined to one same other body (an A-arm's two chassis pivots) are not connected
directly: an A-arm becomes its two arms, a link with a spring seat on it a chain through
the seat. A body with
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
    points = {}  # joint -> (frames, names, world points)
    for j in sorted(by_joint):
        # hardpoint frames first, so each point is named after its hardpoint where it has one
        fids = sorted(by_joint[j], key=lambda f: (f not in hardpoint_of, f))
        frames, names, world = [], [], []
        for f in fids:
            p = data.oMf[f].translation.copy()
            if any(np.linalg.norm(p - w) < COINCIDENT for w in world):
                continue
            frames.append(f)
            names.append(hardpoint_of.get(f, model.frames[f].name))
            world.append(p)
        points[j] = (frames, names, np.array(world).reshape(-1, 3))
    out = {}
    for j, (frames, names, world) in points.items():
        if j == 0:
            kind = CHASSIS
        elif j in wheel_of_joint:
            kind = KNUCKLE
        else:
            kind = MOVING
        if kind == KNUCKLE:
            centre = wheel_of_joint[j].centre_frame
            wc = data.oMf[centre].translation
            i0 = next((i for i, w in enumerate(world) if np.linalg.norm(w - wc) < COINCIDENT), None)
            if i0 is None:
                frames, names = [centre, *frames], [hardpoint_of.get(centre, model.frames[centre].name), *names]
                world = np.vstack([wc, world])
                i0 = 0
            segments = tuple((i0, i) for i in range(len(frames)) if i != i0)
        elif kind == CHASSIS:
            segments = ()
        else:
            segments = minimum_spanning_tree(world, penalty=_same_neighbour_penalty(j, world, points))
        oMi_inv = data.oMi[j].inverse()
        local = np.array([oMi_inv.act(w) for w in world]).reshape(-1, 3)
        name = susp.body_names.get(j, model.names[j])
        out[name] = Body(name=name, joint=j, kind=kind, point_frames=tuple(frames), point_names=tuple(names),
                         points_local=local, segments=segments)
    return out


def _same_neighbour_penalty(joint, world, points) -> np.ndarray:
    """Extra edge length [m] between two points of a body that are both joined to one same
    other body: those two points are a pivot axis (an A-arm's front and rear bushings on the
    chassis), not a member, so the tree avoids that edge unless nothing else connects them."""
    neighbours = []
    for p in world:
        near = set()
        for k, (_, _, w) in points.items():
            if k != joint and len(w) and np.min(np.linalg.norm(w - p, axis=1)) < COINCIDENT:
                near.add(k)
        neighbours.append(near)
    n = len(world)
    pen = np.zeros((n, n))
    for a in range(n):
        for b in range(n):
            if a != b and neighbours[a] & neighbours[b]:
                pen[a, b] = 1e3
    return pen


def minimum_spanning_tree(points, *, penalty=None) -> tuple:
    """Edges ``(i, k)`` of the minimum spanning tree of ``points`` [n, 3] (Prim) under the
    Euclidean edge length plus ``penalty[i, k]`` [m]."""
    pts = np.asarray(points, float)
    n = len(pts)
    if n < 2:
        return ()
    w = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=2)
    if penalty is not None:
        w = w + np.asarray(penalty, float)
    done = np.zeros(n, dtype=bool)
    done[0] = True
    best = w[0].copy()
    parent = np.zeros(n, dtype=int)
    edges = []
    for _ in range(n - 1):
        k = int(np.argmin(np.where(done, np.inf, best)))
        edges.append((int(parent[k]), k))
        done[k] = True
        closer = (~done) & (w[k] < best)
        best[closer] = w[k][closer]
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
