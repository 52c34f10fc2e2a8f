"""Kinematics snapshots own their numbers: no Pinocchio Data per result, no stale views."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import kcsusp
from kcsusp.solve import solve

from conftest import FIVE_LINK_TOML


def test_snapshot_survives_later_solves_and_equals_its_own_data():
    """An equilibrium's kinematics keep their placements and Jacobians after other solves and
    snapshots on the same suspension, equal to the bit to forward kinematics in a Data of
    their own; the snapshot holds no Data."""
    susp = kcsusp.load_model(FIVE_LINK_TOML, mode="compliant")
    eq = solve(susp, load=kcsusp.WheelLoad.from_engineering(fz=5000.0, fy=2500.0))
    kin = eq.kinematics()
    assert kin.data is None
    before = [m.homogeneous.copy() for m in kin.oMf], [m.homogeneous.copy() for m in kin.oMi], kin._J.copy()
    other = solve(susp, load=kcsusp.WheelLoad.from_engineering(fz=2000.0, fx=-1500.0))
    other.kinematics()
    susp.kinematics(susp.neutral())
    own = susp.kinematics(eq.q, susp.model.createData())
    for got, was, ref in zip(kin.oMf, before[0], own.oMf):
        assert np.array_equal(got.homogeneous, was) and np.array_equal(got.homogeneous, ref.homogeneous)
    for got, was, ref in zip(kin.oMi, before[1], own.oMi):
        assert np.array_equal(got.homogeneous, was) and np.array_equal(got.homogeneous, ref.homogeneous)
    assert np.array_equal(kin._J, before[2]) and np.array_equal(kin._J, own._J)
    assert not np.allclose(other.q, eq.q)
    # the outputs read through the snapshot are those of a fresh solve's own kinematics
    again = solve(kcsusp.load_model(FIVE_LINK_TOML, mode="compliant"),
                  load=kcsusp.WheelLoad.from_engineering(fz=5000.0, fy=2500.0))
    assert abs(eq.toe - again.toe) < 1e-12 and abs(eq.camber - again.camber) < 1e-12
    assert isinstance(kin.oMf[0], pin.SE3)


def test_a_suspension_with_its_snapshot_data_copies_and_pickles():
    """A result (and its suspension) can be deep-copied or pickled after snapshots were taken:
    the copy gets a fresh lock and Data, and its snapshots equal the original's."""
    import copy
    import pickle

    import kcsusp
    from kcsusp.solve import solve

    susp = kcsusp.load_model(FIVE_LINK_TOML, mode="compliant")
    res = solve(susp, load=kcsusp.WheelLoad.from_engineering(fz=4500.0))
    q = res.q
    a = susp.kinematics(q)
    for other in (copy.deepcopy(susp), pickle.loads(pickle.dumps(susp))):
        b = other.kinematics(q)
        for f in susp.hardpoints.values():
            assert np.array_equal(a.oMf[f].translation, b.oMf[f].translation)
    assert copy.deepcopy(res).toe == res.toe
