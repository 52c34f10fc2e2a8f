"""Hardpoint interchange: hand-written Adams/Car subsystem and CSV samples of the five-link
(in its original layout, tests/data/five_link_original_layout.toml, the geometry the samples
were written for) read to exactly its hardpoints (frame and unit converted as documented), tables
round-trip through the writers, and a file whose unit or frame cannot be determined is
refused."""

from pathlib import Path

import numpy as np
import pytest

from kcsusp import interchange as ic
from kcsusp.errors import ModelFileError

DATA = Path(__file__).parent / "data" / "interchange"
# the five-link the samples were written for (the shipped one has since moved its spring and toe link)
FIVE_LINK_TOML = Path(__file__).parent / "data" / "five_link_original_layout.toml"
FIVE = ic.model_hardpoints(FIVE_LINK_TOML)


def assert_same(a: dict, b: dict, tol=1e-12):
    """Same names in the same order, coordinates equal to ``tol`` [m] (text round trips of
    mm values through repr are exact; 1e-12 m is 1e-9 mm)."""
    assert list(a) == list(b)
    for n in a:
        np.testing.assert_allclose(a[n], b[n], rtol=0, atol=tol, err_msg=n)


def test_adams_sample_reads_to_the_model():
    """The hand-written .sub (Adams/Car frame, mm, hpl_/hpr_ names) is the five-link corner."""
    assert_same(ic.read_adams_sub(DATA / "five_link_adams.sub"), FIVE)


def test_csv_sample_reads_to_the_model():
    assert_same(ic.read_csv(DATA / "five_link.csv"), FIVE)


@pytest.mark.parametrize("unit", ["mm", "meter", "cm", "inch"])
def test_adams_round_trip(unit):
    """model -> .sub text (any unit) -> read: the same hardpoints."""
    text = ic.adams_sub_text(FIVE, length_unit=unit)
    assert f"LENGTH  =  '{unit}'" in text
    assert_same(ic.read_adams_sub(text=text), FIVE, tol=1e-12)


@pytest.mark.parametrize("unit", ["mm", "m", "in"])
def test_csv_round_trip(unit):
    text = ic.csv_text(FIVE, length_unit=unit)
    assert text.splitlines()[0] == f"name,x_{unit},y_{unit},z_{unit}"
    assert_same(ic.read_csv(text=text), FIVE, tol=1e-12)


def test_csv_sample_is_the_writers_output():
    """The writer's CSV of the model is the hand-written sample, line for line, as numbers."""
    written = ic.csv_text(FIVE).splitlines()
    sample = (DATA / "five_link.csv").read_text().splitlines()
    assert written[0] == sample[0] and len(written) == len(sample)
    for w, s in zip(written[1:], sample[1:]):
        assert w.split(",")[0] == s.split(",")[0]
        np.testing.assert_allclose([float(x) for x in w.split(",")[1:]], [float(x) for x in s.split(",")[1:]],
                                   rtol=1e-15)


def test_toml_block_loads(tmp_path):
    """The [hardpoints] block written from the Adams sample, put in place of the model's own,
    gives the same model file content."""
    import tomllib

    block = ic.hardpoints_toml(ic.read_adams_sub(DATA / "five_link_adams.sub"))
    doc = tomllib.loads(block)
    orig = tomllib.loads(FIVE_LINK_TOML.read_text())["hardpoints"]
    assert list(doc["hardpoints"]) == list(orig)
    for n in orig:
        np.testing.assert_allclose(doc["hardpoints"][n], orig[n], rtol=1e-15)


@pytest.mark.parametrize("edit,words", [
    (lambda t: t.replace(" LENGTH  =  'mm'\n", ""), "unit of the hardpoints cannot be determined"),
    (lambda t: t.replace("'mm'", "'furlong'"), "not a known unit"),
    (lambda t: t.replace("-750.0", "750.0", 1), "frame cannot be the one stated"),
    (lambda t: t.replace("-380.0", "abc"), "'abc' is not a number"),
    (lambda t: t.replace("-380.0", "nan"), "not finite"),
    (lambda t: t.replace("   230.0\n", "\n", 1), "fields"),
    (lambda t: t.replace("{hardpoint_name", "{name"), "no hardpoint table"),
])
def test_adams_refusals(edit, words):
    text = edit((DATA / "five_link_adams.sub").read_text())
    with pytest.raises(ModelFileError, match=words):
        ic.read_adams_sub(text=text)


def test_adams_iso_frame_stated():
    """The same sample read as if it were ISO is refused (its left points are on the right)."""
    with pytest.raises(ModelFileError, match="frame=adams_car"):
        ic.read_adams_sub(DATA / "five_link_adams.sub", frame="iso")


@pytest.mark.parametrize("text,words", [
    ("name,x,y,z\na,1,2,3\n", "length unit cannot be determined"),
    ("name,x_mm,y_m,z_mm\na,1,2,3\n", "different units"),
    ("name,x_mm,y_mm,z_mm\na,1,2\n", "3 fields"),
    ("name,x_mm,y_mm,z_mm\na b,1,2,3\n", "not a valid hardpoint name"),
    ("name,x_mm,y_mm,z_mm\na,1,2,3\na,1,2,3\n", "given twice"),
    ("name,x_mm,y_mm,z_mm\na,1,inf,3\n", "not finite"),
])
def test_csv_refusals(text, words):
    with pytest.raises(ModelFileError, match=words):
        ic.read_csv(text=text)
    assert ic.read_csv(text="name,x,y,z\na,1,2,3\n", length_unit="m")["a"].tolist() == [1.0, 2.0, 3.0]


def test_cli_round_trip(tmp_path, capsys):
    """``kcsusp hardpoints``: model -> .sub (m) -> CSV (in) -> [hardpoints] block (mm): the
    model's hardpoints again (1e-9 mm; inch and metre text are exact reprs of the scaled
    floats, so only the last bit can move)."""
    import tomllib

    from kcsusp.cli import main

    sub, csv_ = tmp_path / "c.sub", tmp_path / "c.csv"
    assert main(["hardpoints", str(FIVE_LINK_TOML), "--to", "sub", "--length-unit", "m", "-o", str(sub)]) == 0
    assert main(["hardpoints", str(sub), "--to", "csv", "--length-unit", "in", "-o", str(csv_)]) == 0
    capsys.readouterr()
    assert main(["hardpoints", str(csv_), "--to", "toml"]) == 0
    block = tomllib.loads(capsys.readouterr().out)["hardpoints"]
    assert_same({n: np.array(v) * 1e-3 for n, v in block.items()}, FIVE, tol=1e-12)
    assert main(["hardpoints", str(sub), "--frame", "iso"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "frame cannot be the one stated" in err
