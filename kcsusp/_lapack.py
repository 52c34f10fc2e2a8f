"""The LAPACK routines the stability verdict and its margins call (``dgetrf``, ``dpotrf``,
``dsytrf``, ``dtrtri``; ``dgeqrf`` and ``dorgqr`` for :func:`qr_full`) and the linearisation's
LU (``dgetrf``, ``dgetrs`` for :func:`lu_factor`, :func:`lu_solve`), without the start-up
cost of ``scipy.linalg``.

``import scipy.linalg`` imports all of SciPy's dense linear algebra and its array-API layer
(about 0.3 s of CPU on a 2-core machine, more than the solve of a one-shot ``kcsusp solve``).
The routines are SciPy's own f2py wrappers in its ``scipy.linalg._flapack`` extension; this
module loads that extension by itself and registers it under its own name, so a later
``import scipy.linalg`` uses the same module object. Should SciPy's layout differ (another
release), the routines come from ``scipy.linalg.lapack`` as usual: same functions, only
slower to import.
"""

from __future__ import annotations

import sys

import numpy as np


def _flapack():
    name = "scipy.linalg._flapack"
    if name in sys.modules:
        return sys.modules[name]
    if "scipy.linalg" in sys.modules:
        from scipy.linalg import _flapack as module

        return module
    try:
        import importlib.machinery
        import importlib.util
        from pathlib import Path

        import scipy

        folder = Path(scipy.__file__).parent / "linalg"
        for suffix in importlib.machinery.EXTENSION_SUFFIXES:
            path = folder / f"_flapack{suffix}"
            if path.is_file():
                break
        else:
            raise ImportError("no _flapack extension")
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        for routine in ("dgetrf", "dgetrs", "dpotrf", "dsytrf", "dtrtri", "dgeqrf", "dorgqr"):
            getattr(module, routine)
    except Exception:  # any other layout: the public module (the same routines)
        from scipy.linalg import lapack as module

        return module
    sys.modules[name] = module
    return module


_module = _flapack()
dgetrf = _module.dgetrf
dgetrs = _module.dgetrs
dpotrf = _module.dpotrf
dsytrf = _module.dsytrf
dtrtri = _module.dtrtri
dgeqrf = _module.dgeqrf
dorgqr = _module.dorgqr


def _call(f, *args, **kwargs):
    """A LAPACK call with its workspace queried first, as ``scipy.linalg`` makes it."""
    kwargs["lwork"] = -1
    kwargs["lwork"] = f(*args, **kwargs)[-2][0].real.astype(np.int_)
    out = f(*args, **kwargs)
    if out[-1] < 0:
        raise ValueError(f"illegal value in argument {-out[-1]} of {f.__name__}")
    return out[:-2]


def lu_factor(a):
    """``(lu, piv)`` of a real square matrix: the LAPACK call ``scipy.linalg.lu_factor(a,
    check_finite=False)`` makes (``dgetrf`` on a copy), so the same numbers to the bit. An
    exactly singular matrix warns as SciPy does (``LinAlgWarning``)."""
    a = np.asarray(a, dtype=float)
    if a.size == 0:
        return np.empty_like(a), np.arange(0, dtype=np.int32)
    lu, piv, info = dgetrf(a, overwrite_a=False)
    if info < 0:
        raise ValueError(f"illegal value in {-info}th argument of internal getrf (lu_factor)")
    if info > 0:
        import warnings

        from scipy.linalg import LinAlgWarning

        warnings.warn(f"Diagonal number {info} is exactly zero. Singular matrix.", LinAlgWarning, stacklevel=2)
    return lu, piv


def lu_solve(lu_and_piv, b):
    """The solution of ``a x = b`` from :func:`lu_factor`'s ``(lu, piv)``: the LAPACK call
    ``scipy.linalg.lu_solve(..., check_finite=False)`` makes (``dgetrs``, ``b`` not
    overwritten), so the same numbers to the bit."""
    lu, piv = lu_and_piv
    b = np.asarray(b, dtype=float)
    if lu.shape[0] != b.shape[0]:
        raise ValueError(f"Shapes of lu {lu.shape} and b {b.shape} are incompatible")
    if b.size == 0:
        return np.empty_like(b)
    x, info = dgetrs(lu, piv, b, trans=0, overwrite_b=False)
    if info != 0:
        raise ValueError(f"illegal value in {-info}th argument of internal getrs")
    return x


def qr_full(a):
    """``Q [M, M], R [M, N]`` of a real non-empty ``[M, N]`` matrix: the same LAPACK calls,
    in the same order and with the same workspace, as ``scipy.linalg.qr(a, mode="full",
    check_finite=False)`` (so the same numbers to the bit)."""
    a = np.asarray(a, dtype=float)
    M, N = a.shape
    if a.size == 0:
        raise ValueError("qr_full needs a non-empty matrix")
    qr, tau = _call(dgeqrf, a, overwrite_a=False)
    R = np.triu(qr)
    if M < N:
        (Q,) = _call(dorgqr, qr[:, :M], tau, overwrite_a=1)
        return Q, R
    qqr = np.empty((M, M))
    qqr[:, :N] = qr
    (Q,) = _call(dorgqr, qqr, tau, overwrite_a=1)
    return Q, R
