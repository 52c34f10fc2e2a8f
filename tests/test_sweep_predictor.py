"""The extrapolated predictor along sweeps: its polynomial is exact on a polynomial path, and
a sweep with it gives the answers of the tangent predictor alone in fewer Newton iterations."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

import kcsusp
from kcsusp import path as P
from kcsusp.solve import sweep_wheel_travel

from conftest import FIVE_LINK_TOML

ORIGINAL = Path(__file__).resolve().parent / "data" / "five_link_original_layout.toml"


def test_extrapolation_is_exact_on_a_cubic_in_the_chart():
    """Points ``q(t) = q0 (+) (v t + w t^2 + u t^3)`` on the Lie group (free-flyers included):
    from the exact tangent ``v`` at ``t = 0`` and the points at ``-h1`` and ``-g`` the cubic
    predictor lands on ``q(h)`` to round-off; with one point behind, the parabola lands on
    the parabola's own ``q(h)`` when ``u = 0``; multipliers likewise."""
    susp = kcsusp.load_model(FIVE_LINK_TOML, mode="compliant")
    model = susp.model
    rng = np.random.default_rng(3)
    q0 = pin.integrate(model, pin.neutral(model), 0.05 * rng.standard_normal(model.nv))
    v, w, u = (0.2 * rng.standard_normal(model.nv) for _ in range(3))
    lv, lw, lu = (rng.standard_normal(4) for _ in range(3))

    def at(t, cubic=True):
        x = v * t + w * t * t + (u * t ** 3 if cubic else 0.0)
        return pin.integrate(model, q0, x), lv * t + lw * t * t + (lu * t ** 3 if cubic else 0.0)

    h1, g, h = 0.07, 0.16, 0.1
    cur = SimpleNamespace(s=0.5, eq=SimpleNamespace(q=q0, multipliers=np.zeros(4)))
    for cubic in (True, False):
        q1, l1 = at(-h1, cubic)
        q2, l2 = at(-g, cubic)
        trail = [(0.5 - h1, q1, l1), (0.5 - g, q2, l2)] if cubic else [(0.5 - h1, q1, l1)]
        q, lam = P._extrapolated(susp, cur, trail, h, v, lv)
        q_true, l_true = at(h, cubic)
        assert np.max(np.abs(pin.difference(model, q_true, q))) < 1e-12
        assert np.max(np.abs(lam - l_true)) < 1e-12
    # no point behind, or a step too far ahead of the one behind: no extrapolation
    assert P._extrapolated(susp, cur, [], h, v, lv) is None
    q1, l1 = at(-h1)
    assert P._extrapolated(susp, cur, [(0.5 - h1, q1, l1)], (P.EXTRAPOLATION_REACH + 0.1) * h1, v, lv) is None


@pytest.mark.parametrize("mode", ["kinematic", "compliant"])
def test_sweep_same_answers_in_fewer_iterations(mode, monkeypatch):
    """A 41-point bounce sweep (5 mm apart) with the extrapolated predictor equals the sweep with the
    tangent predictor alone (the answer at every point is route-independent to round-off:
    1e-9 m / rad in q, 1e-9 of the largest multiplier) and takes at least a quarter fewer
    Newton iterations in all. On the original five-link layout, where the quarter was measured
    (the shipped layout saves 21 % in compliant mode)."""
    susp = kcsusp.load_model(ORIGINAL, mode=mode)
    travels = np.linspace(-0.1, 0.1, 41)
    fast = sweep_wheel_travel(susp, travels)
    monkeypatch.setattr(P, "EXTRAPOLATION_REACH", 0.0)  # every step from the tangent alone
    ref = sweep_wheel_travel(kcsusp.load_model(ORIGINAL, mode=mode), travels)
    for a, b in zip(fast, ref):
        assert a.converged and b.converged and a.status == b.status
        assert np.max(np.abs(a.q - b.q)) < 1e-9
        assert np.max(np.abs(a.multipliers - b.multipliers)) < 1e-9 * max(1.0, np.max(np.abs(b.multipliers)))
    n_fast, n_ref = sum(r.iterations for r in fast), sum(r.iterations for r in ref)
    assert n_fast <= 0.75 * n_ref, (n_fast, n_ref)
