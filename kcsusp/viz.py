"""3D viewer of a suspension corner in Meshcat: the bodies, wheel, spring, bushings and
forces at one equilibrium or along a sweep, as a live viewer, a standalone HTML file or a
notebook cell. meshcat is imported inside the functions that need it.

Global frame ISO 8855 (x forward, y left, z up), SI (metres in the scene, forces drawn at
a fixed scale per scene). The scene is built from the model's frames and bodies
(:mod:`kcsusp.bodies`), never from a topology's names:

- every moving body is one node ``/meshcat/kcsusp/pose/<body>`` placed by its joint
  placement, with thick segments (cylinders and ball ends) between its points, its hardpoints
  as small spheres (and names on request) and the bushings whose frame I it carries (a triad
  in the bushing frame);
- the knuckle carries the tyre (a ring of the wheel radius on the spin axis) and the rim;
- the chassis carries a marker at every mount;
- the spring is a coil (a polyline helix) between its seats, inside a faint cylinder of the
  clearance envelope;
- forces are arrows (lines) of a common scale: the force each ball joint applies to its
  second body, the load the suspension puts on the chassis at each mount (each bushing, the
  spring seat, the rack), the rig force at the wheel centre and the applied wheel load;
- a moved pose is drawn over a semi-transparent ghost of the design pose
  (``/meshcat/kcsusp/ghost``); a sweep plays as a Meshcat animation (its time slider, and a
  slider in the sweep's own unit in the standalone file).

The standalone HTML is written without a server: :class:`_OfflineWindow` keeps the scene
tree exactly as meshcat's server does and packs the same page (``Visualizer.static_html``).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .bodies import CHASSIS, KNUCKLE, corner_parts, suspension_bodies
from .clearance import (DEFAULT_KNUCKLE_RADIUS, DEFAULT_LINK_RADIUS, DEFAULT_SPRING_RADIUS,
                        DEFAULT_TYRE_WIDTH)
from .errors import InputError

TESTS = ("bounce", "steer", "lateral", "roll")
BOUNCE_TRAVELS_MM = tuple(float(t) for t in range(-80, 81, 5))
STEER_FRACTION = 0.8  # steer sweep: +/- this fraction of the rack travel limit
STEER_STEPS = 33
ROOT = "kcsusp"

COLOURS = {
    "link": 0x3d7cc9, "knuckle": 0x9a9a9a, "tyre": 0x262626, "rim": 0xc8c8c8, "spring": 0xd69e00,
    "envelope": 0xd69e00, "rack": 0x707070, "mount": 0x303030, "hardpoint": 0xfafafa, "bushing": 0xff8c1a,
    "ghost": 0x7f9fbf, "highlight": 0xe0201b, "reaction": 0xd62728, "ball": 0x9b30d9, "load": 0x2ca02c,
    "rig": 0x1f77b4, "clearance": 0xe0201b,
}
FORCE_ARROW_LENGTH = 0.25  # [m] drawn length of the largest force in the scene
GHOST_OPACITY = 0.25


# ---------------------------------------------------------------------- meshcat plumbing

def _meshcat():
    try:
        import meshcat
        import meshcat.geometry  # noqa: F401
        import meshcat.animation  # noqa: F401
    except ImportError as exc:
        raise InputError(f"the viewer needs the 'meshcat' package ({exc}); pip install meshcat") from None
    return meshcat


def _packb(data) -> bytes:
    """``umsgpack.packb(data)``, the bytes meshcat's page reads, from the compiled ``msgpack``
    when it is installed (a tenth of the time; its typed arrays handed over as the same
    extension records), else from ``umsgpack``."""
    import umsgpack

    try:
        import msgpack
    except ImportError:  # pragma: no cover - the pure-Python packer
        return umsgpack.packb(data)

    def ext(obj):
        if isinstance(obj, umsgpack.Ext):
            return msgpack.ExtType(obj.type, obj.data)
        raise TypeError(f"cannot pack {type(obj).__name__}")

    try:
        return msgpack.packb(data, default=ext, use_bin_type=True)
    except (TypeError, ValueError, OverflowError):  # what msgpack does not take, umsgpack may
        return umsgpack.packb(data)


class _OfflineWindow:
    """A meshcat viewer window without a server.

    It stores every command in a scene tree the way ``meshcat.servers.zmqserver`` does, so
    ``Visualizer.static_html()`` returns the same standalone page the server would, and it
    keeps the commands in order so that they can be replayed into a live server.
    """

    web_url = None

    def __init__(self):
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()
        self.commands = []
        self.controls = []  # commands the viewer page understands but the tree does not keep

    def send(self, command):
        from meshcat.servers.tree import SceneTree, find_node

        data = command.lower()
        self.commands.append(command)
        packed = _packb(data)
        kind = data["type"]
        if kind == "set_control":
            self.controls.append(packed)
            return
        path = [p for p in data.get("path", "").split("/") if p]
        if kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()
            return
        node = find_node(self.tree, path)
        if kind == "set_object":
            node.object = packed
            node.properties = []
        elif kind == "set_transform":
            node.transform = packed
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed

    def get_scene(self) -> str:
        import base64
        import os

        import meshcat
        from meshcat.servers.tree import walk

        def create_command(blob):  # as meshcat.servers.zmqserver.create_command
            return ('\nfetch("data:application/octet-binary;base64,' + base64.b64encode(blob).decode("utf-8")
                    + '")\n    .then(res => res.arrayBuffer())\n'
                    '    .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));\n')

        blobs = []
        for node in walk(self.tree):
            if node.object is not None:
                blobs.append(node.object)
            blobs.extend(node.properties)
            if node.transform is not None:
                blobs.append(node.transform)
            if node.animation is not None:
                blobs.append(node.animation)
        blobs.extend(self.controls)
        commands = "".join(create_command(b) for b in blobs)
        with open(os.path.join(os.path.dirname(meshcat.__file__), "viewer", "dist", "main.min.js")) as f:
            mainjs = f.read()
        return _PAGE.format(mainminjs=mainjs, commands=commands)

    def open(self):
        raise InputError("an offline scene has no server to open; write it with View.save() "
                         "or serve it with View.serve()")


# the page meshcat's server writes for static_html (meshcat.servers.zmqserver), verbatim in
# structure: the viewer bundle, then one fetch per scene command
_PAGE = """<!DOCTYPE html>
<html>
    <head> <meta charset=utf-8> <title>kcsusp - MeshCat</title> </head>
    <body>
        <div id="meshcat-pane">
        </div>
        <script>
            {mainminjs}
        </script>
        <script>
            var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
            {commands}
        </script>
         <style>
            body {{margin: 0; }}
            #meshcat-pane {{
                width: 100vw;
                height: 100vh;
                overflow: hidden;
            }}
        </style>
        <script id="embedded-json"></script>
    </body>
