"""Bad input, everywhere: every malformed model file ends in exit 1 and one line naming the
file, the block and key and what was expected; valid files with unusual names are
accepted; implausible values are refused with the reason. The files under data/bad_input/
are the inputs that once ended in a traceback, were wrongly refused or wrongly accepted."""

import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

import kcsusp
from kcsusp.cli import main

from conftest import FIVE_LINK_TOML, ROOT

DATA = Path(__file__).parent / "data" / "bad_input"

#: file -> words the one-line message must contain (besides the file's path)
REFUSED = {
    "t1_bushings_scalar.toml": ["[bushings] must be a table"],
    "t1_deep_array.toml": ["nested too deeply"],
    "t1_int_overflow.toml": ["[wheel].camber", "401 digits"],
    "t1_layout_axis_nested.toml": ["[[layout.joints]] entry 1", "axis", "2 names"],
    "t1_layout_body_bigint.toml": ["[[layout.links]] entry 2", "body must be a name"],
    "t1_layout_body_list.toml": ["[[layout.links]] entry 1", "body must be a name"],
    "t1_layout_joint_body_list.toml": ["[[layout.joints]] entry 1", "body1 must be a name"],
    "t1_layout_knuckle_pivot_int.toml": ["[layout].knuckle_pivot", "list of names"],
    "t1_layout_knuckle_points_int.toml": ["[layout].knuckle_points", "list of names"],
    "t1_layout_points_int.toml": ["[[layout.arms]] entry 1", "points", "list of names"],
    "t1_layout_rack_at_unknown.toml": ["hardpoint 'nope' is missing"],
    "t1_non_utf8.toml": ["not UTF-8", "offset 5"],
    "t1_rack_not_table.toml": ["[rack] must be a table"],
    "t1_side_list.toml": ["[model].side must be one of left, right"],
    "t1_silently_ignored_typos.toml": ["[model]: unknown key 'sides'", "did you mean 'side'"],
    "t2_urdf_inf_tyre_rate.urdf": ["tyre_rate", "finite"],
    "t2_urdf_nan_travel_limit.urdf": ["travel_limit", "finite"],
    "t2_urdf_tyre_rate_not_a_number.urdf": ["tyre_rate", "'abc'"],
}

#: valid files that were refused or crashed: (file, CLI arguments after the path)
ACCEPTED = {
    "t1_name_ampersand.toml": ["--fz", "4000"],
    "t1_name_double_dash.toml": ["--fz", "4000"],
    "t1_valid_file_named_with--dashes.toml": ["--fz", "4000"],
    "t2_xml_injection_via_model_name.toml": ["--fz", "4000"],
    "t6_model_name_with_path.toml": ["--fz", "4000"],
    "t2_urdf_utf16.urdf": ["--fz", "4000"],
    "t1_shipped_sliding_pillar_text_output.toml": ["--fz", "3000"],  # text output, not --json
}


def run(capsys, argv):
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def assert_one_line_error(code, err, path, words):
    assert code == 1, err
    assert err.count("\n") == 1 and err.startswith("kcsusp: error: "), err
    assert "Traceback" not in err
    assert str(path) in err, err
    for w in words:
        assert w in err, (w, err)


def test_every_sample_is_covered():
    """Each file of data/bad_input/ is in exactly one of the two tables below."""
    names = {p.name for p in DATA.iterdir()}
    assert names == set(REFUSED) | set(ACCEPTED)
    assert not set(REFUSED) & set(ACCEPTED)


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_refused_with_one_line(capsys, name):
    """A malformed file: exit 1 and one line naming the file and the key at fault."""
    path = DATA / name
    code, _, err = run(capsys, ["solve", str(path), "--fz", "4000", "--json"])
    assert_one_line_error(code, err, path, REFUSED[name])


@pytest.mark.parametrize("name", sorted(ACCEPTED))
def test_valid_unusual_file_accepted(capsys, name):
    """Names with &, --, quotes, markup or path separators, a file name with --, a UTF-16
    URDF and a generic layout in text output are valid input: a converged solve."""
    code, out, err = run(capsys, ["solve", str(DATA / name), *ACCEPTED[name]])
    assert code == 0, err
    assert "converged" in out and "Traceback" not in err


