"""Universal-joint cross axes set in the model file ([universal_joints]): the built joint
uses the given axis, a link-carried point off the link axis moves as the universal joint's
own kinematics say (an independent construction from the solved link end points), a point
on the link axis does not depend on the axes, and bad entries are one-line errors."""

import copy

import numpy as np
import pytest

from kcsusp.errors import KcsuspError
from kcsusp.model import suspension_from_urdf
from kcsusp.solve import solve
from kcsusp.spec import read_toml, spec_from_dict
from kcsusp.topologies import build_urdf
from kcsusp.topologies.base import universal_axes

from pathlib import Path

FIVE = Path(__file__).resolve().parents[1] / "models" / "five_link.toml"
RAW = read_toml(FIVE)
INNER, OUTER, POINT = "lower_rear_inner", "lower_rear_outer", "spring_lower"
OFF_AXIS = np.array([0.0, 0.0, 30.0])  # mm: the spring seat moved (further) off the link's axis


def _raw(axis=None, off=None, side="left", on_axis=False):
    """The shipped five-link's table, optionally with the universal joint's first axis, the
    spring seat put on the lower rear link's axis (60 % from its inner end; the shipped seat
    is 15 mm below it) and the seat moved by ``off`` [mm]."""
    r = copy.deepcopy(RAW)
    r["model"]["side"] = side
    if axis is not None:
        r["universal_joints"] = {INNER: list(axis)}
    if on_axis:
        hp = r["hardpoints"]
        hp[POINT] = list(np.add(hp[INNER], 0.6 * np.subtract(hp[OUTER], hp[INNER])))
    if off is not None:
        r["hardpoints"][POINT] = list(np.add(r["hardpoints"][POINT], off))
    return r


def _solve(raw, travel_m=0.05):
    spec = spec_from_dict(raw, source="test")
    susp = suspension_from_urdf(build_urdf(spec), mode="kinematic", source="test")
    eq = solve(susp, wheel_travel=travel_m)
    assert eq.converged, eq.message
    return spec, eq


def test_the_default_axis_given_explicitly_gives_the_same_motion():
    """Given as the default first axis (scaled: only its direction counts), the off-axis seat
    moves exactly as without the entry (round-off apart)."""
    spec = spec_from_dict(_raw(), source="test")
    a1, _ = universal_axes(spec.hardpoints[INNER], spec.hardpoints[OUTER])
    p_default = _solve(_raw(off=OFF_AXIS))[1].hardpoints()[POINT]
    p_given = _solve(_raw(axis=a1 * 3.0, off=OFF_AXIS))[1].hardpoints()[POINT]
    assert np.linalg.norm(p_given - p_default) < 1e-12


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("axis", [(0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.3, -0.2, 0.9)])
def test_an_off_axis_point_follows_the_universal_joint(axis, side):
    """The link's rotation is fixed by its end points and the joint: the first cross axis a1
    stays fixed in the chassis, the second a2 (fixed in the link) stays perpendicular to a1
    and to the link axis e. Rebuild the rotation from the solved end points that way and
    carry the design offset of the spring seat: it must match the solved seat to 1e-9 m."""
    spec, eq = _solve(_raw(axis=axis, off=OFF_AXIS, side=side))
    hp0 = spec.hardpoints
    a_file = np.array(axis) * (np.array([1.0, -1.0, 1.0]) if side == "right" else 1.0)
    a1, a2 = universal_axes(hp0[INNER], hp0[OUTER], a_file)
    hp = eq.hardpoints()
    e0 = (hp0[OUTER] - hp0[INNER]) / np.linalg.norm(hp0[OUTER] - hp0[INNER])
    e = (hp[OUTER] - hp[INNER]) / np.linalg.norm(hp[OUTER] - hp[INNER])
    assert np.allclose(hp[INNER], hp0[INNER], atol=1e-12)  # rigid inner end in kinematic mode
    a2n = np.cross(e, a1)
    a2n /= np.linalg.norm(a2n)
    a2n *= np.sign(a2n @ a2)  # continuity from the design pose (0.05 m of travel turns it by degrees)
    B0 = np.column_stack([e0, a2, np.cross(e0, a2)])
    B = np.column_stack([e, a2n, np.cross(e, a2n)])
    R = B @ B0.T
    predicted = hp[INNER] + R @ (hp0[POINT] - hp0[INNER])
    assert np.linalg.norm(predicted - hp[POINT]) < 1e-9


def test_a_point_on_the_link_axis_does_not_depend_on_the_axes_and_an_off_axis_one_does():
    on = [_solve(_raw(axis=a, on_axis=True))[1].hardpoints()[POINT] for a in (None, (0, 0, 1), (1, 0, 0))]
    assert max(np.linalg.norm(p - on[0]) for p in on) < 1e-12
    off = [_solve(_raw(axis=a, on_axis=True, off=OFF_AXIS))[1].hardpoints()[POINT] for a in (None, (0, 0, 1))]
    assert np.linalg.norm(off[1] - off[0]) > 1e-7


@pytest.mark.parametrize("entry, message", [
    ({INNER: [0.0, 0.0, 0.0]}, "must not be zero"),
    ({"nowhere": [0.0, 0.0, 1.0]}, "not in \\[hardpoints\\]"),
    ({"wheel_centre": [0.0, 0.0, 1.0]}, "not the inner end of a two-point link"),
    ({INNER: [1.0, 2.0]}, "universal_joints"),
])
def test_bad_entries_are_one_line_errors(entry, message):
    r = _raw()
    r["universal_joints"] = entry
    with pytest.raises(KcsuspError, match=message):
        build_urdf(spec_from_dict(r, source="test"))


def test_an_axis_along_the_link_is_refused():
    spec = spec_from_dict(_raw(), source="test")
    e = spec.hardpoints[OUTER] - spec.hardpoints[INNER]
    r = _raw(axis=e * 1e3)
    with pytest.raises(KcsuspError, match=r"universal_joints\]\.lower_rear_inner .*deg from the link's own axis"):
        build_urdf(spec_from_dict(r, source="test"))
