"""kcsusp against a peer multibody engine, exudyn's native static solver, on one model.

Run: python scripts/bench_peer.py [--rounds N] [--model FILE]   (needs the ``bench`` extra:
pip install -e '.[bench]')

The model is Project Chrono's generic double wishbone with pivot bushings
(``models/double_wishbone_chrono.toml``); ``scripts/peer_exudyn.py`` builds the same
suspension in exudyn (rigid bodies, spherical joints, bushings as 6-DoF spring connectors with
the same rates, the coil spring, the tyre load at the same knuckle-fixed point). Workloads:

- a warm 250 N step: from the equilibrium under Fz = 6000 N to Fz = 6250 N (compliant);
- a 41-point bounce sweep, -100..+100 mm, the rig holding the wheel-centre height, compliant
  and kinematic: kcsusp's ``sweep_wheel_travel``; in exudyn a coordinate constraint on the
  wheel-centre height, the sweep solved outward from design, each point from its neighbour,
  as kcsusp does.

Each figure is the median over ``--rounds`` interleaved rounds (every workload of both tools
once per round, in turn) of the calling thread's CPU time (``time.thread_time``), so that a
machine shared with other work still gives comparable figures; BLAS and exudyn run on one
thread. The loads act at the design contact point fixed in the knuckle in both tools
(kcsusp ``load_point="fixed"``). Before timing, both tools' answers are compared (wheel
centre, toe, camber); the table says how close they are. Uses kcsusp's public API only.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import kcsusp  # noqa: E402
from kcsusp.solve import solve, sweep_wheel_travel  # noqa: E402

from peer_exudyn import ExudynCorner  # noqa: E402

MODEL = HERE.parent / "models" / "double_wishbone_chrono.toml"
TRAVELS = np.linspace(-0.1, 0.1, 41)     # [m]
BASE_FZ, STEP_FZ = 6000.0, 250.0         # [N]


def thread_cpu(fun):
    t = time.thread_time()
    out = fun()
    return time.thread_time() - t, out


def exudyn_sweep(corner: ExudynCorner, travels) -> list:
    """The bounce sweep in exudyn: the point nearest design from the design configuration,
    then outward, each point from its inward neighbour (the last converged one). Returns
    (ok, wheel centre [m], toe [rad], camber [rad], Newton iterations) per travel, in the
    order given."""
    values = [float(t) for t in travels]
    i0 = int(np.argmin(np.abs(values)))
    out = [None] * len(values)

    def point(i):
        corner.set_wheel_travel(values[i])
        ok = corner.solve()
        out[i] = (ok, corner.wheel_centre(), corner.toe(), corner.camber(), corner.iterations)
        return ok

    corner.reset()
    point(i0)
    design = corner.state()
    for branch in (range(i0 + 1, len(values)), range(i0 - 1, -1, -1)):
        start = design
        for i in branch:
            corner.set_start(start)
            if point(i):
                start = corner.state()
    return out


class Workloads:
    """Both tools' models and a callable per (workload, tool)."""

    def __init__(self, model: Path):
        W = kcsusp.WheelLoad.from_engineering
        self.load_base = W(fz=BASE_FZ, load_point="fixed")
        self.load_step = W(fz=BASE_FZ + STEP_FZ, load_point="fixed")
        self.k = {m: kcsusp.load_model(model, mode=m) for m in ("compliant", "kinematic")}
        self.base = solve(self.k["compliant"], load=self.load_base).raise_for_status()
        self.ex_load = ExudynCorner(model, mode="compliant")
        self.ex_load.set_load([0.0, 0.0, BASE_FZ])
        self.ex_load.reset()
        if not self.ex_load.solve():
            raise RuntimeError("exudyn: no equilibrium at the base load")
        self.ex_base = self.ex_load.state()
        self.ex_rig = {m: ExudynCorner(model, mode=m, rig=True) for m in ("compliant", "kinematic")}

    # kcsusp
    def k_warm(self):
        return solve(self.k["compliant"], load=self.load_step, warm_start=self.base)

    def k_sweep(self, mode):
        return sweep_wheel_travel(self.k[mode], TRAVELS)

    # exudyn
    def e_warm(self):
        c = self.ex_load
        c.set_start(self.ex_base)
        c.set_load([0.0, 0.0, BASE_FZ + STEP_FZ])
        ok = c.solve()
        return ok, c.wheel_centre(), c.toe(), c.camber(), c.iterations

    def e_sweep(self, mode):
        return exudyn_sweep(self.ex_rig[mode], TRAVELS)


def differences(k_results, e_results):
    """Largest |difference| over the points: wheel centre [mm] (any axis), toe, camber [deg]."""
    wc = toe = camber = 0.0
    for r, (ok, e_wc, e_toe, e_camber, _) in zip(k_results, e_results):
        if not (r.converged and ok):
            return None
        wc = max(wc, float(np.abs(r.wheel_centre - e_wc).max()) * 1e3)
        toe = max(toe, abs(math.degrees(r.toe - e_toe)))
        camber = max(camber, abs(math.degrees(r.camber - e_camber)))
    return wc, toe, camber


