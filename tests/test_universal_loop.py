"""A universal joint closing a loop ([[layout.joints]] type = "universal"): a ball joint and
one cross row (axis1 on body1 perpendicular to axis2 on body2). Checked against the same
joint built as two revolutes in series through a cross body, on both sides, and the cross
row's Jacobian and Hessian against finite differences."""

import copy
from pathlib import Path

import numpy as np
import pytest

import kcsusp
from kcsusp.constraints import AxisPerpendicular
from kcsusp.errors import KcsuspError
from kcsusp.model import suspension_from_urdf
from kcsusp.solve import solve
from kcsusp.spec import read_toml, spec_from_dict
from kcsusp.topologies import build_urdf

from derivative_checks import chart, fd_hessian, fd_jacobian, random_state, relative_error

DATA = Path(__file__).resolve().parent / "data" / "generic"
UNIVERSAL = DATA / "swing_axle_universal.toml"
REVOLUTES = DATA / "swing_axle_two_revolutes.toml"
W = kcsusp.WheelLoad.from_engineering


def _load(path, side):
    raw = read_toml(path)
    raw["model"]["side"] = side
    spec = spec_from_dict(raw, source=str(path))
    return suspension_from_urdf(build_urdf(spec), mode="kinematic", source=str(path))


@pytest.mark.parametrize("side", ["left", "right"])
def test_universal_joint_equals_two_revolutes_through_a_cross(side):
    u, r = _load(UNIVERSAL, side), _load(REVOLUTES, side)
    assert u.nv == r.nv - 1  # the cross body's own coordinate
    assert sum(isinstance(c, AxisPerpendicular) for c in u.closures) == 1
    for kw in (dict(load=W(fz=5000.0, fy=2000.0, fx=-1000.0)), dict(load=W(fz=3000.0, mz=150.0)),
               dict(wheel_travel=0.05), dict(wheel_travel=-0.04)):
        a, b = solve(u, **kw), solve(r, **kw)
        assert a.converged and b.converged
        assert np.max(np.abs(a.wheel_centre_mm - b.wheel_centre_mm)) < 1e-9
        assert abs(a.toe_deg - b.toe_deg) < 1e-9 and abs(a.camber_deg - b.camber_deg) < 1e-9
        assert abs(a.camber_deg) > 1.0 or "load" in kw  # the swing axle cambers with travel: not vacuous


def test_cross_row_jacobian_and_hessian_match_finite_differences():
    """At a random pose (0.05 rad / m per coordinate), the row phi = n . e: its Jacobian
    against central differences along the chart (h = 1e-6: error ~1e-10) and its Hessian
    contraction against second differences of lam * phi (h = 1e-4: error ~1e-7)."""
    susp = _load(UNIVERSAL, "left")
    c = next(c for c in susp.closures if isinstance(c, AxisPerpendicular))
    q = random_state(susp, seed=3, scale=0.05)
    phi0, J = c.evaluate(susp.kinematics(q))
    assert abs(phi0[0]) > 1e-3  # off the constraint surface: a general point

    def phi(v):
        return c.evaluate(susp.kinematics(chart(susp, q, v)))[0]

    assert relative_error(J, fd_jacobian(phi, susp.nv)) < 1e-7
    lam = np.array([350.0])
    H = c.hessian(susp.kinematics(q), lam)
    Hf = fd_hessian(lambda v: float(lam @ phi(v)), susp.nv)
    assert relative_error(H, Hf) < 1e-5


def test_balance_with_the_universal_joint():
    """The chassis reactions (universal joint, toe link, spring) balance the wheel load."""
    susp = _load(UNIVERSAL, "left")
    res = solve(susp, load=W(fz=5000.0, fy=2000.0, fx=-1000.0, mz=80.0))
    assert res.converged
    f, m, c = res.applied_wrench()
    rx = res.chassis_reactions()
    tf = sum(r["force"] for r in rx)
    tm = sum(r["moment"] + np.cross(r["point"] - c, r["force"]) for r in rx)
    assert np.linalg.norm(tf - f) < 1e-9 * np.linalg.norm(f)
    assert np.linalg.norm(tm - m) < 1e-9 * np.linalg.norm(f)


@pytest.mark.parametrize("change, message", [
    (lambda j: j.pop("axis2"), "needs axis1 .* and axis2"),
    (lambda j: j.update(axis2=[1.0, 0.0, 0.05]), "within 10 deg of axis1"),
    (lambda j: j.update(axis1=[0.0, 0.0, 0.0]), "must not be zero"),
])
def test_bad_universal_joints_are_one_line_errors(change, message):
    raw = copy.deepcopy(read_toml(UNIVERSAL))
    change(raw["layout"]["joints"][0])
    with pytest.raises(KcsuspError, match=message):
        build_urdf(spec_from_dict(raw, source="test"))


def test_axis_keys_on_another_joint_type_are_refused():
    raw = copy.deepcopy(read_toml(UNIVERSAL))
    raw["layout"]["joints"][1]["axis1"] = [1.0, 0.0, 0.0]
    with pytest.raises(KcsuspError, match="axis1 and axis2 are for a universal joint"):
        build_urdf(spec_from_dict(raw, source="test"))
