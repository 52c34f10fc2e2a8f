"""The solver's per-suspension caches (the design state, the problem plan of grouped
evaluators, snapshot placements, the linearisation's LU) change no number: a model with
other rates never reuses another model's design state, even when it shares the cache
dictionary, and answers with the caches equal answers computed afresh."""

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import kcsusp
import kcsusp.solve as S
from kcsusp.path import design_state, start_inputs
from kcsusp.variants import with_rates

from derivative_checks import random_state

FIVE_LINK = Path(__file__).resolve().parents[1] / "models" / "five_link.toml"


@pytest.fixture(scope="module")
def compliant():
    return kcsusp.load_model(FIVE_LINK, mode="compliant")


def _free_design_state(susp):
    inputs = S.make_inputs(susp, kcsusp.WheelLoad(), 0.0, None)
    return design_state(susp, start_inputs(susp, inputs), S.SolveOptions())


def _fresh(susp):
    """The same suspension with an empty cache (every cached quantity computed anew)."""
    return dataclasses.replace(susp, _support_cache={})


def _rate_variant(susp):
    """A variant whose compliant design state differs: a softer spring and a stiffer
    lower-front bushing (its rates x2)."""
    b = next(e for e in susp.bushings if e.name == "lower_front_inner")
    return with_rates(susp, {"spring": 0.6 * susp.spring.rate,
                             "lower_front_inner": {"k_trans": 2.0 * b.k_trans, "k_rot": 2.0 * b.k_rot}})


def test_rate_variant_gets_its_own_design_state(compliant):
    """A rate variant's design state is its own equilibrium (not the base model's), and it
    equals the design state of the same variant computed with an empty cache to 1e-12 m."""
    base = _free_design_state(compliant)
    variant = _rate_variant(compliant)
    ds = _free_design_state(variant)
    assert ds.converged and base.converged
    assert ds is not base and ds.suspension is variant
    # the softer spring lets the wheel centre sit visibly lower (mm, not round-off)
    assert np.linalg.norm(ds.wheel_centre - base.wheel_centre) > 1e-4
    again = _free_design_state(_fresh(variant))
    assert np.max(np.abs(pin.difference(variant.model, ds.q, again.q))) <= 1e-12
    assert np.max(np.abs(ds.multipliers - again.multipliers)) <= 1e-12 * max(1.0, np.max(np.abs(again.multipliers)))


def test_shared_cache_dictionary_is_not_a_stale_design_state(compliant):
    """A copy made with ``dataclasses.replace`` keeps the cache dictionary of its original;
    with other elements it must still get the design state of its own elements (the key
    holds the element tuples' identity), equal to a fresh computation."""
    base = _free_design_state(compliant)  # fills the base model's cache
    variant = _rate_variant(compliant)
    shared = dataclasses.replace(variant, _support_cache=compliant._support_cache)
    ds = _free_design_state(shared)
    assert ds is not base
    ref = _free_design_state(_fresh(variant))
    assert np.max(np.abs(pin.difference(variant.model, ds.q, ref.q))) <= 1e-12
    # and the problem plan of the shared dictionary is the copy's own: the same assembly
    inputs = S.make_inputs(shared, kcsusp.WheelLoad.from_engineering(fz=3000.0), 0.0, 0.01)
    q = random_state(shared, 3, 0.03)
    lam = np.random.default_rng(3).standard_normal(S._Problem(shared, inputs).m) * 100.0
    a = S._Problem(shared, inputs).assemble(shared.kinematics(q), lam)
    b = S._Problem(_fresh(variant), inputs).assemble(variant.kinematics(q), lam)
    for x, y in zip(a[1:], b[1:]):
        assert np.array_equal(x, y)


