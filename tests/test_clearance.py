"""Clearance (coal): signed distances of capsules against closed-form segment geometry, a
contact placed at a known wheel travel found at the right grid points, the pair table's
structure (which pairs are checked), failed grid points recorded, and the CLI."""

import math

import numpy as np
import pandas as pd
import pytest

from kcsusp import clearance
from kcsusp.cli import main
from kcsusp.solve import solve

from conftest import FIVE_LINK_TOML

LINKS = ("upper_front", "upper_rear", "lower_front", "lower_rear", "tierod")


def _segment_distance(p1, q1, p2, q2):
    """Closest distance between segments [p1, q1] and [p2, q2] by dense sampling of one
    and the exact point-segment distance to the other (independent of coal)."""
    best = math.inf
    for s in np.linspace(0.0, 1.0, 20001):
        best = min(best, _point_segment_distance(p1 + s * (q1 - p1), p2, q2))
    return best


def _point_segment_distance(c, a, b):
    ab = b - a
    t = float(np.clip((c - a) @ ab / (ab @ ab), 0.0, 1.0))
    return float(np.linalg.norm(c - (a + t * ab)))


@pytest.mark.parametrize("p2, q2", [
    ((0.1, -0.5, 0.2), (0.1, 0.5, 0.2)),    # skew, closest points inside both segments: 0.2
    ((0.8, -0.5, 0.2), (0.8, 0.5, 0.2)),    # closest point at an end of the first segment
    ((0.9, 0.0, 0.0), (1.9, 0.0, 0.0)),     # collinear, end to end: 0.4
    ((0.0, 0.3, 0.1), (0.6, -0.2, 0.45)),   # generic skew pair
])
def test_capsule_distance_is_segment_distance_minus_radii(p2, q2):
    """Two capsules of radii r1, r2 are ``d_segments - r1 - r2`` apart. Reference: the
    closed-form point-segment distance minimised over 20001 samples of the other segment
    (error below 1e-7 m for these 1 m segments); coal's capsule-capsule distance is exact, so
    1e-6 m is the tolerance."""
    p1, q1 = np.array([-0.5, 0.0, 0.0]), np.array([0.5, 0.0, 0.0])
    p2, q2 = np.array(p2), np.array(q2)
    r1, r2 = 0.012, 0.02
    d, n1, n2 = clearance.shape_distance(clearance.segment_shape("capsule", r1, p1, q1),
                                         clearance.segment_shape("capsule", r2, p2, q2))
    expected = _segment_distance(p1, q1, p2, q2) - r1 - r2
    assert d == pytest.approx(expected, abs=1e-6)
    # the nearest points lie on the capsule surfaces, |n1 - n2| apart
    assert np.linalg.norm(n2 - n1) == pytest.approx(d, abs=1e-6)


def test_overlapping_capsules_give_negative_penetration():
    """Capsules whose axes are 10 mm apart with radii 12 and 20 mm overlap by 22 mm: the
    signed distance is -22 mm (a contact is distance <= 0)."""
    a = clearance.segment_shape("capsule", 0.012, [-0.5, 0, 0], [0.5, 0, 0])
    b = clearance.segment_shape("capsule", 0.020, [0, -0.5, 0.01], [0, 0.5, 0.01])
    d, _, _ = clearance.shape_distance(a, b)
    assert d == pytest.approx(-0.022, abs=1e-6)


# ---------------------------------------------------------------------- contact at a known travel

SPHERE_RADIUS = 0.02  # [m]
TARGET_TRAVEL = 0.045  # [m] the travel the obstacle is placed for (the exact one comes from bisection)


def _upper_front_gap(kinematic, centre, travel):
    """Analytic gap [m] between the upper_front link capsule and the sphere at a wheel travel:
    point-segment distance from the sphere centre to the link's hardpoints at the solved pose,
    minus both radii."""
    hp = solve(kinematic, wheel_travel=travel).raise_for_status().hardpoints()
    return _point_segment_distance(centre, hp["upper_front_inner"], hp["upper_front_outer"]) \
        - clearance.DEFAULT_LINK_RADIUS - SPHERE_RADIUS


@pytest.fixture(scope="module")
def sphere_above_upper_front(kinematic):
    """A sphere fixed to the chassis right above the midpoint of the upper front link at
    45 mm bump (the link rises into it in bump), and the travel where the gap closes, by
    bisection on the analytic gap at solved poses."""
    hp = solve(kinematic, wheel_travel=TARGET_TRAVEL).raise_for_status().hardpoints()
    mid = 0.5 * (hp["upper_front_inner"] + hp["upper_front_outer"])
    centre = mid + np.array([0.0, 0.0, clearance.DEFAULT_LINK_RADIUS + SPHERE_RADIUS])
    lo, hi = 0.0, 0.08
    assert _upper_front_gap(kinematic, centre, lo) > 0 > _upper_front_gap(kinematic, centre, hi)
    for _ in range(40):
        mid_t = 0.5 * (lo + hi)
        if _upper_front_gap(kinematic, centre, mid_t) > 0:
            lo = mid_t
        else:
            hi = mid_t
    return centre, 0.5 * (lo + hi)


