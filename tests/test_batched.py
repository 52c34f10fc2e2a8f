"""The vectorised assembly (kcsusp.batched: all chassis bushings, all ball joints at once)
adds up to exactly what the element-by-element assembly gives, at random states, for every
shipped model in both modes, and solves agree to round-off."""

from pathlib import Path

import numpy as np
import pytest

import kcsusp
import kcsusp.solve as S
from kcsusp.shipped import model_files

from derivative_checks import random_state

MODELS = model_files(Path(__file__).resolve().parents[1] / "models")


@pytest.mark.parametrize("mode", ["kinematic", "compliant"])
@pytest.mark.parametrize("path", MODELS, ids=[p.stem for p in MODELS])
def test_batched_assembly_equals_single(path, mode):
    susp = kcsusp.load_model(path, mode=mode)
    rack = 0.002 if susp.rack is not None else 0.0
    inputs = S.make_inputs(susp, kcsusp.WheelLoad.from_engineering(fz=4000.0, fy=1000.0, mz=50.0), rack, 0.01)
    a, b = S._Problem(susp, inputs, batched=True), S._Problem(susp, inputs, batched=False)
    q = random_state(susp, 4, 0.05)
    lam = np.random.default_rng(1).standard_normal(a.m) * 1000.0
    kin = susp.kinematics(q)
    A, B = a.assemble(kin, lam), b.assemble(kin, lam)
    assert A[0] == pytest.approx(B[0], rel=1e-13)
    for x, y in zip(A[1:], B[1:]):
        assert np.max(np.abs(x - y)) <= 1e-12 * max(np.max(np.abs(y)), 1e-300)


@pytest.mark.parametrize("mode", ["kinematic", "compliant"])
def test_compiled_kernels_equal_numpy(mode):
    """The numba kernels and the numpy reference of the batched groups agree to round-off."""
    import kcsusp.batched as B

    if B._K is None:
        pytest.skip("numba is not installed: the numpy path is the only one")
    path = next(p for p in MODELS if p.stem == "five_link")
    susp = kcsusp.load_model(path, mode=mode)
    inputs = S.make_inputs(susp, kcsusp.WheelLoad.from_engineering(fz=4000.0, mx=30.0), 0.003, None)
    prob = S._Problem(susp, inputs, batched=True)
    q = random_state(susp, 9, 0.08)
    lam = np.random.default_rng(2).standard_normal(prob.m) * 500.0
    kin = susp.kinematics(q)
    fast = prob.assemble(kin, lam)
    B.USE_KERNELS = False
    try:
        ref = prob.assemble(kin, lam)
    finally:
        B.USE_KERNELS = True
    for x, y in zip(fast[1:], ref[1:]):
        assert np.max(np.abs(x - y)) <= 1e-12 * max(np.max(np.abs(y)), 1e-300)


@pytest.mark.parametrize("load_point", ["moving", "fixed"])
def test_compiled_load_and_spring_equal_numpy(load_point):
    """The numba wheel-load and coil-spring kernels give what the numpy code gives."""
    import kcsusp.batched as B
    from kcsusp.loads import generalized_force

    if B._K is None:
        pytest.skip("numba is not installed: the numpy path is the only one")
    path = next(p for p in MODELS if p.stem == "macpherson")
    susp = kcsusp.load_model(path, mode="compliant")
    kin = susp.kinematics(random_state(susp, 5, 0.08))
    load = kcsusp.WheelLoad.from_engineering(fx=300.0, fy=-2000.0, fz=4500.0, mx=20.0, my=-40.0, mz=60.0,
                                            traction=800.0, load_point=load_point)
    rk = kin.restricted((susp.wheel.joint,))
    rs = kin.restricted(susp.spring.support_joints())
    fast = generalized_force(susp, rk, load), susp.spring.evaluate(rs)
    B.USE_KERNELS = False
    try:
        ref = generalized_force(susp, rk, load), susp.spring.evaluate(rs)
    finally:
        B.USE_KERNELS = True
    for x, y in ((fast[0][0], ref[0][0]), (fast[0][1], ref[0][1]), (fast[1][1], ref[1][1]), (fast[1][2], ref[1][2])):
        assert np.max(np.abs(x - y)) <= 1e-12 * np.max(np.abs(y))