LOAD_CASES = {"vertical 6 kN": (0.0, 0.0, 6000.0), "lateral 3 kN at 6 kN": (0.0, 3000.0, 6000.0),
              "braking 3 kN at 6 kN": (-3000.0, 0.0, 6000.0)}


def agreement(model: Path):
    """Largest differences kcsusp - exudyn under the load cases and along the 41-point bounce
    sweep, for kinematic mode and for compliant mode with exudyn's native bushing law and with
    kcsusp's (rotation-vector) law in exudyn's connector."""
    variants = (("kinematic", "kinematic", {}), ("compliant, exudyn's native bushing law", "compliant", {}),
                ("compliant, kcsusp's bushing law in exudyn", "compliant", {"rotation_vector": True}))
    print(f"\nagreement kcsusp - exudyn, largest |difference|: wheel centre [mm] (any axis), toe, camber [deg]")
    for label, mode, options in variants:
        susp = kcsusp.load_model(model, mode=mode)
        corner = ExudynCorner(model, mode=mode, **options)
        for case, (fx, fy, fz) in LOAD_CASES.items():
            eq = solve(susp, load=kcsusp.WheelLoad.from_engineering(fx=fx, fy=fy, fz=fz, load_point="fixed"))
            corner.reset()
            corner.set_load([fx, fy, fz])
            ok = corner.solve()
            d = differences([eq], [(ok, corner.wheel_centre(), corner.toe(), corner.camber(), 0)])
            print(f"  {label:42s} {case:22s} " + ("failed" if d is None else
                                                  f"{d[0]:.1e} mm  {d[1]:.1e} deg  {d[2]:.1e} deg"))
        rig = ExudynCorner(model, mode=mode, rig=True, **options)
        d = differences(sweep_wheel_travel(susp, TRAVELS), exudyn_sweep(rig, TRAVELS))
        print(f"  {label:42s} {'bounce -100..100 mm':22s} " + ("failed" if d is None else
                                                             f"{d[0]:.1e} mm  {d[1]:.1e} deg  {d[2]:.1e} deg"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=25, help="interleaved rounds (median of these; default 25)")
    ap.add_argument("--model", type=Path, default=MODEL, help="double-wishbone hardpoint file")
    ap.add_argument("--agreement", action="store_true",
                    help="also print the kcsusp - exudyn differences per load case and bushing law")
    args = ap.parse_args(argv)
    if args.rounds < 1:
        ap.error("--rounds must be at least 1")
    w = Workloads(args.model)
    jobs = [("warm 250 N step, compliant", w.k_warm, w.e_warm),
            ("41-point bounce sweep, compliant", lambda: w.k_sweep("compliant"), lambda: w.e_sweep("compliant")),
            ("41-point bounce sweep, kinematic", lambda: w.k_sweep("kinematic"), lambda: w.e_sweep("kinematic"))]
    # one untimed run of each: first-call costs, and the agreement of the answers
    notes = []
    for name, k_fun, e_fun in jobs:
        kr, er = k_fun(), e_fun()
        kr = kr if isinstance(kr, list) else [kr]
        er = er if isinstance(er, list) else [er]
        diff = differences(kr, er)
        k_it = sum(r.iterations for r in kr)
        e_it = sum(x[4] for x in er)
        notes.append((diff, k_it, e_it, sum(r.converged for r in kr), sum(bool(x[0]) for x in er)))
    times = {name: ([], []) for name, _, _ in jobs}
    for _ in range(args.rounds):
        for name, k_fun, e_fun in jobs:
            tk, _ = thread_cpu(k_fun)
            te, _ = thread_cpu(e_fun)
            times[name][0].append(tk)
            times[name][1].append(te)

    comp = w.k["compliant"]
    print(f"kcsusp {kcsusp.__version__} against exudyn {_exudyn_version()}: {args.model.name} "
          f"({comp.nv} coordinates compliant, {w.k['kinematic'].nv} kinematic in kcsusp)")
    print(f"per-thread CPU time, median of {args.rounds} interleaved rounds; loads at the knuckle-fixed design "
          "contact point")
    print(f"{'workload':34s} {'kcsusp ms':>10s} {'exudyn ms':>10s} {'kcsusp/exudyn':>14s}   "
          "Newton iterations (kcsusp, exudyn); largest difference wc mm, toe deg, camber deg")
    for (name, _, _), (diff, k_it, e_it, k_ok, e_ok) in zip(jobs, notes):
        tk = statistics.median(times[name][0]) * 1e3
        te = statistics.median(times[name][1]) * 1e3
        d = "answers not comparable (a point failed)" if diff is None else \
            f"{diff[0]:.1e} mm, {diff[1]:.1e} deg, {diff[2]:.1e} deg"
        points = len(TRAVELS) if "sweep" in name else 1
        conv = "" if k_ok == e_ok == points else f"; converged: kcsusp {k_ok}, exudyn {e_ok} of {points}"
        print(f"{name:34s} {tk:10.2f} {te:10.2f} {tk / te:13.1f}x   {k_it}, {e_it}; {d}{conv}")
    if args.agreement:
        agreement(args.model)
    return 0


def _exudyn_version():
    import exudyn

    return exudyn.__version__


if __name__ == "__main__":
    raise SystemExit(main())