def test_cached_answers_equal_fresh_answers(compliant):
    """Solves and a sweep with every cache warm equal those computed with the caches cleared
    before each call, to 1e-12 (relative for forces) -- in practice to the bit."""
    susp = _fresh(compliant)
    loads = [kcsusp.WheelLoad.from_engineering(fz=3500.0, fy=f) for f in (-1500.0, 0.0, 2000.0)]
    warm = [S.solve(susp, load=ld) for ld in loads]
    cold = []
    for ld in loads:
        susp._support_cache.clear()
        cold.append(S.solve(susp, load=ld))
    for a, b in zip(warm, cold):
        assert a.converged and b.converged and a.message == b.message
        assert np.max(np.abs(pin.difference(susp.model, a.q, b.q))) <= 1e-12
        assert np.max(np.abs(a.multipliers - b.multipliers)) <= 1e-12 * max(1.0, np.max(np.abs(b.multipliers)))


def test_plan_keeps_the_order_of_the_sums():
    """A problem's evaluators from the suspension's plan (its own extra rows and ramped
    spring put in place) assemble to exactly what grouping all its items afresh gives:
    the same terms added in the same order, for the design-state homotopy (a ramped
    spring), a rig row and the rack driver, in both modes."""
    for mode in ("kinematic", "compliant"):
        susp = kcsusp.load_model(FIVE_LINK, mode=mode)
        inputs = S.make_inputs(susp, kcsusp.WheelLoad.from_engineering(fz=2000.0, mz=40.0), 0.004, 0.012)
        for preload in (1.0, 0.37):
            prob = S._Problem(susp, inputs, preload=preload)
            ref = S._Problem(susp, inputs, preload=preload)
            cache = susp._support_cache
            ref._element_eval = [(e, S._support_of(e)) for e, _ in S._grouped(ref.elements, True, cache)]
            offsets = np.cumsum([0] + ref.sizes)
            ref._constraint_eval = [
                (c, np.concatenate([np.arange(offsets[i], offsets[i + 1]) for i in idx]), S._support_of(c))
                for c, idx in S._grouped(ref.constraints, True, cache)]
            q = random_state(susp, 5, 0.04)
            lam = np.random.default_rng(5).standard_normal(prob.m) * 300.0
            kin = susp.kinematics(q)
            for x, y in zip(prob.assemble(kin, lam), ref.assemble(kin, lam)):
                assert np.array_equal(x, y)


def test_snapshot_placements_are_copies(compliant):
    """A snapshot's placements (copied in one call) keep their numbers when the solver's
    Data is used for another configuration, and equal those of a Data of their own."""
    susp = compliant
    q1, q2 = random_state(susp, 11, 0.05), random_state(susp, 12, 0.05)
    snap = susp.kinematics(q1)
    susp.kinematics(q2, susp.scratch_data())
    data = susp.model.createData()
    pin.framesForwardKinematics(susp.model, data, q1)
    for f in range(len(susp.model.frames)):
        assert np.array_equal(snap.oMf[f].homogeneous, data.oMf[f].homogeneous)
    for j in range(susp.model.njoints):
        assert np.array_equal(snap.oMi[j].homogeneous, data.oMi[j].homogeneous)


def test_linearisation_lu_is_scipys():
    """The linearisation's LU without importing scipy.linalg makes SciPy's LAPACK calls:
    the same factors and solutions to the bit, for a KKT-like matrix and several columns."""
    import scipy.linalg as sla

    from kcsusp import _lapack

    rng = np.random.default_rng(7)
    H = rng.standard_normal((12, 12))
    J = rng.standard_normal((4, 12))
    K = np.block([[H + H.T, J.T], [J, np.zeros((4, 4))]])
    b = rng.standard_normal((16, 5))
    lu, piv = _lapack.lu_factor(K)
    lu_s, piv_s = sla.lu_factor(K, check_finite=False)
    assert np.array_equal(lu, lu_s) and np.array_equal(piv, piv_s)
    assert np.array_equal(_lapack.lu_solve((lu, piv), b), sla.lu_solve((lu_s, piv_s), b, check_finite=False))
