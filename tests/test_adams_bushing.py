"""Adams-style bushing property files (.bus): hand-written samples in the Adams layout read
to the same SI curves in two unit systems, the rate at zero deflection is the slope of the
curve kcsusp builds from the table, a model's bushing written as a .bus and read back into
the model solves to the same equilibrium, and malformed files are one-line errors."""

import math
import re
from pathlib import Path

import numpy as np
import pytest

import kcsusp
from kcsusp import adams_bushing as ab
from kcsusp.cli import main
from kcsusp.curves import HermiteCurve
from kcsusp.errors import ModelFileError
from kcsusp.solve import solve

DATA = Path(__file__).resolve().parent / "data" / "adams"
STOPS = Path(__file__).resolve().parents[1] / "models" / "five_link_stops.toml"


def test_sample_reads_in_si_with_its_rates():
    b = ab.read_adams_bushing(DATA / "lca_front_mm.bus")
    assert b.units["LENGTH"] == "mm" and b.units["ANGLE"] == "degrees"
    x, y = b.curves["y"]  # a straight line: 1000 N/mm
    assert np.allclose(x, [-5e-3, 0.0, 5e-3], rtol=0, atol=1e-15) and b.rates["y"] == pytest.approx(1e6, rel=1e-12)
    # torques are N*mm against degrees: 80000 N*mm per 20 deg = 80 N*m / 0.349 rad
    assert b.rates["rx"] == pytest.approx(80.0 / math.radians(20.0), rel=1e-12)
    assert b.k_trans.shape == (3,) and b.k_rot.shape == (3,)
    assert not b.is_linear()  # x and z are progressive


def test_two_unit_systems_give_the_same_bushing():
    a = ab.read_adams_bushing(DATA / "lca_front_mm.bus")
    b = ab.read_adams_bushing(DATA / "lca_front_si.bus")
    for d in ab.DIRECTIONS:
        for u, v in zip(a.curves[d], b.curves[d]):
            assert np.allclose(u, v, rtol=1e-12, atol=0.0)
        assert a.rates[d] == pytest.approx(b.rates[d], rel=1e-12)


def test_rate_at_zero_is_the_slope_of_kcsusps_own_curve():
    """The asymmetric z curve (300 N/mm in rebound, 250 N/mm in bump near 0): its rate is
    the slope at 0 of the monotone cubic a model builds through the table, not either
    segment's."""
    b = ab.read_adams_bushing(DATA / "lca_front_mm.bus")
    x, y = b.curves["z"]
    slope = HermiteCurve.pchip(x, y, x_ref=0.0).value(0.0)[1]
    assert b.rates["z"] == pytest.approx(slope, rel=1e-12)
    assert 250e3 < b.rates["z"] < 300e3


def test_model_bushing_round_trips_through_a_bus_file_to_the_same_equilibrium(tmp_path):
    """five_link_stops' lower_rear_inner (a y table, linear elsewhere) written as .bus, read
    back as a [bushings] block with six tables, put in place of the original block: the
    compliant corner under a lateral and a vertical load sits where it did (1e-9 mm,
    1e-9 deg), the tables reproducing the linear directions exactly."""
    bus = tmp_path / "lri.bus"
    assert main(["bushing", str(STOPS), "--name", "lower_rear_inner", "-o", str(bus)]) == 0
    block = tmp_path / "lri.toml"
    assert main(["bushing", str(bus), "--name", "lower_rear_inner", "-o", str(block)]) == 0
    text = STOPS.read_text()
    new_block = block.read_text().replace("# orientation_zyx", "orientation_zyx")
    edited = re.sub(r"\[bushings\.lower_rear_inner\]\n(?:.*\n)*?table_y = .*\n", new_block, text, count=1)
    assert edited != text and edited.count("[bushings.lower_rear_inner]") == 1
    assert [ln.split(" =")[0] for ln in new_block.splitlines() if ln.startswith("table_")] == [
        f"table_{d}" for d in ab.DIRECTIONS]
    model = tmp_path / "five_link_stops_bus.toml"
    model.write_text(edited)
    a_s = kcsusp.load_model(STOPS, mode="compliant")
    b_s = kcsusp.load_model(model, mode="compliant")
    for load in (kcsusp.WheelLoad.from_engineering(fz=4500.0, fy=3000.0),
                 kcsusp.WheelLoad.from_engineering(fz=7000.0, fx=-2000.0)):
        a, b = solve(a_s, load=load), solve(b_s, load=load)
        assert a.converged and b.converged
        assert np.max(np.abs(a.wheel_centre_mm - b.wheel_centre_mm)) < 1e-9
        assert abs(a.toe_deg - b.toe_deg) < 1e-9 and abs(a.camber_deg - b.camber_deg) < 1e-9


def test_linear_rates_only_and_the_writer_reads_back():
    kt, kr = np.array([3.2e6, 4.2e5, 2.5e5]), np.array([16.0, 3.0, 3.0])
    b = ab.read_adams_bushing(text=ab.adams_bushing_text(kt, kr))
    assert b.is_linear()
    assert np.allclose(b.k_trans, kt, rtol=1e-12) and np.allclose(b.k_rot, kr, rtol=1e-12)
    block = ab.bushing_toml(b, "m1")
    assert "table_" not in block and "[bushings.m1]" in block
    assert "k_trans = [3200.0, 420.0, 250.0]" in block


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace(" LENGTH             = 'mm'\n", ""), "no \\[UNITS\\] LENGTH"),
    (lambda t: t.replace("'newton'", "'furlong'"), "not a known unit"),
    (lambda t: t.replace("  0.0              0.0\n  5.0           5000.0", "  0.0            100.0\n  5.0           5000.0"),
     "pass through \\(0, 0\\)"),
    (lambda t: t.replace("  6.0          21000.0", "  6.0           2000.0"), "falls"),
    (lambda t: t.replace("  3.0           6000.0", "  3.0           six"), "not two numbers"),
    (lambda t: re.sub(r"\[TZ_CURVE\](.*\n)*", "", t), "no curve for rz"),
    (lambda t: "[UNITS]\n LENGTH = 'mm'\n", "no curve found"),
])
def test_malformed_files_are_one_line_errors(edit, message):
    text = edit((DATA / "lca_front_mm.bus").read_text())
    with pytest.raises(ModelFileError, match=message) as exc:
        ab.read_adams_bushing(text=text)
    assert "\n" not in str(exc.value)


def test_cli_refuses_an_unknown_bushing_and_an_unknown_file_kind(tmp_path, capsys):
    assert main(["bushing", str(STOPS), "--name", "nowhere"]) == 1
    assert "no bushing 'nowhere'" in capsys.readouterr().err
    assert main(["bushing", str(tmp_path / "x.txt"), "--name", "a"]) == 1
