"""Benchmarks of the equilibrium solver on the shipped five-link corner (prints figures).

Run: python scripts/bench.py [--repeat N] [--fuzz N] [--fuzz-only] [--fuzz-models STEM ...] [--study] [--peer]
     python scripts/bench.py --goals-only [--rounds N] [--cli-rounds N] [--kc-rounds N]
     python scripts/bench.py --kc-only [--kc-rounds N]

Medians on this machine (thread CPU time, so that figures from a shared machine stay
comparable) for: a cold compliant solve (design pose to Fz = 6000 N), a warm solve (one
250 N step from an equilibrium), a 41-point compliant and a 41-point kinematic bounce sweep
(-100..+100 mm, rig holds the wheel centre), each next to a naive baseline: scipy.optimize.root
on the same residual (r, phi) with a finite-difference Jacobian, in the same tangent chart,
from the same start; sensitivities and goal attainment; the K&C suite. Then the speed goals,
each figure next to its goal: warm step, cold solve, both sweeps, the corner K&C suite in
each mode without plots, the axle tests against the corner tests, the one-shot
``kcsusp solve MODEL --json`` process (wall and CPU time), the peak resident memory of
``kcsusp kc``, and the share of a warm solve spent in the path's checks (stability and
rank, assembly branch sign, step limits, poses). With ``--fuzz N``, N random loads (forces,
moments, traction, rack and wheel travel) per shipped model in both modes: how many
converged, folded, locked up, were unstable or failed, the solve times (p50, p99, max), and
the count of unflagged wrong answers (a converged result that does not balance to 1e-9 or is
off the design assembly branch), which must be 0. The kc figure (``--kc-only``, and after the
goals): wall and CPU time of ``kcsusp kc models/five_link.toml --no-plots`` as a fresh process
and of ``kc.run_kc`` in a warm one.
"""

from __future__ import annotations

import argparse
import statistics
import time
import zlib
from pathlib import Path

import numpy as np
import pinocchio as pin
import scipy.optimize

import kcsusp
from kcsusp.axle import load_axle
from kcsusp.solve import Inputs, _Problem, _start_multipliers, solve, sweep_wheel_travel

MODEL = Path(__file__).resolve().parents[1] / "models" / "five_link.toml"


def median_time(fun, repeat):
    """Median thread CPU time [s] of ``repeat`` calls, and the last result."""
    times = []
    out = None
    for _ in range(repeat):
        t = time.thread_time()
        out = fun()
        times.append(time.thread_time() - t)
    return statistics.median(times), out


def interleaved(workloads: dict, rounds: int) -> dict:
    """Median thread CPU time [s] of each workload, run in turn in every round (so that a
    change in the machine's load falls on all of them alike)."""
    times = {k: [] for k in workloads}
    for _ in range(rounds):
        for k, fun in workloads.items():
            t = time.thread_time()
            fun()
            times[k].append(time.thread_time() - t)
    return {k: statistics.median(v) for k, v in times.items()}


