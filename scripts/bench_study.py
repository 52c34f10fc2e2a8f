"""Design-study throughput: variants per second for the five-link K&C suite with 1 and 2
Dask workers, and for the small-signal mode.

The study is the shipped tolerance study (models/studies/five_link_study.toml: 42
parameters, +/-2 mm on the chassis hardpoints, +/-15 % on the bushing rates) cut to a few
variants, recording the full corner K&C suite (compliance, bounce, steer, lateral, braking,
traction, aligning) in both modes. The machine is shared: each variant's cost is its
worker's thread CPU time (``cpu_s``, the model built once per worker counted apart), and
the per-worker rate is variants per CPU second; the wall-clock rate of each run is printed
too but depends on the machine's other load. Rounds are interleaved (1 worker, 2 workers,
small-signal, again) and the medians reported.

    PYTHONPATH=. python scripts/bench_study.py [--variants 8] [--rounds 2]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "models" / "studies" / "five_link_study.toml"
SUITE = ["compliance", "bounce", "steer", "lateral", "braking", "traction", "aligning"]


def _study_text(n: int, *, suite: bool) -> str:
    raw = tomllib.loads(STUDY.read_text())
    lines = STUDY.read_text().splitlines()
    out = []
    for line in lines:
        if line.startswith("model ="):
            line = f'model = "{(ROOT / "models" / "five_link.toml").as_posix()}"'
        elif line.startswith("n ="):
            line = f"n = {n}"
        elif line.startswith("chunk ="):
            line = "chunk = 2"
        elif line.startswith("tests =") and suite:
            line = "tests = [" + ", ".join(f'"{t}"' for t in SUITE) + "]"
        elif line.startswith("check =") and suite:
            line = "check = 2"
        out.append(line)
    assert raw["sampler"]["method"] == "monte_carlo"
    return "\n".join(out) + "\n"


def _small_signal_text(n: int) -> str:
    text = _study_text(n, suite=False).replace('tests = ["compliance", "bounce"]', 'tests = ["compliance"]')
    start = text.index("metrics = [")
    end = text.index("]", text.index("lateral_force_compliance", start)) + 1
    compliance = ["lateral_force_steer", "lateral_force_camber", "braking_steer", "traction_steer",
                  "aligning_torque_steer", "wheel_rate", "lateral_force_compliance"]
    text = text[:start] + "metrics = [" + ", ".join(f'"{m}"' for m in compliance) + "]" + text[end:]
    return text.replace('metric = "bump_steer"', 'metric = "wheel_rate"').replace(
        "band = [-28.0, -25.0]", "band = [25.0, 35.0]")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variants", type=int, default=8, help="variants per run (default 8)")
    ap.add_argument("--rounds", type=int, default=2, help="interleaved rounds (default 2)")
    ap.add_argument("--small-signal-variants", type=int, default=1000,
                    help="variants of the small-signal run (default 1000, the shipped study's size)")
    ap.add_argument("--skip-suite", action="store_true", help="the small-signal run only")
    args = ap.parse_args(argv)

    from distributed import Client, LocalCluster

    from kcsusp.study import run_study

    tmp = Path(tempfile.mkdtemp(prefix="kcsusp_bench_study_"))
    suite = tmp / "suite.toml"
    suite.write_text(_study_text(args.variants, suite=True))
    small = tmp / "small.toml"
    small.write_text(_small_signal_text(args.small_signal_variants))
    clusters = {}
    for w in (() if args.skip_suite else (1, 2)):
        cluster = LocalCluster(n_workers=w, threads_per_worker=1, processes=True, dashboard_address=":0")
        clusters[w] = (cluster, Client(cluster))
    per_cpu = {1: [], 2: []}
    wall = {1: [], 2: []}
    ss_rate, ss_err, ss_cpu = [], [], []
    try:
        for r in range(args.rounds):
            for w in clusters:
                t0 = time.perf_counter()
                res = run_study(suite, tmp / f"suite_{w}_{r}", client=clusters[w][1], report=False)
                wall[w].append(args.variants / (time.perf_counter() - t0))
                df = res.results
                per_cpu[w].append(len(df) / df["cpu_s"].sum() * 1.0)
                assert (df["status"] == "ok").all(), df.loc[df["status"] != "ok", "reason"].tolist()
            c0 = time.process_time()
            res = run_study(small, tmp / f"small_{r}", workers=0, small_signal=True, report=False)
            ss = res.summary["small_signal"]
            ss_cpu.append(time.process_time() - c0)
            ss_rate.append(ss["variants_per_s"])
            ss_err.append((max(e["max_error_over_spread"] for e in ss["errors"]),
                           max(e["max_error_over_nominal"] for e in ss["errors"])))
    finally:
        for cluster, client in clusters.values():
            client.close()
            cluster.close()
    med = statistics.median
    print(f"five-link K&C corner suite ({', '.join(SUITE)}; kinematic and compliant), {args.variants} variants "
          f"of the shipped tolerance study, medians of {args.rounds} interleaved rounds:")
    for w in clusters:
        print(f"  {w} worker{'s' if w > 1 else ''}: {med(per_cpu[w]):.3g} variants per worker CPU second "
              f"(thread time), {med(wall[w]):.3g} variants/s wall clock on this shared machine")
    print(f"  small-signal mode ({args.small_signal_variants} variants, compliance metrics, in this process): "
          f"{med(ss_rate):.4g} variants/s wall clock including the nominal sensitivities "
          f"({args.small_signal_variants / med(ss_cpu):.4g} variants per CPU second for the whole run, checks "
          f"included); on the {ss['checked']} checked variants the largest prediction error is "
          f"{med(e[0] for e in ss_err):.3g} x the metric's spread and {100 * med(e[1] for e in ss_err):.3g} % of its "
          "nominal value")


if __name__ == "__main__":
    main()
