"""The load cases shared by test_equilibrium_reference.py and test_force_balance.py.

Each case is given in the reference solver's keywords (mm, N, N*m; see
``tests/reference/force_balance.py::reference_equilibrium``); :func:`kcsusp_inputs`
turns one into kcsusp's ``solve`` arguments (SI). Loads at the contact point, global ISO
axes, ``Fz > 0`` pushes the wheel up; ``traction`` is +x at the wheel centre; rack travel
is the rack's +y displacement; ``wheel_travel_mm`` makes a rig hold the wheel centre at
that height above design.
"""

from __future__ import annotations

import kcsusp

#: the free-wheel cases with the load at the moving contact point (the brief's main list)
MAIN = {
    "Fz2000": dict(force_N=(0.0, 0.0, 2000.0)),
    "Fz4000": dict(force_N=(0.0, 0.0, 4000.0)),
    "Fz6000": dict(force_N=(0.0, 0.0, 6000.0)),
    "Fy+3000": dict(force_N=(0.0, 3000.0, 4000.0)),
    "Fy-3000": dict(force_N=(0.0, -3000.0, 4000.0)),
    "Fx+3000": dict(force_N=(3000.0, 0.0, 4000.0)),
    "Fx-3000": dict(force_N=(-3000.0, 0.0, 4000.0)),
    "Mz+200": dict(force_N=(0.0, 0.0, 4000.0), moment_Nm=(0.0, 0.0, 200.0)),
    "Mz-200": dict(force_N=(0.0, 0.0, 4000.0), moment_Nm=(0.0, 0.0, -200.0)),
    "traction3000": dict(force_N=(0.0, 0.0, 4000.0), traction_N=3000.0),
}

#: hub-marker load point, rack travel and rig cases
EXTRA = {
    "fixed/Fy+3000": dict(force_N=(0.0, 3000.0, 4000.0), load_point="fixed"),
    "fixed/Fx-3000": dict(force_N=(-3000.0, 0.0, 4000.0), load_point="fixed"),
    "fixed/Mz+200": dict(force_N=(0.0, 0.0, 4000.0), moment_Nm=(0.0, 0.0, 200.0), load_point="fixed"),
    "fixed/traction3000": dict(force_N=(0.0, 0.0, 4000.0), traction_N=3000.0, load_point="fixed"),
    "rack+10": dict(force_N=(0.0, 0.0, 4000.0), rack_mm=10.0),
    "rack-10": dict(force_N=(0.0, 0.0, 4000.0), rack_mm=-10.0),
    "rack+10/Fy-3000": dict(force_N=(0.0, -3000.0, 4000.0), rack_mm=10.0),
    "rig+40": dict(wheel_travel_mm=40.0),
    "rig-40/FxFy": dict(force_N=(-1000.0, 2000.0, 0.0), wheel_travel_mm=-40.0),
}

CASES = {**MAIN, **EXTRA}
MODES = ("compliant", "kinematic")


def kcsusp_inputs(case: dict) -> dict:
    """``solve`` keyword arguments (SI) for a case given in reference keywords."""
    f = case.get("force_N", (0.0, 0.0, 0.0))
    m = case.get("moment_Nm", (0.0, 0.0, 0.0))
    load = kcsusp.WheelLoad.from_engineering(
        fx=f[0], fy=f[1], fz=f[2], mx=m[0], my=m[1], mz=m[2], traction=case.get("traction_N", 0.0),
        load_point=case.get("load_point", "moving"))
    wt = case.get("wheel_travel_mm")
    return dict(load=load, rack_travel=case.get("rack_mm", 0.0) * 1e-3,
                wheel_travel=None if wt is None else wt * 1e-3)
