"""Clearance between the bodies of a suspension over its wheel envelope (coal, imported lazily).

Global frame ISO 8855 (x forward, y left, z up); SI inside, mm at the edges. Collision
geometry comes from the model's hardpoints (:mod:`kcsusp.bodies`), never from a topology's
names:

- every link or arm: a capsule of radius ``link_radius`` on each segment between its points;
- the knuckle: capsules of radius ``knuckle_radius`` from the wheel centre to each of its points;
- the tyre envelope: a cylinder of the wheel radius and width ``tyre_width`` on the spin axis,
  centred at the wheel centre (it rides on the knuckle);
- the coil spring: a cylinder of radius ``spring_radius`` between its seats;
- optional :class:`Obstacle` s fixed to the chassis (a body panel, a brake line, a test probe).

A pair of bodies that share a point at design (a ball joint, bushing, tree joint or spring
seat joins them; the tyre shares the knuckle's points) is never checked: such bodies touch by
construction. Distances are signed: coal returns the penetration depth as a negative distance
when two shapes overlap, so ``distance <= 0`` is a contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .bodies import CHASSIS, KNUCKLE, corner_parts, share_a_point, suspension_bodies
from .errors import InputError

DEFAULT_LINK_RADIUS = 0.012  # [m]
DEFAULT_KNUCKLE_RADIUS = 0.020  # [m]
DEFAULT_TYRE_WIDTH = 0.225  # [m]
DEFAULT_SPRING_RADIUS = 0.060  # [m]

TYRE, SPRING, OBSTACLE = "tyre", "spring", "obstacle"


@dataclass(frozen=True)
class Segment:
    """A capsule or cylinder of ``radius`` [m] between two endpoints, each a point fixed in a
    frame: ``oMf[frame].act(offset)`` (offsets [m] in the frame's axes)."""

    shape: str  # "capsule" | "cylinder"
    radius: float
    frame_a: int
    frame_b: int
    offset_a: tuple = (0.0, 0.0, 0.0)
    offset_b: tuple = (0.0, 0.0, 0.0)

    def endpoints(self, kin):
        a = kin.oMf[self.frame_a].act(np.asarray(self.offset_a, float))
        b = kin.oMf[self.frame_b].act(np.asarray(self.offset_b, float))
        return a, b


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A shape fixed to the chassis: a coal geometry (``coal.Sphere``, ``coal.Box``, ...)
    placed by a 4x4 homogeneous transform [m] in the global frame."""

    name: str
    geometry: object
    placement: np.ndarray = field(default_factory=lambda: np.eye(4))


@dataclass(frozen=True, eq=False)
class CollisionBody:
    """One body's collision shapes and the design points it is joined at (global) [m]."""

    name: str
    kind: str  # "link", "knuckle", "tyre", "spring", "obstacle"
    segments: tuple = ()
    anchors: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    obstacle: Obstacle | None = None


def shape_sizes(*, link_radius=DEFAULT_LINK_RADIUS, knuckle_radius=DEFAULT_KNUCKLE_RADIUS,
                tyre_width=DEFAULT_TYRE_WIDTH, spring_radius=DEFAULT_SPRING_RADIUS, link_radius_mm=None,
                knuckle_radius_mm=None, tyre_width_mm=None, spring_radius_mm=None) -> dict:
    """The collision shapes' sizes in SI from their ``_mm`` keywords or their deprecated SI
    names (:func:`kcsusp.api_units.si_input`: a metre or more is refused as a unit mistake);
    each must be a positive length."""
    from .api_units import si_input

    sizes = {"link_radius": si_input("link_radius", link_radius, link_radius_mm, si_default=DEFAULT_LINK_RADIUS),
             "knuckle_radius": si_input("knuckle_radius", knuckle_radius, knuckle_radius_mm,
                                        si_default=DEFAULT_KNUCKLE_RADIUS),
             "tyre_width": si_input("tyre_width", tyre_width, tyre_width_mm, si_default=DEFAULT_TYRE_WIDTH),
             "spring_radius": si_input("spring_radius", spring_radius, spring_radius_mm,
                                       si_default=DEFAULT_SPRING_RADIUS)}
    for what, v in sizes.items():
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"{what} must be a positive length, got {v!r} m")
    return sizes


