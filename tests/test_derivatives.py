"""Analytic derivatives of kcsusp against finite differences on the configuration group.

Everything is checked in the chart ``v -> q (+) v`` (``pin.integrate``) at seeded random
states ``q`` that are NOT equilibria (so terms that vanish at equilibrium are exercised):

* every force element: ``evaluate(kin)`` gradient and Hessian vs central differences of
  its energy ``f(v) = V(q (+) v)``;
* every constraint row the solver uses (loop-closing ball joints, the rack driver, the
  rig's wheel-centre height): Jacobian vs differences of ``phi``, ``hessian(kin, lam)``
  vs the Hessian of ``lam . phi``;
* the wheel load's generalised force ``Q`` and its derivative ``dQ/dv``
  (``kcsusp.loads.generalized_force``) vs a construction from the knuckle's placement
  alone: ``Q_a(v) = F . (du_a + dw_a x c(v)) + M . dw_a + T e_x . (du_a + dw_a x WC(v))``
  with ``(du_a, dw_a)`` the world twist of the knuckle for a unit change of ``v_a`` at
  chart point ``v`` (central differences of ``log6``); for a fixed load point without a
  moment also vs the gradient / Hessian of the work potential ``F . c(v) + T WC_x(v)``;
* every element's ``gradient_parameter_jacobian`` vs differences of its gradient with
  respect to its own rates.

Models: the shipped compliant five-link corner (tree bushings and a universal joint in
the tie rod), its kinematic version (universal joints everywhere, the revolute pairs
where Pinocchio's own kinematic Hessian is wrong), and a variant with a bushing at a
knuckle-end point (a loop element between two moving bodies), rotated bushing frames
and a compliant rack (a joint spring).

Tolerance 1e-6 relative (largest entry) throughout: central differences with
``fd_gradient``'s h = 1e-6 err by ~1e-10 and ``fd_hessian``'s h = 1e-4 by ~1e-8
(truncation h^2 plus rounding eps |f| / h^2; observed <= 5e-8), while any wrong term
(a missing geometric-stiffness part, a transposed order matrix, a wrong jlog3 sign) is
O(1e-3) relative or more.
"""

from __future__ import annotations

import copy
import sys
import tomllib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from conftest import FIVE_LINK_TOML  # noqa: E402
from derivative_checks import (chart, fd_gradient, fd_hessian, fd_jacobian, random_state,  # noqa: E402
                               relative_error)

import kcsusp  # noqa: E402
from kcsusp.constraints import JointDriver, WheelCentreHeight  # noqa: E402
from kcsusp.elements import Bushing, CoilSpring, JointSpring  # noqa: E402
from kcsusp.loads import generalized_force  # noqa: E402

TOL = 1e-6
EZ = np.array([0.0, 0.0, 1.0])

with open(FIVE_LINK_TOML, "rb") as _fh:
    _TOML = tomllib.load(_fh)
assert _TOML["model"]["units"]["length"] == "mm"
assert _TOML["wheel"]["toe"] == 0.0 and _TOML["wheel"]["camber"] == 0.0
WHEEL_RADIUS = _TOML["wheel"]["radius"] * 1e-3
WC_DESIGN = np.array(_TOML["hardpoints"]["wheel_centre"]) * 1e-3
SPIN_AXIS_DESIGN = np.array([0.0, 1.0, 0.0])  # left wheel, zero toe and camber: outboard = +y


def orient(text, bushing, zyx):
    """Give bushing ``bushing`` of the model text the orientation ``zyx`` [deg]."""
    i = text.index(f"[bushings.{bushing}]")
    old = "orientation_zyx = [0.0, 0.0, 0.0]"
    j = text.index(old, i)
    assert "[bushings." not in text[i + 1:j], f"{bushing} has no orientation line of its own"
    return text[:j] + f"orientation_zyx = {list(zyx)}" + text[j + len(old):]


def variant_text():
    """The shipped model plus: a bushing at a knuckle-end point with a rotated frame (a
    loop element between two moving bodies), two rotated inner bushings, and a compliant
    steering rack (a joint spring, N/mm)."""
    text = FIVE_LINK_TOML.read_text()
    text = orient(text, "upper_front_inner", (-35.0, 5.0, 50.0))
    text = orient(text, "lower_rear_inner", (25.0, 10.0, -15.0))
    assert "travel_limit = 80.0" in text
    text = text.replace("travel_limit = 80.0", "travel_limit = 80.0\nstiffness = 5000.0")
    return text + """
[bushings.lower_front_outer]
k_trans = [8000.0, 6000.0, 4000.0]
k_rot   = [90000.0, 70000.0, 50000.0]
orientation_zyx = [10.0, -20.0, 30.0]
"""