def test_sweep_flags_contact_at_the_travel_it_happens(kinematic, sphere_above_upper_front):
    """An obstacle placed so that the upper front link touches it at t* (bisection, between
    40 and 50 mm): the sweep over -80..80 mm in 10 mm steps gives, at every grid point, the
    analytic gap (to 1e-6 m: coal's sphere-capsule distance is exact), flags contact exactly
    at the grid points past t*, and reports the minimum at the top of the sweep."""
    import coal

    centre, t_star = sphere_above_upper_front
    assert 0.040 < t_star < 0.050
    placement = np.eye(4)
    placement[:3, 3] = centre
    ob = clearance.Obstacle("probe", coal.Sphere(SPHERE_RADIUS), placement)
    travels = [t * 1e-3 for t in range(-80, 81, 10)]
    res = clearance.sweep(kinematic, travels_m=travels, racks_m=[0.0], obstacles=[ob])
    assert res.points["converged"].all()
    d = res.distances
    probe = d[(d["body_a"] == "upper_front") & (d["body_b"] == "probe")].set_index("wheel_travel_mm")
    for t in travels:
        expected = _upper_front_gap(kinematic, centre, t)
        assert probe.at[round(t * 1e3, 6), "distance_mm"] * 1e-3 == pytest.approx(expected, abs=1e-6)
        assert (probe.at[round(t * 1e3, 6), "distance_mm"] <= 0) == (t > t_star)
    row = res.table[(res.table["body_a"] == "upper_front") & (res.table["body_b"] == "probe")].iloc[0]
    assert bool(row["contact"])
    assert row["wheel_travel_mm"] == 80.0 and row["rack_mm"] == 0.0
    assert row["min_distance_mm"] == pytest.approx(probe["distance_mm"].min())


# ---------------------------------------------------------------------- pair table

def test_pair_table_checks_every_pair_not_joined_directly(kinematic):
    """The five-link's bodies are its five links, the knuckle, the tyre and the spring. Every
    link is joined to the knuckle (its outer ball joint) and so to the tyre riding on it; the
    spring sits on the lower rear link ([spring] body in the hardpoint file) and the chassis.
    Every other pair is checked, once: the 10 link-link pairs, the spring against the other
    four links, the knuckle and the tyre. The table has one row per pair with its minimum,
    where it occurs, and the contact flag (min <= 0), closest first."""
    travels = [-0.04, 0.0, 0.04]
    racks = [-0.02, 0.0, 0.02]
    res = clearance.sweep(kinematic, travels_m=travels, racks_m=racks)
    joined = {frozenset(p) for link in LINKS for p in ((link, "knuckle"), (link, "tyre"))}
    joined |= {frozenset(("knuckle", "tyre")), frozenset(("spring", "lower_rear"))}
    names = (*LINKS, "knuckle", "tyre", "spring")
    expected = {frozenset((a, b)) for i, a in enumerate(names) for b in names[i + 1:]} - joined
    t = res.table
    assert list(t.columns) == ["body_a", "body_b", "min_distance_mm", "wheel_travel_mm", "rack_mm", "contact"]
    got = [frozenset((a, b)) for a, b in zip(t["body_a"], t["body_b"])]
    assert len(got) == len(set(got)) == 16
    assert set(got) == expected
    assert t["min_distance_mm"].is_monotonic_increasing
    assert (t["contact"] == (t["min_distance_mm"] <= 0)).all()
    assert set(t["wheel_travel_mm"]) <= {-40.0, 0.0, 40.0} and set(t["rack_mm"]) <= {-20.0, 0.0, 20.0}
    assert len(res.points) == 9 and res.points["converged"].all()
    # the table's minimum is the minimum of the per-point distances, at the point it names
    d = res.distances
    for _, r in t.iterrows():
        sel = d[(d["body_a"] == r["body_a"]) & (d["body_b"] == r["body_b"])]
        i = sel["distance_mm"].idxmin()
        assert r["min_distance_mm"] == sel.at[i, "distance_mm"]
        assert (r["wheel_travel_mm"], r["rack_mm"]) == (sel.at[i, "wheel_travel_mm"], sel.at[i, "rack_mm"])
    assert res.closest == (t.iloc[0]["body_a"], t.iloc[0]["body_b"])


