"""Inequality rows: a compliant steering rack (a spring about the commanded travel) against
its travel stops, solved with ProxSuite picking the active set and an exact LU step on it."""

import numpy as np
import pytest

import kcsusp
from kcsusp.solve import solve

from conftest import FIVE_LINK_TOML

W = kcsusp.WheelLoad.from_engineering
LIMIT_MM = 1.0


def _model(tmp_path, *, stiffness_n_per_mm, limit_mm, name):
    text = FIVE_LINK_TOML.read_text().replace(
        "travel_limit = 80.0", f"travel_limit = {limit_mm}\nstiffness = {stiffness_n_per_mm}")
    p = tmp_path / f"{name}.toml"
    p.write_text(text)
    return kcsusp.load_model(p, mode="compliant")


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("rack")
    return {
        "stopped": _model(tmp, stiffness_n_per_mm=20.0, limit_mm=LIMIT_MM, name="stopped"),
        "free": _model(tmp, stiffness_n_per_mm=20.0, limit_mm=80.0, name="free"),
        "stiff": _model(tmp, stiffness_n_per_mm=2000.0, limit_mm=LIMIT_MM, name="stiff"),
        "stiff_free": _model(tmp, stiffness_n_per_mm=2000.0, limit_mm=80.0, name="stiff_free"),
    }


def _rack_mm(res):
    return res.q[res.suspension.rack.idx_q] * 1e3


def test_stop_inactive_when_the_rack_stays_inside(models):
    """A stiff steering rack (2000 N/mm) moves less than the 1 mm stop under a small
    aligning torque: the same answer as without the stop, no active row."""
    a = solve(models["stiff"], load=W(fz=4000.0, mz=5.0))
    b = solve(models["stiff_free"], load=W(fz=4000.0, mz=5.0))
    assert a.converged and b.converged and not a.active_bounds
    assert abs(_rack_mm(a)) < LIMIT_MM
    assert np.max(np.abs(a.wheel_centre - b.wheel_centre)) * 1e3 < 1e-9


@pytest.mark.parametrize("mz", [200.0, -200.0])
def test_stop_active_under_large_load(models, mz):
    """200 N*m would push the rack past 1 mm (the free model shows it); with the stop the rack
    sits exactly on it, the stop pushes the right way, and the pose equals that of a rack
    rigidly held at the limit (an independent route: no inequality at all)."""
    free = solve(models["free"], load=W(fz=4000.0, mz=mz))
    assert free.converged and abs(_rack_mm(free)) > LIMIT_MM
    res = solve(models["stopped"], load=W(fz=4000.0, mz=mz))
    assert res.converged, res.message
    assert len(res.active_bounds) == 1
    side = np.sign(_rack_mm(free))
    assert _rack_mm(res) == pytest.approx(side * LIMIT_MM, abs=1e-12)
    mu = res.bound_multipliers[0]
    assert mu * side > 0  # the stop pushes the rack back toward centre
    # the same pose with the rack rigidly driven to the stop and its spring still there:
    rigid = kcsusp.load_model(FIVE_LINK_TOML, mode="compliant")
    held = solve(rigid, load=W(fz=4000.0, mz=mz), rack_travel=side * LIMIT_MM * 1e-3)
    assert held.converged
    assert np.max(np.abs(res.wheel_centre - held.wheel_centre)) * 1e3 < 1e-8
    assert abs(np.degrees(res.toe - held.toe)) < 1e-8
    # global balance with the stop's reaction in the rack mount
    f, m, c = res.applied_wrench()
    total = sum(r["force"] for r in res.chassis_reactions())
    assert np.linalg.norm(total - f) < 1e-9 * np.linalg.norm(f)
