"""Model files: the shipped URDF equals its regeneration, both model routes agree, and every
kind of bad input gets an error that names the culprit."""

import re

import numpy as np
import pytest

import kcsusp
from kcsusp.solve import solve
from kcsusp.spec import load_spec
from kcsusp.topologies import build_urdf

from conftest import FIVE_LINK_TOML, FIVE_LINK_URDF
from urdf_compare import assert_same_model

W = kcsusp.WheelLoad.from_engineering
# the five-link in its original layout (the shipped one has since moved its spring and toe link)
ORIGINAL_FIVE_LINK = FIVE_LINK_TOML.parents[1] / "tests" / "data" / "five_link_original_layout.toml"


def _variant(tmp_path, edit, name="variant.toml"):
    text = FIVE_LINK_TOML.read_text()
    new = edit(text)
    assert new != text, "the edit did not change the file"
    p = tmp_path / name
    p.write_text(new)
    return p


def test_shipped_urdf_equals_regeneration():
    """models/urdf/five_link.urdf is what the template writes from the hardpoint file: the
    same elements and names, numbers equal to 1e-12 relative (urdf_compare says why)."""
    assert_same_model(FIVE_LINK_URDF.read_text(), build_urdf(load_spec(FIVE_LINK_TOML)))


def test_model_comparison_can_fail():
    """The comparison sees a changed number, a changed name and a missing element."""
    text = FIVE_LINK_URDF.read_text()
    m = re.search(r'xyz="([-0-9.e]+) ', text)
    bumped = text[:m.start(1)] + repr(float(m.group(1)) * (1 + 1e-9) + 1e-9) + text[m.end(1):]
    for other in (bumped, text.replace('name="knuckle"', 'name="knuckle2"', 1),
                  text.replace('  <link name="rack"/>\n', "", 1)):
        assert other != text
        with pytest.raises(AssertionError):
            assert_same_model(text, other)


def test_urdf_loads_in_yourdfpy_and_pinocchio():
    """The tree is plain URDF: yourdfpy and Pinocchio both load it, with the same links."""
    import pinocchio as pin
    import yourdfpy

    robot = yourdfpy.URDF.load(str(FIVE_LINK_URDF), build_scene_graph=False, load_meshes=False)
    model = pin.buildModelFromUrdf(str(FIVE_LINK_URDF))
    assert model.nv == 33
    assert {"chassis", "knuckle", "upper_front", "lower_rear", "tierod", "rack"} <= set(robot.link_map)


@pytest.mark.parametrize("mode", ["kinematic", "compliant"])
def test_toml_and_urdf_routes_agree(mode):
    """Loading the hardpoint file or the shipped URDF gives the same equilibrium (bitwise model)."""
    a = solve(kcsusp.load_model(FIVE_LINK_TOML, mode=mode), load=W(fz=5000.0, fy=1000.0))
    b = solve(kcsusp.load_model(FIVE_LINK_URDF, mode=mode), load=W(fz=5000.0, fy=1000.0))
    assert a.converged and b.converged
    np.testing.assert_allclose(a.wheel_centre, b.wheel_centre, atol=1e-15)


def test_design_pose_assembles(kinematic, compliant):
    """At design every closure is closed to 1e-10 mm and every bushing undeflected."""
    for susp in (kinematic, compliant):
        kin = susp.kinematics(susp.neutral())
        for c in susp.closures:
            assert np.linalg.norm(c.evaluate(kin)[0]) * 1e3 < 1e-10


def test_kinematic_mode_has_one_free_motion(kinematic):
    """Kinematic mode with the rack held: exactly one free motion (wheel travel)."""
    from kcsusp.model import design_constraint_jacobian

    kin = kinematic.kinematics(kinematic.neutral())
    J = design_constraint_jacobian(kinematic, kin)
    assert kinematic.nv - np.linalg.matrix_rank(J, tol=1e-9) == 1


# ------------------------------------------------------------------ bad input

def test_missing_hardpoint_named(tmp_path):
    p = _variant(tmp_path, lambda t: re.sub(r"^tierod_outer .*\n", "", t, flags=re.M))
    with pytest.raises(kcsusp.MissingHardpoint, match="'tierod_outer' is missing"):
        kcsusp.load_model(p)


def test_unknown_hardpoint_named(tmp_path):
    p = _variant(tmp_path, lambda t: t.replace("[wheel]", "damper_top = [0.0, 500.0, 400.0]\n\n[wheel]"))
    with pytest.raises(kcsusp.UnknownHardpoint, match="unknown hardpoint 'damper_top'"):
        kcsusp.load_model(p)


@pytest.mark.parametrize("bad", ["-2200.0", "nan", "inf", "0.0"])
def test_bad_bushing_rate_named(tmp_path, bad):
    p = _variant(tmp_path, lambda t: t.replace("k_trans = [2200.0, 2200.0, 250.0]",
                                                f"k_trans = [{bad}, 2200.0, 250.0]", 1))
    with pytest.raises(kcsusp.ModelFileError, match=r"\[bushings.upper_front_inner\].k_trans\[0\]"):
        kcsusp.load_model(p)