@pytest.mark.parametrize("name", ["t2_xml_injection_via_model_name.toml", "t1_name_ampersand.toml",
                                  "t1_name_double_dash.toml", "t1_valid_file_named_with--dashes.toml"])
def test_build_escapes_names(capsys, tmp_path, name):
    """``kcsusp build`` writes well-formed XML with no DOCTYPE whatever the model name and
    file name; the robot name reads back exactly as the file gives it."""
    import tomllib

    out = tmp_path / "m.urdf"
    code, _, err = run(capsys, ["build", str(DATA / name), "-o", str(out)])
    assert code == 0, err
    text = out.read_text()
    assert "<!DOCTYPE" not in text and "<!ENTITY" not in text
    root = ET.fromstring(text)  # well-formed
    expected = tomllib.loads((DATA / name).read_text())["model"]["name"]
    assert root.get("name") == expected
    # the comment is one comment: the document has exactly one "<!--" and one "-->"
    assert text.count("<!--") == 1 and text.count("-->") == 1


def test_utf16_urdf_equals_utf8(tmp_path):
    """The UTF-16 URDF is the same model as its UTF-8 text."""
    import numpy as np

    path = DATA / "t2_urdf_utf16.urdf"
    utf8 = tmp_path / "same.urdf"
    utf8.write_text(re.sub(r"^\s*<\?xml[^>]*\?>", "", path.read_bytes().decode("utf-16")), encoding="utf-8")
    a, b = kcsusp.load_model(path, mode="kinematic"), kcsusp.load_model(utf8, mode="kinematic")
    assert a.nv == b.nv
    np.testing.assert_array_equal(a.spring.free_length, b.spring.free_length)


# ------------------------------------------------------------------ special files

@pytest.mark.parametrize("kind", ["device", "directory", "fifo"])
def test_only_regular_files_are_read(capsys, tmp_path, kind):
    """/dev/zero, a directory or a FIFO as the model: refused at once (never read, never hangs)."""
    if kind == "device":
        path = Path("/dev/zero")
        if not path.exists():
            pytest.skip("no /dev/zero")
        path = tmp_path / "zero.toml"
        os.symlink("/dev/zero", path)
    elif kind == "directory":
        path = tmp_path / "dir.toml"
        path.mkdir()
    else:
        path = tmp_path / "pipe.urdf"
        os.mkfifo(path)
    code, _, err = run(capsys, ["solve", str(path)])
    assert_one_line_error(code, err, path, ["regular file" if kind != "directory" else "directory"])


def test_size_limit(capsys, tmp_path, monkeypatch):
    """A file larger than the limit is refused before it is read."""
    import kcsusp.files as files

    monkeypatch.setattr(files, "MAX_MODEL_BYTES", 1000)
    code, _, err = run(capsys, ["solve", str(FIVE_LINK_TOML)])
    assert_one_line_error(code, err, FIVE_LINK_TOML, ["larger than the 1000 bytes"])


# ------------------------------------------------------------------ unknown keys and ranges

def _variant(tmp_path, old, new, name="variant.toml"):
    text = FIVE_LINK_TOML.read_text()
    assert old in text, old
    p = tmp_path / name
    p.write_text(text.replace(old, new, 1))
    return p