def test_failed_grid_point_is_recorded_not_fatal(kinematic):
    """A wheel travel of 500 mm is past the mechanism's range (the rig drives the linkage
    into its dead centre at the end of travel, about 381 mm: a lock-up): that grid point is
    recorded with its status and reason, the others still give the table."""
    res = clearance.sweep(kinematic, travels_m=[0.0, 0.05, 0.5], racks_m=[0.0])
    pts = res.points.set_index("wheel_travel_mm")
    assert not pts.at[500.0, "converged"] and pts.at[500.0, "status"] == "lock-up" and pts.at[500.0, "message"]
    assert pts.loc[[0.0, 50.0], "converged"].all()
    assert res.table["min_distance_mm"].notna().all()
    assert set(res.distances["wheel_travel_mm"]) == {0.0, 50.0}
    assert "no equilibrium at travel +500 mm" in clearance.format_table(res)


def test_parse_range_mm():
    """Ranges include their stop; lists and single values work; bad input names the flag."""
    assert clearance.parse_range_mm("-80:80:40", what="--travel") == pytest.approx([-0.08, -0.04, 0.0, 0.04, 0.08])
    assert clearance.parse_range_mm("0:25:10", what="--travel") == pytest.approx([0.0, 0.01, 0.02])
    assert clearance.parse_range_mm("-5,0,7.5", what="--steer") == pytest.approx([-0.005, 0.0, 0.0075])
    assert clearance.parse_range_mm("0", what="--steer") == [0.0]
    for bad in ("1:2", "5:1:1", "0:10:0", "x", "", "nan"):
        with pytest.raises(clearance.InputError, match="--travel"):
            clearance.parse_range_mm(bad, what="--travel")


def test_cli_clearance_prints_table_and_writes_csv(tmp_path, capsys):
    """``kcsusp clearance MODEL --travel -40:40:40 --steer -20:20:20 --csv FILE``: exit 0, the
    table on stdout with every checked pair, the same pairs in the CSV (mm columns)."""
    out = tmp_path / "clearance.csv"
    code = main(["clearance", str(FIVE_LINK_TOML), "--travel", "-40:40:40", "--steer", "-20:20:20",
                 "--csv", str(out)])
    text = capsys.readouterr().out
    assert code == 0
    df = pd.read_csv(out)
    assert list(df.columns) == ["body_a", "body_b", "min_distance_mm", "wheel_travel_mm", "rack_mm", "contact"]
    assert len(df) == 16
    for a, b in zip(df["body_a"], df["body_b"]):
        assert any(a in line and b in line for line in text.splitlines())
    assert "9 of 9 grid points solved" in text


def test_cli_clearance_bad_input(capsys):
    """A rack travel past the rack's limit and a malformed range are bad input (exit 1, one line)."""
    assert main(["clearance", str(FIVE_LINK_TOML), "--steer", "-100:100:100"]) == 1
    err = capsys.readouterr().err
    assert "travel limit" in err and len(err.strip().splitlines()) == 1
    assert main(["clearance", str(FIVE_LINK_TOML), "--travel", "a:b:c"]) == 1
    assert "--travel" in capsys.readouterr().err
    assert main(["clearance", str(FIVE_LINK_TOML), "--spring-radius", "-5"]) == 1
    assert "--spring-radius" in capsys.readouterr().err


def test_bodies_from_frames_for_every_template():
    """Bodies come from the frames, not from names: in every shipped model each moving body
    with n distinct points has n - 1 segments (a tree), the knuckle a star from the wheel
    centre; a double wishbone's A-arms are their two arms (the front-rear pivot line, the
    longest side, is not a segment)."""
    import kcsusp
    from kcsusp.bodies import KNUCKLE, MOVING, suspension_bodies
    from kcsusp.shipped import model_files

    for path in model_files(FIVE_LINK_TOML.parent):
        susp = kcsusp.load_model(path, mode="kinematic")
        for body in suspension_bodies(susp).values():
            n = len(body.point_frames)
            if body.kind in (MOVING, KNUCKLE) and n >= 2:
                assert len(body.segments) == n - 1, (path, body.name)
            if body.kind == KNUCKLE:
                centre = body.point_frames.index(susp.wheel.centre_frame) if susp.wheel.centre_frame in \
                    body.point_frames else 0
                assert all(centre in seg for seg in body.segments)
    dw = kcsusp.load_model(FIVE_LINK_TOML.parent / "double_wishbone.toml", mode="kinematic")
    bodies = suspension_bodies(dw)
    for name in ("uca", "lca"):  # the pivot line is never a segment
        body = bodies[name]
        edges = {frozenset((body.point_names[i], body.point_names[k])) for i, k in body.segments}
        assert frozenset((f"{name}_front", f"{name}_rear")) not in edges, edges
    uca = bodies["uca"]  # three points: front, rear, outer -> the two arms
    ends = [uca.point_names[i].split("@")[0] for seg in uca.segments for i in seg]
    assert len(uca.segments) == 2 and ends.count("uca_outer") == 2, ends
