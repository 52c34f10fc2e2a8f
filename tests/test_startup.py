"""Start-up of the command line: what a one-shot solve imports, the LAPACK routines loaded
without ``scipy.linalg``, the numpy path of a single solve, and ``kcsusp warmup``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import kcsusp
from kcsusp import batched

ROOT = Path(__file__).resolve().parents[1]
FIVE_LINK = ROOT / "models" / "five_link.toml"


def test_one_shot_solve_imports_no_heavy_module():
    """``kcsusp solve --json`` in a fresh process loads neither numba (its kernels), nor
    scipy.linalg, nor the plotting and table libraries, and prints a converged answer."""
    code = ("import io, json, sys, contextlib\n"
            "from kcsusp.cli import main\n"
            "buf = io.StringIO()\n"
            "with contextlib.redirect_stdout(buf):\n"
            f"    rc = main(['solve', {str(FIVE_LINK)!r}, '--fz', '4500', '--json'])\n"
            "heavy = [m for m in ('numba', 'scipy.linalg', 'matplotlib', 'pandas', 'meshcat', 'kcsusp.rig',\n"
            "                     'kcsusp.linearize', 'kcsusp._kernels') if m in sys.modules]\n"
            "print(json.dumps([rc, heavy, json.loads(buf.getvalue())['converged']]))\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    rc, heavy, converged = json.loads(out.stdout.strip().splitlines()[-1])
    assert rc == 0 and converged
    assert heavy == []


def test_lapack_routines_are_scipys_and_qr_is_bit_equal():
    """The routines loaded without ``scipy.linalg`` are SciPy's own, and ``qr_full`` makes the
    calls ``scipy.linalg.qr(mode="full")`` makes: the same Q and R to the bit, both shapes."""
    import scipy.linalg as sla
    import scipy.linalg.lapack as lapack

    from kcsusp import _lapack

    for name in ("dgetrf", "dpotrf", "dsytrf", "dtrtri", "dgeqrf", "dorgqr"):
        assert getattr(_lapack, name) is getattr(lapack, name), name
    rng = np.random.default_rng(7)
    for rows, cols in ((49, 16), (33, 15), (6, 6), (7, 1), (3, 8)):
        a = rng.standard_normal((cols, rows)).T  # a transposed view, as the null space passes it
        Q, R = _lapack.qr_full(a)
        Q2, R2 = sla.qr(a, mode="full", check_finite=False)
        assert np.array_equal(Q, Q2) and np.array_equal(R, R2)


def test_numpy_path_is_scoped_and_gives_the_same_equilibrium():
    """Inside ``numpy_path`` the kernels are off and restored after it (also on an error);
    a solve on the numpy path equals the compiled one to round-off (1e-9 relative)."""
    from kcsusp.solve import solve

    susp = kcsusp.load_model(FIVE_LINK, mode="compliant")
    load = kcsusp.WheelLoad.from_engineering(fz=5000.0, fy=2000.0)
    fast = solve(susp, load=load)
    assert batched.USE_KERNELS
    with pytest.raises(RuntimeError):
        with batched.numpy_path():
            assert batched.kernels() is None
            raise RuntimeError("inside")
    assert batched.USE_KERNELS
    with batched.numpy_path():
        ref = solve(kcsusp.load_model(FIVE_LINK, mode="compliant"), load=load)
    assert fast.converged and ref.converged
    scale = np.maximum(np.abs(ref.q), 1.0)
    assert np.max(np.abs(fast.q - ref.q) / scale) < 1e-9
    assert np.max(np.abs(fast.multipliers - ref.multipliers)) < 1e-9 * max(1.0, np.max(np.abs(ref.multipliers)))


def test_warmup_reports_every_kernel():
    """``kcsusp warmup`` leaves every kernel with a compiled signature, each counted as
    compiled or loaded from the cache, and names the cache folder."""
    from kcsusp.cli import main
    from kcsusp.warmup import format_status, warm_up

    if batched._K is None:
        pytest.skip("numba is not installed: nothing to compile")
    kernels, seconds, folder = warm_up()
    names = {k.name for k in kernels}
    assert names == {"assembly_bushing_rows", "ball_hessian", "ball_residual", "chassis_bushings", "coil_spring",
                     "det_sign", "fused_assembly", "joint_placements", "rate_limits", "wheel_load"}
    for k in kernels:
        assert k.signatures >= 1
    assert seconds > 0.0 and folder
    text = format_status(kernels, seconds, folder)
    assert "10 compiled kernels" in text and folder in text
    assert main(["warmup"]) == 0
