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


def test_sweep_in_millimetres_equals_the_metre_alias_and_refuses_mm_as_metres():
    kin = kcsusp.load_model(FIVE, mode="kinematic")
    a = kcsusp.sweep_wheel_travel(kin, [-0.02, 0.0, 0.03], rack_travel=0.004)
    b = kcsusp.sweep_wheel_travel(kin, travels_mm=[-20.0, 0.0, 30.0], rack_travel_mm=4.0)
    assert all(r.converged for r in a + b)
    for ra, rb in zip(a, b):
        assert np.array_equal(ra.q, rb.q)
        assert rb.corners()[0].wheel_travel_mm == pytest.approx(ra.corners()[0].wheel_travel * 1e3, abs=1e-12)
        assert rb.inputs.rack_travel_mm == pytest.approx(4.0, abs=1e-12)
    with pytest.raises(InputError, match=r"travels=40 is in metres.*travels_mm=40"):
        kcsusp.sweep_wheel_travel(kin, [0.0, 40.0])
    with pytest.raises(InputError, match="not both"):
        kcsusp.sweep_wheel_travel(kin, [0.0], travels_mm=[0.0])


def test_unit_named_twins_of_model_and_result_data(susp):
    assert susp.wheel.radius_mm == susp.wheel.radius * 1e3
    assert susp.rack.travel_limit_mm == susp.rack.travel_limit * 1e3
    assert all(np.array_equal(m.point_mm, m.point * 1e3) for m in susp.mounts)
    res = solve(susp, wheel_travel_mm=25.0)
    assert res.converged
    view = res.corners()[0]
    assert view.wheel_travel_mm == pytest.approx(25.0, abs=1e-12)
    assert res.inputs.wheel_travel_mm == pytest.approx(25.0, abs=1e-12)
    assert res.inputs.wheel_travels_mm == (res.inputs.wheel_travel_mm,)
    # the rig holds the wheel centre 25 mm above design, read in mm on both sides
    assert view.wheel_centre_mm[2] - view.design_wheel_centre_mm[2] == pytest.approx(25.0, abs=1e-9)
    assert res.constraint_residual_mm == res.constraint_residual * 1e3
    hp, hp_mm = res.hardpoints(), res.hardpoints_mm()
    assert hp.keys() == hp_mm.keys() and all(np.array_equal(hp_mm[k], hp[k] * 1e3) for k in hp)


def test_clearance_and_kc_take_mm_and_refuse_metres_given_mm():
    from kcsusp import clearance
    from kcsusp.kc import run_kc

    kin = kcsusp.load_model(FIVE, mode="kinematic")
    si = clearance.collision_bodies(kin, link_radius=0.015, tyre_width=0.2)
    mm = clearance.collision_bodies(kin, link_radius_mm=15.0, tyre_width_mm=200.0)
    assert [s.radius for b in si for s in b.segments] == pytest.approx([s.radius for b in mm for s in b.segments],
                                                                       abs=1e-15)
    assert np.allclose([s.offset_b for b in si for s in b.segments], [s.offset_b for b in mm for s in b.segments],
                       rtol=0, atol=1e-15)  # the tyre's half width, 0.1 m
    with pytest.raises(InputError, match=r"link_radius=12 is in metres.*link_radius_mm=12"):
        clearance.collision_bodies(kin, link_radius=12.0)
    with pytest.raises(InputError, match="not both"):
        clearance.collision_bodies(kin, link_radius=0.015, link_radius_mm=15.0)
    a = clearance.sweep(kin, travels_m=[0.0, 0.02], racks_m=[0.0])
    b = clearance.sweep(kin, travels_mm=[0.0, 20.0])
    assert np.allclose(a.table["min_distance_mm"], b.table["min_distance_mm"], atol=1e-9, equal_nan=True)
    with pytest.raises(InputError, match=r"travels_m=20 is in metres.*travels_mm=20"):
        clearance.sweep(kin, travels_m=[0.0, 20.0])
    with pytest.raises(InputError, match="travel_mm"):
        run_kc(FIVE, "unused", travel=40.0, travel_mm=40.0)


def test_reaction_points_are_given_in_mm_beside_metres():
    """chassis_reactions() and joint_reactions() carry each point in mm (``point_mm``) beside
    the deprecated metres, and the reactions still balance the applied load about it."""
    comp = kcsusp.load_model(FIVE, mode="compliant")
    res = solve(comp, load=kcsusp.WheelLoad.from_engineering(fz=4000.0, fy=2000.0))
    rx, jr = res.chassis_reactions(), res.joint_reactions()
    assert rx and jr
    for r in rx + jr:
        assert np.array_equal(r["point_mm"], r["point"] * 1e3)
    f, m, c = res.applied_wrench()
    tm = sum(r["moment"] + np.cross(r["point_mm"] * 1e-3 - c, r["force"]) for r in rx)
    assert np.linalg.norm(tm - m) < 1e-9 * max(np.linalg.norm(f), 1.0)
