"""The workbench's in-place 3D update (kcsusp.app.scene) against the scene kcsusp.viz
builds: the poses sent for a new equilibrium turn the loaded scene of an old one into
exactly the scene a rebuild would give, when the structure is the same; and the scene page
applies its commands in order before it reports ready."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("meshcat")

from kcsusp.app.scene import Structure, pose_transforms, scene_page  # noqa: E402
from kcsusp.app.session import ModelSession  # noqa: E402
from kcsusp.viz import build_view  # noqa: E402

from conftest import FIVE_LINK_TOML  # noqa: E402

RATE = ("bushings", "lower_rear_inner", "k_trans", 1)


def _strip(node):
    """A lowered meshcat object without its random uuids (and their references)."""
    if isinstance(node, dict):
        return {k: _strip(v) for k, v in node.items() if k not in ("uuid", "geometry", "material")}
    if isinstance(node, list):
        return [_strip(v) for v in node]
    if isinstance(node, np.ndarray):
        return node.tolist()
    return node


def _scene(eq):
    """path -> last transform (4x4), path -> object (uuids stripped) of the built scene."""
    transforms, objects = {}, {}
    for cmd in build_view(eq).vis.window.commands:
        low = cmd.lower()
        if low["type"] == "set_transform":
            transforms[low["path"]] = np.array(low["matrix"], float).reshape(4, 4).T
        elif low["type"] == "set_object":
            objects[low["path"]] = _strip(low["object"])
    return transforms, objects


@pytest.fixture(scope="module")
def two_equilibria():
    """The shipped five-link under Fy = 2 kN, then with the lower rear inner bushing's lateral
    rate doubled (a rate edit) and Fy = 3 kN (an input edit): same structure, other pose."""
    s = ModelSession.open(FIVE_LINK_TOML)
    s.set_input("fy", "2000")
    a = s.solve()
    assert s.edit(RATE, "840") is None
    s.set_input("fy", "3000")
    b = s.solve()
    assert a.converged and b.converged
    return a, b


def test_pose_update_turns_the_old_scene_into_the_new_one(two_equilibria):
    """Every node transform of the rebuilt scene of b equals the scene of a with b's poses
    applied (1e-12: the same arithmetic); the objects are the same, so nothing else moves.
    The poses do change the scene (the check can fail)."""
    a, b = two_equilibria
    assert Structure(b).same(Structure(a))
    ta, oa = _scene(a)
    tb, ob = _scene(b)
    assert oa == ob
    updated = dict(ta)
    poses = pose_transforms(b)
    for path, m in poses:
        assert path in ta, path
        updated[path] = np.array(m, float).reshape(4, 4).T
    assert updated.keys() == tb.keys()
    moved = [p for p in tb if not np.allclose(ta[p], tb[p], atol=1e-9)]
    assert moved and set(moved) <= {p for p, _ in poses}
    for p in tb:
        np.testing.assert_allclose(updated[p], tb[p], atol=1e-12, err_msg=p)


def test_structure_changes_force_a_rebuild(two_equilibria):
    """A rig (its force arrow) or the kinematic model (no bushings) is another structure."""
    a, _ = two_equilibria
    s = ModelSession.open(FIVE_LINK_TOML)
    s.set_input("wheel_travel", "10")
    rig = s.solve()
    assert rig.converged and not Structure(rig).same(Structure(a))
    s.set_input("wheel_travel", "")
    s.mode = "kinematic"
    kin = s.solve()
    assert kin.converged and not Structure(kin).same(Structure(a))


def test_scene_page_applies_its_commands_in_order_then_reports_ready(two_equilibria):
    a, _ = two_equilibria
    text = build_view(a).html()
    n = text.count('fetch("data:application/octet-binary;base64,')
    page, synchronous = scene_page(text, "s7")
    assert synchronous and n > 100
    assert "fetch(\"data:" not in page and page.count('kcsusp_command("') == n
    assert page.index("const KCSUSP_SCENE = 's7'") < page.index("new MeshCat.Viewer")
    assert page.index('kcsusp_command("') < page.index("kcsusp_ready")
