"""The Meshcat viewer: the scene tree of the standalone HTML (every body, the wheel, the
spring, bushings, labels), the animation of a bounce sweep placing the knuckle where the rig
holds the wheel centre, the notebook object, the CLI, and the page rendered in a real
headless Chromium (skipped only when /usr/bin/chromium is absent)."""

import base64
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from kcsusp import viz
from kcsusp.cli import main

from conftest import FIVE_LINK_TOML

import kcsusp

DESIGN = tomllib.loads(FIVE_LINK_TOML.read_text())
LINKS = ("upper_front", "upper_rear", "lower_front", "lower_rear", "tierod")
CHROMIUM = Path(viz.CHROMIUM)
POSE = "/meshcat/kcsusp/pose"


def scene_commands(html: str) -> list:
    """The meshcat commands embedded in a standalone page (base64 msgpack blobs, in order)."""
    import umsgpack

    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def object_paths(commands) -> set:
    return {c["path"] for c in commands if c["type"] == "set_object"}


def assert_expected_objects(paths: set):
    """The five-link's bodies as the hardpoint file names them: each link is a segment between
    its two points, the knuckle a star of five segments from the wheel centre to its five
    outer points, the tyre and rim on the knuckle, the spring coil, a triad per bushing."""
    for link in LINKS:
        assert f"{POSE}/{link}/segment_0" in paths, link
    assert {f"{POSE}/knuckle/segment_{k}" for k in range(5)} <= paths
    assert f"{POSE}/knuckle/segment_5" not in paths
    assert {f"{POSE}/knuckle/tyre", f"{POSE}/knuckle/rim", f"{POSE}/spring/coil"} <= paths
    for name in DESIGN["bushings"]:
        assert f"{POSE}/chassis/bushings/{name}/triad" in paths, name
    for name in DESIGN["hardpoints"]:
        assert any(p.endswith(f"/hardpoints/{name}") for p in paths), name


@pytest.fixture(scope="module")
def bounce_view(compliant):
    return viz.build_view(compliant, test="bounce", labels=True)


@pytest.fixture(scope="module")
def bounce_html(bounce_view):
    return bounce_view.html()


def test_static_html_holds_every_body(bounce_html):
    """The standalone page's scene tree holds every link, the knuckle, tyre, rim, spring,
    bushing triads, hardpoints and (with labels) one text label per hardpoint; a moved pose
    comes with the ghost of the design pose."""
    cmds = scene_commands(bounce_html)
    paths = object_paths(cmds)
    assert_expected_objects(paths)
    texts = set()
    for c in cmds:
        if c["type"] == "set_object":
            texts |= {t.get("text") for t in c["object"].get("textures", [])}
    assert set(DESIGN["hardpoints"]) <= texts
    for link in (*LINKS, "knuckle"):
        assert f"/meshcat/kcsusp/ghost/{link}/segment_0" in paths
    assert "/meshcat/kcsusp/ghost/spring/coil" in paths
    assert "<script>" in bounce_html and "MeshCat.Viewer" in bounce_html  # the viewer bundle is inline


def test_bounce_animation_places_knuckle_at_rig_height(bounce_view, bounce_html, compliant):
    """The bounce animation has one keyframe per sweep point (-80..80 mm, 5 mm), and the
    knuckle's keyframes put its joint frame - the wheel centre - at design height + the travel
    the rig holds (1e-6 m: the solver's constraint tolerance); the spring is scaled to its
    length; the slider covers the travels in mm."""
    cmds = scene_commands(bounce_html)
    anim = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anim) == 1
    clips = {a["path"]: a["clip"] for a in anim[0]["animations"]}
    knuckle = {t["name"]: t["keys"] for t in clips[f"{POSE}/knuckle"]["tracks"]}
    travels = np.arange(-80.0, 80.1, 5.0) * 1e-3
    assert bounce_view.frames == len(knuckle[".position"]) == len(travels) and not bounce_view.failed
    kin0 = compliant.kinematics(compliant.neutral())
    assert np.allclose(kin0.oMi[compliant.wheel.joint].translation,
                       kin0.oMf[compliant.wheel.centre_frame].translation)
    z0 = kin0.oMf[compliant.wheel.centre_frame].translation[2]
    z = np.array([k["value"][2] for k in sorted(knuckle[".position"], key=lambda k: k["time"])])
    np.testing.assert_allclose(z - z0, travels, atol=1e-6)
    spring = {t["name"]: t["keys"] for t in clips[f"{POSE}/spring"]["tracks"]}
    lengths = [k["value"][2] for k in spring[".scale"]]
    assert max(lengths) - min(lengths) > 0.05  # a 160 mm bounce moves the seat by tens of mm
    controls = [c for c in cmds if c["type"] == "set_control"]
    assert len(controls) == 1 and controls[0]["name"] == "wheel travel [mm]"
    assert (controls[0]["min"], controls[0]["max"]) == (-80.0, 80.0)


