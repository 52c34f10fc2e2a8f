"""Model content a file can state: bushing frames by axis vectors (the same model as the
equivalent ZYX angles), damper points optional on the double wishbone, and extra named
hardpoints on any body (carried rigidly by it)."""

import math
import re

import numpy as np
import pytest

import kcsusp
from kcsusp.conventions import rotation_zyx
from kcsusp.solve import solve

from conftest import FIVE_LINK_TOML, ROOT

W = kcsusp.WheelLoad.from_engineering
DW = ROOT / "models" / "double_wishbone.toml"


def _write(tmp_path, text, name="m.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_bushing_axes_equal_zyx_angles(tmp_path):
    """A bushing turned by ZYX angles (30, -10, 5 deg) and the same bushing given by its frame's
    z and x axes (the columns of that rotation, scaled and with x tilted towards z) give the
    same compliant equilibrium under a combined load (wheel centre to 1e-9 mm)."""
    R = rotation_zyx(np.radians([30.0, -10.0, 5.0]))
    base = FIVE_LINK_TOML.read_text()
    old = "k_rot   = [16000.0, 3000.0, 3000.0]\norientation_zyx = [0.0, 0.0, 0.0]"
    assert base.count(old) == 2
    angles = base.replace(old, "k_rot   = [16000.0, 3000.0, 3000.0]\norientation_zyx = [30.0, -10.0, 5.0]", 1)
    z, x = 2.5 * R[:, 2], R[:, 0] + 0.7 * R[:, 2]  # any length; x only needs to lie towards x
    fmt = lambda v: "[" + ", ".join(repr(float(c)) for c in v) + "]"  # noqa: E731
    axes = base.replace(old, f"k_rot   = [16000.0, 3000.0, 3000.0]\nz_axis = {fmt(z)}\nx_axis = {fmt(x)}", 1)
    a = kcsusp.load_model(_write(tmp_path, angles, "a.toml"))
    b = kcsusp.load_model(_write(tmp_path, axes, "b.toml"))
    load = W(fz=4500.0, fy=2000.0, fx=-1500.0)
    ra, rb = solve(a, load=load), solve(b, load=load)
    assert ra.converged and rb.converged
    np.testing.assert_allclose(ra.wheel_centre * 1e3, rb.wheel_centre * 1e3, atol=1e-9)
    # and the turn matters: the unturned bushing moves the wheel centre by more than 1e-3 mm
    r0 = solve(kcsusp.load_model(FIVE_LINK_TOML), load=load)
    assert np.linalg.norm(r0.wheel_centre - ra.wheel_centre) * 1e3 > 1e-3


@pytest.mark.parametrize("extra,words", [
    ("z_axis = [0.0, 0.0, 1.0]\norientation_zyx = [1.0, 0.0, 0.0]", "not both"),
    ("z_axis = [0.0, 0.0, 0.0]", "must not be zero"),
    ("z_axis = [0.0, 0.0, 1.0]\nx_axis = [0.0, 0.0, -3.0]", "parallel"),
    ("x_axis = [1.0, 0.0, 0.0]", "x_axis needs z_axis"),
])
def test_bad_bushing_axes(tmp_path, extra, words):
    text = FIVE_LINK_TOML.read_text().replace("orientation_zyx = [0.0, 0.0, 0.0]      # deg, bushing frame relative to global",
                                              extra, 1)
    with pytest.raises(kcsusp.ModelFileError, match=r"\[bushings.upper_front_inner\].*" + words):
        kcsusp.load_model(_write(tmp_path, text))


def test_damper_points_optional(tmp_path):
    """The double wishbone without its damper points is the same mechanism: the same
    equilibrium (the damper points carry no element)."""
    text = re.sub(r"^damper_(upper|lower) .*\n", "", DW.read_text(), flags=re.M)
    assert "damper_upper" not in text
    a = kcsusp.load_model(DW)
    b = kcsusp.load_model(_write(tmp_path, text))
    ra, rb = solve(a, load=W(fz=4000.0, fy=1500.0)), solve(b, load=W(fz=4000.0, fy=1500.0))
    assert ra.converged and rb.converged
    np.testing.assert_allclose(ra.wheel_centre, rb.wheel_centre, atol=1e-12)
    assert "damper_upper" in a.hardpoints and "damper_upper" not in b.hardpoints


def test_extra_hardpoint_rides_on_its_body(tmp_path):
    """A point listed in [hardpoint_bodies] on the knuckle keeps its distance to the wheel
    centre through bump (rigid on the knuckle), and one on the chassis stays put."""
    text = FIVE_LINK_TOML.read_text().replace(
        "[wheel]", "abs_sensor = [40.0, 700.0, 60.0]\nbody_marker = [0.0, 500.0, 500.0]\n\n"
                   "[hardpoint_bodies]\nabs_sensor = \"knuckle\"\nbody_marker = \"chassis\"\n\n[wheel]", 1)
    susp = kcsusp.load_model(_write(tmp_path, text), mode="kinematic")
    d0 = math.dist([40.0, 700.0, 60.0], [0.0, 750.0, 0.0]) * 1e-3
    for travel in (-0.05, 0.06):
        res = solve(susp, load=W(fz=4000.0), wheel_travel=travel)
        assert res.converged
        kin = res.kinematics()
        p = kin.oMf[susp.frames["abs_sensor"]].translation
        assert abs(np.linalg.norm(p - res.wheel_centre) - d0) < 1e-12
        np.testing.assert_allclose(kin.oMf[susp.frames["body_marker"]].translation, [0.0, 0.5, 0.5], atol=1e-15)


@pytest.mark.parametrize("table,words", [
    ('abs_sensor = "wheel"', "'wheel' is not a body of this suspension"),
    ('spring_lower = "knuckle"', "is a hardpoint of template 'five_link' already"),
    ('ghost = "knuckle"', "'ghost' is not in [hardpoints]"),
])
def test_bad_hardpoint_bodies(tmp_path, table, words):
    text = FIVE_LINK_TOML.read_text().replace(
        "[wheel]", f"abs_sensor = [40.0, 700.0, 60.0]\n\n[hardpoint_bodies]\n{table}\n\n[wheel]", 1)
    with pytest.raises(kcsusp.ModelFileError, match=re.escape(words)):
        kcsusp.load_model(_write(tmp_path, text))


RACK_TILT = (0.0, 1.0, 0.15)  # a rack rising 0.15 mm per mm to the left


def _tilted_rack(tmp_path, axis=RACK_TILT):
    text = FIVE_LINK_TOML.read_text().replace("travel_limit = 80.0", f"travel_limit = 80.0\naxis = {list(axis)}", 1)
    return _write(tmp_path, text, "rack.toml")


def test_rack_slides_along_its_axis(tmp_path):
    """With [rack].axis given, rack travel t moves the rack's tie-rod point by t along the
    unit axis (kinematic mode, wheel held at design: 1e-12 m)."""
    susp = kcsusp.load_model(_tilted_rack(tmp_path), mode="kinematic")
    frame = susp.frames["tierod_inner@rack"]
    p0 = susp.kinematics(susp.neutral()).oMf[frame].translation.copy()
    a = np.array(RACK_TILT) / np.linalg.norm(RACK_TILT)
    for t in (-0.03, 0.02):
        res = solve(susp, load=W(fz=4000.0), rack_travel=t, wheel_travel=0.0)
        assert res.converged
        np.testing.assert_allclose(res.kinematics().oMf[frame].translation - p0, t * a, atol=1e-12)


def test_tilted_rack_right_side_is_the_mirror(tmp_path):
    """The right corner of a file with a tilted rack is the mirror image of the left: left at
    rack travel t and right at -t have the same toe (1e-9 deg) and mirrored wheel centres."""
    path = _tilted_rack(tmp_path)
    left = kcsusp.load_model(path, mode="kinematic")
    right = kcsusp.load_model(path, mode="kinematic", side="right")
    for t in (-0.02, 0.015):
        a = solve(left, load=W(fz=4000.0), rack_travel=t, wheel_travel=0.0)
        b = solve(right, load=W(fz=4000.0), rack_travel=-t, wheel_travel=0.0)
        assert a.converged and b.converged
        assert math.degrees(a.toe) == pytest.approx(math.degrees(b.toe), abs=1e-9)
        np.testing.assert_allclose(a.wheel_centre * [1, -1, 1], b.wheel_centre, atol=1e-12)
    # the tilt matters: the untilted rack gives another toe at the same travel
    flat = solve(kcsusp.load_model(FIVE_LINK_TOML, mode="kinematic"), load=W(fz=4000.0), rack_travel=0.015,
                 wheel_travel=0.0)
    assert abs(math.degrees(flat.toe - a.toe)) > 1e-3


def test_rack_axis_must_run_across(tmp_path):
    with pytest.raises(kcsusp.ModelFileError, match=r"\[rack\].axis .* within 45 deg of \+y"):
        kcsusp.load_model(_tilted_rack(tmp_path, (1.0, 0.2, 0.0)))
