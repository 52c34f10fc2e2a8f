"""Model-level warnings (``Suspension.warnings``) and the spring-seat check: a seat off the
body it is declared on warns with its distance and the body's nearest point, the distance is
the true one (checked against the segment distance of a two-point link computed here), it warns
beyond 1 mm plus the file's declared ``[spring].seat_offset`` and not before, the offset is
checked like every key, no shipped model, starter or axle warns, and the command line and the
JSON carry the warnings apart from a result's own ``warnings``."""

import json
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

import kcsusp
from kcsusp import model_checks
from kcsusp.cli import main
from kcsusp.model import suspension_from_urdf
from kcsusp.shipped import STARTERS, model_files, starter_text
from kcsusp.spec import spec_from_dict
from kcsusp.topologies import build_urdf

MODELS = Path(__file__).resolve().parents[1] / "models"
FIVE = MODELS / "five_link.toml"
SEAT = re.compile(r"spring 'spring': its lower seat is ([0-9.]+) mm from its body '(\w+)' "
                  r"\(nearest point '(\w+)', ([0-9.]+) mm away")


def _raw(path=FIVE) -> dict:
    return tomllib.loads(Path(path).read_text())


def _built(raw, mode="kinematic"):
    return suspension_from_urdf(build_urdf(spec_from_dict(raw, source="edited.toml")), mode=mode)


def _segment_distance(x, a, b) -> float:
    d = b - a
    t = min(1.0, max(0.0, float((x - a) @ d / (d @ d))))
    return float(np.linalg.norm(a + t * d - x))


def _lower_rear(raw):
    hp = {k: np.array(v, float) for k, v in raw["hardpoints"].items()}
    return hp["lower_rear_inner"], hp["lower_rear_outer"], hp["spring_lower"]


def _off_link(raw, distance_mm):
    """The five-link file with its seat moved to ``distance_mm`` from its link's axis, at the
    same place along it, straight down as far as the axis allows (the link runs across)."""
    a, b, x = _lower_rear(raw)
    e = (b - a) / np.linalg.norm(b - a)
    foot = a + ((x - a) @ e) * e
    n = np.array([0.0, 0.0, -1.0]) - (-e[2]) * e
    n /= np.linalg.norm(n)
    raw["hardpoints"]["spring_lower"] = (foot + distance_mm * n).tolist()
    return raw


def test_a_seat_far_off_its_link_warns_with_its_true_distance():
    raw = _off_link(_raw(), 180.0)
    susp = _built(raw)
    assert len(susp.warnings) == 1, susp.warnings
    m = SEAT.search(susp.warnings[0])
    assert m, susp.warnings[0]
    a, b, x = _lower_rear(raw)
    # a two-point link's hull is the segment between its ends: the distance computed here
    assert float(m.group(1)) == pytest.approx(_segment_distance(x, a, b), abs=0.05)  # printed to 0.1 mm
    assert float(m.group(1)) == pytest.approx(180.0, abs=0.05)
    assert m.group(2) == "lower_rear"
    assert m.group(3) == "lower_rear_outer"  # the nearer end
    assert float(m.group(4)) == pytest.approx(min(np.linalg.norm(x - a), np.linalg.norm(x - b)), abs=0.05)
    assert "[spring].body" in susp.warnings[0] and "\n" not in susp.warnings[0]
    # the file declares its 15 mm seat pan: the warning says so, and how to declare this distance
    assert "declared seat_offset 15 mm, so more than 16 mm" in susp.warnings[0]
    assert "[spring].seat_offset = 180 mm" in susp.warnings[0]
    # the same warning in either mode: it is a property of the file, not of the mode
    assert _built(raw, mode="compliant").warnings == susp.warnings


def _with_offset(raw, offset_mm):
    """``raw`` with ``[spring].seat_offset`` set to ``offset_mm`` (None: the key removed, so 0)."""
    raw["spring"].pop("seat_offset", None)
    if offset_mm is not None:
        raw["spring"]["seat_offset"] = offset_mm
    return raw


def test_without_a_declared_offset_a_seat_beyond_1_mm_warns():
    # 0.5 mm either side of the 1 mm limit: the distance is exact (the segment distance above)
    assert _built(_with_offset(_off_link(_raw(), 0.5), None)).warnings == []
    assert _built(_with_offset(_off_link(_raw(), 0.0), None)).warnings == []  # on the axis
    warned = _built(_with_offset(_off_link(_raw(), 1.5), None)).warnings
    assert len(warned) == 1 and float(SEAT.search(warned[0]).group(1)) == pytest.approx(1.5, abs=0.05)
    assert "no seat_offset declared, so more than 1 mm" in warned[0]
    assert "[spring].seat_offset = 2 mm" in warned[0]
    # the shipped seat, 14.9 mm below the link's axis, warns once its declaration is removed
    assert len(_built(_with_offset(_raw(), None)).warnings) == 1
    assert _built(_with_offset(_raw(), 0.0)).warnings == _built(_with_offset(_raw(), None)).warnings