</html>
"""


class _SetControl:
    """A slider in the viewer's control panel (the page's ``set_control`` command)."""

    def __init__(self, name, callback, value, lo, hi, step):
        self.name, self.callback, self.value, self.lo, self.hi, self.step = name, callback, value, lo, hi, step

    def lower(self):
        return {"type": "set_control", "name": self.name, "callback": self.callback, "value": self.value,
                "min": self.lo, "max": self.hi, "step": self.step}


class _SetAnimation:
    """``set_animation`` with a loop mode (meshcat-python 0.3 sends play and repetitions only)."""

    def __init__(self, animation, *, play=True, repetitions=1_000_000, loop_mode=2202):
        self.animation, self.play, self.repetitions, self.loop_mode = animation, play, repetitions, loop_mode

    def lower(self):
        return {"type": "set_animation", "animations": self.animation.lower(), "path": "",
                "options": {"play": self.play, "repetitions": self.repetitions, "loopMode": self.loop_mode}}


def _geometry_classes():
    """Scene elements meshcat-python 0.3 lacks but its viewer page draws: a torus and a
    text sprite (the page's ``_text`` canvas texture)."""
    g = _meshcat().geometry

    class Torus(g.Geometry):
        def __init__(self, radius, tube):
            super().__init__()
            self.radius, self.tube = radius, tube

        def lower(self, object_data):
            return {"uuid": self.uuid, "type": "TorusGeometry", "radius": self.radius, "tube": self.tube,
                    "radialSegments": 16, "tubularSegments": 64, "arc": 2 * math.pi}

    class TextTexture(g.Texture):
        def __init__(self, text, font_size=64, font_face="sans-serif"):
            super().__init__()
            self.text, self.font_size, self.font_face = text, font_size, font_face

        def lower(self, object_data):
            return {"uuid": self.uuid, "type": "_text", "text": self.text, "font_size": self.font_size,
                    "font_face": self.font_face}

    class SpriteMaterial(g.Material):
        def __init__(self, texture):
            super().__init__()
            self.texture = texture

        def lower(self, object_data):
            return {"uuid": self.uuid, "type": "SpriteMaterial", "color": 0xffffff, "transparent": True,
                    "depthTest": False, "map": self.texture.lower_in_object(object_data)}

    class TextSprite(g.Object):
        """A camera-facing label; its size is the node's scale [m]. (An ``Object``, so that
        ``set_object`` takes it as it is.)"""

        def __init__(self, text):
            g.SceneElement.__init__(self)
            self.geometry = None
            self.material = SpriteMaterial(TextTexture(text))

        def lower(self):
            data = {"metadata": {"version": 4.5, "type": "Object"}, "geometries": [], "materials": [],
                    "textures": [], "images": [],
                    "object": {"uuid": self.uuid, "type": "Sprite", "material": self.material.uuid,
                               "renderOrder": 10}}
            self.material.lower_in_object(data)
            return data

    return Torus, TextSprite


# ---------------------------------------------------------------------- small geometry

def _rot_from_to(u, v) -> np.ndarray:
    u = np.asarray(u, float) / np.linalg.norm(u)
    v = np.asarray(v, float) / np.linalg.norm(v)
    return pin.Quaternion.FromTwoVectors(u, v).matrix()


def _homogeneous(R=None, p=None, scale=None) -> np.ndarray:
    M = np.eye(4)
    if R is not None:
        M[:3, :3] = R
    if scale is not None:
        M[:3, :3] = M[:3, :3] @ np.diag(scale)
    if p is not None:
        M[:3, 3] = p
    return M


def _helix(turns: int = 7, radius: float = DEFAULT_SPRING_RADIUS, per_turn: int = 24) -> np.ndarray:
    """A coil of unit length along z from 0 to 1 [3, n] (closed end turns)."""
    n = turns * per_turn + 1
    phi = np.linspace(0.0, 2 * math.pi * turns, n)
    s = np.linspace(0.0, 1.0, n)
    return np.vstack([radius * np.cos(phi), radius * np.sin(phi), s]).astype(np.float32)


# ---------------------------------------------------------------------- poses

@dataclass(frozen=True, eq=False)
class _Frames:
    """What one scene shows: the equilibria (one per animation frame) and the slider."""

    equilibria: list
    values: list  # slider value per frame (mm)
    label: str | None
    failed: list = field(default_factory=list)  # messages of sweep points without equilibrium


def sweep_for_test(susp, test: str) -> _Frames:
    """The equilibria of a viewer test: ``bounce`` (the rig holds the wheel centre at
    -80..+80 mm, 5 mm steps) or ``steer`` (rack travel over +/-0.8 of its limit at design
    height). Points without an equilibrium are left out and reported."""
    from .clearance import grid_equilibria

    if test == "bounce":
        values = list(BOUNCE_TRAVELS_MM)
        sols = grid_equilibria(susp, [v * 1e-3 for v in values], [0.0])
        results = [sols[(v * 1e-3, 0.0)] for v in values]
        label = "wheel travel [mm]"
    elif test == "steer":
        if susp.rack is None:
            raise InputError(f"model '{susp.name}' has no steering rack: the steer test needs one")
        lim = STEER_FRACTION * susp.rack.travel_limit
        values = [round(v, 6) for v in np.linspace(-lim, lim, STEER_STEPS) * 1e3]
        results = _steer_sweep(susp, [v * 1e-3 for v in values])
        label = "rack travel [mm]"
    elif test in ("lateral", "roll"):
        from . import rig

        if test == "roll":
            if not susp.is_axle:
                raise InputError("the roll test needs an axle: give a hardpoint file to 'kcsusp view MODEL.toml "
                                 "--test roll' (it builds the axle), or kcsusp.axle.load_axle(...) in Python")
            tr = rig.roll(susp)
            label = "roll angle [deg]"
        else:
            if susp.is_axle:
                raise InputError("the lateral viewer test is a single-corner test: give a corner model")
            tr = rig.lateral(susp)
            label = "lateral force [N]"
        values = [r[tr.x] for r in tr.rows]
        results = [e if e is not None else _Failed(r["status"], r["message"]) for e, r in zip(tr.equilibria, tr.rows)]
    else:
        raise InputError(f"unknown viewer test '{test}' (known: {', '.join(TESTS)})")
    unit = label.split("[")[-1].rstrip("]")
    eqs, vals, failed = [], [], []
    for v, res in zip(values, results):
        if res.converged:
            eqs.append(res)
            vals.append(v)
        else:
            failed.append(f"{label.split(' [')[0]} {v:+g} {unit}: {res.status}: {res.message}")
    if not eqs:
        raise InputError(f"the {test} sweep of '{susp.name}' found no equilibrium: {failed[0]}")
    return _Frames(eqs, vals, label, failed)


@dataclass
class _Failed:
    """A sweep point without an equilibrium (status and reason only)."""

    status: str
    message: str
    converged: bool = False


def _steer_sweep(susp, racks_m) -> list:
    """Rack travel sweep at design wheel-centre height, from the value nearest 0 outwards
    both ways, warm-started."""
    from .solve import solve

    out = [None] * len(racks_m)
    i0 = int(np.argmin(np.abs(racks_m)))
    for order in (range(i0, len(racks_m)), range(i0, -1, -1)):
        warm = None
        for i in order:
            res = out[i] if out[i] is not None else solve(susp, rack_travel=float(racks_m[i]), wheel_travel=0.0,
                                                         warm_start=warm)
            out[i] = res
            if res.converged:
                warm = res
    return out


def _frames_for(target, test) -> tuple:
    """``(suspension, _Frames, moved)`` for a Suspension, an Equilibrium or a list of them."""
    from .model import Suspension

    if isinstance(target, Suspension):
        susp = target
        if test is None:
            return susp, _Frames([None], [0.0], None), False
        return susp, sweep_for_test(susp, test), True
    if isinstance(target, (list, tuple)):
        eqs = [e for e in target if e.converged]
        if not eqs:
            raise InputError("none of the equilibria given to the viewer converged")
        failed = [f"{e.status}: {e.message}" for e in target if not e.converged]
        return eqs[0].suspension, _Frames(eqs, list(range(len(eqs))), "sweep point", failed), True
    if hasattr(target, "suspension") and hasattr(target, "q"):
        if test is not None:
            return _frames_for(target.suspension, test)
        if not target.converged:
            raise InputError(f"the equilibrium to view did not converge ({target.status}): {target.message}")
        return target.suspension, _Frames([target], [0.0], None), True
    raise InputError(f"cannot view a {type(target).__name__}: give a Suspension, an Equilibrium or a list of them")


def _forces(eq) -> dict:
    """``{key: (kind, point [m], force [N])}`` drawn at one equilibrium (global)."""
    out = {}
    if eq is None:
        return out
    for r in eq.joint_reactions():
        out[f"ball/{r['joint']}"] = ("ball", r["point"], r["force"])
    for r in eq.chassis_reactions():
        out[f"chassis/{r['joint']}"] = ("reaction", r["point"], r["force"])
    kin = eq.kinematics()
    for b in eq.suspension.bushings:
        if b.mount is None:  # a bushing between two moving bodies: force on body B at frame J
            fb = b.wrenches(kin)[0][1]
            out[f"bushing/{b.name}"] = ("reaction", kin.oMf[b.frame_j].translation.copy(), fb)
    views = eq.corners() if callable(getattr(eq, "corners", None)) else [eq]
    for c in views:
        tag = f"/{c.corner.name}" if len(views) > 1 else ""
        if c.rig_force is not None:
            out[f"rig{tag}"] = ("rig", c.wheel_centre, np.array([0.0, 0.0, c.rig_force]))
        f, _, p = c.applied_wrench()
        if np.linalg.norm(f) > 1e-9:
            out[f"load{tag}"] = ("load", p, f)
    return out


# ---------------------------------------------------------------------- the scene

@dataclass(eq=False)
class View:
    """A built scene: ``vis`` (a meshcat Visualizer on an offline window), what it shows and
    what was left out. ``save(path)`` writes the standalone HTML; ``serve()`` replays it into
    a live meshcat server; in a notebook it displays itself inline."""

    vis: object
    suspension: object
    frames: int
    slider: str | None
    failed: list
    closest: tuple | None = None  # (body a, body b, min distance [m])
    height: int = 500

    def html(self) -> str:
        """The scene as one standalone HTML page (Meshcat's static HTML)."""
        return self.vis.static_html()

    def save(self, path) -> Path:
        """Write :meth:`html` to ``path``; returns the path."""
        path = Path(path)
        path.write_text(self.html(), encoding="utf-8")
        return path

    def serve(self, *, open_browser: bool = True):
        """Start a meshcat server, send it the scene and (optionally) open a browser on it.
        Returns the live ``meshcat.Visualizer`` (its server lives as long as this process)."""
        meshcat = _meshcat()
        live = meshcat.Visualizer()
        for cmd in self.vis.window.commands:
            if not isinstance(cmd, _SetControl):  # the server does not relay custom controls
                live.window.send(cmd)
        if open_browser:
            live.open()
        return live

    def _repr_html_(self):
        return self.vis.render_static(height=self.height)._repr_html_()


def build_view(target, *, test: str | None = None, labels: bool = False, forces: bool = True,
               ghost: bool = True, closest: bool = False, link_radius: float = DEFAULT_LINK_RADIUS,
               knuckle_radius: float = DEFAULT_KNUCKLE_RADIUS, tyre_width: float = DEFAULT_TYRE_WIDTH,
               spring_radius: float = DEFAULT_SPRING_RADIUS, fps: float = 12.0, link_radius_mm: float | None = None,
               knuckle_radius_mm: float | None = None, tyre_width_mm: float | None = None,
               spring_radius_mm: float | None = None) -> View:
    """Build the Meshcat scene of ``target`` (a Suspension: its design pose, or the sweep
    ``test`` = ``bounce`` | ``steer``; an Equilibrium; or a list of Equilibria to animate).

    ``labels`` names every hardpoint; ``forces`` draws force arrows; ``ghost`` draws the
    design pose under a moved one; ``closest`` colours the closest pair of bodies not joined
    directly over the frames shown (coal) and draws the gap. ``link_radius_mm``,
    ``knuckle_radius_mm``, ``tyre_width_mm``, ``spring_radius_mm`` [mm] as in
    :func:`kcsusp.clearance.collision_bodies` (``link_radius``, ... the same in metres,
    deprecated). ``fps``: frames per second of an animation.
    """
    from .clearance import shape_sizes

    sizes = shape_sizes(link_radius=link_radius, knuckle_radius=knuckle_radius, tyre_width=tyre_width,
                        spring_radius=spring_radius, link_radius_mm=link_radius_mm,
                        knuckle_radius_mm=knuckle_radius_mm, tyre_width_mm=tyre_width_mm,
                        spring_radius_mm=spring_radius_mm)
    link_radius, knuckle_radius = sizes["link_radius"], sizes["knuckle_radius"]
    tyre_width, spring_radius = sizes["tyre_width"], sizes["spring_radius"]
    meshcat = _meshcat()
    g = meshcat.geometry
    Torus, TextSprite = _geometry_classes()
    susp, fr, moved = _frames_for(target, test)
    eqs = fr.equilibria
    qs = [susp.neutral() if e is None else e.q for e in eqs]
    vis = meshcat.Visualizer(window=_OfflineWindow())
    root = vis[ROOT]
    bodies = suspension_bodies(susp)
    corners = corner_parts(susp)
    sprung = [c for c in corners if c.spring is not None]
    kin0 = susp.kinematics(susp.neutral())
    kins = [susp.kinematics(q) for q in qs]

    highlight = set()
    gap = None
    if closest:
        highlight, gap, closest_info = _closest_pair(susp, qs, link_radius=link_radius, knuckle_radius=knuckle_radius,
                                                     tyre_width=tyre_width, spring_radius=spring_radius)
    else:
        closest_info = None

    def material(kind, name=None, *, opacity=1.0, ghosted=False):
        if ghosted:
            return g.MeshLambertMaterial(color=COLOURS["ghost"], opacity=GHOST_OPACITY, depthWrite=False)
        colour = COLOURS["highlight"] if name in highlight else COLOURS[kind]
        return g.MeshLambertMaterial(color=colour, opacity=opacity)

    def draw_body(node, body, *, ghosted):
        """Segments, ball ends and (for the knuckle) the wheel, in the body's joint frame."""
        kind = "knuckle" if body.kind == KNUCKLE else "link"
        r = knuckle_radius if body.kind == KNUCKLE else link_radius
        pts = body.points_local
        for k, (i, j) in enumerate(body.segments):
            a, b = pts[i], pts[j]
            L = float(np.linalg.norm(b - a))
            if L < 1e-9:
                continue
            seg = node[f"segment_{k}"]
            seg.set_object(g.Cylinder(L, r), material(kind, body.name, ghosted=ghosted))
            seg.set_transform(_homogeneous(_rot_from_to([0, 1, 0], b - a), 0.5 * (a + b)))
        if len(body.segments):
            for i, p in enumerate(pts):
                end = node[f"end_{i}"]
                end.set_object(g.Sphere(1.5 * r), material(kind, body.name, ghosted=ghosted))
                end.set_transform(_homogeneous(p=p))
        if susp.rack is not None and body.joint == susp.rack.joint and not body.segments:
            axis = kin0.oMi[body.joint].rotation.T @ susp.rack.axis_world
            rod = node["rack"]
            rod.set_object(g.Cylinder(2 * susp.rack.travel_limit, 0.6 * link_radius * 2),
                           material("rack", body.name, ghosted=ghosted))
            rod.set_transform(_homogeneous(_rot_from_to([0, 1, 0], axis), pts[0] if len(pts) else None))
        if body.kind == KNUCKLE:
            for corner in corners:
                if corner.wheel.joint == body.joint:
                    draw_wheel(node, corner, ghosted=ghosted)

    def draw_wheel(node, corner, *, ghosted):
        w = corner.wheel
        oMk0 = kin0.oMi[w.joint]
        centre = oMk0.actInv(kin0.oMf[w.centre_frame].translation)
        axis = w.spin_axis_local
        R, W = w.radius, tyre_width
        rim_r = 0.65 * R
        tube = 0.5 * (R - rim_r)
        tyre = node["tyre"]
        tyre.set_object(Torus(R - tube, tube), material("tyre", corner.tyre_name, ghosted=ghosted))
        tyre.set_transform(_homogeneous(_rot_from_to([0, 0, 1], axis), centre, scale=[1, 1, 0.5 * W / tube]))
        rim = node["rim"]
        rim.set_object(g.Cylinder(0.8 * W, rim_r), g.MeshLambertMaterial(
            color=COLOURS["ghost" if ghosted else "rim"], opacity=0.1 if ghosted else 0.3, depthWrite=False))
        rim.set_transform(_homogeneous(_rot_from_to([0, 1, 0], axis), centre))

    def draw_spring(node, corner, *, ghosted):
        hot = corner.spring_name in highlight
        node["coil"].set_object(g.Line(g.PointsGeometry(_helix(radius=spring_radius)), g.LineBasicMaterial(
            color=COLOURS["ghost" if ghosted else ("highlight" if hot else "spring")],
            opacity=0.5 if ghosted else 1.0)))
        env = node["envelope"]
        env.set_object(g.Cylinder(1.0, spring_radius), g.MeshLambertMaterial(
            color=COLOURS["highlight" if hot else "envelope"],
            opacity=0.06 if ghosted else 0.18, depthWrite=False))
        env.set_transform(_homogeneous(_rot_from_to([0, 1, 0], [0, 0, 1]), [0, 0, 0.5]))

    def spring_pose(kin, spring):
        p1 = kin.oMf[spring.frame1].translation
        p2 = kin.oMf[spring.frame2].translation
        d = p2 - p1
        L = float(np.linalg.norm(d))
        return _homogeneous(_rot_from_to([0, 0, 1], d), p1), L

    moving = [b for b in bodies.values() if b.kind != CHASSIS]
    pose = root["pose"]
    for body in moving:
        draw_body(pose[body.name], body, ghosted=False)
        pose[body.name].set_transform(kins[0].oMi[body.joint].homogeneous)
    for corner in sprung:
        draw_spring(pose[corner.spring_name], corner, ghosted=False)
        M, L = spring_pose(kins[0], corner.spring)
        pose[corner.spring_name].set_transform(M @ np.diag([1, 1, L, 1]))

    # chassis: mount markers and the bushings it carries
    chassis = next(b for b in bodies.values() if b.kind == CHASSIS)
    marks = [p for p, n in zip(chassis.points_local, chassis.point_names) if n != chassis.name]
    for m in susp.mounts:
        if all(np.linalg.norm(np.asarray(m.point) - p) > 1e-6 for p in marks):
            marks.append(np.asarray(m.point, float))
    for i, p in enumerate(marks):
        mk = pose["chassis"][f"mount_{i}"]
        mk.set_object(g.Box([0.035, 0.035, 0.035]), material("mount"))
        mk.set_transform(_homogeneous(p=p))

    # hardpoints (small spheres, optional labels) and bushings, on the body that carries them
    body_of_joint = {b.joint: b.name for b in bodies.values()}
    for name, fid in susp.hardpoints.items():
        j = susp.model.frames[fid].parentJoint
        p = kin0.oMi[j].actInv(kin0.oMf[fid].translation)
        node = pose[body_of_joint[j]]
        hp = node["hardpoints"][name]
        hp.set_object(g.Sphere(0.008), material("hardpoint"))
        hp.set_transform(_homogeneous(p=p))
        if labels:
            lab = node["labels"][name]
            lab.set_object(TextSprite(name))
            lab.set_transform(_homogeneous(p=p + np.array([0.0, 0.0, 0.035]), scale=[0.16, 0.16, 0.16]))
    for b in susp.bushings:
        node = pose[body_of_joint[b.joint_a]]["bushings"][b.name]
        node.set_transform(kin0.oMi[b.joint_a].actInv(kin0.oMf[b.frame_i]).homogeneous)
        node["triad"].set_object(g.triad(0.07))
        node["sleeve"].set_object(g.Sphere(0.022), material("bushing", opacity=0.7))

    if ghost and moved:
        gh = root["ghost"]
        for body in moving:
            draw_body(gh[body.name], body, ghosted=True)
            gh[body.name].set_transform(kin0.oMi[body.joint].homogeneous)
        for corner in sprung:
            draw_spring(gh[corner.spring_name], corner, ghosted=True)
            M, L = spring_pose(kin0, corner.spring)
            gh[corner.spring_name].set_transform(M @ np.diag([1, 1, L, 1]))

    # forces: one arrow per key, a common scale over the scene
    force_frames = [_forces(e) for e in eqs] if forces else [{} for _ in eqs]
    keys = sorted({k for ff in force_frames for k in ff})
    fmax = max((float(np.linalg.norm(v[2])) for ff in force_frames for v in ff.values()), default=0.0)
    fscale = FORCE_ARROW_LENGTH / fmax if fmax > 0 else 0.0
    arrows = root["forces"]

    def arrow_pose(kind, point, vec, scale):
        n = float(np.linalg.norm(vec))
        R = _rot_from_to([1, 0, 0], vec) if n > 1e-12 else np.eye(3)
        return _homogeneous(R, point), max(n * scale, 1e-6)

    kinds = {}
    for ff in force_frames:
        for k, v in ff.items():
            kinds[k] = v[0]
    for k in keys:
        arrows[k]["arrow"].set_object(_arrow(g, COLOURS[kinds[k]]))
    if gap is not None:
        root["clearance"]["gap"]["arrow"].set_object(_arrow(g, COLOURS["clearance"], head=False))

    def place_dynamic(frame_vis, i, *, animated):
        """Everything that moves, at frame ``i``: body placements, spring, arrows, gap line."""
        kin = kins[i]
        for body in moving:
            frame_vis[ROOT]["pose"][body.name].set_transform(kin.oMi[body.joint].homogeneous)
        for corner in sprung:
            M, L = spring_pose(kin, corner.spring)
            _set_pose(frame_vis[ROOT]["pose"][corner.spring_name], M, [1, 1, L], animated)
        for k in keys:
            v = force_frames[i].get(k)
            if v is None:
                M, s = _homogeneous(), 1e-6
            else:
                M, s = arrow_pose(v[0], v[1], v[2], fscale)
            _set_pose(frame_vis[ROOT]["forces"][k], M, [s, 1, 1], animated)
        if gap is not None:
            p1, p2 = gap[i]
            M, s = arrow_pose("clearance", p1, p2 - p1, 1.0)
            _set_pose(frame_vis[ROOT]["clearance"]["gap"], M, [s, 1, 1], animated)

    place_dynamic(vis, 0, animated=False)
    if len(eqs) > 1:
        anim = meshcat.animation.Animation(default_framerate=fps)
        for i in range(len(eqs)):
            with anim.at_frame(vis, i) as frame_vis:
                place_dynamic(frame_vis, i, animated=True)
        vis.window.send(_SetAnimation(anim))
        if fr.label is not None:
            lo, hi = float(fr.values[0]), float(fr.values[-1])
            n = len(fr.values)
            # slider in the sweep's unit: picks the frame of the nearest value (frames are sorted)
            vals = ",".join(f"{v:.6g}" for v in fr.values)
            # the sweep plays back and forth: reset before seeking, or a seek during a backward
            # pass shows the mirrored frame
            callback = ("(v) => { const a = viewer.animator; const vals = [" + vals + "]; "
                        "let i = 0; for (let k = 1; k < vals.length; k++) "
                        "{ if (Math.abs(vals[k] - v) < Math.abs(vals[i] - v)) i = k; } "
                        "a.pause(); a.actions.forEach((x) => x.reset()); "
                        f"const t = i / {fps!r}; a.seek(t); a.display_progress(t); }}")
            step = (hi - lo) / max(n - 1, 1) if hi > lo else 1.0
            vis.window.send(_SetControl(fr.label, callback, float(fr.values[0]), min(lo, hi), max(lo, hi), step))
    _camera_and_ground(vis, *_framing(susp, kin0))
    return View(vis=vis, suspension=susp, frames=len(eqs), slider=fr.label if len(eqs) > 1 else None,
                failed=list(fr.failed), closest=closest_info)


def _set_pose(node_vis, M, scale, animated):
    """Place a node by a rigid transform ``M`` and a scale (an animation frame when
    ``animated``: meshcat's animation frame takes position and rotation, the scale is its
    own track)."""
    if animated:
        node_vis.set_transform(M)
        node_vis.set_property("scale", "vector3", [float(s) for s in scale])
    else:
        node_vis.set_transform(M @ np.diag([*scale, 1.0]))


def _arrow(g, colour, *, head=True):
    """An arrow of unit length along x (the node's x scale sets its length); the head is
    0.15 of the length long and 24 mm wide."""
    pts = [[0, 0, 0], [1, 0, 0]]
    if head:
        for dy, dz in ((0.012, 0), (-0.012, 0), (0, 0.012), (0, -0.012)):
            pts += [[1, 0, 0], [0.85, dy, dz]]
    return g.LineSegments(g.PointsGeometry(np.array(pts, dtype=np.float32).T),
                          g.LineBasicMaterial(color=colour))


def _closest_pair(susp, qs, **radii):
    """The pair of bodies not joined directly that comes closest over the poses ``qs``:
    ``(names to highlight, [(p_a, p_b)] per pose, (a, b, min distance [m]))``."""
    from .clearance import body_pairs, collision_bodies, pair_distances

    bodies = collision_bodies(susp, **radii)
    pairs = body_pairs(bodies)
    per_pose = [pair_distances(susp, bodies, pairs, q) for q in qs]
    best = min(((d[p][0], p) for d in per_pose for p in pairs), key=lambda x: x[0])
    dist, pair = best
    gap = [(d[pair][1], d[pair][2]) for d in per_pose]
    return set(pair), gap, (pair[0], pair[1], dist)


def _framing(susp, kin0):
    """Centre [m] and size [m] of the corner at design, and the design ground height [m]."""
    from .conventions import contact_point

    pts = [kin0.oMf[f].translation for f in susp.hardpoints.values()]
    ground_z = math.inf
    for corner in corner_parts(susp):
        w = corner.wheel
        wc = kin0.oMf[w.centre_frame].translation
        pts += [wc - w.radius, wc + w.radius]
        a = kin0.oMi[w.joint].rotation @ w.spin_axis_local
        ground_z = min(ground_z, float(contact_point(wc, a, w.radius)[2]))
    pts = np.array(pts)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return 0.5 * (lo + hi), float(np.linalg.norm(hi - lo)), ground_z


def _camera_and_ground(vis, centre, extent, ground_z):
    """Centre the scene, aim the camera at it from inboard, front and above, put the grid on
    the design ground plane and mark the vehicle origin with a triad.

    meshcat's orbit camera always looks at the world origin, so the scene root
    ``/meshcat/kcsusp`` is translated by ``-centre`` instead of moving the camera.
    """
    g = _meshcat().geometry
    root = vis[ROOT]
    root.set_transform(_homogeneous(p=-centre))
    root["origin"].set_object(g.triad(0.1))
    vis["/Axes"].set_property("visible", False)
    s = 1 if centre[1] >= 0 else -1  # look from inboard: the links are in front of the wheel
    offset = np.array([1.0, -0.75 * s, 0.55])
    offset = offset / np.linalg.norm(offset) * 0.9 * extent
    # the camera node is rotated +90 deg about x (meshcat's y-up camera in a z-up scene)
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(offset[0]), float(offset[2]), float(-offset[1])])
    # meshcat's own grid lies at z = 0; the design ground plane gets a grid of its own
    vis["/Grid"].set_property("visible", False)
    half, step = 2.0, 0.1
    ticks = np.arange(-half, half + 1e-9, step)
    lines = []
    for t in ticks:
        lines += [[t, -half, 0.0], [t, half, 0.0], [-half, t, 0.0], [half, t, 0.0]]
    ground = root["ground"]
    ground.set_object(g.LineSegments(g.PointsGeometry((np.array(lines) + [centre[0], centre[1], 0.0]).T
                                                      .astype(np.float32)),
                                     g.LineBasicMaterial(color=0x9aa4b0, opacity=0.5)))
    ground.set_transform(_homogeneous(p=[0.0, 0.0, ground_z]))


