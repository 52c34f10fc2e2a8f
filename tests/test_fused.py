"""The fused assembly (kcsusp.fused: linear bushings, ball joints, point-on-line rows, coil
springs and wheel loads in one compiled call, each on its own columns) gives what the group-by-group compiled
assembly and the numpy element-by-element assembly give, at random states, for every shipped
model in both modes, both load points, with rack and rig rows, on an axle, without the
Hessian; its log3 is pinocchio's; a bushing near a half turn takes the reference path; and
solves agree with the reference path to round-off."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import kcsusp
import kcsusp.solve as S
from kcsusp import batched, fused
from kcsusp.shipped import model_files

from derivative_checks import random_state

ROOT = Path(__file__).resolve().parents[1]
MODELS = model_files(ROOT / "models")

pytestmark = pytest.mark.skipif(batched._K is None, reason="numba is not installed: no fused path")


def _without_fused(prob, kin, lam, hessian=True):
    core, prob._fused = prob.fused_core(), None
    try:
        return prob.assemble(kin, lam, hessian=hessian)
    finally:
        prob._fused = core


def _close(A, B, tol=1e-12):
    assert A[0] == pytest.approx(B[0], rel=1e-12, abs=1e-12 * max(abs(B[0]), 1.0))
    for x, y in zip(A[1:], B[1:]):
        if y is None:
            assert x is None
            continue
        assert x.shape == y.shape
        assert np.max(np.abs(x - y), initial=0.0) <= tol * max(np.max(np.abs(y), initial=0.0), 1e-300)


@pytest.mark.parametrize("load_point", ["moving", "fixed"])
@pytest.mark.parametrize("mode", ["kinematic", "compliant"])
@pytest.mark.parametrize("path", MODELS, ids=[p.stem for p in MODELS])
def test_fused_equals_groups_and_numpy(path, mode, load_point):
    susp = kcsusp.load_model(path, mode=mode)
    rack = 0.002 if susp.rack is not None else 0.0
    load = kcsusp.WheelLoad.from_engineering(fx=-700.0, fy=1200.0, fz=4200.0, mx=15.0, my=-30.0, mz=40.0,
                                            traction=600.0, load_point=load_point)
    inputs = S.make_inputs(susp, load, rack, 0.01)
    prob = S._Problem(susp, inputs)
    assert prob.fused_core() is not None  # every shipped layout has fused elements
    q = random_state(susp, 11, 0.05)
    lam = np.random.default_rng(3).standard_normal(prob.m) * 800.0
    kin = susp.kinematics(q)
    fast = prob.assemble(kin, lam)
    groups = _without_fused(prob, kin, lam)
    _close(fast, groups)
    with batched.numpy_path():
        assert prob.fused_core()[0].evaluate(kin, lam, True) is None  # kernels off: the reference path
        ref = S._Problem(susp, inputs, batched=False).assemble(kin, lam)
    _close(fast, ref)
    _close(prob.assemble(kin, lam, hessian=False), _without_fused(prob, kin, lam, hessian=False))


@pytest.mark.parametrize("stem", ["five_link", "four_link", "integral_link", "macpherson", "double_wishbone",
                                  "generic_double_pivot", "generic_semi_trailing", "double_wishbone_chrono"])
def test_fused_call_takes_every_element_of_the_linear_layouts(stem):
    """On the layouts built of linear bushings, ball joints, point-on-line rows and a coil
    spring, nothing is left to the one-at-a-time loop (no rig, no rack row); on a layout with
    stops and a table bushing, those (and only those) are."""
    for mode in ("kinematic", "compliant"):
        susp = kcsusp.load_model(ROOT / "models" / f"{stem}.toml", mode=mode)
        prob = S._Problem(susp, S.make_inputs(susp, kcsusp.WheelLoad.from_engineering(fz=4000.0), 0.0, None))
        core, rest_e, rest_c = prob.fused_core()
        left = [type(e).__name__ for e, _ in rest_e] + [type(c).__name__ for c, _, _ in rest_c]
        assert left == [] or (susp.rack is not None and left == ["JointDriver"]), left
    susp = kcsusp.load_model(ROOT / "models" / "five_link_stops.toml", mode="compliant")
    prob = S._Problem(susp, S.make_inputs(susp, kcsusp.WheelLoad.from_engineering(fz=4000.0), 0.0, None))
    _, rest_e, rest_c = prob.fused_core()
    assert sorted(type(e).__name__ for e, _ in rest_e) == ["Stop", "Stop", "TableBushing"]
    assert [type(c).__name__ for c, _, _ in rest_c] == (["JointDriver"] if susp.rack is not None else [])


@pytest.mark.parametrize("mode", ["kinematic", "compliant"])
def test_fused_axle_equals_reference(mode):
    """Two corners: two wheel loads, each corner's elements on their own columns."""
    from kcsusp.axle import load_axle

    axle = load_axle(ROOT / "models" / "five_link.toml", mode=mode)
    loads = {c.name: kcsusp.WheelLoad.from_engineering(fy=(900.0 if i else -400.0), fz=3900.0 + 300.0 * i)
             for i, c in enumerate(axle.corners)}
    inputs = S.make_inputs(axle, loads, 0.0, {axle.corners[0].name: 0.01, axle.corners[1].name: None})
    prob = S._Problem(axle, inputs)
    kin = axle.kinematics(random_state(axle, 5, 0.04))
    lam = np.random.default_rng(8).standard_normal(prob.m) * 500.0
    _close(prob.assemble(kin, lam), S._Problem(axle, inputs, batched=False).assemble(kin, lam))


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-9, 3e-6, 1e-5, 1e-3, 0.1, 1.0, 2.5, 3.1])
def test_log3_is_pinocchios(angle):
    from kcsusp._kernels import _log3

    rng = np.random.default_rng(int(angle * 1e6) % 1000)
    for _ in range(5):
        axis = rng.standard_normal(3)
        axis /= np.linalg.norm(axis)
        R = pin.exp3(angle * axis)
        out = np.empty(3)
        assert _log3(np.ascontiguousarray(R), out)
        ref = pin.log3(R)
        assert np.max(np.abs(out - ref)) <= 4e-16 * max(1.0, angle)