@pytest.mark.parametrize("offset_mm", [15.0, 40.0])
def test_a_declared_offset_silences_exactly_up_to_it_plus_1_mm(offset_mm):
    for distance, warns in ((offset_mm - 10.0, False), (offset_mm, False), (offset_mm + 0.9, False),
                            (offset_mm + 1.1, True), (offset_mm + 5.0, True)):
        w = _built(_with_offset(_off_link(_raw(), distance), offset_mm)).warnings
        assert len(w) == int(warns), (distance, w)
        if warns:
            assert f"declared seat_offset {offset_mm:g} mm, so more than {offset_mm + 1:g} mm" in w[0]
            assert float(SEAT.search(w[0]).group(1)) == pytest.approx(distance, abs=0.05)


def test_the_shipped_offsets_are_just_above_the_measured_distances():
    """Each shipped declaration is the seat's measured distance (its warning without the
    declaration) rounded up to the next mm: no more slack than the distance needs."""
    declared = 0
    for path in model_files(MODELS):
        offset = _raw(path)["spring"].get("seat_offset")
        if offset is None:
            continue
        declared += 1
        w = _built(_with_offset(_raw(path), None)).warnings
        assert len(w) == 1, (path.name, w)
        distance = float(SEAT.search(w[0]).group(1))
        assert offset - 1.0 < distance < offset, (path.name, distance)
    assert declared == 6


def test_a_seat_declared_on_the_wrong_body_warns():
    raw = _raw(MODELS / "double_wishbone.toml")
    raw["spring"]["body"] = "uca"
    w = _built(raw).warnings
    assert len(w) == 1 and SEAT.search(w[0]).group(2) == "uca"
    assert "no seat_offset declared" in w[0]
    # a declared seat pan does not hide it: the seat is hundreds of mm off the upper arm
    raw["spring"]["seat_offset"] = 15.0
    w = _built(raw).warnings
    assert len(w) == 1 and float(SEAT.search(w[0]).group(1)) > 100.0 and "declared seat_offset 15 mm" in w[0]
    # the five-link seat declared on its upper front link instead of its lower rear link
    raw = _raw()
    raw["spring"]["body"] = "upper_front"
    w = _built(raw).warnings
    assert len(w) == 1 and SEAT.search(w[0]).group(2) == "upper_front" and float(SEAT.search(w[0]).group(1)) > 100.0


@pytest.mark.parametrize("value, expected", [
    (-1.0, r"\[spring\]\.seat_offset = -1\.0 mm is outside 0 to 1000 mm"),
    (1500.0, r"\[spring\]\.seat_offset = 1500\.0 mm is outside 0 to 1000 mm"),
    (float("nan"), r"\[spring\]\.seat_offset"),
    ("15", r"\[spring\]\.seat_offset"),
])
def test_a_bad_seat_offset_is_a_one_line_error(value, expected):
    raw = _raw()
    raw["spring"]["seat_offset"] = value
    with pytest.raises(kcsusp.ModelFileError, match=expected):
        spec_from_dict(raw, source="edited.toml")


def test_the_urdf_carries_the_offset_and_checks_it():
    urdf = build_urdf(spec_from_dict(_raw(), source="five_link.toml"))
    assert 'seat_offset="0.015"' in urdf  # SI, as every URDF number
    assert suspension_from_urdf(urdf, mode="kinematic").warnings == []
    assert len(suspension_from_urdf(urdf.replace('seat_offset="0.015"', ""), mode="kinematic").warnings) == 1
    for bad in ("nan", "-0.001", "2.0", "x"):
        with pytest.raises(kcsusp.ModelFileError, match="seat_offset"):
            suspension_from_urdf(urdf.replace('seat_offset="0.015"', f'seat_offset="{bad}"'), mode="kinematic")


def test_an_axle_checks_each_corner_with_the_one_declaration(tmp_path):
    from kcsusp.axle import load_axle

    assert load_axle(FIVE, mode="kinematic").warnings == []
    text, n = re.subn(r"^seat_offset\s*=.*\n", "", FIVE.read_text(), flags=re.M)
    assert n == 1
    path = tmp_path / "no_offset.toml"
    path.write_text(text)
    w = load_axle(path, mode="kinematic").warnings
    assert len(w) == 2 and {x.split("'")[1] for x in w} == {"left.spring", "right.spring"}
    assert all(float(re.search(r"lower seat is ([0-9.]+) mm", x).group(1)) == pytest.approx(14.9, abs=0.05) for x in w)


def test_hull_distance_of_a_triangle_and_a_tetrahedron():
    tri = np.array([[0.0, 0, 0], [1.0, 0, 0], [0.0, 1, 0]])
    assert model_checks.hull_distance([0.2, 0.2, 0.3], tri) == pytest.approx(0.3, abs=1e-9)  # above the face
    assert model_checks.hull_distance([-1.0, -1.0, 0.0], tri) == pytest.approx(np.sqrt(2), abs=1e-9)  # a vertex
    assert model_checks.hull_distance([0.5, -0.4, 0.0], tri) == pytest.approx(0.4, abs=1e-9)  # an edge
    tet = np.vstack([tri, [0.0, 0, 1]])
    assert model_checks.hull_distance([0.1, 0.1, 0.1], tet) == pytest.approx(0.0, abs=1e-9)  # inside