# ---------------------------------------------------------------------- front doors

CHROMIUM = "/usr/bin/chromium"


def headless_screenshot(page, png, *, size=(1024, 768), budget_ms: int = 5000, chromium: str = CHROMIUM,
                        timeout_s: float = 120.0) -> Path:
    """Render a standalone page (a file path) in headless Chromium and save a PNG of the
    window (``size`` in pixels). With Playwright installed (the ``app`` extra) Chromium is
    driven through it: the page is loaded, its WebGL canvas awaited and the shot taken after
    ``min(budget_ms, 1500)`` ms of drawing. Without Playwright, Chromium's own ``--screenshot``
    is used with ``budget_ms`` of virtual time, tried twice. A throwaway profile keeps the run
    independent of any user profile. Raises :class:`~kcsusp.errors.InputError` when Chromium
    is missing or fails."""
    return headless_screenshots([(page, png)], size=size, budget_ms=budget_ms, chromium=chromium,
                                timeout_s=timeout_s)[0]


def headless_screenshots(shots, *, size=(1024, 768), budget_ms: int = 5000, chromium: str = CHROMIUM,
                         timeout_s: float = 120.0) -> list:
    """:func:`headless_screenshot` of several ``(page, png)`` pairs, in one browser when
    Playwright drives it. Returns the PNG paths."""
    shots = [(Path(page).resolve(), Path(png)) for page, png in shots]
    if not Path(chromium).exists():
        raise InputError(f"no Chromium at {chromium} (Debian: apt-get install chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sync_playwright = None
    if sync_playwright is not None:
        _screenshot_playwright(sync_playwright, shots, size, budget_ms, chromium, timeout_s)
    else:
        for page, png in shots:
            _screenshot_cli(page, png, size, budget_ms, chromium, timeout_s)
    for page, png in shots:
        if not png.exists():
            raise InputError(f"headless Chromium wrote no screenshot of {page}")
    return [png for _, png in shots]


def _screenshot_playwright(sync_playwright, shots, size, budget_ms, chromium, timeout_s):
    page = shots[0][0]
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=str(chromium), timeout=timeout_s * 1e3,
                                         args=["--no-sandbox", "--disable-gpu", "--disable-quic"])
            try:
                for page, png in shots:
                    tab = browser.new_page(viewport={"width": int(size[0]), "height": int(size[1])})
                    tab.set_default_timeout(timeout_s * 1e3)
                    tab.goto(page.as_uri(), wait_until="load")
                    if tab.query_selector("script") is not None:  # a scripted page (the viewer) draws on a canvas
                        tab.wait_for_selector("canvas")
                    tab.wait_for_timeout(min(int(budget_ms), 1500))
                    tab.screenshot(path=str(png))
                    tab.close()
            finally:
                browser.close()
    except Exception as exc:  # Playwright's own errors (timeouts, launch failures) carry the reason
        raise InputError(f"headless Chromium could not render {page}: {exc}") from None


