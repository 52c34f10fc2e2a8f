"""Geometry of the K&C metrics (kcsusp.metrics) against CONVENTIONS.md, by hand-built poses.

Global frame ISO 8855 (x forward, y left, z up); side s = +1 left, -1 right; SI inside.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from kcsusp.conventions import (MIRROR, camber, contact_point, ground_normal_in_wheel_plane, heading,
                                outboard_normal, spin_axis_from_angles, toe)
from kcsusp.metrics import (SteerAxis, anti_pitch_percent, axis_ground_point, axis_wheel_centre_point,
                            caster, kingpin_offset_wc, kpi, mechanical_trail, normal_trail,
                            per_wheel_longitudinal_force, per_wheel_weight_transfer,
                            roll_centre_height_above_ground, roll_centre_z, scrub_radius,
                            steer_geometry)

SIDES = (1, -1)
DEG = math.pi / 180.0


def axis_from_angles(caster_rad: float, kpi_rad: float, side: int) -> np.ndarray:
    """Unit upward k with the given caster and KPI (inverse of caster() and kpi())."""
    k = np.array([-math.tan(caster_rad), -side * math.tan(kpi_rad), 1.0])
    return k / np.linalg.norm(k)


# --------------------------------------------------------------------------- toe and camber


@pytest.mark.parametrize("side", SIDES)
def test_toe_in_of_one_degree_reads_plus_one_degree_and_turns_the_front_inboard(side):
    """+1 deg toe-in reads toe = +1 deg on either side, and the heading points toward y = 0."""
    a = spin_axis_from_angles(1.0 * DEG, 0.0, side)
    assert math.degrees(toe(a, side)) == pytest.approx(1.0, abs=1e-12)
    assert math.degrees(camber(a)) == pytest.approx(0.0, abs=1e-12)
    f = heading(a, side)
    # front of the wheel turned toward the centreline: lateral heading component is -s sin(1 deg)
    assert f[1] == pytest.approx(-side * math.sin(1.0 * DEG), abs=1e-15)
    assert f[0] == pytest.approx(math.cos(1.0 * DEG), abs=1e-15)


@pytest.mark.parametrize("side", SIDES)
def test_camber_of_one_degree_reads_plus_one_degree_and_leans_the_top_outboard(side):
    """+1 deg camber reads camber = +1 deg on either side; the wheel-plane 'up' leans outboard."""
    a = spin_axis_from_angles(0.0, 1.0 * DEG, side)
    assert math.degrees(camber(a)) == pytest.approx(1.0, abs=1e-12)
    assert math.degrees(toe(a, side)) == pytest.approx(0.0, abs=1e-12)
    up = ground_normal_in_wheel_plane(a)  # from CP toward WC and on to the top of the wheel
    assert side * up[1] == pytest.approx(math.sin(1.0 * DEG), abs=1e-15)


@pytest.mark.parametrize("side", SIDES)
def test_toe_and_camber_together_round_trip(side):
    """Toe and camber read back independently when both are set (-0.3 deg toe, -1.5 deg camber)."""
    a = spin_axis_from_angles(-0.3 * DEG, -1.5 * DEG, side)
    assert math.degrees(toe(a, side)) == pytest.approx(-0.3, abs=1e-12)
    assert math.degrees(camber(a)) == pytest.approx(-1.5, abs=1e-12)


# --------------------------------------------------------------------------- Lotus report

# Published Lotus Suspension Analysis report of a double wishbone, quoted in CONVENTIONS.md:
LOTUS_CASTER_DEG = 16.22
LOTUS_KPI_DEG = 9.75
LOTUS_KINGPIN_OFFSET_GROUND_MM = 50.13  # = our scrub radius
LOTUS_CASTOR_OFFSET_GROUND_MM = 76.31  # = our mechanical trail
LOTUS_MECHANICAL_TRAIL_MM = 73.27  # = our normal trail
LOTUS_KINGPIN_OFFSET_WC_MM = 98.13  # = our kingpin offset at wheel centre
#: half a unit of the report's last printed digit (0.01 mm, 0.01 deg)
PRINTED = 0.005


def lotus_corner(side: int):
    """A wheel (zero toe and camber) and ball joints that realise the Lotus report's numbers.

    Derivation, from the definitions alone. At zero toe and camber ``a = (0, s, 0)``, so
    ``n_out = (0, s, 0)`` and ``f = (1, 0, 0)``. Scrub radius ``(CP - P_g).n_out = 50.13 mm``
    and mechanical trail ``(P_g - CP).f = 76.31 mm`` put ``P_g = CP - 50.13 mm n_out +
    76.31 mm f``. The axis climbs ``R`` from CP's plane to WC's plane, so
    ``P_w = P_g + (R / k_z) k`` and ``(WC - P_w).n_out = 50.13 mm - R s k_y / k_z
    = 50.13 mm + R tan(KPI)``. The report's 98.13 mm thus fixes
    ``R = 48.00 mm / tan(9.75 deg) = 279.34 mm`` (the report does not print R; a plausible
    wheel radius). The ball joints are two points of that line, 120 mm and 450 mm above CP.
    The wheel sits 20 mm above z = 0 (in bump on a rig): everything is measured from CP's
    plane, not from z = 0.
    """
    radius = 1e-3 * (LOTUS_KINGPIN_OFFSET_WC_MM - LOTUS_KINGPIN_OFFSET_GROUND_MM) / math.tan(LOTUS_KPI_DEG * DEG)
    a = spin_axis_from_angles(0.0, 0.0, side)
    wc = np.array([0.1, side * 0.78, radius + 0.02])
    cp = contact_point(wc, a, radius)
    k = axis_from_angles(LOTUS_CASTER_DEG * DEG, LOTUS_KPI_DEG * DEG, side)
    p_g = (cp - 1e-3 * LOTUS_KINGPIN_OFFSET_GROUND_MM * outboard_normal(a)
           + 1e-3 * LOTUS_CASTOR_OFFSET_GROUND_MM * heading(a, side))
    lower = p_g + (0.12 / k[2]) * k
    upper = p_g + (0.45 / k[2]) * k
    return wc, a, radius, cp, lower, upper


@pytest.mark.parametrize("side", SIDES)
def test_lotus_report_numbers_are_reproduced_to_printed_precision(side):
    """Lotus report (CONVENTIONS.md): every steer metric of the derived corner comes back.

    Caster, KPI, scrub radius, mechanical trail and (through the derived R) the kingpin
    offset at WC are inputs of the construction: they must come back to rounding (1e-9),
    which checks that the functions invert the hand derivation (P_g, P_w, n_out, f, R).
    Normal trail (Lotus "mechanical trail", 73.27 mm) is the one independent prediction:
    nothing in the construction sets it, and it must match the report to its printed
    precision (0.005 mm).
    """
    wc, a, radius, cp, lower, upper = lotus_corner(side)
    assert radius == pytest.approx(0.27934, abs=5e-6)
    geometry = steer_geometry(SteerAxis.from_two_points(lower, upper), wc, a, side, radius)
    assert geometry["caster_deg"] == pytest.approx(LOTUS_CASTER_DEG, abs=1e-9)
    assert geometry["kpi_deg"] == pytest.approx(LOTUS_KPI_DEG, abs=1e-9)
    assert geometry["scrub_radius_mm"] == pytest.approx(LOTUS_KINGPIN_OFFSET_GROUND_MM, abs=1e-9)
    assert geometry["mechanical_trail_mm"] == pytest.approx(LOTUS_CASTOR_OFFSET_GROUND_MM, abs=1e-9)
    assert geometry["normal_trail_mm"] == pytest.approx(LOTUS_MECHANICAL_TRAIL_MM, abs=PRINTED)
    assert geometry["normal_trail_mm"] == pytest.approx(
        LOTUS_CASTOR_OFFSET_GROUND_MM * math.cos(LOTUS_CASTER_DEG * DEG), abs=1e-9)
    assert geometry["kingpin_offset_wc_mm"] == pytest.approx(LOTUS_KINGPIN_OFFSET_WC_MM, abs=1e-9)
    assert math.isnan(geometry["steer_axis_pitch_mm_per_rad"])


def test_normal_trail_is_the_side_view_distance_from_the_contact_point():
    """Normal trail equals the x-z distance from CP to the nearest point of the projected axis."""
    wc, a, radius, cp, lower, upper = lotus_corner(1)
    # closest point of the 2-D line lower' + t (upper' - lower') to CP', by least squares
    p, d, c = lower[[0, 2]], (upper - lower)[[0, 2]], cp[[0, 2]]
    t = (c - p) @ d / (d @ d)
    distance = np.linalg.norm(p + t * d - c)
    axis = SteerAxis.from_two_points(lower, upper)
    assert normal_trail(axis, cp) == pytest.approx(distance, abs=1e-12)
    assert 1e3 * distance == pytest.approx(LOTUS_MECHANICAL_TRAIL_MM, abs=PRINTED)


def test_steer_metrics_do_not_depend_on_which_axis_point_or_order_is_given():
    """The axis is a line: swapping the two points or sliding the point along it changes nothing."""
    wc, a, radius, cp, lower, upper = lotus_corner(1)
    reference = steer_geometry(SteerAxis.from_two_points(lower, upper), wc, a, 1, radius)
    swapped = SteerAxis.from_two_points(upper, lower)
    assert swapped.direction[2] > 0.0
    slid = SteerAxis(point=lower + 3.0 * (upper - lower), direction=-(upper - lower))
    for axis in (swapped, slid):
        geometry = steer_geometry(axis, wc, a, 1, radius)
        for key, value in reference.items():
            if not math.isnan(value):
                assert geometry[key] == pytest.approx(value, abs=1e-9), key


def test_axis_points_lie_on_the_axis_in_the_stated_planes():
    """P_g is on the axis at CP's height and P_w at WC's height."""
    wc, a, radius, cp, lower, upper = lotus_corner(-1)
    axis = SteerAxis.from_two_points(lower, upper)
    for point, height in ((axis_ground_point(axis, cp), cp[2]), (axis_wheel_centre_point(axis, wc), wc[2])):
        assert point[2] == pytest.approx(height, abs=1e-15)
        assert np.linalg.norm(np.cross(point - lower, axis.direction)) == pytest.approx(0.0, abs=1e-14)


# --------------------------------------------------------------------------- signs in words


@pytest.mark.parametrize("side", SIDES)
def test_axis_top_leaning_rearward_gives_positive_caster(side):
    """Upper joint 50 mm behind the lower one, 300 mm higher: caster = atan(50/300) > 0."""
    lower = np.array([0.0, side * 0.70, 0.10])
    upper = np.array([-0.05, side * 0.70, 0.40])
    k = SteerAxis.from_two_points(lower, upper).direction
    assert math.degrees(caster(k)) == pytest.approx(math.degrees(math.atan2(0.05, 0.30)), abs=1e-12)
    assert caster(k) > 0.0


def test_axis_top_leaning_inboard_gives_positive_kpi_on_both_sides_and_mirrors():
    """Upper joint 40 mm inboard of the lower one: KPI > 0 left and right; mirror keeps caster and KPI."""
    lower_left = np.array([0.01, 0.72, 0.10])
    upper_left = np.array([-0.03, 0.68, 0.42])  # inboard on the left is toward -y
    k_left = SteerAxis.from_two_points(lower_left, upper_left).direction
    k_right = SteerAxis.from_two_points(MIRROR @ lower_left, MIRROR @ upper_left).direction
    assert k_right[1] > 0.0  # inboard on the right is toward +y
    expected_kpi = math.atan2(0.04, 0.32)
    assert kpi(k_left, 1) == pytest.approx(expected_kpi, abs=1e-12)
    assert kpi(k_right, -1) == pytest.approx(expected_kpi, abs=1e-12)
    assert caster(k_right) == pytest.approx(caster(k_left), abs=1e-15)
    assert caster(k_left) > 0.0
    # the wrong side flag flips KPI: the side is part of the definition
    assert kpi(k_right, 1) == pytest.approx(-expected_kpi, abs=1e-12)


@pytest.mark.parametrize("side", SIDES)
def test_ground_point_inboard_of_contact_point_gives_positive_scrub(side):
    """A vertical axis meeting the ground 30 mm inboard of CP: scrub radius +30 mm, trail 0."""
    a = spin_axis_from_angles(0.0, 0.0, side)
    cp = np.array([0.0, side * 0.80, 0.0])
    axis = SteerAxis(point=np.array([0.0, side * 0.77, 0.3]), direction=np.array([0.0, 0.0, 1.0]))
    assert scrub_radius(axis, cp, a) == pytest.approx(0.030, abs=1e-15)
    assert mechanical_trail(axis, cp, a, side) == pytest.approx(0.0, abs=1e-15)
    outboard = SteerAxis(point=np.array([0.0, side * 0.83, 0.3]), direction=np.array([0.0, 0.0, 1.0]))
    assert scrub_radius(outboard, cp, a) == pytest.approx(-0.030, abs=1e-15)


@pytest.mark.parametrize("side", SIDES)
def test_ground_point_ahead_of_contact_point_gives_positive_trail(side):
    """A vertical axis meeting the ground 25 mm ahead of CP: mechanical and normal trail +25 mm."""
    a = spin_axis_from_angles(0.0, 0.0, side)
    cp = np.array([0.0, side * 0.80, 0.0])
    axis = SteerAxis(point=np.array([0.025, side * 0.80, 0.3]), direction=np.array([0.0, 0.0, 1.0]))
    assert mechanical_trail(axis, cp, a, side) == pytest.approx(0.025, abs=1e-15)
    assert normal_trail(axis, cp) == pytest.approx(0.025, abs=1e-15)
    assert scrub_radius(axis, cp, a) == pytest.approx(0.0, abs=1e-15)
    behind = SteerAxis(point=np.array([-0.025, side * 0.80, 0.3]), direction=np.array([0.0, 0.0, 1.0]))
    assert mechanical_trail(behind, cp, a, side) == pytest.approx(-0.025, abs=1e-15)
    assert normal_trail(behind, cp) == pytest.approx(-0.025, abs=1e-15)


@pytest.mark.parametrize("side", SIDES)
def test_offsets_follow_the_wheel_when_it_is_toed(side):
    """At 5 deg toe-in, scrub and trail are measured along n_out and f, not along global y and x."""
    toe_rad = 5.0 * DEG
    a = spin_axis_from_angles(toe_rad, 0.0, side)
    cp = np.array([0.0, side * 0.80, 0.0])
    n_out, f = outboard_normal(a), heading(a, side)
    p_g = cp - 0.04 * n_out + 0.02 * f
    axis = SteerAxis(point=p_g, direction=np.array([0.0, 0.0, 1.0]))
    assert scrub_radius(axis, cp, a) == pytest.approx(0.04, abs=1e-15)
    assert mechanical_trail(axis, cp, a, side) == pytest.approx(0.02, abs=1e-15)
    # normal trail is a global side-view distance: the x offset of P_g from CP (vertical axis)
    assert normal_trail(axis, cp) == pytest.approx((p_g - cp)[0], abs=1e-15)


def test_horizontal_axis_has_no_ground_point():
    """A horizontal steer axis raises instead of returning a point at infinity."""
    axis = SteerAxis(point=np.zeros(3), direction=np.array([1.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match="horizontal"):
        axis_ground_point(axis, np.array([0.0, 0.8, -0.3]))
    with pytest.raises(ValueError, match="horizontal"):
        axis_wheel_centre_point(axis, np.array([0.0, 0.8, 0.0]))


# --------------------------------------------------------------------------- screw axis

LINE_POINT = np.array([0.12, 0.71, 0.25])
LINE_DIRECTION = np.array([-0.25, -0.15, 1.0]) / np.linalg.norm([-0.25, -0.15, 1.0])


def twist_about_line(rate: float, pitch: float):
    """(omega, v at origin) of a screw motion about LINE at ``rate`` [rad/s] with ``pitch`` [m/rad].

    A body point x moves at ``v(x) = omega x (x - p) + pitch omega``, so ``v(0) = p x omega + pitch omega``.
    """
    omega = rate * LINE_DIRECTION
    return omega, np.cross(LINE_POINT, omega) + pitch * omega


def assert_on_line_and_closest_to_origin(axis: SteerAxis):
    assert np.allclose(axis.direction, LINE_DIRECTION, atol=1e-15)
    assert np.linalg.norm(np.cross(axis.point - LINE_POINT, LINE_DIRECTION)) == pytest.approx(0.0, abs=1e-15)
    assert axis.point @ axis.direction == pytest.approx(0.0, abs=1e-15)


def test_pure_rotation_gives_its_line_and_zero_pitch():
    """A rotation about a known line returns that line (closest point to the origin) and pitch 0."""
    axis = SteerAxis.from_screw(*twist_about_line(2.0, 0.0))
    assert_on_line_and_closest_to_origin(axis)
    assert axis.pitch == pytest.approx(0.0, abs=1e-15)


def test_screw_with_known_pitch_returns_it():
    """A screw of pitch 12 mm/rad about a known line returns the line and 0.012 m/rad."""
    axis = SteerAxis.from_screw(*twist_about_line(0.7, 0.012))
    assert_on_line_and_closest_to_origin(axis)
    assert axis.pitch == pytest.approx(0.012, abs=1e-15)


def test_screw_direction_is_flipped_to_point_up_and_pitch_is_kept():
    """Steering the other way (omega pointing down) gives the same upward axis and the same pitch."""
    axis = SteerAxis.from_screw(*twist_about_line(-1.5, -0.004))
    assert axis.direction[2] > 0.0
    assert_on_line_and_closest_to_origin(axis)
    assert axis.pitch == pytest.approx(-0.004, abs=1e-15)
    same_motion_reversed = SteerAxis.from_screw(*twist_about_line(1.5, -0.004))
    assert same_motion_reversed.pitch == pytest.approx(axis.pitch, abs=1e-15)


def test_screw_of_a_ball_joint_rotation_matches_the_two_point_axis():
    """The twist of a rotation about two ball joints gives the same steer geometry as the joints."""
    wc, a, radius, cp, lower, upper = lotus_corner(1)
    omega = 0.3 * (upper - lower) / np.linalg.norm(upper - lower)
    screw = SteerAxis.from_screw(omega, np.cross(lower, omega))
    joints = steer_geometry(SteerAxis.from_two_points(lower, upper), wc, a, 1, radius)
    geometry = steer_geometry(screw, wc, a, 1, radius)
    for key, value in joints.items():
        if key != "steer_axis_pitch_mm_per_rad":
            assert geometry[key] == pytest.approx(value, abs=1e-9), key
    assert geometry["steer_axis_pitch_mm_per_rad"] == pytest.approx(0.0, abs=1e-12)


def test_pure_translation_has_no_screw_axis():
    """A twist with zero angular velocity raises ValueError that says why."""
    with pytest.raises(ValueError, match="no screw axis"):
        SteerAxis.from_screw(np.zeros(3), np.array([0.0, 0.0, 1.0]))


def test_steer_axis_is_immutable():
    """SteerAxis is frozen and its arrays are read-only (a caller cannot move a shared axis)."""
    axis = SteerAxis.from_two_points([0.0, 0.7, 0.1], [0.0, 0.68, 0.4])
    with pytest.raises(AttributeError):
        axis.pitch = 1.0
    with pytest.raises(ValueError):
        axis.point[0] = 1.0


# --------------------------------------------------------------------------- roll centre


@pytest.mark.parametrize("side", SIDES)
def test_swing_axle_roll_centre_is_the_pivot(side):
    """A wheel swinging about a pivot on the centreline at height h: RC_z = h, h - CP_z above ground."""
    pivot = np.array([0.0, 0.0, 0.31])
    cp = np.array([0.05, side * 0.76, 0.02])
    omega = np.array([side * 1.3, 0.0, 0.0])  # bump on either side
    v_cp = np.cross(omega, cp - pivot)
    assert v_cp[2] > 0.0
    assert roll_centre_z(cp, v_cp) == pytest.approx(0.31, abs=1e-15)
    assert roll_centre_height_above_ground(cp, v_cp) == pytest.approx(0.31 - 0.02, abs=1e-15)


@pytest.mark.parametrize("side", SIDES)
def test_instant_centre_off_the_centreline_gives_the_front_view_construction(side):
    """Front-view IC at (y_ic, z_ic): RC is where the line CP-IC crosses y = 0 (textbook construction)."""
    ic = np.array([0.0, side * 2.1, 0.18])
    cp = np.array([0.0, side * 0.75, 0.0])
    v_cp = np.cross(np.array([-side * 0.8, 0.0, 0.0]), cp - ic)
    slope = (ic[2] - cp[2]) / (ic[1] - cp[1])
    expected = cp[2] + slope * (0.0 - cp[1])
    assert expected == pytest.approx(-0.75 * 0.18 / 1.35, abs=1e-15)  # IC outboard of CP: RC below ground
    assert roll_centre_z(cp, v_cp) == pytest.approx(expected, abs=1e-15)


def test_vertical_contact_point_motion_puts_the_roll_centre_at_the_contact_point():
    """CP moving straight up (v_y = 0, as on an infinitely long swing arm): RC_z = CP_z, height 0."""
    cp = np.array([0.0, 0.76, -0.04])
    v_cp = np.array([0.02, 0.0, 1.0])
    assert roll_centre_z(cp, v_cp) == pytest.approx(-0.04, abs=1e-15)
    assert roll_centre_height_above_ground(cp, v_cp) == 0.0


def test_horizontal_contact_point_motion_has_no_roll_centre():
    """v_z = 0 raises instead of returning an infinite roll centre."""
    with pytest.raises(ValueError, match="no roll centre"):
        roll_centre_z(np.array([0.0, 0.76, 0.0]), np.array([0.0, 1.0, 0.0]))


# --------------------------------------------------------------------------- anti-pitch

H, L = 0.55, 2.70  # CG height and wheelbase [m]


def test_weight_transfer_signs_for_front_rear_braking_acceleration():
    """+h/(2L) front braking, -h/(2L) rear braking, the opposite under acceleration."""
    q = H / (2 * L)
    assert per_wheel_weight_transfer(H, L, "front", "braking") == pytest.approx(q, abs=1e-15)
    assert per_wheel_weight_transfer(H, L, "rear", "braking") == pytest.approx(-q, abs=1e-15)
    assert per_wheel_weight_transfer(H, L, "front", "acceleration") == pytest.approx(-q, abs=1e-15)
    assert per_wheel_weight_transfer(H, L, "rear", "acceleration") == pytest.approx(q, abs=1e-15)
    with pytest.raises(ValueError, match="known: front, rear"):
        per_wheel_weight_transfer(H, L, "middle", "braking")


def test_longitudinal_force_signs_and_points():
    """Braking -beta/2 at CP; chassis-reacted drive +delta/2 at WC; hub-mounted drive at CP."""
    assert per_wheel_longitudinal_force(0.68, "braking") == (pytest.approx(-0.34, abs=1e-15), "contact_point")
    assert per_wheel_longitudinal_force(0.68, "braking", drive="hub") == (
        pytest.approx(-0.34, abs=1e-15), "contact_point")
    assert per_wheel_longitudinal_force(1.0, "acceleration") == (0.5, "wheel_centre")
    assert per_wheel_longitudinal_force(1.0, "acceleration", drive="hub") == (0.5, "contact_point")
    with pytest.raises(ValueError, match="known: braking, acceleration"):
        per_wheel_longitudinal_force(0.5, "coasting")
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        per_wheel_longitudinal_force(1.2, "braking")


def swing_arm_dz_wc(force_x: float, force_z: float, at: np.ndarray, wc: np.ndarray, pivot: np.ndarray,
                    wheel_rate: float = 30e3) -> float:
    """WC vertical displacement [m] of a side-view swing arm under a force at ``at``.

    The wheel carrier pivots about an axis along y through ``pivot`` (the side-view instant
    centre), held by a vertical spring of ``wheel_rate`` at WC. A rotation ``phi`` about +y
    moves a point ``p`` by ``phi (r_z, 0, -r_x)``, ``r = p - pivot``; virtual work gives
    ``phi = Q / (k r_wc,x^2)`` with ``Q = F . (r_z, 0, -r_x)`` at the load point.
    """
    r_load, r_wc = at - pivot, wc - pivot
    generalised_force = force_x * r_load[2] - force_z * r_load[0]
    phi = generalised_force / (wheel_rate * r_wc[0] ** 2)
    return -phi * r_wc[0]


def anti_percent_of_swing_arm(axle: str, manoeuvre: str, fraction: float, pivot, *, drive="chassis"):
    wc = np.array([0.0, 0.78, 0.30])
    cp = np.array([0.0, 0.78, 0.0])
    dz_w = swing_arm_dz_wc(0.0, per_wheel_weight_transfer(H, L, axle, manoeuvre), cp, wc, pivot)
    fx, where = per_wheel_longitudinal_force(fraction, manoeuvre, drive=drive)
    dz_f = swing_arm_dz_wc(fx, 0.0, cp if where == "contact_point" else wc, wc, pivot)
    return anti_pitch_percent(dz_f, dz_w)


def test_anti_dive_of_a_swing_arm_is_the_textbook_tan_theta_formula():
    """Front braking, side-view IC behind and above CP: anti-dive = 100 beta tan(theta) L / h.

    theta is the angle of the line CP-IC (outboard brakes), the classic result; the helpers'
    signs are checked through a virtual-work model, not against each other. 100 % when
    tan(theta) = h / (beta L); 0 % with the IC on the ground.
    """
    beta = 0.7
    pivot = np.array([-1.2, 0.78, 0.20])  # behind and above the front contact point
    tan_theta = 0.20 / 1.2
    assert anti_percent_of_swing_arm("front", "braking", beta, pivot) == pytest.approx(
        100 * beta * tan_theta * L / H, rel=1e-12)
    full = np.array([-1.0, 0.78, H / (beta * L)])
    assert anti_percent_of_swing_arm("front", "braking", beta, full) == pytest.approx(100.0, rel=1e-12)
    on_ground = np.array([-1.0, 0.78, 0.0])
    assert anti_percent_of_swing_arm("front", "braking", beta, on_ground) == pytest.approx(0.0, abs=1e-12)


def test_anti_lift_of_a_rear_swing_arm_under_braking_is_positive_for_an_ic_ahead_and_above():
    """Rear braking, IC ahead of and above CP: anti-lift = 100 (1 - beta_front) tan(theta) L / h > 0."""
    beta_rear = 0.3
    pivot = np.array([1.5, 0.78, 0.15])
    expected = 100 * beta_rear * (0.15 / 1.5) * L / H
    assert expected > 0.0
    assert anti_percent_of_swing_arm("rear", "braking", beta_rear, pivot) == pytest.approx(expected, rel=1e-12)


def test_anti_squat_with_chassis_reacted_drive_uses_the_wheel_centre_line():
    """Rear acceleration, drive torque on the chassis: tan(theta) of the line WC-IC; hub drive: CP-IC."""
    delta = 1.0
    pivot = np.array([1.5, 0.78, 0.45])  # 150 mm above WC, 450 mm above CP
    assert anti_percent_of_swing_arm("rear", "acceleration", delta, pivot) == pytest.approx(
        100 * delta * (0.15 / 1.5) * L / H, rel=1e-12)
    assert anti_percent_of_swing_arm("rear", "acceleration", delta, pivot, drive="hub") == pytest.approx(
        100 * delta * (0.45 / 1.5) * L / H, rel=1e-12)


def test_anti_pitch_percent_formula_and_zero_deflection():
    """-100 dz_f / dz_w: a force deflection that cancels the transfer is 100 %; dz_w = 0 raises."""
    assert anti_pitch_percent(-0.002, 0.002) == pytest.approx(100.0, abs=1e-12)
    assert anti_pitch_percent(0.001, 0.004) == pytest.approx(-25.0, abs=1e-12)
    with pytest.raises(ValueError, match="undefined"):
        anti_pitch_percent(0.001, 0.0)