def collision_bodies(susp, *, link_radius: float = DEFAULT_LINK_RADIUS,
                     knuckle_radius: float = DEFAULT_KNUCKLE_RADIUS, tyre_width: float = DEFAULT_TYRE_WIDTH,
                     spring_radius: float = DEFAULT_SPRING_RADIUS, obstacles=(), link_radius_mm: float | None = None,
                     knuckle_radius_mm: float | None = None, tyre_width_mm: float | None = None,
                     spring_radius_mm: float | None = None) -> tuple:
    """The :class:`CollisionBody` s of ``susp`` plus ``obstacles``: links as capsules of
    ``link_radius_mm`` [mm] (default 12), the knuckle's of ``knuckle_radius_mm`` (20), the
    tyre a cylinder ``tyre_width_mm`` wide (225), the spring a capsule of ``spring_radius_mm``
    (60). ``link_radius``, ... are the same in metres (deprecated)."""
    sizes = shape_sizes(link_radius=link_radius, knuckle_radius=knuckle_radius, tyre_width=tyre_width,
                        spring_radius=spring_radius, link_radius_mm=link_radius_mm,
                        knuckle_radius_mm=knuckle_radius_mm, tyre_width_mm=tyre_width_mm,
                        spring_radius_mm=spring_radius_mm)
    link_radius, knuckle_radius = sizes["link_radius"], sizes["knuckle_radius"]
    tyre_width, spring_radius = sizes["tyre_width"], sizes["spring_radius"]
    kin0 = susp.kinematics(susp.neutral())
    out = []
    anchors_of_joint = {}
    for body in suspension_bodies(susp).values():
        anchors_of_joint[body.joint] = body.points_world(kin0)
        if body.kind == CHASSIS or not body.segments:
            continue
        r = knuckle_radius if body.kind == KNUCKLE else link_radius
        segs = tuple(Segment("capsule", r, fa, fb) for fa, fb in body.segment_frames())
        out.append(CollisionBody(body.name, "knuckle" if body.kind == KNUCKLE else "link", segs,
                                 anchors_of_joint[body.joint]))
    for corner in corner_parts(susp):
        wheel = corner.wheel
        wc = wheel.centre_frame
        axis_world = kin0.oMi[wheel.joint].rotation @ wheel.spin_axis_local
        axis_in_wc = kin0.oMf[wc].rotation.T @ axis_world
        half = 0.5 * tyre_width * axis_in_wc
        tyre = Segment("cylinder", wheel.radius, wc, wc, tuple(-half), tuple(half))
        # the tyre rides on the knuckle: it is joined to whatever the knuckle is joined to
        out.append(CollisionBody(corner.tyre_name, TYRE, (tyre,), anchors_of_joint.get(
            wheel.joint, kin0.oMf[wc].translation[None, :])))
        sp = corner.spring
        if sp is not None:
            seats = np.array([kin0.oMf[sp.frame1].translation, kin0.oMf[sp.frame2].translation])
            out.append(CollisionBody(corner.spring_name, SPRING,
                                     (Segment("cylinder", spring_radius, sp.frame1, sp.frame2),), seats))
    names = {b.name for b in out}
    for ob in obstacles:
        if ob.name in names:
            raise InputError(f"obstacle name '{ob.name}' is already a body of the suspension "
                             f"(bodies: {', '.join(sorted(names))})")
        names.add(ob.name)
        out.append(CollisionBody(ob.name, OBSTACLE, (), np.zeros((0, 3)), ob))
    return tuple(out)


def body_pairs(bodies) -> list:
    """Pairs ``(a, b)`` of body names to check: every pair that does not share a point at
    design (obstacles share none), in the order of ``bodies``."""
    pairs = []
    for i, a in enumerate(bodies):
        for b in bodies[i + 1:]:
            if a.kind == OBSTACLE or b.kind == OBSTACLE or not share_a_point(a.anchors, b.anchors):
                pairs.append((a.name, b.name))
    return pairs


