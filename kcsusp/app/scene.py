"""The workbench's 3D view updated in place: after an edit that keeps the scene's structure
(a rate, a solve input), only the poses of what moves are sent to the loaded Meshcat page,
instead of building and reloading the whole scene.

The scene is the one :func:`kcsusp.viz.build_view` draws for one equilibrium; this module
computes the same node transforms its animation frames set (every moving body at its joint
placement, the spring between its seats, the force arrows at the scene's common scale) for
another equilibrium with the same structure, so the loaded page shows what a rebuilt scene
would. Global ISO 8855 frame, metres (the scene's units); forces in N set the arrow lengths.

``structure(eq)`` says what the loaded page must share with an equilibrium for an in-place
update: the same Pinocchio model (a rate edit swaps elements, never the model), mode,
bodies, springs, bushings and force arrows. Anything else is a rebuild.
"""

from __future__ import annotations

import re

import numpy as np

BASE = "/meshcat"  # the Visualizer's root path


def _parts(susp):
    from ..bodies import CHASSIS, corner_parts, suspension_bodies

    moving = [b for b in suspension_bodies(susp).values() if b.kind != CHASSIS]
    sprung = [c for c in corner_parts(susp) if c.spring is not None]
    return moving, sprung


class Structure:
    """What a loaded scene page was drawn from (compared by :meth:`same`)."""

    def __init__(self, eq):
        from ..viz import _forces

        susp = eq.suspension
        self.model = susp.model
        self.mode = susp.mode
        moving, sprung = _parts(susp)
        self.names = (tuple(b.name for b in moving), tuple(c.spring_name for c in sprung),
                      tuple(b.name for b in susp.bushings))
        self.forces = tuple(sorted((k, v[0]) for k, v in _forces(eq).items()))

    def same(self, other: "Structure | None") -> bool:
        return (other is not None and other.model is self.model and other.mode == self.mode
                and other.names == self.names and other.forces == self.forces)


def pose_transforms(eq) -> list:
    """``[(node path, 16 numbers column-major)]``: the transforms of every node that moves
    between equilibria of one structure, as :func:`kcsusp.viz.build_view` sets them for
    ``eq`` (its ``place_dynamic`` of a single frame)."""
    from ..viz import FORCE_ARROW_LENGTH, ROOT, _forces, _homogeneous, _rot_from_to

    susp = eq.suspension
    kin = eq.kinematics()
    moving, sprung = _parts(susp)
    root = f"{BASE}/{ROOT}"
    out = []

    def put(path, M):
        out.append((path, [float(v) for v in np.asarray(M, float).T.reshape(-1)]))

    for body in moving:
        put(f"{root}/pose/{body.name}", kin.oMi[body.joint].homogeneous)
    for c in sprung:
        p1 = kin.oMf[c.spring.frame1].translation
        d = kin.oMf[c.spring.frame2].translation - p1
        length = float(np.linalg.norm(d))
        put(f"{root}/pose/{c.spring_name}", _homogeneous(_rot_from_to([0, 0, 1], d), p1) @ np.diag([1, 1, length, 1]))
    forces = _forces(eq)
    fmax = max((float(np.linalg.norm(v[2])) for v in forces.values()), default=0.0)
    fscale = FORCE_ARROW_LENGTH / fmax if fmax > 0 else 0.0
    for key in sorted(forces):
        _, point, vec = forces[key]
        n = float(np.linalg.norm(vec))
        R = _rot_from_to([1, 0, 0], vec) if n > 1e-12 else np.eye(3)
        put(f"{root}/forces/{key}", _homogeneous(R, point) @ np.diag([max(n * fscale, 1e-6), 1, 1, 1]))
    return out


# ---------------------------------------------------------------------- the scene page

#: a scene command of the page meshcat writes: fetched from a data URL, applied when it resolves
_FETCH = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)\s*'
                    r'\.then\(res => res\.arrayBuffer\(\)\)\s*'
                    r'\.then\(buffer => viewer\.handle_command_bytearray\(new Uint8Array\(buffer\)\)\);')

#: added to every scene page: the workbench's messages (seek the sweep animation to a time [s]; set node
#: transforms of this page's scene) and, once the page's own commands are applied, a "ready"
#: to the workbench (which then sends the newest poses of this scene)
_LISTENER = """<script>
window.addEventListener('message', (e) => {
  const d = e.data;
  if (!d) return;
  if (typeof d.kcsusp_seek === 'number' && viewer.animator) {
    // reset first: the sweep plays back and forth, and seeking a backward pass would show the
    // mirrored frame (three.js ping-pong loop parity)
    const a = viewer.animator; a.pause(); a.actions.forEach((x) => x.reset());
    a.seek(d.kcsusp_seek); a.display_progress(d.kcsusp_seek);
  }
  if (d.kcsusp_pose && d.kcsusp_pose.key === KCSUSP_SCENE) {
    for (const [path, m] of d.kcsusp_pose.transforms)
      viewer.handle_command({type: 'set_transform', path: path, matrix: new Float32Array(m)});
    window.parent.postMessage({kcsusp_posed: KCSUSP_SCENE, revision: d.kcsusp_pose.revision}, '*');
  }
});
window.parent.postMessage({kcsusp_ready: KCSUSP_SCENE}, '*');
</script>"""


def scene_page(text: str, key: str) -> tuple:
    """The standalone scene page ``text`` (of :meth:`kcsusp.viz.View.html`) for the workbench:
    its scene commands applied synchronously, in order (so that the "ready" it sends comes
    after them), and the workbench's listener. Returns ``(page, synchronous)``;
    ``synchronous`` is False when the page's commands were not in the expected form (they
    then stay as they were)."""
    page, n = _FETCH.subn(lambda m: f'kcsusp_command("{m.group(1)}");', text)
    head = ("<script>const KCSUSP_SCENE = %r; function kcsusp_command(b64) { "
            "const s = atob(b64); const a = new Uint8Array(s.length); "
            "for (let i = 0; i < s.length; i++) a[i] = s.charCodeAt(i); "
            "viewer.handle_command_bytearray(a); }</script>" % key)
    at = page.find("<body>")
    page = page[:at + 6] + head + page[at + 6:] if at >= 0 else head + page
    at = page.rfind("</body>")
    page = page[:at] + _LISTENER + page[at:] if at >= 0 else page + _LISTENER
    return page, n > 0


#: the workbench page's side: keeps the newest poses per scene and answers a scene's "ready"
PARENT_SCRIPT = """<script>
window.kcsusp_pose = null;
window.kcsusp_send_pose = (pose) => {
  window.kcsusp_pose = pose;
  const f = document.querySelector('[data-testid="scene"]');
  if (f && f.contentWindow) f.contentWindow.postMessage({kcsusp_pose: pose}, '*');
};
window.addEventListener('message', (e) => {
  const d = e.data;
  if (!d) return;
  if (d.kcsusp_ready && window.kcsusp_pose && window.kcsusp_pose.key === d.kcsusp_ready && e.source)
    e.source.postMessage({kcsusp_pose: window.kcsusp_pose}, '*');
  if (d.kcsusp_posed) {
    const f = document.querySelector('[data-testid="scene"]');
    if (f) f.dataset.posed = d.kcsusp_posed + ':' + d.revision;
  }
});
</script>"""