def test_force_arrows_scale_with_force(compliant):
    """Arrows share one scale: at one equilibrium each arrow's length is |F| times the scale,
    and the largest force is drawn 0.25 m long."""
    from kcsusp.solve import solve

    eq = solve(compliant, wheel_travel=0.03).raise_for_status()
    cmds = scene_commands(viz.build_view(eq).html())
    forces = viz._forces(eq)
    fmax = max(np.linalg.norm(v[2]) for v in forces.values())
    lengths = {}
    for c in cmds:
        if c["type"] == "set_transform" and c["path"].startswith("/meshcat/kcsusp/forces/"):
            M = np.array(c["matrix"]).reshape(4, 4).T
            lengths[c["path"][len("/meshcat/kcsusp/forces/"):]] = np.linalg.norm(M[:3, 0])
    assert set(lengths) == set(forces)
    for k, (_, _, f) in forces.items():
        assert lengths[k] == pytest.approx(max(np.linalg.norm(f) * 0.25 / fmax, 1e-6), rel=1e-6)
    assert max(lengths.values()) == pytest.approx(0.25)


def test_show_returns_inline_displayable(compliant):
    """``show`` gives an object a notebook displays inline: ``_repr_html_`` is an iframe of the
    standalone page (no server)."""
    out = viz.show(compliant, height=300)
    html = out._repr_html_()
    assert "<iframe" in html and "srcdoc=" in html and "300px" in html


def test_closest_pair_is_coloured(kinematic):
    """``closest=True`` names the closest pair over the shown poses and draws its gap."""
    v = viz.build_view(kinematic, test="bounce", closest=True, forces=False)
    a, b, d = v.closest
    from kcsusp import clearance

    res = clearance.sweep(kinematic, travels_m=[t * 1e-3 for t in range(-80, 81, 5)], racks_m=[0.0])
    assert (a, b) == res.closest
    assert d * 1e3 == pytest.approx(res.table.iloc[0]["min_distance_mm"], abs=1e-9)
    assert "/meshcat/kcsusp/clearance/gap/arrow" in object_paths(scene_commands(v.html()))


def test_cli_view_writes_standalone_html(tmp_path, capsys):
    """``kcsusp view MODEL --test steer --out FILE --labels --no-browser``: exit 0, the file is
    the standalone scene with every body and a rack-travel slider."""
    out = tmp_path / "steer.html"
    assert main(["view", str(FIVE_LINK_TOML), "--test", "steer", "--out", str(out), "--labels",
                 "--no-browser"]) == 0
    assert str(out) in capsys.readouterr().out
    cmds = scene_commands(out.read_text())
    assert_expected_objects(object_paths(cmds))
    controls = [c for c in cmds if c["type"] == "set_control"]
    assert controls and controls[0]["name"] == "rack travel [mm]"
    assert controls[0]["max"] == pytest.approx(0.8 * DESIGN["rack"]["travel_limit"])


def test_cli_view_bad_model_is_bad_input(tmp_path, capsys):
    assert main(["view", str(tmp_path / "nothere.toml"), "--out", str(tmp_path / "x.html"), "--no-browser"]) == 1
    assert "not found" in capsys.readouterr().err


