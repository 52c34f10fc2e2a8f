"""SO(3) helpers of the bushing element: jlog3 and the derivative of jlog3^T tau, against
finite differences of Pinocchio's log3 across the series/closed-form switch (0.15 rad),
and the vectorised versions against the scalar ones."""

import numpy as np
import pinocchio as pin
import pytest

from kcsusp.batched import _c_coeff_batch, _jlog3_batch
from kcsusp.kinematics import C_SERIES_BELOW, _c_coeff, jlog3, jlog3_transpose_derivative

ANGLES = [1e-7, 1e-3, 0.05, C_SERIES_BELOW * 0.999, C_SERIES_BELOW * 1.001, 0.5, 2.0, 3.0]


def _theta(angle, seed=0):
    axis = np.random.default_rng(seed).standard_normal(3)
    return angle * axis / np.linalg.norm(axis)


@pytest.mark.parametrize("angle", ANGLES)
def test_jlog3_is_the_derivative_of_log3(angle):
    """jlog3(theta) = d log3(R exp(w)) / dw at w = 0 (central differences, h = 1e-6:
    error ~h^2 + eps/h ~ 1e-10)."""
    theta = _theta(angle)
    R = pin.exp3(theta)
    h = 1e-6
    fd = np.column_stack([(pin.log3(R @ pin.exp3(h * e)) - pin.log3(R @ pin.exp3(-h * e))) / (2 * h)
                          for e in np.eye(3)])
    np.testing.assert_allclose(jlog3(theta), fd, atol=1e-8)


@pytest.mark.parametrize("angle", ANGLES[:-1])
def test_jlog3_transpose_derivative(angle):
    """d (jlog3(theta)^T tau) / d theta against central differences in theta."""
    theta, tau = _theta(angle, 1), np.array([0.3, -1.2, 0.7])
    h = 1e-6 * max(angle, 1e-3)
    fd = np.column_stack([(jlog3(theta + h * e).T @ tau - jlog3(theta - h * e).T @ tau) / (2 * h)
                          for e in np.eye(3)])
    np.testing.assert_allclose(jlog3_transpose_derivative(theta, tau), fd, atol=1e-7)


def test_batched_coefficients_equal_scalar():
    t = np.array(ANGLES)
    c, d = _c_coeff_batch(t)
    ref = np.array([_c_coeff(float(x)) for x in t])
    np.testing.assert_allclose(c, ref[:, 0], rtol=1e-14)
    np.testing.assert_allclose(d, ref[:, 1], rtol=1e-14)
    th = np.array([_theta(a, i) for i, a in enumerate(ANGLES)])
    Jb, _, _ = _jlog3_batch(th)
    for k, x in enumerate(th):
        np.testing.assert_allclose(Jb[k], jlog3(x), rtol=1e-14, atol=1e-15)