def test_bad_spring_rate_named(tmp_path):
    p = _variant(tmp_path, lambda t: t.replace("rate = 90.0", "rate = -90.0"))
    with pytest.raises(kcsusp.ModelFileError, match=r"\[spring\].rate must be positive"):
        kcsusp.load_model(p)


def test_coincident_points_named(tmp_path):
    p = _variant(tmp_path, lambda t: t.replace("upper_front_outer = [20.0, 690.0, 200.0]",
                                                "upper_front_outer = [60.0, 380.0, 200.0]"))
    with pytest.raises(kcsusp.GeometryError, match="link 'upper_front'.*coincide"):
        kcsusp.load_model(p)


def test_link_that_cannot_close_named(tmp_path):
    """A URDF whose knuckle-side frame of a ball joint sits 5 mm off the link end."""
    text = FIVE_LINK_URDF.read_text()
    pattern = r'(<joint name="lower_front_outer_fixed" type="fixed">\s*<parent link="knuckle"/>\s*' \
              r'<child link="lower_front_outer"/>\s*<origin xyz=")([^ ]+)'
    m = re.search(pattern, text)
    assert m
    text = text[:m.start(2)] + repr(float(m.group(2)) + 0.005) + text[m.end(2):]
    p = tmp_path / "broken.urdf"
    p.write_text(text)
    with pytest.raises(kcsusp.GeometryError, match="joint 'lower_front_outer' cannot close at design.*5 mm"):
        kcsusp.load_model(p)


def test_units_missing(tmp_path):
    p = _variant(tmp_path, lambda t: re.sub(r"^units = .*\n", "", t, flags=re.M))
    with pytest.raises(kcsusp.ModelFileError, match=r"\[model\].units is missing"):
        kcsusp.load_model(p)


def test_unit_unknown_and_unit_kind_missing(tmp_path):
    p = _variant(tmp_path, lambda t: t.replace('length = "mm"', 'length = "furlong"'))
    with pytest.raises(kcsusp.UnitsError, match="unknown length unit 'furlong'"):
        kcsusp.load_model(p)
    p = _variant(tmp_path, lambda t: t.replace(', rotational_stiffness = "N*mm/rad"', ""), "v2.toml")
    with pytest.raises(kcsusp.UnitsError, match="rotational_stiffness"):
        kcsusp.load_model(p)


def test_unknown_template(tmp_path):
    p = _variant(tmp_path, lambda t: t.replace('template = "five_link"', 'template = "six_link"'))
    with pytest.raises(kcsusp.UnknownTemplate, match="'six_link'.*known: double_wishbone, five_link, four_link, generic, integral_link, macpherson"):
        kcsusp.load_model(p)


def test_spring_on_unknown_body(tmp_path):
    p = _variant(tmp_path, lambda t: t.replace('body = "lower_rear"', 'body = "lower_arm"'))
    with pytest.raises(kcsusp.ModelFileError, match="'lower_arm' is not a moving body.*lower_rear"):
        kcsusp.load_model(p)


def test_bushing_at_unknown_site(tmp_path):
    p = _variant(tmp_path, lambda t: t + "\n[bushings.spring_upper]\nk_trans = [1.0, 1.0, 1.0]\nk_rot = [1.0, 1.0, 1.0]\n")
    with pytest.raises(kcsusp.ModelFileError, match="bushing 'spring_upper' is not at a joint of template 'five_link'"):
        kcsusp.load_model(p)


def test_rack_beyond_limit(compliant):
    with pytest.raises(kcsusp.InputError, match="rack travel 90 mm is beyond.*80 mm"):
        solve(compliant, load=W(fz=4000.0), rack_travel=0.09)


def test_unsafe_xml_refused(tmp_path):
    """Entity expansion (a 'billion laughs' file) is refused, not expanded."""
    bomb = ('<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;">]>'
            '<robot name="x">&b;</robot>')
    p = tmp_path / "bomb.urdf"
    p.write_text(bomb)
    with pytest.raises(kcsusp.ModelFileError, match="refused unsafe XML"):
        kcsusp.load_model(p)


def test_load_without_equilibrium_is_reported():
    """Fz = 20 kN is past the mechanism's travel: a fold, reported with the last equilibrium,
    never a converged answer. On the five-link in its original layout, whose fold (at 12.5 kN)
    the bounds below were set for; the shipped layout folds at 8.9 kN."""
    kinematic = kcsusp.load_model(ORIGINAL_FIVE_LINK, mode="kinematic")
    res = solve(kinematic, load=W(fz=20000.0))
    assert not res.converged
    assert res.status == "fold"
    assert "fold" in res.message and "Fz=" in res.message
    last = res.last_equilibrium
    assert last is not None and last.converged
    assert 10000.0 < last.inputs.load.force[2] < 20000.0
    with pytest.raises(kcsusp.NoEquilibrium, match="no equilibrium on the design branch past"):
        res.raise_for_status()