def test_hull_distance_equals_a_least_squares_projection_on_the_simplex():
    """Against an independent method: scipy's non-negative least squares for the hull weights
    (the sum held by a row weighted 1e5, so it is met to ~1e-10), on random point sets of 1 to
    8 points, some coplanar, with query points inside and outside."""
    from scipy.optimize import nnls

    rng = np.random.default_rng(11)
    for n in range(1, 9):
        for _ in range(40):
            P = rng.normal(size=(n, 3))
            if n >= 3 and rng.random() < 0.3:
                P[:, 2] = 0.0
            x = 1.5 * rng.normal(size=3)
            A = np.vstack([P.T, 1e5 * np.ones(n)])
            w, _ = nnls(A, np.r_[x, 1e5])
            ref = float(np.linalg.norm((w / w.sum()) @ P - x))
            assert model_checks.hull_distance(x, P) == pytest.approx(ref, abs=1e-8)


@pytest.mark.parametrize("path", model_files(MODELS) + sorted((MODELS / "urdf").glob("*.urdf")),
                         ids=lambda p: p.name)
def test_no_shipped_model_warns(path):
    assert kcsusp.load_model(path, mode="compliant").warnings == []


def test_no_starter_or_axle_warns():
    from kcsusp.axle import load_axle

    for template in STARTERS:
        assert _built(tomllib.loads(starter_text(template))).warnings == [], template
    assert load_axle(FIVE, mode="kinematic").warnings == []


@pytest.fixture
def off_seat_file(tmp_path):
    text = FIVE.read_text()
    raw = _off_link(_raw(), 180.0)
    new = "[" + ", ".join(f"{v:.6f}" for v in raw["hardpoints"]["spring_lower"]) + "]"
    text, n = re.subn(r"^spring_lower\s*=\s*\[[^\]]*\]", f"spring_lower = {new}", text, flags=re.M)
    assert n == 1
    path = tmp_path / "off_seat.toml"
    path.write_text(text)
    return path


def test_cli_solve_and_build_print_model_warnings(off_seat_file, capsys, tmp_path):
    code = main(["solve", str(off_seat_file), "--fz", "4000", "--mode", "kinematic", "--json"])
    out, err = capsys.readouterr()
    assert code == 0
    d = json.loads(out)
    assert len(d["model_warnings"]) == 1 and SEAT.search(d["model_warnings"][0])
    assert d["warnings"] == []  # the result's own warnings stay apart
    assert err.count("kcsusp: warning: spring 'spring': its lower seat") == 1
    assert main(["solve", str(off_seat_file), "--fz", "4000", "--mode", "kinematic"]) == 0
    assert "kcsusp: warning: spring 'spring'" in capsys.readouterr().err
    assert main(["sensitivity", str(off_seat_file), "--fz", "4000", "--mode", "kinematic", "--params", "spring",
                 "--outputs", "toe_deg", "--json"]) == 0
    out, err = capsys.readouterr()
    assert len(json.loads(out)["model_warnings"]) == 1 and "kcsusp: warning: spring 'spring'" in err
    assert main(["build", str(off_seat_file), "-o", str(tmp_path / "x.urdf")]) == 0
    assert "kcsusp: warning: spring 'spring'" in capsys.readouterr().err
    assert main(["solve", str(FIVE), "--fz", "4000", "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["model_warnings"] == [] and "warning" not in err


def test_kc_summary_lists_model_warnings(off_seat_file, tmp_path, capsys, monkeypatch):
    import kcsusp.rig as rig

    monkeypatch.setattr(rig, "LOAD_CASES", {"Fz4000": dict(fz=4000.0)})
    out = tmp_path / "r"
    assert main(["kc", str(off_seat_file), "--out", str(out), "--tests", "load_cases", "--no-plots",
                 "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "kcsusp: warning: " in err and "its lower seat is 180.0 mm" in err
    summary = (out / "summary.txt").read_text()
    assert "model warnings: 1" in summary and "its lower seat is 180.0 mm from its body 'lower_rear'" in summary
    # the same in metrics.json and on the report page, above the numbers
    (warned,) = json.loads((out / "metrics.json").read_text())["model_warnings"].values()
    assert len(warned) == 1 and "its lower seat is 180.0 mm" in warned[0]
    page = (out / "report.html").read_text()
    assert "Model warnings (1)" in page and page.index("Model warnings") < page.index("<h2>Metrics")
    assert "its lower seat is 180.0 mm" in page


def test_kc_report_of_a_clean_model_has_no_warning_section(tmp_path, monkeypatch):
    import kcsusp.rig as rig

    monkeypatch.setattr(rig, "LOAD_CASES", {"Fz4000": dict(fz=4000.0)})
    out = tmp_path / "r"
    assert main(["kc", str(MODELS / "five_link.toml"), "--out", str(out), "--tests", "load_cases", "--no-plots",
                 "--quiet"]) == 0
    assert json.loads((out / "metrics.json").read_text())["model_warnings"] == {"five_link_example": []}
    assert "Model warnings" not in (out / "report.html").read_text()