@pytest.fixture(scope="module")
def models(compliant, kinematic, tmp_path_factory):
    path = tmp_path_factory.mktemp("variant") / "five_link_variant.toml"
    path.write_text(variant_text())
    variant = kcsusp.load_model(path, mode="compliant")
    names = {e.name for e in variant.elements}
    assert {"lower_front_outer", "rack"} <= names  # the loop bushing and the rack spring exist
    assert "lower_front_outer" not in {c.name for c in variant.closures}
    kin = variant.kinematics(variant.neutral())
    for b in variant.bushings:  # the rotated frames took effect, the others stayed global
        rotated = b.name in ("upper_front_inner", "lower_rear_inner", "lower_front_outer")
        assert (np.linalg.norm(kin.oMf[b.frame_i].rotation - np.eye(3)) > 0.1) == rotated, b.name
    return {"compliant": compliant, "kinematic": kinematic, "variant": variant}


# (model, seed, tangent scale of the random state: 0.02 -> ~1 deg / 20 mm,
#  0.2 -> bushing rotations of ~10 deg, where jlog3's curvature terms matter)
STATES = [("compliant", 0, 0.02), ("compliant", 1, 0.2), ("kinematic", 2, 0.02), ("kinematic", 3, 0.2),
          ("variant", 4, 0.02), ("variant", 5, 0.2)]
STATE_IDS = [f"{m}-seed{s}-scale{x}" for m, s, x in STATES]


class ChartState:
    """One random state and memoised evaluations at chart points ``q (+) v``, so that all
    elements and constraints share the finite-difference kinematics."""

    def __init__(self, susp, seed, scale):
        self.susp = susp
        self.q = random_state(susp, seed, scale)
        self.nv = susp.nv
        self.rng = np.random.default_rng(1000 + seed)
        self.elements = [e.with_reference(0.004) if isinstance(e, JointSpring) else e for e in susp.elements]
        # A bushing's rotational rates (N*m/rad) are ~1e-5 of its translational ones times
        # a lever squared, so in the full Hessian an error in the rotational terms (e.g. the
        # jlog3 curvature part) would hide below the relative tolerance. The energy is
        # linear in the rates, so each part is also checked on its own, at its own scale.
        self.parts = []
        for e in self.elements:
            self.parts.append((e.name, e))
            if isinstance(e, Bushing):
                self.parts.append((f"{e.name}[rotational part]", _with_rates(e, k_trans=np.zeros(3))))
                self.parts.append((f"{e.name}[translational part]", _with_rates(e, k_rot=np.zeros(3))))
        rack = susp.rack
        z0 = susp.kinematics(susp.neutral()).oMf[susp.wheel.centre_frame].translation[2]
        self.constraints = list(susp.closures) + [
            JointDriver("rack", joint=rack.joint, idx_q=rack.idx_q, idx_v=rack.idx_v,
                        axis_world=rack.axis_world, target=0.004),
            WheelCentreHeight("rig", frame=susp.wheel.centre_frame, joint=susp.wheel.joint, target=z0 + 0.03),
        ]
        self.oMk0 = susp.kinematics(susp.neutral()).oMi[susp.wheel.joint].copy()
        self._cache = {}
        self._data = susp.model.createData()

    def kin(self, v=None):
        return self.susp.kinematics(self.q if v is None else chart(self.susp, self.q, v))

    def at(self, v):
        key = v.tobytes()
        rec = self._cache.get(key)
        if rec is None:
            kin = self.kin(v)
            rec = {"V": np.array([e.evaluate(kin, hessian=False)[0] for _, e in self.parts]),
                   "phi": [c.evaluate(kin)[0].copy() for c in self.constraints]}
            self._cache[key] = rec
        return rec

    def oMk(self, v):
        """Knuckle placement at q (+) v, by Pinocchio's forward kinematics alone."""
        key = ("oMk", v.tobytes())
        M = self._cache.get(key)
        if M is None:
            pin.forwardKinematics(self.susp.model, self._data, chart(self.susp, self.q, v))
            M = self._cache[key] = self._data.oMi[self.susp.wheel.joint].copy()
        return M


_STATES: dict = {}


@pytest.fixture
def state(models, request):
    """The ChartState of ``request.param = (model, seed, scale)``, shared by the tests."""
    model, seed, scale = request.param
    key = (id(models[model]), seed, scale)
    if key not in _STATES:
        _STATES[key] = ChartState(models[model], seed, scale)
    return _STATES[key]