# ---------------------------------------------------------------------- coal

def _coal():
    try:
        import coal
    except ImportError as exc:  # pragma: no cover - coal is a dependency
        raise InputError(f"clearance needs the 'coal' package ({exc}); pip install coal") from None
    return coal


def _rotation_z_to(e):
    """A rotation matrix whose z axis is the unit vector ``e``."""
    import pinocchio as pin

    return pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), e).matrix()


def segment_shape(shape: str, radius: float, a, b):
    """A coal capsule or cylinder of ``radius`` [m] from point ``a`` to point ``b`` [m]
    (global): ``(geometry, coal.Transform3s)``. coal's shapes lie along their local z axis,
    centred, and take the full length ``|b - a|``."""
    coal = _coal()
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    L = float(np.linalg.norm(d))
    if shape not in ("capsule", "cylinder"):
        raise InputError(f"unknown segment shape '{shape}' (known: capsule, cylinder)")
    if L < 1e-12:
        geom = coal.Sphere(radius) if shape == "capsule" else coal.Cylinder(radius, 1e-9)
        R = np.eye(3)
    else:
        geom = coal.Capsule(radius, L) if shape == "capsule" else coal.Cylinder(radius, L)
        R = _rotation_z_to(d / L)
    return geom, coal.Transform3s(R, 0.5 * (a + b))


def shape_distance(shape_a, shape_b):
    """Signed distance [m] between two placed coal shapes ``(geometry, Transform3s)`` and
    the nearest points on each (global) [m]; negative: penetration depth."""
    coal = _coal()
    res = coal.DistanceResult()
    d = coal.distance(shape_a[0], shape_a[1], shape_b[0], shape_b[1], coal.DistanceRequest(), res)
    return float(d), np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2())


def _placed_shapes(body: CollisionBody, kin):
    """``[(coal geometry, coal.Transform3s), ...]`` of a body at a configuration."""
    if body.obstacle is not None:
        coal = _coal()
        M = np.asarray(body.obstacle.placement, float)
        return [(body.obstacle.geometry, coal.Transform3s(M[:3, :3].copy(), M[:3, 3].copy()))]
    return [segment_shape(s.shape, s.radius, *s.endpoints(kin)) for s in body.segments]


def pair_distances(susp, bodies, pairs, q) -> dict:
    """Signed minimum distance of each pair at configuration ``q`` (or an Equilibrium):
    ``{(a, b): (distance [m], nearest point on a, nearest point on b)}`` (points global [m];
    negative distance: penetration depth)."""
    q = getattr(q, "q", q)
    kin = susp.kinematics(q)
    by_name = {b.name: b for b in bodies}
    placed = {}
    out = {}
    for a, b in pairs:
        for n in (a, b):
            if n not in placed:
                placed[n] = _placed_shapes(by_name[n], kin)
        best = (math.inf, None, None)
        for sa in placed[a]:
            for sb in placed[b]:
                d = shape_distance(sa, sb)
                if d[0] < best[0]:
                    best = d
        out[(a, b)] = best
    return out


# ---------------------------------------------------------------------- sweep

@dataclass(frozen=True, eq=False)
class ClearanceResult:
    """A clearance sweep over a wheel-travel x rack-travel grid.

    ``table``: one row per checked pair (``body_a``, ``body_b``, ``min_distance_mm``,
    ``wheel_travel_mm``, ``rack_mm`` where the minimum occurs, ``contact`` when
    ``min_distance_mm <= 0``), closest pair first. ``points``: one row per grid point
    (``wheel_travel_mm``, ``rack_mm``, ``converged``, ``status``, ``message``).
    ``distances``: one row per converged grid point and pair (``distance_mm``).
    """

    suspension: object
    table: object
    points: object
    distances: object
    bodies: tuple

    @property
    def failed(self):
        """The grid points without an equilibrium (rows of ``points``)."""
        return self.points[~self.points["converged"]]

    @property
    def closest(self):
        """The closest pair ``(a, b)`` over the sweep (None when no point converged)."""
        t = self.table.dropna(subset=["min_distance_mm"])
        if t.empty:
            return None
        r = t.iloc[0]
        return (r["body_a"], r["body_b"])


