"""The global balance check shared by the property tests."""

import numpy as np


def assert_balanced(res, rel=1e-9):
    """The chassis reactions of a single-corner, rig-free equilibrium balance the applied
    wheel load, forces and moments about the load point, to ``rel`` of the load [N]."""
    f, m, c = res.applied_wrench()
    rx = res.chassis_reactions()
    tf = sum(r["force"] for r in rx)
    tm = sum(r["moment"] + np.cross(r["point"] - c, r["force"]) for r in rx)
    scale = max(np.linalg.norm(f), 1.0)
    assert np.linalg.norm(tf - f) < rel * scale
    assert np.linalg.norm(tm - m) < rel * scale
