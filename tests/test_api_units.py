"""The engineering-unit edge of the Python API: millimetre inputs to ``solve`` equal the SI
ones, unit-named result properties equal the SI ones converted, and a wheel travel given
in millimetres under the metre keyword is refused with the right keyword named."""

import math
from pathlib import Path

import numpy as np
import pytest

import kcsusp
from kcsusp.axle import load_axle
from kcsusp.errors import InputError
from kcsusp.solve import solve

FIVE = Path(__file__).resolve().parents[1] / "models" / "five_link.toml"


@pytest.fixture(scope="module")
def susp():
    return kcsusp.load_model(FIVE, mode="compliant")


def test_millimetre_inputs_equal_metre_inputs(susp):
    a = solve(susp, wheel_travel=0.03, rack_travel=0.004)
    b = solve(susp, wheel_travel_mm=30.0, rack_travel_mm=4.0)
    assert a.converged and b.converged
    assert np.array_equal(a.q, b.q)
    assert b.inputs.rack_travel == pytest.approx(0.004, abs=1e-15)


def test_unit_named_properties_are_the_si_ones_converted(susp):
    res = solve(susp, load=kcsusp.WheelLoad.from_engineering(fz=4500.0, fy=1000.0))
    assert res.converged
    for view in (res, res.corners()[0]):
        assert view.toe_deg == math.degrees(view.toe) and view.camber_deg == math.degrees(view.camber)
        assert np.array_equal(view.wheel_centre_mm, view.wheel_centre * 1e3)
        assert np.array_equal(view.contact_point_mm, view.contact_point * 1e3)
        assert view.spring_length_mm == view.spring_length * 1e3


def test_a_wheel_travel_in_mm_under_the_metre_keyword_is_refused(susp):
    with pytest.raises(InputError, match=r"wheel_travel=40 is in metres.*wheel_travel_mm=40"):
        solve(susp, wheel_travel=40.0)
    with pytest.raises(InputError, match="not both"):
        solve(susp, wheel_travel=0.04, wheel_travel_mm=40.0)
    with pytest.raises(InputError, match="not both"):
        solve(susp, rack_travel=0.004, rack_travel_mm=4.0)


def test_axle_wheel_travel_mm_by_corner():
    axle = load_axle(FIVE, mode="kinematic")
    a = solve(axle, wheel_travel={"left": 0.02, "right": -0.02})
    b = solve(axle, wheel_travel_mm={"left": 20.0, "right": -20.0})
    assert a.converged and np.array_equal(a.q, b.q)
    with pytest.raises(InputError, match="in metres"):
        solve(axle, wheel_travel={"left": 20.0, "right": -20.0})