# ------------------------------------------------------------------ force elements
@pytest.mark.parametrize("state", STATES, ids=STATE_IDS, indirect=True)
def test_element_gradient_and_hessian(state):
    """Each force element's energy gradient and Hessian in the tangent space equal the
    first and second derivatives of its energy along the chart q (+) v."""
    kin0 = state.kin()
    assert state.elements, "no elements"
    for i, (name, e) in enumerate(state.parts):
        V, g, H = e.evaluate(kin0)
        V2, g2, H2 = e.evaluate(kin0, hessian=False)
        assert V2 == V and H2 is None
        np.testing.assert_array_equal(g2, g)
        f = lambda v, i=i: state.at(v)["V"][i]  # noqa: E731
        assert f(np.zeros(state.nv)) == pytest.approx(V, rel=1e-14)
        assert V > 0.0, name  # a random state deflects every element
        err_g = relative_error(g, fd_gradient(f, state.nv))
        err_h = relative_error(H, fd_hessian(f, state.nv))
        assert err_g < TOL, (name, err_g)
        assert err_h < TOL, (name, err_h)


@pytest.mark.parametrize("state", STATES, ids=STATE_IDS, indirect=True)
def test_element_gradient_parameter_jacobian(state):
    """d(gradient)/d(own rates) of each element equals differences of its gradient under
    perturbed rates (k_trans, k_rot of a bushing; the rate of a coil or rack spring)."""
    kin0 = state.kin()
    for e in state.elements:
        G = e.gradient_parameter_jacobian(kin0)
        names = e.parameter_names()
        if isinstance(e, Bushing):
            params = np.concatenate([e.k_trans, e.k_rot])
        else:
            assert isinstance(e, (CoilSpring, JointSpring))
            params = np.array([e.rate])
        assert G.shape == (state.nv, len(names)) == (state.nv, len(params)), e.name
        for k, p in enumerate(params):
            # the gradient is linear in the element's own rates (free length, reference
            # and frames fixed), so a large step has no truncation error: h = p / 2
            h = 0.5 * p
            col = (_with_param(e, k, p + h).evaluate(kin0, hessian=False)[1]
                   - _with_param(e, k, p - h).evaluate(kin0, hessian=False)[1]) / (2 * h)
            err = relative_error(G[:, k], col)
            assert err < TOL, (names[k], err)


def _with_rates(e, *, k_trans=None, k_rot=None):
    other = copy.copy(e)
    other.k_trans = e.k_trans.copy() if k_trans is None else np.asarray(k_trans, float)
    other.k_rot = e.k_rot.copy() if k_rot is None else np.asarray(k_rot, float)
    return other


def _with_param(e, k, value):
    other = copy.copy(e)
    if isinstance(e, Bushing):
        kt, kr = e.k_trans.copy(), e.k_rot.copy()
        (kt if k < 3 else kr)[k % 3] = value
        other.k_trans, other.k_rot = kt, kr
    else:
        other.rate = float(value)
    return other


# ------------------------------------------------------------------ constraints
@pytest.mark.parametrize("state", STATES, ids=STATE_IDS, indirect=True)
def test_constraint_jacobian_and_hessian(state):
    """Each constraint's Jacobian equals the derivative of its residual phi along the chart,
    and its Hessian contraction with multipliers lam equals the Hessian of lam . phi
    (zero for the linear rack driver, which returns None)."""
    kin0 = state.kin()
    zero = np.zeros(state.nv)
    for i, c in enumerate(state.constraints):
        phi, J = c.evaluate(kin0)
        assert phi.shape == (c.size,) and J.shape == (c.size, state.nv)
        np.testing.assert_allclose(state.at(zero)["phi"][i], phi, rtol=0, atol=1e-15)
        Jf = fd_jacobian(lambda v, i=i: state.at(v)["phi"][i], state.nv)
        err_j = relative_error(J, Jf)
        assert err_j < TOL, (c.name, err_j)
        lam = 1000.0 * state.rng.standard_normal(c.size)  # N, typical joint forces
        Hc = c.hessian(kin0, lam)
        Hf = fd_hessian(lambda v, i=i: lam @ state.at(v)["phi"][i], state.nv)
        if Hc is None:
            assert isinstance(c, JointDriver)
            # phi is linear in the chart coordinate: the differences are pure rounding,
            # eps |lam . phi| / h^2 with |phi| < 1 m, h = 1e-4
            assert np.max(np.abs(Hf)) < 1e3 * np.finfo(float).eps * np.abs(lam).sum() / 1e-8, c.name
        else:
            err_h = relative_error(Hc, Hf)
            assert err_h < TOL, (c.name, err_h)


