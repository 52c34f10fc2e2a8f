"""Plausibility checks of a built model that warn rather than refuse: the model-level
warnings of :attr:`kcsusp.Suspension.warnings`.

A warning is one line naming the element, the number and why. They are filled when a model
is loaded or built (:func:`kcsusp.model.suspension_from_urdf`), printed by the command line as
``warning: ...`` lines on stderr, listed as ``model_warnings`` in the JSON of a result and in
the K&C report (its summary, ``metrics.json`` and the top of ``report.html``). They are distinct from a result's own ``warnings`` (a bushing
rotated past its linear range at that equilibrium, a solver note).

The spring-seat check
---------------------
A spring's lower seat (``spring_lower``, on the body ``[spring].body`` names) must lie on that
body. The body is the convex hull of its points: every hardpoint on it other than the seat
(its joints and bushings, a knuckle's wheel centre, damper and extra points), together with
the axis of every sliding joint on it (a strut, a pillar), on which a seat sits by design.
A hull and not the segments between the points, because a seat pan is a plate of the body:
a wishbone's seat lies inside its triangle, not on one of its edges.

A seat farther than :data:`SEAT_TOLERANCE` (1 mm) from the body warns, naming its distance,
the body, the body's nearest point, the declared offset and how to declare one if the offset
is intended. Real seats may sit off their body's points by design: on a pan below a link (14.9
mm below the axis of the five-link's lower rear link) or below the plane of a trailing arm
(80.7 mm below the semi-trailing arm's pivots and wheel centre). Such a file declares it:
``[spring].seat_offset`` is the seat's intended distance from its body's points (the shipped
files declare 15 and 81 mm), and the seat warns only beyond ``seat_offset`` + 1 mm. A declared
pan stays silent, and a seat on the wrong body or with mistyped coordinates (hundreds of mm
off) still warns. The URDF carries it as the ``seat_offset`` attribute [m] of
``<kcsusp:spring>`` (absent: 0). An axle's two corners share the one ``[spring]`` block: each
corner's seat is checked against its own body with that offset.
"""

from __future__ import annotations

import numpy as np

#: [m] a seat farther than its declared ``seat_offset`` plus this from its body's points warns
SEAT_TOLERANCE = 1e-3


def model_warnings(susp, *, seat_offsets=None) -> list:
    """The model-level warnings of a built suspension (any mode), one line each.
    ``seat_offsets``: spring name -> its declared seat offset [m] (absent: 0)."""
    return spring_seat_warnings(susp, seat_offsets=seat_offsets)


def spring_seat_warnings(susp, *, seat_offsets=None) -> list:
    """A warning for each spring whose lower seat lies farther than its declared seat offset
    [m] (``seat_offsets``: spring name -> offset, absent: 0) plus :data:`SEAT_TOLERANCE` from
    the body it is declared on."""
    import pinocchio as pin

    from .constraints import PointOnLine

    seat_offsets = seat_offsets or {}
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
        offset = float(seat_offsets.get(sp.name, 0.0))
        if distance > offset + SEAT_TOLERANCE:
            i = int(np.argmin(np.linalg.norm(P - seat, axis=1)))
            body = susp.body_names.get(joint, model.names[joint])
            declared = (f"declared seat_offset {offset * 1e3:g} mm" if offset > 0.0
                        else "no seat_offset declared")
            out.append(f"spring '{sp.name}': its lower seat is {distance * 1e3:.1f} mm from its body '{body}' "
                       f"(nearest point '{names[i]}', {np.linalg.norm(P[i] - seat) * 1e3:.1f} mm away; "
                       f"{declared}, so more than {(offset + SEAT_TOLERANCE) * 1e3:g} mm): check [spring].body "
                       "and spring_lower, or, if the seat is meant to sit off the body (a seat pan), declare it: "
                       f"[spring].seat_offset = {_suggest_mm(distance)} mm (in the file's length unit)")
    return out


def _suggest_mm(distance) -> str:
    """The measured distance [m] rounded up to a whole mm, as a length in mm."""
    return f"{int(np.ceil(distance * 1e3 - 1e-9)):d}"


def hull_distance(x, points) -> float:
    """Distance [m] from ``x`` to the convex hull of ``points`` [n, 3] (a point, a segment,
    a polygon or a polyhedron), exactly: the nearest hull point lies on a simplex of at most
    four of the points (Caratheodory), where it is the projection of ``x`` on that simplex's
    affine hull with non-negative barycentric weights; every such projection is a hull point,
    so the least of their distances is the distance. Plain numpy (loading a model must not
    import scipy.optimize)."""
    from itertools import combinations

    P = np.asarray(points, float)
    x = np.asarray(x, float)
    best = float(np.min(np.linalg.norm(P - x, axis=1)))
    scale = max(1e-12, float(np.ptp(P, axis=0).max()))
    for k in range(2, min(4, len(P)) + 1):
        idx = np.array(list(combinations(range(len(P)), k)))
        S0 = P[idx[:, 0]]  # [m, 3]
        D = P[idx[:, 1:]] - S0[:, None, :]  # [m, k-1, 3] edges from the first point
        G = D @ D.transpose(0, 2, 1)  # [m, k-1, k-1]
        ok = np.abs(np.linalg.det(G)) > 1e-12 * scale ** (2 * (k - 1))  # degenerate: a smaller simplex covers it
        if not ok.any():
            continue
        D, G, S0 = D[ok], G[ok], S0[ok]
        t = np.linalg.solve(G, np.einsum("mij,mj->mi", D, x - S0)[..., None])[..., 0]  # [m, k-1]
        w0 = 1.0 - t.sum(axis=1)
        inside = (t >= -1e-12).all(axis=1) & (w0 >= -1e-12)
        if inside.any():
            proj = S0[inside] + np.einsum("mi,mij->mj", t[inside], D[inside])
            best = min(best, float(np.min(np.linalg.norm(proj - x, axis=1))))
    return best