def test_log3_refuses_a_half_turn():
    from kcsusp._kernels import _log3

    out = np.empty(3)
    assert not _log3(np.ascontiguousarray(pin.exp3(np.array([0.0, 0.0, np.pi - 1e-7]))), out)


def test_a_bushing_turned_half_round_takes_the_reference_path():
    """A chassis bushing turned by nearly pi: the fused call declines and the assembly is the
    reference one."""
    susp = kcsusp.load_model(ROOT / "models" / "five_link.toml", mode="compliant")
    inputs = S.make_inputs(susp, kcsusp.WheelLoad.from_engineering(fz=4000.0), 0.0, None)
    prob = S._Problem(susp, inputs)
    q = susp.neutral().copy()
    b = next(e for e in susp.elements if isinstance(e, kcsusp.elements.Bushing) and e.joint_a == 0)
    j = susp.model.joints[b.joint_b]
    assert j.nq == 7  # a free body: turn it by nearly a half turn about z
    q[j.idx_q + 3:j.idx_q + 7] = pin.Quaternion(pin.exp3(np.array([0.0, 0.0, np.pi - 1e-6]))).coeffs()
    kin = susp.kinematics(q)
    lam = np.zeros(prob.m)
    assert prob.fused_core()[0].evaluate(kin, lam, True) is None
    _close(prob.assemble(kin, lam), S._Problem(susp, inputs, batched=False).assemble(kin, lam))