# ---------------------------------------------------------------------- real browser

def _screenshot(page: Path, png: Path):
    from PIL import Image

    viz.headless_screenshot(page, png, size=(1024, 768), budget_ms=5000)
    return np.asarray(Image.open(png).convert("RGB")).astype(float)


@pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium is not installed (CI installs it in .ci/run)")
def test_exported_html_renders_in_headless_chromium(tmp_path, bounce_html):
    """The exported page, opened from a file:// URL in headless Chromium, draws the scene.

    Baselines measured on this page at 1024x768: a blank page has pixel variance 0, meshcat's
    empty scene (its gradient background) about 3500; the five-link scene changes about 11 %
    of the pixels against the empty scene and covers about 4 % with the dark tyre. So: the
    variance must be well above a blank page's, at least 3 % of the pixels must differ from
    the empty scene by more than 40 levels, and at least 1 % below the control bar must be
    tyre-dark (the empty scene has none there). The scene tree in the same file holds every
    body."""
    from meshcat import Visualizer

    page = tmp_path / "view.html"
    page.write_text(bounce_html)
    empty = tmp_path / "empty.html"
    empty.write_text(Visualizer(window=viz._OfflineWindow()).static_html())
    blank = tmp_path / "blank.html"
    blank.write_text("<html><body></body></html>")
    from PIL import Image

    names = ("scene", "empty", "blank")
    pngs = viz.headless_screenshots([(p, tmp_path / f"{n}.png") for n, p in zip(names, (page, empty, blank))],
                                    size=(1024, 768), budget_ms=5000)
    shots = {n: np.asarray(Image.open(png).convert("RGB")).astype(float) for n, png in zip(names, pngs)}
    scene, background = shots["scene"], shots["empty"]
    assert shots["blank"].var() < 1.0
    assert scene.shape == (768, 1024, 3)
    assert scene.var() > 1000.0
    changed = float((np.abs(scene - background).max(axis=2) > 40).mean())
    assert changed > 0.03, changed
    dark = float((scene[30:].max(axis=2) < 70).mean())
    assert dark > 0.01, dark
    assert float((background[30:].max(axis=2) < 70).mean()) < 0.001
    assert_expected_objects(object_paths(scene_commands(page.read_text())))


def test_viewer_without_meshcat_says_so(compliant, monkeypatch):
    """Without meshcat the viewer raises a one-line InputError naming the package (``kc``
    then writes its report without view.html and says so)."""
    import sys

    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(viz.InputError, match="meshcat"):
        viz.build_view(compliant)


def test_lateral_and_roll_viewer_tests(compliant):
    """The lateral test animates the Fy sweep on the corner (7 frames, slider in N); the
    roll test animates the axle (both knuckles keyframed, slider in deg); roll on a corner
    model is refused with a message saying to give the axle."""
    from kcsusp.axle import load_axle

    lat = viz.build_view(compliant, test="lateral", forces=False)
    cmds = scene_commands(lat.html())
    controls = [c for c in cmds if c["type"] == "set_control"]
    assert lat.frames == 7 and controls[0]["name"] == "lateral force [N]"
    from kcsusp import rig

    levels = rig.Ranges().lateral_values(compliant)  # scaled to the design load: +/-0.8 x 4000 N
    assert (controls[0]["min"], controls[0]["max"]) == (levels[0], levels[-1]) == (-3200.0, 3200.0)
    axle = load_axle(FIVE_LINK_TOML, mode="compliant")
    roll = viz.build_view(axle, test="roll", forces=False)
    cmds = scene_commands(roll.html())
    anim = [c for c in cmds if c["type"] == "set_animation"][0]
    paths = {a["path"] for a in anim["animations"]}
    assert any(p.endswith("left.knuckle") for p in paths) and any(p.endswith("right.knuckle") for p in paths)
    assert roll.frames == 7
    with pytest.raises(kcsusp.InputError, match="roll test needs an axle"):
        viz.build_view(compliant, test="roll")
