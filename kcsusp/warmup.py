"""Fill the disk cache of the compiled kernels ahead of the first long job (``kcsusp warmup``).

The hot kernels of the assembly (:mod:`kcsusp._kernels`) are compiled by numba on their first
call with each set of argument types and cached on disk (``__pycache__`` beside the module, or
``NUMBA_CACHE_DIR``). On a fresh install the first job that uses them (``kcsusp kc``, a sweep, a
study) compiles them for tens of seconds of CPU; later processes load them from the cache in about half a
second. :func:`warm_up` runs a few solves of the shipped five-link corner in both modes, both
load points, with rack and rig travel and a short bounce sweep, so that every kernel is compiled
for the argument types the solver passes, and reports what it compiled and what it found cached.
"""

from __future__ import annotations

import time
from dataclasses import dataclass


@dataclass(frozen=True)
class KernelStatus:
    """One compiled kernel after the warm-up: its name, how many argument-type signatures it
    has, how many of those came from the disk cache and how many were compiled now."""

    name: str
    signatures: int
    loaded: int
    compiled: int


def warm_up() -> tuple[list[KernelStatus], float, str]:
    """Compile (or load from the disk cache) every kernel the solver calls. Returns (status per
    kernel, CPU seconds taken, the cache folder); an empty list when numba is not installed
    (the numpy path is then the only one)."""
    import numpy as np

    from . import batched, fused
    from .loads import WheelLoad
    from .model import load_model
    from .shipped import model_path
    from .solve import solve, sweep_wheel_travel

    t0 = time.process_time()
    K = batched._K
    if K is None:
        return [], time.process_time() - t0, ""
    was = batched.USE_KERNELS
    batched.USE_KERNELS = True
    try:
        path = model_path("five_link")
        for mode in ("compliant", "kinematic"):
            susp = load_model(path, mode=mode)
            for point in ("moving", "fixed"):
                solve(susp, load=WheelLoad.from_engineering(fz=4500.0, fy=1500.0, fx=-800.0, mz=20.0,
                                                            traction=300.0, load_point=point),
                      rack_travel=2e-3)
            solve(susp, load=WheelLoad.from_engineering(fz=4000.0), wheel_travel=0.01)
            sweep_wheel_travel(susp, np.linspace(-0.01, 0.01, 3))
            # the group-by-group kernels, which the assembly falls back to where the fused
            # call declines (a bushing near a half turn)
            fused_was, fused.ENABLED = fused.ENABLED, False
            try:
                for point in ("moving", "fixed"):
                    solve(load_model(path, mode=mode), load=WheelLoad.from_engineering(
                        fz=4500.0, fy=1500.0, traction=300.0, load_point=point))
            finally:
                fused.ENABLED = fused_was
    finally:
        batched.USE_KERNELS = was
    out = []
    folder = ""
    for name in sorted(vars(K)):
        disp = getattr(K, name)
        if not hasattr(disp, "signatures") or not hasattr(disp, "stats") or name.startswith("_"):
            continue
        stats = disp.stats
        folder = folder or str(stats.cache_path or "")
        out.append(KernelStatus(name, len(disp.signatures), len(stats.cache_hits), len(stats.cache_misses)))
    return out, time.process_time() - t0, folder


def format_status(kernels: list[KernelStatus], seconds: float, folder: str) -> str:
    """The report of :func:`warm_up` as lines of text."""
    if not kernels:
        return "numba is not installed: the solver runs its numpy path (nothing to compile)"
    compiled = sum(k.compiled for k in kernels)
    loaded = sum(k.loaded for k in kernels)
    lines = [f"{len(kernels)} compiled kernels, {sum(k.signatures for k in kernels)} signatures: "
             f"{compiled} compiled now, {loaded} loaded from the cache, in {seconds:.1f} s CPU"]
    lines += [f"  {k.name:20s} {k.signatures} signature(s), {k.compiled} compiled, {k.loaded} from the cache"
              for k in kernels]
    lines.append(f"cache: {folder}" if folder else "cache: none (numba could not write one; every process "
                                                    "compiles again)")
    return "\n".join(lines)
