"""Finite-difference machinery for checking the analytic tangent on the Lie group.

``f(v) = E(q (+) v)`` is a plain function of the tangent vector ``v`` in the chart at
``q``; its gradient and Hessian at ``v = 0`` are what the analytic code claims to give.
Central differences with step ``h``: truncation ~h^2, rounding ~eps/h^2.
"""

import numpy as np
import pinocchio as pin


def chart(susp, q, v):
    return pin.integrate(susp.model, q, v)


def fd_gradient(fun, n, h=1e-6):
    g = np.zeros(n)
    for a in range(n):
        e = np.zeros(n)
        e[a] = h
        g[a] = (fun(e) - fun(-e)) / (2 * h)
    return g


def fd_hessian(fun, n, h=1e-4):
    H = np.zeros((n, n))
    f0 = fun(np.zeros(n))
    for a in range(n):
        ea = np.zeros(n)
        ea[a] = h
        H[a, a] = (fun(ea) - 2 * f0 + fun(-ea)) / h**2
        for b in range(a):
            eb = np.zeros(n)
            eb[b] = h
            H[a, b] = H[b, a] = (fun(ea + eb) - fun(ea - eb) - fun(-ea + eb) + fun(-ea - eb)) / (4 * h * h)
    return H


def fd_jacobian(vecfun, n, h=1e-6):
    cols = []
    for a in range(n):
        e = np.zeros(n)
        e[a] = h
        cols.append((vecfun(e) - vecfun(-e)) / (2 * h))
    return np.array(cols).T


def random_state(susp, seed, scale=0.02):
    rng = np.random.default_rng(seed)
    return chart(susp, susp.neutral(), scale * rng.standard_normal(susp.nv))


def relative_error(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))