def one_shot_cli(args, rounds: int, *, numba_cache: str | None = None, prime: bool = True):
    """(median wall time [s], median CPU time [s] of the process and its children, peak
    resident memory [MiB]) of ``python -m kcsusp.cli ARGS`` as a fresh process, run by a
    small wrapper process that reports its child's resource use. Bytecode is written and
    read (in a folder of its own, filled by one untimed run first), as an installed package
    has it (``prime``); ``numba_cache``: numba's cache folder for the runs (an empty one: the
    first run after an install)."""
    import json
    import os
    import subprocess
    import sys
    import tempfile

    wrapper = ("import json, resource, subprocess, sys, time\n"
               "t = time.perf_counter()\n"
               "p = subprocess.run([sys.executable, '-m', 'kcsusp.cli'] + sys.argv[1:], stdout=subprocess.DEVNULL)\n"
               "wall = time.perf_counter() - t\n"
               "r = resource.getrusage(resource.RUSAGE_CHILDREN)\n"
               "print(json.dumps([p.returncode, wall, r.ru_utime + r.ru_stime, r.ru_maxrss]))\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = str(MODEL.parents[1]) + (":" + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env["PYTHONPYCACHEPREFIX"] = os.path.join(tempfile.gettempdir(), "kcsusp-bench-pycache")
    if numba_cache is not None:
        env["NUMBA_CACHE_DIR"] = numba_cache
    elif prime:
        subprocess.run([sys.executable, "-m", "kcsusp.cli"] + list(args), capture_output=True, env=env)
    walls, cpus, rss = [], [], []
    for _ in range(rounds):
        out = subprocess.run([sys.executable, "-c", wrapper] + list(args), capture_output=True, text=True, env=env,
                             check=True)
        code, wall, cpu, maxrss = json.loads(out.stdout.strip().splitlines()[-1])
        if code != 0:
            raise RuntimeError(f"kcsusp {' '.join(args)} exited with {code}")
        walls.append(wall)
        cpus.append(cpu)
        rss.append(maxrss / 1024.0)  # ru_maxrss is in KiB on Linux
    return statistics.median(walls), statistics.median(cpus), max(rss)


def goals(rounds: int, cli_rounds: int):
    """Every measurable figure of the speed goals, next to its goal (thread CPU time,
    medians of interleaved rounds; the one-shot CLI in wall time as a fresh process)."""
    import tempfile

    from kcsusp import rig

    W = kcsusp.WheelLoad.from_engineering
    comp = kcsusp.load_model(MODEL, mode="compliant")
    kin = kcsusp.load_model(MODEL, mode="kinematic")
    axle = load_axle(MODEL, mode="compliant")
    base = solve(comp, load=W(fz=4000.0))
    base_axle = solve(axle, load=W(fz=4000.0))
    travels = np.linspace(-0.1, 0.1, 41)
    corner_tests = rig.CORNER_TESTS
    work = {
        "warm": lambda: solve(comp, load=W(fz=4250.0), warm_start=base),
        "warm_axle": lambda: solve(axle, load=W(fz=4250.0), warm_start=base_axle),
        "cold": lambda: solve(comp, load=W(fz=6000.0)),
        "sweep_c": lambda: sweep_wheel_travel(comp, travels),
        "sweep_k": lambda: sweep_wheel_travel(kin, travels),
    }
    t = interleaved(work, rounds)
    suites = {
        "kc_k": lambda: rig.run_suite(kcsusp.load_model(MODEL, mode="kinematic"), tests=corner_tests),
        "kc_c": lambda: rig.run_suite(kcsusp.load_model(MODEL, mode="compliant"), tests=corner_tests),
        "axle_k": lambda: rig.run_suite(kcsusp.load_model(MODEL, mode="kinematic"),
                                        axle=load_axle(MODEL, mode="kinematic"), tests=rig.AXLE_TESTS),
        "axle_c": lambda: rig.run_suite(kcsusp.load_model(MODEL, mode="compliant"),
                                        axle=load_axle(MODEL, mode="compliant"), tests=rig.AXLE_TESTS),
    }
    t.update(interleaved(suites, max(3, rounds // 5)))
    wall, cpu, _ = one_shot_cli(["solve", str(MODEL), "--json"], cli_rounds)
    with tempfile.TemporaryDirectory() as empty:
        wall_first, _, _ = one_shot_cli(["solve", str(MODEL), "--json"], 1, numba_cache=empty)
    with tempfile.TemporaryDirectory() as tmp:
        _, _, kc_rss = one_shot_cli(["kc", str(MODEL), "--out", str(Path(tmp) / "r"), "--quiet", "--force"], 1, prime=False)
    ms = 1e3
    rows = [
        ("warm compliant 250 N step", t["warm"] * ms, "ms", "<= 0.3 ms"),
        ("cold compliant solve, design -> Fz 6 kN", t["cold"] * ms, "ms", "<= 1 ms"),
        ("41-point bounce sweep, compliant", t["sweep_c"] * ms, "ms", "<= 10 ms"),
        ("41-point bounce sweep, kinematic", t["sweep_k"] * ms, "ms", "<= 10 ms"),
        ("K&C corner suite, kinematic, no plots", t["kc_k"] * ms, "ms", "<= 150 ms"),
        ("K&C corner suite, compliant, no plots", t["kc_c"] * ms, "ms", "<= 150 ms"),
        ("K&C axle tests / corner tests, kinematic", t["axle_k"] / t["kc_k"], "x", "<= 2x"),
        ("K&C axle tests / corner tests, compliant", t["axle_c"] / t["kc_c"], "x", "<= 2x"),
        ("warm 250 N step, axle / corner", t["warm_axle"] / t["warm"], "x", "(axle: two corners)"),
        ("kcsusp solve MODEL --json, one shot (wall)", wall * 1e3, "ms", "<= 500 ms"),
        ("kcsusp solve MODEL --json, one shot (CPU)", cpu * 1e3, "ms", ""),
        ("  first run, empty numba cache, minus warm (wall)", (wall_first - wall) * 1e3, "ms", "<= 5000 ms"),
        ("kcsusp kc MODEL (all tests, plots), peak RSS", kc_rss, "MiB", "<= 250 MiB"),
    ]
    print(f"\ngoals: five-link corner, thread CPU time, medians of {rounds} interleaved rounds "
          f"({max(3, rounds // 5)} for the suites; corner tests {', '.join(corner_tests)}; axle tests "
          f"{', '.join(rig.AXLE_TESTS)}); the CLI as a fresh process, median of {cli_rounds}")
    for name, value, unit, goal in rows:
        print(f"  {name:48s} {value:10.2f} {unit:4s} goal {goal}")
    shares, per = path_overhead(comp, base, W(fz=4250.0))
    parts = ", ".join(f"{k} {100 * v:.1f} %" for k, v in shares.items())
    branch = sum(v for k, v in shares.items() if k != "stability and rank")
    print(f"  path_overhead: the branch check and step control take {100 * branch:.1f} % of a warm 250 N solve "
          f"({per * 1e3:.2f} ms thread CPU; goal < 10 %), {100 * sum(shares.values()):.1f} % with the stability "
          f"and lock-up verdict: {parts}")


def kc_figure(rounds: int = 3) -> dict:
    """Wall and CPU time [s] of the README's main job on the five-link without plots
    (``kcsusp kc models/five_link.toml --no-plots``): as a fresh process (what a user waits
    for: imports, loading the compiled kernels, the suite, the report; medians of
    ``rounds`` runs, CPU of the process) and as ``kc.run_kc`` in this process after one
    untimed run (the suite and the report only; process CPU time). Printed; returned."""
    import tempfile

    from kcsusp.kc import run_kc

    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "report")
        wall_p, cpu_p, _ = one_shot_cli(["kc", str(MODEL), "--no-plots", "--quiet", "--force", "--out", out], rounds)
        run_kc([MODEL], out, plots=False, quiet=True, force=True)
        walls, cpus = [], []
        for _ in range(rounds):
            t, c = time.perf_counter(), time.process_time()
            run_kc([MODEL], out, plots=False, quiet=True, force=True)
            walls.append(time.perf_counter() - t)
            cpus.append(time.process_time() - c)
    fig = {"process_wall": wall_p, "process_cpu": cpu_p, "run_kc_wall": statistics.median(walls),
           "run_kc_cpu": statistics.median(cpus)}
    print(f"\nkc: kcsusp kc five_link --no-plots, medians of {rounds} runs (CPU: process time; the machine "
          "is shared, so CPU is the comparable figure)")
    print(f"  {'fresh process (imports, kernels, suite, report)':48s} wall {wall_p:6.2f} s   CPU {cpu_p:6.2f} s")
    print(f"  {'run_kc in a warm process (suite and report)':48s} wall {fig['run_kc_wall']:6.2f} s   "
          f"CPU {fig['run_kc_cpu']:6.2f} s")
    return fig


def naive_root(susp, inputs: Inputs, q0, lam0):
    """scipy root (hybr, finite-difference Jacobian) on [r; phi] in the chart at q0."""
    prob = _Problem(susp, inputs)
    nv = susp.nv

    def residual(x):
        q = pin.integrate(susp.model, q0, x[:nv])
        lam = x[nv:]
        _, g, _, phi, J = prob.assemble(susp.kinematics(q), lam, hessian=False)
        return np.concatenate([(g + J.T @ lam) * prob.r_weight, phi * prob.phi_weight])

    sol = scipy.optimize.root(residual, np.concatenate([np.zeros(nv), lam0]), method="hybr",
                              options={"xtol": 1e-12})
    return sol


#: the path's checks of a corrected point, by what they decide: module, function
PATH_CHECKS = {
    "stability and rank": ("solve", "_stability"),
    "assembly branch sign": ("path", "_sign_of"),
    "step limits": ("path", "_rate_limits"),
    "poses and motion": ("path", ("_pose", "_motion")),
}


def path_overhead(susp, base, load, rounds=200):
    """Share of a warm solve's thread CPU time spent in each of the path's checks (the
    stability and rank verdict, the assembly-branch sign, the configuration-step limits,
    the pose bookkeeping). Returns ({check: share}, CPU seconds per solve)."""
    from kcsusp import path as P
    from kcsusp import solve as S

    modules = {"path": P, "solve": S}
    spent = dict.fromkeys(PATH_CHECKS, 0.0)
    patched = []

    def timed(check, fun):
        def wrapper(*a, **k):
            t = time.thread_time()
            try:
                return fun(*a, **k)
            finally:
                spent[check] += time.thread_time() - t
        return wrapper

    for check, (mod, names) in PATH_CHECKS.items():
        for name in (names,) if isinstance(names, str) else names:
            fun = getattr(modules[mod], name)
            patched.append((modules[mod], name, fun))
            setattr(modules[mod], name, timed(check, fun))
    try:
        solve(susp, load=load, warm_start=base)
        spent = dict.fromkeys(PATH_CHECKS, 0.0)
        t = time.thread_time()
        for _ in range(rounds):
            solve(susp, load=load, warm_start=base)
        total = time.thread_time() - t
    finally:
        for mod, name, fun in patched:
            setattr(mod, name, fun)
    return {k: v / total for k, v in spent.items()}, total / rounds


def fuzz(n: int, seed: int = 20261216, only: list[str] | None = None, modes=("kinematic", "compliant")):
    """Random loads on every shipped model in both modes; prints one table row per model and
    mode. Returns the number of unflagged wrong answers (must be 0). Solve times are the
    thread's CPU time, so that figures from a run sharing the machine stay comparable.
    ``only``: model stems to run (default: all); ``modes``: the modes to run. Each model and
    mode draws its loads from its own generator (seeded by the seed, the model and the mode),
    so a row is the same whichever others are run."""
    from kcsusp import path as P
    from kcsusp.shipped import model_files

    W = kcsusp.WheelLoad.from_engineering
    models = model_files(MODEL.parent)
    if only:
        models = [m for m in models if m.stem in only]
    print(f"\nrandom loads: {n} per model and mode (Fx, Fy +-4 kN, Fz -2..12 kN, Mz +-300 N*m, traction "
          "+-3 kN, rack +-30 mm, wheel travel free or +-120 mm)")
    print(f"{'model':28s} {'mode':10s} {'ok':>6s} {'fold':>6s} {'lockup':>6s} {'unstab':>6s} {'failed':>6s} "
          f"{'p50 ms':>8s} {'p99 ms':>8s} {'max ms':>8s} {'unflagged':>9s}   (ms: thread CPU time)")
    bad_total = 0
    for path in models:
        for mode in modes:
            rng = np.random.default_rng([seed, zlib.crc32(f"{path.stem}/{mode}".encode())])
            susp = kcsusp.load_model(path, mode=mode)
            counts = dict.fromkeys(("ok", "fold", "lock-up", "unstable", "no-convergence"), 0)
            times, bad = [], 0
            sign0 = P.design_sign(susp)
            nclos = sum(c.size for c in susp.closures)
            for _ in range(n):
                travel = None if rng.random() < 0.6 else float(rng.uniform(-0.12, 0.12))
                load = W(fx=rng.uniform(-4000, 4000), fy=rng.uniform(-4000, 4000),
                         fz=0.0 if travel is not None else rng.uniform(-2000, 12000), mz=rng.uniform(-300, 300),
                         traction=rng.uniform(-3000, 3000))
                rack = float(rng.uniform(-0.03, 0.03)) if susp.rack is not None else 0.0
                t = time.thread_time()
                res = solve(susp, load=load, rack_travel=rack, wheel_travel=travel)
                times.append(time.thread_time() - t)
                counts[res.status if res.status in counts else "no-convergence"] += 1
                if res.converged:
                    ok = True
                    if travel is None:
                        f, m, c = res.applied_wrench()
                        rx = res.chassis_reactions()
                        tf = sum(r["force"] for r in rx)
                        tm = sum(r["moment"] + np.cross(r["point"] - c, r["force"]) for r in rx)
                        scale = max(np.linalg.norm(f), 1.0)
                        ok = np.linalg.norm(tf - f) < 1e-9 * scale and np.linalg.norm(tm - m) < 1e-9 * scale
                    J = res.tangent[1][:nclos] if nclos else np.zeros((0, susp.nv))
                    ok = ok and (not sign0 or P._sign_of(susp, susp.kinematics(res.q), None, J) == sign0)
                    bad += not ok
                elif not res.message:
                    bad += 1
            ms = np.array(times) * 1e3
            bad_total += bad
            print(f"{path.stem:28s} {mode:10s} {counts['ok']:6d} {counts['fold']:6d} {counts['lock-up']:6d} "
                  f"{counts['unstable']:6d} {counts['no-convergence']:6d} {np.percentile(ms, 50):8.2f} "
                  f"{np.percentile(ms, 99):8.2f} {ms.max():8.2f} {bad:9d}", flush=True)
    print(f"unflagged wrong answers: {bad_total}")
    return bad_total


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--fuzz", type=int, default=10000, help="random loads per model and mode (0: none)")
    ap.add_argument("--fuzz-only", action="store_true", help="only the random-load table")
    ap.add_argument("--fuzz-models", nargs="+", metavar="STEM", help="shipped models to fuzz (default: all)")
    ap.add_argument("--fuzz-modes", nargs="+", choices=("kinematic", "compliant"), default=("kinematic", "compliant"),
                    help="modes to fuzz (default: both)")
    ap.add_argument("--goals-only", action="store_true", help="only the figures of the speed goals")
    ap.add_argument("--rounds", type=int, default=25, help="interleaved rounds for the goal figures")
    ap.add_argument("--cli-rounds", type=int, default=5, help="one-shot CLI runs for the goal figures")
    ap.add_argument("--kc-only", action="store_true",
                    help="only the kc figure: wall and CPU of `kcsusp kc five_link --no-plots`")
    ap.add_argument("--kc-rounds", type=int, default=3, help="runs for the kc figure (median)")
    ap.add_argument("--study", action="store_true",
                    help="also the design-study throughput: variants per second for the five-link K&C suite with 1 "
                         "and 2 Dask workers and for the small-signal mode (scripts/bench_study.py)")
    ap.add_argument("--peer", action="store_true",
                    help="also kcsusp beside exudyn's native static solver (scripts/bench_peer.py, the bench extra)")
    args = ap.parse_args(argv)
    if args.fuzz_only:
        return 1 if fuzz(args.fuzz, only=args.fuzz_models, modes=args.fuzz_modes) else 0
    if args.kc_only:
        kc_figure(args.kc_rounds)
        return 0
    if args.goals_only:
        goals(args.rounds, args.cli_rounds)
        kc_figure(args.kc_rounds)
        return 0
    R = args.repeat
    comp = kcsusp.load_model(MODEL, mode="compliant")
    kin = kcsusp.load_model(MODEL, mode="kinematic")
    W = kcsusp.WheelLoad.from_engineering
    rows = []

    t_cold, res = median_time(lambda: solve(comp, load=W(fz=6000.0)), R)
    assert res.converged, res.message
    rows.append(("cold compliant solve, design -> Fz 6000 N", t_cold, f"{res.iterations} Newton iterations"))

    base = solve(comp, load=W(fz=4000.0))
    t_warm, res = median_time(lambda: solve(comp, load=W(fz=4250.0), warm_start=base), R)
    assert res.converged, res.message
    rows.append(("warm compliant solve, one 250 N step", t_warm, f"{res.iterations} Newton iterations"))

    travels = np.linspace(-0.1, 0.1, 41)
    t_sc, sw = median_time(lambda: sweep_wheel_travel(comp, travels), max(3, R // 3))
    ok = sum(r.converged for r in sw)
    rows.append(("41-point compliant bounce sweep", t_sc, f"{ok}/41 converged"))
    t_sk, sw = median_time(lambda: sweep_wheel_travel(kin, travels), max(3, R // 3))
    ok = sum(r.converged for r in sw)
    rows.append(("41-point kinematic bounce sweep", t_sk, f"{ok}/41 converged"))

    # naive baselines: scipy root with finite-difference Jacobian, same residual
    inputs = Inputs(W(fz=6000.0))
    prob = _Problem(comp, inputs)
    q0 = comp.neutral()
    lam0 = _start_multipliers(prob, q0)
    t_naive_cold, sol = median_time(lambda: naive_root(comp, inputs, q0, lam0), max(3, R // 5))
    rows.append(("  baseline scipy root, cold Fz 6000 N", t_naive_cold,
                 f"success={sol.success}, {sol.nfev} residual calls"))
    inputs_w = Inputs(W(fz=4250.0))
    t_naive_warm, sol = median_time(lambda: naive_root(comp, inputs_w, base.q, base.multipliers), max(3, R // 5))
    rows.append(("  baseline scipy root, warm 250 N step", t_naive_warm,
                 f"success={sol.success}, {sol.nfev} residual calls"))

    # sensitivities at the 5 kN equilibrium, against one cold solve of it
    from kcsusp import optimize
    from kcsusp.sensitivity import sensitivity

    eq5 = solve(comp, load=W(fz=5000.0))
    t_solve5, _ = median_time(lambda: solve(comp, load=W(fz=5000.0)), R)
    rows.append(("cold compliant solve, design -> Fz 5000 N", t_solve5, "the reference for the rows below"))
    geo = ["toe_deg", "camber_deg", "wheel_centre_mm.*", "contact_point_mm.*", "spring_*", "hardpoints_mm.*"]
    t_sg, s = median_time(lambda: sensitivity(eq5, params=("bushings", "spring"), outputs=geo), R)
    rows.append(("sensitivity: 25 rates x geometric outputs", t_sg,
                 f"{len(s.outputs)} outputs, exact; {t_sg / t_solve5:.2f} x one solve"))
    t_sa, s = median_time(lambda: sensitivity(eq5, params=("bushings", "spring")), max(3, R // 5))
    rows.append(("sensitivity: 25 rates x every output", t_sa,
                 f"{len(s.outputs)} outputs incl. bushings, reactions; {t_sa / t_solve5:.1f} x one solve"))
    t_sm, s = median_time(lambda: sensitivity(eq5, params=("bushings", "spring"), outputs=[], metrics=True), 3)
    rows.append(("sensitivity: 25 rates x compliance metrics", t_sm, f"{len(s.outputs)} metrics (tangent derivative)"))
    t_sall, s = median_time(lambda: sensitivity(eq5), 1)
    rows.append(("sensitivity: all parameters x every output", t_sall,
                 f"{len(s.parameters)} parameters (geometry: 4 model rebuilds each), {len(s.outputs)} outputs"))
    targets = MODEL.parent / "five_link_targets.toml"
    problem = optimize.load_targets(targets)
    t_opt, res_o = median_time(lambda: optimize.optimise(comp, problem), 3)
    rows.append(("optimise 24 rates to 5 targets (goal attainment)", t_opt,
                 f"{targets.name}: {res_o.iterations} iterations, {res_o.evaluations} evaluations, "
                 f"{'every target met' if res_o.converged else 'NOT met'}"))

    # the full default K&C suite of the corner (no axle tests), without and with plots
    from kcsusp import rig
    from kcsusp.kc import run_kc

    corner_tests = tuple(t for t in rig.ALL_TESTS if t not in rig.AXLE_TESTS)
    t_suite, _ = median_time(lambda: [rig.run_suite(kcsusp.load_model(MODEL, mode=m), tests=corner_tests)
                                      for m in ("kinematic", "compliant")], 3)
    rows.append(("K&C suite, corner tests, both modes, no plots", t_suite, f"{', '.join(corner_tests)}"))
    t_axle, _ = median_time(lambda: rig.run_suite(kcsusp.load_model(MODEL, mode="compliant"),
                                                  axle=load_axle(MODEL, mode="compliant"), tests=rig.ALL_TESTS), 3)
    rows.append(("K&C suite incl. axle roll/steer, compliant only", t_axle, "corner + axle tests"))
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        t_full, _ = median_time(lambda: run_kc([MODEL], tmp, quiet=True, plots=True, force=True), 1)
    rows.append(("kcsusp kc (everything: both modes, axle, plots, HTML)", t_full, "one run"))

    print(f"kcsusp {kcsusp.__version__} benchmark, five-link corner ({comp.nv} coordinates compliant, "
          f"{kin.nv} kinematic); medians of {R} runs, thread CPU time")
    for name, t, note in rows:
        print(f"{name:48s} {t * 1e3:9.2f} ms   {note}")
    print(f"ratio baseline/kcsusp: cold {t_naive_cold / t_cold:.1f}x, warm {t_naive_warm / t_warm:.1f}x")
    goals(args.rounds, args.cli_rounds)
    kc_figure(args.kc_rounds)
    if args.study:
        _sibling("bench_study").main([])
    if args.peer:
        _sibling("bench_peer").main([])
    if args.fuzz:
        return 1 if fuzz(args.fuzz, only=args.fuzz_models, modes=args.fuzz_modes) else 0
    return 0


def _sibling(name: str):
    """The benchmark script ``scripts/<name>.py`` beside this one, as a module."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, Path(__file__).with_name(f"{name}.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


if __name__ == "__main__":
    raise SystemExit(main())