def grid_equilibria(susp, travels_m, racks_m, *, progress=None) -> dict:
    """``{(wheel travel [m], rack travel [m]): Equilibrium}`` over the grid: for each rack
    travel, the rig holds the wheel centre at each travel, swept from the travel nearest
    design outwards both ways (warm-started; a failed point is kept with its reason)."""
    from .solve import sweep_wheel_travel

    travels = sorted(float(t) for t in travels_m)
    if susp.rack is None:
        if any(r != 0.0 for r in racks_m):
            raise InputError(f"model '{susp.name}' has no steering rack: give rack travel 0 only")
    limit = math.inf if susp.rack is None else susp.rack.travel_limit
    for r in racks_m:
        if abs(r) > limit * (1 + 1e-12):
            raise InputError(f"rack travel {r * 1e3:.4g} mm is beyond the rack's travel limit of "
                             f"+/-{limit * 1e3:.4g} mm")
    out = {}
    if not travels:
        return out
    i0 = int(np.argmin(np.abs(travels)))
    up, down = travels[i0:], travels[i0::-1]
    for r in racks_m:
        for seq in (up, down):
            for t, res in zip(seq, sweep_wheel_travel(susp, seq, rack_travel=float(r))):
                out[(t, float(r))] = res
            if progress is not None:
                progress.update(len(seq))
    return out


def sweep(susp, *, travels_m=None, racks_m=None, obstacles=(), link_radius: float = DEFAULT_LINK_RADIUS,
          knuckle_radius: float = DEFAULT_KNUCKLE_RADIUS, tyre_width: float = DEFAULT_TYRE_WIDTH,
          spring_radius: float = DEFAULT_SPRING_RADIUS, progress=None, travels_mm=None, racks_mm=None,
          link_radius_mm: float | None = None, knuckle_radius_mm: float | None = None,
          tyre_width_mm: float | None = None, spring_radius_mm: float | None = None) -> ClearanceResult:
    """Minimum distance of every pair of bodies not joined directly over the grid of wheel
    travels ``travels_mm`` [mm] (rig holds the wheel centre, + bump) and rack travels
    ``racks_mm`` [mm] (+ the rack's displacement along its axis; default: 0 only). Shapes as in
    :func:`collision_bodies` (``*_mm``). A grid point without an equilibrium is recorded with
    its reason and skipped. ``travels_m``, ``racks_m``, ``link_radius``, ... are the same in
    metres (deprecated; a metre or more is refused as a unit mistake)."""
    import pandas as pd

    from .api_units import si_input

    travels_m = si_input("travels_m", travels_m, travels_mm)
    racks_m = si_input("racks_m", racks_m, racks_mm)
    if travels_m is None:
        raise InputError("clearance.sweep: give travels_mm [mm]")
    racks_m = [0.0] if racks_m is None else racks_m
    bodies = collision_bodies(susp, link_radius=link_radius, knuckle_radius=knuckle_radius,
                              tyre_width=tyre_width, spring_radius=spring_radius, obstacles=obstacles,
                              link_radius_mm=link_radius_mm, knuckle_radius_mm=knuckle_radius_mm,
                              tyre_width_mm=tyre_width_mm, spring_radius_mm=spring_radius_mm)
    pairs = body_pairs(bodies)
    sols = grid_equilibria(susp, travels_m, racks_m, progress=progress)
    point_rows, dist_rows = [], []
    best = {p: (math.inf, math.nan, math.nan) for p in pairs}
    for r in racks_m:
        for t in sorted(float(x) for x in travels_m):
            res = sols[(t, float(r))]
            t_mm, r_mm = t * 1e3, float(r) * 1e3
            point_rows.append({"wheel_travel_mm": t_mm, "rack_mm": r_mm, "converged": bool(res.converged),
                               "status": res.status, "message": res.message})
            if not res.converged:
                continue
            for p, (d, _, _) in pair_distances(susp, bodies, pairs, res.q).items():
                dist_rows.append({"wheel_travel_mm": t_mm, "rack_mm": r_mm, "body_a": p[0], "body_b": p[1],
                                  "distance_mm": d * 1e3})
                if d < best[p][0]:
                    best[p] = (d, t_mm, r_mm)
    rows = []
    for (a, b), (d, t_mm, r_mm) in best.items():
        finite = math.isfinite(d)
        rows.append({"body_a": a, "body_b": b, "min_distance_mm": d * 1e3 if finite else math.nan,
                     "wheel_travel_mm": t_mm, "rack_mm": r_mm, "contact": bool(finite and d <= 0.0)})
    table = pd.DataFrame(rows, columns=["body_a", "body_b", "min_distance_mm", "wheel_travel_mm", "rack_mm",
                                        "contact"])
    table = table.sort_values("min_distance_mm", kind="stable", na_position="last").reset_index(drop=True)
    points = pd.DataFrame(point_rows, columns=["wheel_travel_mm", "rack_mm", "converged", "status", "message"])
    distances = pd.DataFrame(dist_rows, columns=["wheel_travel_mm", "rack_mm", "body_a", "body_b", "distance_mm"])
    return ClearanceResult(susp, table, points, distances, bodies)