@pytest.mark.parametrize("old,new,words", [
    ('side = "left"', 'sides = "right"', ["[model]: unknown key 'sides'", "'side'"]),
    ("travel_limit = 80.0", "travel_limits = 20.0", ["[rack]: unknown key 'travel_limits'", "'travel_limit'"]),
    ("rate = 90.0", "rat = 90.0", ["[spring]: unknown key 'rat'", "'rate'"]),
    ("radius = 330.0", "radius = 330.0\ncambr = 1.0", ["[wheel]: unknown key 'cambr'", "'camber'"]),
    ("orientation_zyx = [0.0, 0.0, 0.0]      # deg, bushing frame relative to global",
     "orientation = [0.0, 0.0, 0.0]",
     ["[bushings.upper_front_inner]: unknown key 'orientation'", "'orientation_zyx'"]),
    ("lever = 200.0", "levr = 200.0", ["[anti_roll_bar]: unknown key 'levr'", "'lever'"]),
    ("wheelbase = 2800.0", "wheel_base = 2800.0", ["[vehicle]: unknown key 'wheel_base'", "'wheelbase'"]),
    ("[wheel]", "[wheels]", ["unknown block [wheels]", "'wheel'"]),
    ('force = "N"', 'forces = "N"', ["[model].units", "force"]),
    ('template = "five_link"', 'template = "five_lnk"', ["unknown template 'five_lnk'", "'five_link'"]),
    ("tierod_outer      =", "tierod_outr      =", ["hardpoint 'tierod_outer' is missing", "the file gives 'tierod_outr': misspelt?"]),
])
def test_unknown_keys_suggest_the_nearest(capsys, tmp_path, old, new, words):
    """A mistyped key in any block is an error that names the nearest known key."""
    p = _variant(tmp_path, old, new)
    code, _, err = run(capsys, ["solve", str(p)])
    assert_one_line_error(code, err, p, words)


@pytest.mark.parametrize("old,new,words", [
    ("toe = 0.0", "toe = 180.0", ["[wheel].toe = 180.0 deg is outside -10 to 10 deg"]),
    ("camber = 0.0", "camber = -12.0", ["[wheel].camber", "outside -10 to 10 deg"]),
    ("wheel_centre      = [0.0, 750.0, 0.0]", "wheel_centre      = [0.0, 1e308, 0.0]",
     ["hardpoint 'wheel_centre'[1]", "outside -10 to 10 m"]),
    ('length = "mm"', 'length = "m"', ["hardpoint 'wheel_centre'[1] = 750.0 m is outside -10 to 10 m",
                                       "[model].units.length"]),
    ("radius = 330.0", "radius = 33.0", ["[wheel].radius = 33.0 mm is outside 100 to 1500 mm"]),
    ("radius = 330.0", "radius = nan", ["[wheel].radius must be finite"]),
    ("rate = 90.0", "rate = inf", ["[spring].rate must be finite"]),
    ("track = 1540.0         # mm", "track = 1540.0\nrack_ratio = 200.0",
     ["[vehicle].rack_ratio = 200.0 mm/rad is outside 20 to 200 mm per handwheel turn"]),
    ("brake_fraction = 0.35", "brake_fraction = 1.5", ["[vehicle].brake_fraction", "outside 0 to 1"]),
    ("design_load = 4000.0", "design_load = -4000.0", ["[spring].design_load must be positive"]),
    ('axle = "rear"', 'axle = "back"', ["[vehicle].axle must be one of front, rear"]),
    ('body = "lower_rear"', 'body = 3', ["[spring].body must be a name"]),
    ("upper_front_inner = [60.0, 380.0, 200.0]", '"upper front" = [60.0, 380.0, 200.0]',
     ["'upper front' is not a valid name"]),
])
def test_implausible_values_refused_with_reason(capsys, tmp_path, old, new, words):
    """Values outside their plausible range (or of the wrong kind) are refused, saying why."""
    p = _variant(tmp_path, old, new)
    code, _, err = run(capsys, ["solve", str(p)])
    assert_one_line_error(code, err, p, words)


def test_corner_span_catches_a_wrong_length_unit(capsys, tmp_path):
    """mm numbers declared as cm make the corner 7.5 m wide: refused, naming the unit."""
    text = FIVE_LINK_TOML.read_text().replace('length = "mm"', 'length = "cm"').replace("radius = 330.0", "radius = 33.0")
    p = tmp_path / "cm.toml"
    p.write_text(text)
    code, _, err = run(capsys, ["solve", str(p)])
    assert_one_line_error(code, err, p, ["the hardpoints span", "cm", "another unit"])


def test_rotational_unit_needed_only_when_used(tmp_path):
    """A model without bushings or anti-roll bar needs no rotational_stiffness unit."""
    text = (ROOT / "models" / "generic_sliding_pillar.toml").read_text()
    text = text.replace(', angle = "deg", rotational_stiffness = "N*mm/rad"', "")
    p = tmp_path / "plain.toml"
    p.write_text(text)
    susp = kcsusp.load_model(p, mode="compliant")
    assert susp.name == "sliding_pillar_example"
