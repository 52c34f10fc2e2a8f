"""Plausibility checks of a built model that warn rather than refuse: the model-level
warnings of :attr:`kcsusp.Suspension.warnings`.

A warning is one line naming the element, the number and why. They are filled when a model
is loaded or built (:func:`kcsusp.model.suspension_from_urdf`), printed by the command line as
``warning: ...`` lines on stderr, listed as ``model_warnings`` in the JSON of a result and in
the K&C report's summary. They are distinct from a result's own ``warnings`` (a bushing
rotated past its linear range at that equilibrium, a solver note).

The spring-seat check
---------------------
A spring's lower seat (``spring_lower``, on the body ``[spring].body`` names) must lie on that
body. The body is the convex hull of its points: every hardpoint on it other than the seat
(its joints and bushings, a knuckle's wheel centre, damper and extra points), together with
the axis of every sliding joint on it (a strut, a pillar), on which a seat sits by design.
A hull and not the segments between the points, because a seat pan is a plate of the body:
a wishbone's seat lies inside its triangle, not on one of its edges.

A seat farther from the body than :data:`SEAT_TOLERANCE_FRACTION` of the body's size (its
largest distance between two of its points), and at least :data:`SEAT_TOLERANCE_MIN`, is
named with its distance and the body's nearest point. Not 1 mm: real seats sit off the line of
their body's joints by design, on a pan below a link (15 mm below the axis of the five-link's
lower rear link) or below the plane of a trailing arm (81 mm below the semi-trailing arm's
pivots and wheel centre, 12 % of the arm's size); a seat a quarter of its body's size away is
no longer on it: it is on another body, or its coordinates are mistyped.
"""

from __future__ import annotations

import numpy as np

#: a seat farther than this fraction of its body's size from the body warns
SEAT_TOLERANCE_FRACTION = 0.25
#: ... and farther than this [m] at least (a body of coincident points)
SEAT_TOLERANCE_MIN = 1e-3


def model_warnings(susp) -> list:
    """The model-level warnings of a built suspension (any mode), one line each."""
    return spring_seat_warnings(susp)


def spring_seat_warnings(susp) -> list:
    """A warning for each spring whose lower seat lies off the body it is declared on."""
    import pinocchio as pin

    from .constraints import PointOnLine

    model = susp.model
    kin = susp.kinematics(susp.neutral())
    structural = set(susp.body_names.values())
    out = []
    for corner in susp.corners:
        sp = corner.spring
        seat_fid = sp.frame2
        joint = model.frames[seat_fid].parentJoint
        if joint == 0:
            continue  # a seat on the chassis: both seats on one body, nothing to check
        seat = kin.oMf[seat_fid].translation
        names, points = [], []
        for fid, fr in enumerate(model.frames):
            if (fr.type != pin.FrameType.BODY or fr.parentJoint != joint or fid == seat_fid
                    or fr.name in structural or fr.name.endswith("_cross")):
                continue
            p = kin.oMf[fid].translation
            if any(np.linalg.norm(p - q) < 1e-9 for q in points):
                continue
            names.append(fr.name.split("@")[0])
            points.append(p.copy())
        if not points:
            continue
        P = np.array(points)
        distance = hull_distance(seat, P)
        for c in susp.closures:
            if isinstance(c, PointOnLine) and joint in (c.joint_a, c.joint_b):
                line = kin.oMf[c.line_frame]
                r = seat - line.translation
                e = line.rotation[:, 2]
                distance = min(distance, float(np.linalg.norm(r - (r @ e) * e)))
        size = max((float(np.linalg.norm(a - b)) for a in P for b in P), default=0.0)
        tolerance = max(SEAT_TOLERANCE_MIN, SEAT_TOLERANCE_FRACTION * size)
        if distance > tolerance:
            i = int(np.argmin(np.linalg.norm(P - seat, axis=1)))
            body = susp.body_names.get(joint, model.names[joint])
            out.append(f"spring '{sp.name}': its lower seat is {distance * 1e3:.1f} mm from its body '{body}' "
                       f"(nearest point '{names[i]}', {np.linalg.norm(P[i] - seat) * 1e3:.1f} mm away; more than "
                       f"{tolerance * 1e3:.0f} mm, {SEAT_TOLERANCE_FRACTION:.0%} of the body's size): the seat is not on '{body}' "
                       "(check [spring].body and spring_lower)")
    return out


def hull_distance(x, points) -> float:
    """Distance [m] from ``x`` to the convex hull of ``points`` [n, 3] (a point, a segment,
    a polygon or a polyhedron): the hull point ``sum w_i p_i`` (``w >= 0``, ``sum w = 1``)
    nearest ``x``, by non-negative least squares with the sum held by a heavily weighted row."""
    from scipy.optimize import nnls

    P = np.asarray(points, float)
    x = np.asarray(x, float)
    if len(P) == 1:
        return float(np.linalg.norm(P[0] - x))
    c = P.mean(axis=0)
    s = max(1e-6, float(np.abs(P - c).max()))
    weight = 1e4
    A = np.vstack([((P - c) / s).T, weight * np.ones(len(P))])
    try:
        w, _ = nnls(A, np.r_[(x - c) / s, weight])
    except RuntimeError:  # no convergence (not seen): the nearest point bounds the distance from above
        return float(np.min(np.linalg.norm(P - x, axis=1)))
    w = w / w.sum()  # exactly a hull point: the distance is the true one or a hair above it
    return float(np.linalg.norm(w @ P - x))