@pytest.mark.parametrize("stem", ["five_link", "double_wishbone", "macpherson", "five_link_stops"])
def test_solves_agree_with_the_reference_path(stem):
    """The same equilibrium (1e-10 relative) with and without the fused call, in both modes."""
    for mode in ("kinematic", "compliant"):
        load = kcsusp.WheelLoad.from_engineering(fz=5200.0, fy=1500.0, fx=-900.0)
        fast = S.solve(kcsusp.load_model(ROOT / "models" / f"{stem}.toml", mode=mode), load=load)
        fused.ENABLED = False
        try:
            ref = S.solve(kcsusp.load_model(ROOT / "models" / f"{stem}.toml", mode=mode), load=load)
        finally:
            fused.ENABLED = True
        assert fast.converged and ref.converged, (fast.message, ref.message)
        assert np.max(np.abs(fast.q - ref.q) / np.maximum(np.abs(ref.q), 1.0)) < 1e-10
        assert np.max(np.abs(fast.multipliers - ref.multipliers)) < 1e-10 * max(1.0, np.max(np.abs(ref.multipliers)))


def _fk_against_pinocchio(model, tables, q):
    from kcsusp._kernels import joint_placements

    data = model.createData()
    pin.forwardKinematics(model, data, q)
    R, t = joint_placements(np.ascontiguousarray(q), *tables)
    for i in range(model.njoints):
        assert np.max(np.abs(R[i] - data.oMi[i].rotation)) <= 1e-15
        assert np.max(np.abs(t[i] - data.oMi[i].translation)) <= 1e-15 * max(1.0, np.max(np.abs(t[i])))


@pytest.mark.parametrize("mode", ["kinematic", "compliant"])
@pytest.mark.parametrize("path", MODELS, ids=[p.stem for p in MODELS])
def test_compiled_joint_placements_are_pinocchios(path, mode):
    """The compiled forward kinematics (the snapshot's stacked joint placements) equals
    pinocchio's ``oMi`` at random configurations, and a snapshot's placements come from it."""
    susp = kcsusp.load_model(path, mode=mode)
    tables = susp.fk_tables()
    assert tables is not None
    for seed in range(3):
        _fk_against_pinocchio(susp.model, tables, random_state(susp, seed, 0.3))
    kin = susp.kinematics(random_state(susp, 7, 0.1))
    R, t = kin.placements()
    assert np.max(np.abs(t[susp.wheel.joint] - kin.oMi[susp.wheel.joint].translation)) <= 1e-15


def test_compiled_joint_placements_of_every_joint_kind():
    """Every kind the compiled forward kinematics knows, chained, against pinocchio; a kind it
    does not know gives no tables (the snapshot then reads pinocchio's placements)."""
    from types import SimpleNamespace

    from kcsusp.model import Suspension

    model = pin.Model()
    rng = np.random.default_rng(4)

    def placement():
        return pin.SE3(pin.exp3(rng.standard_normal(3)), rng.standard_normal(3))

    parent = 0
    joints = [pin.JointModelFreeFlyer(), pin.JointModelRX(), pin.JointModelRY(), pin.JointModelRZ(),
              pin.JointModelPX(), pin.JointModelPY(), pin.JointModelPZ(),
              pin.JointModelRevoluteUnaligned(*(np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5]))),
              pin.JointModelPrismaticUnaligned(*(np.array([-0.3, 0.4, 1.2]) / np.linalg.norm([-0.3, 0.4, 1.2]))),
              pin.JointModelSpherical()]
    for k, j in enumerate(joints):
        parent = model.addJoint(parent if k % 3 else 0, j, placement(), f"j{k}")
    tables = Suspension.fk_tables(SimpleNamespace(model=model, _support_cache={}))
    assert tables is not None
    for _ in range(4):
        _fk_against_pinocchio(model, tables, pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq)))
    other = pin.Model()
    other.addJoint(0, pin.JointModelRUBX(), placement(), "unbounded")
    assert Suspension.fk_tables(SimpleNamespace(model=other, _support_cache={})) is None