# ------------------------------------------------------------------ wheel load
# Nested central differences: the twist (inner, log6) errs by ~H_TWIST^2 (truncation) plus
# ~eps / H_TWIST (rounding); differencing it again divides that rounding by H_OUTER. With
# both 1e-4 the total is ~1e-8 (observed <= 2e-8; with H_TWIST = 1e-5 rounding gives ~1e-7).
H_TWIST = 1e-4
H_OUTER = 1e-4


def _twists(state, v):
    """World twists (du_a, dw_a) of the knuckle for unit changes of v_a at chart point v."""
    key = ("twists", v.tobytes())
    if key in state._cache:
        return state._cache[key]
    out = []
    for a in range(state.nv):
        e = np.zeros(state.nv)
        e[a] = H_TWIST
        m = pin.log6(state.oMk(v + e) * state.oMk(v - e).inverse())
        out.append((m.linear / (2 * H_TWIST), m.angular / (2 * H_TWIST)))
    state._cache[key] = out
    return out


def _points(state, v):
    """Wheel centre, contact point of the pose and the knuckle-fixed design contact point,
    from the knuckle placement alone (CONVENTIONS.md formulas)."""
    M = state.oMk(v) * state.oMk0.inverse()  # knuckle motion from design
    wc = M.act(WC_DESIGN)
    a = M.rotation @ SPIN_AXIS_DESIGN
    g = EZ - a[2] * a
    cp = wc - WHEEL_RADIUS * g / np.linalg.norm(g)
    fixed = M.act(WC_DESIGN - WHEEL_RADIUS * EZ)
    return wc, cp, fixed


def _Q_from_twists(state, v, load):
    wc, cp, fixed = _points(state, v)
    c = cp if load.load_point == "moving" else fixed
    ft = np.array([load.traction, 0.0, 0.0]) + load.wc_force
    return np.array([load.force @ (du + np.cross(dw, c)) + load.moment @ dw + ft @ (du + np.cross(dw, wc))
                     for du, dw in _twists(state, v)])


LOADS = {
    "all-components": dict(fx=1200.0, fy=-2500.0, fz=4000.0, mx=100.0, my=-60.0, mz=150.0, traction=1800.0),
    "vertical": dict(fz=4000.0),
    "dead-at-WC": dict(fy=-1500.0, traction=600.0, wc_fz=3800.0),  # a rig force kept as a dead load
}


@pytest.mark.parametrize("load_point", ["moving", "fixed"])
@pytest.mark.parametrize("state", STATES, ids=STATE_IDS, indirect=True)
def test_load_generalized_force_and_stiffness(state, load_point):
    """The wheel load's generalised force equals F . (velocity of the load point) + M .
    (angular velocity) + traction at WC, built from the knuckle's twist, and its
    derivative (the load stiffness: non-symmetric for the moving contact point) equals the
    chart derivative of that construction."""
    kin0 = state.kin()
    zero = np.zeros(state.nv)
    for name, kw in LOADS.items():
        load = kcsusp.WheelLoad.from_engineering(**kw, load_point=load_point)
        Q, dQ = generalized_force(state.susp, kin0, load)
        Q2, none = generalized_force(state.susp, kin0, load, hessian=False)
        assert none is None
        np.testing.assert_array_equal(Q2, Q)
        err_q = relative_error(Q, _Q_from_twists(state, zero, load))
        assert err_q < TOL, (name, err_q)
        dQf = fd_jacobian(lambda v: _Q_from_twists(state, v, load), state.nv, h=H_OUTER)
        err_dq = relative_error(dQ, dQf)
        assert err_dq < TOL, (name, err_dq)


@pytest.mark.parametrize("state", STATES, ids=STATE_IDS, indirect=True)
def test_fixed_point_force_is_the_gradient_of_its_work(state):
    """For a force (and traction) at knuckle-fixed points the load is conservative: Q is the
    gradient and dQ/dv the (symmetric) Hessian of W(v) = F . c(v) + T WC_x(v)."""
    kin0 = state.kin()
    load = kcsusp.WheelLoad.from_engineering(fx=1200.0, fy=-2500.0, fz=4000.0, traction=1800.0,
                                             load_point="fixed", wc_fz=-700.0)
    Q, dQ = generalized_force(state.susp, kin0, load)

    def work(v):
        wc, _, fixed = _points(state, v)
        return load.force @ fixed + load.traction * wc[0] + load.wc_force @ wc

    err_q = relative_error(Q, fd_gradient(work, state.nv))
    err_dq = relative_error(dQ, fd_hessian(work, state.nv))
    assert err_q < TOL, err_q
    assert err_dq < TOL, err_dq
