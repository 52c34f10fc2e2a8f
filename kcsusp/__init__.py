"""kcsusp: suspension kinematics and compliance (K&C) on Pinocchio.

Global frame ISO 8855 (x forward, y left, z up); SI inside, engineering units (mm, N,
N*m, deg) at the edges. See CONVENTIONS.md in the docs for every sign.
"""

from __future__ import annotations

from .errors import (GeometryError, InputError, KcsuspError, LockUp, MissingHardpoint,
                     ModelFileError, NoEquilibrium, SolveError, UnitsError, UnknownHardpoint,
                     UnknownTemplate)
from .loads import WheelLoad
from .model import Suspension, load_model, suspension_from_urdf

__version__ = "0.1.0"

__all__ = [
    "GeometryError", "InputError", "KcsuspError", "LockUp", "MissingHardpoint", "ModelFileError",
    "NoEquilibrium", "SolveError", "UnitsError", "UnknownHardpoint", "UnknownTemplate", "WheelLoad",
    "Suspension", "load_model", "suspension_from_urdf", "solve", "sweep_wheel_travel", "Equilibrium",
    "SolveOptions",
]


def __getattr__(name):
    # the solver is imported on first use so that `import kcsusp` stays light; `kcsusp.solve`
    # is the solver module (its function is `kcsusp.solve.solve`), imported here too
    if name in ("solve", "sweep_wheel_travel", "Equilibrium", "SolveOptions"):
        import importlib

        module = importlib.import_module(f"{__name__}.solve")  # not `from . import solve`: that asks this hook again
        return module if name == "solve" else getattr(module, name)
    raise AttributeError(f"module 'kcsusp' has no attribute {name!r}")