def _screenshot_cli(page, png, size, budget_ms, chromium, timeout_s):
    import subprocess
    import tempfile

    last = None
    for _attempt in range(2):  # Chromium's own --screenshot mode now and then never returns: try once more
        with tempfile.TemporaryDirectory(prefix="kcsusp-chromium-") as profile:
            cmd = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                   "--disable-background-networking", "--disable-component-update", "--disable-sync",
                   f"--user-data-dir={profile}", f"--screenshot={png.resolve()}",
                   f"--window-size={int(size[0])},{int(size[1])}", f"--virtual-time-budget={int(budget_ms)}",
                   page.as_uri()]
            try:
                subprocess.run(cmd, check=True, timeout=timeout_s / 2, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE)
                return
            except (subprocess.CalledProcessError, subprocess.TimeoutExpired) as exc:
                last = exc
    raise InputError(f"headless Chromium could not render {page}: {last}")


def export_html(target, path, **options) -> View:
    """Build the scene of ``target`` (see :func:`build_view`) and write it as a standalone
    HTML file that opens without a server. Returns the :class:`View`."""
    view = build_view(target, **options)
    view.save(path)
    return view


def show(target, *, height: int = 500, **options) -> View:
    """The scene of a Suspension or an Equilibrium (or a sweep, ``test=``) for a Jupyter
    cell: the returned :class:`View` displays itself inline (an iframe of the standalone
    page, no server needed)."""
    view = build_view(target, **options)
    view.height = int(height)
    return view


def view(target, *, out=None, open_browser: bool = True, wait: bool = True, **options) -> View:
    """Open the scene of ``target``: with ``out``, write the standalone HTML there and open
    that file in a browser; without, start a live meshcat server and open its page (and,
    with ``wait``, keep serving until Ctrl-C)."""
    import time
    import webbrowser

    v = build_view(target, **options)
    if out is not None:
        path = v.save(out)
        if open_browser and not webbrowser.open(path.resolve().as_uri()):
            print(f"kcsusp: no browser to open; open {path.resolve()} yourself", file=sys.stderr)
        return v
    live = v.serve(open_browser=open_browser)
    print(f"kcsusp: meshcat viewer at {live.url()}", file=sys.stderr)
    if wait:
        print("kcsusp: press Ctrl-C to stop the viewer", file=sys.stderr)
        try:
            while True:
                time.sleep(3600)
        except KeyboardInterrupt:
            pass
    return v


#: the public API of this module (docs/python-api.md)
__all__ = [
    "build_view", "view", "show", "export_html", "View"
]