def format_table(result: ClearanceResult) -> str:
    """The pair table as text (mm), contacts flagged, failed grid points listed."""
    t = result.table
    w = max([len("body a")] + [len(str(n)) for n in (*t["body_a"], *t["body_b"])]) + 2
    lines = [f"{'body a':<{w}}{'body b':<{w}}{'min distance [mm]':>19}{'at travel [mm]':>16}{'rack [mm]':>11}"
             "  contact"]
    for _, r in t.iterrows():
        d = r["min_distance_mm"]
        ds = "no equilibrium" if not math.isfinite(d) else f"{d:.2f}"
        flag = "CONTACT" if r["contact"] else "-"
        lines.append(f"{r['body_a']:<{w}}{r['body_b']:<{w}}{ds:>19}{r['wheel_travel_mm']:>16.1f}"
                     f"{r['rack_mm']:>11.1f}  {flag}")
    n, failed = len(result.points), result.failed
    lines.append("")
    lines.append(f"{n - len(failed)} of {n} grid points solved; {int(t['contact'].sum())} pairs in contact "
                 "(distance <= 0: the shapes overlap by that depth)")
    for _, r in failed.iterrows():
        lines.append(f"  no equilibrium at travel {r['wheel_travel_mm']:+g} mm, rack {r['rack_mm']:+g} mm: "
                     f"{r['status']}: {r['message']}")
    return "\n".join(lines)


def parse_range_mm(text: str, *, what: str) -> list:
    """``"start:stop:step"`` (stop included), ``"a,b,c"`` or one value, in mm -> metres."""
    text = text.strip()
    try:
        if ":" in text:
            parts = [float(x) for x in text.split(":")]
            if len(parts) != 3:
                raise ValueError
            start, stop, step = parts
            if not (step > 0 and stop >= start):
                raise InputError(f"{what} range '{text}': need start <= stop and a positive step [mm]")
            n = int(math.floor((stop - start) / step + 1e-9)) + 1
            if n > 10000:
                raise InputError(f"{what} range '{text}' has {n} points (at most 10000)")
            values = [start + i * step for i in range(n)]
        else:
            values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise InputError(f"{what} '{text}' is not a range start:stop:step or a list a,b,c in mm") from None
    if not values or not all(math.isfinite(v) for v in values):
        raise InputError(f"{what} '{text}' gives no finite values")
    return [round(v, 9) * 1e-3 for v in values]


#: the public API of this module (docs/python-api.md)
__all__ = [
    "sweep", "collision_bodies", "format_table", "ClearanceResult"
]
