"""The workbench's long runs as plain functions: the K&C suite of the open models, the
sensitivity table at an equilibrium, the rate optimisation. Each takes a :class:`Job` that
counts progress and can be asked to stop; the page runs them in a worker thread and reads
the job's counters, so the page never waits on them.

Frames, units and sign conventions are those of the functions they call
(:mod:`kcsusp.kc`, :mod:`kcsusp.sensitivity`, :mod:`kcsusp.optimize`).
"""

from __future__ import annotations

import tempfile
import threading
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path


class Stopped(Exception):
    """A run stopped on request."""


@dataclass
class Job:
    """Progress of one run: ``done`` of ``total`` steps, a line of status, ``history`` of
    an optimisation's evaluations (appended live), ``stop()`` to end it at its next step."""

    total: int = 0
    done: int = 0
    status: str = ""
    history: list = field(default_factory=list)
    started: float = field(default_factory=time.perf_counter)
    _stop: threading.Event = field(default_factory=threading.Event)

    def update(self, n: int = 1):  # the progress protocol of kcsusp.rig sweeps (tqdm's update)
        self.done += n
        if self._stop.is_set():
            raise Stopped("stopped")

    def stop(self):
        self._stop.set()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    @property
    def fraction(self) -> float:
        return min(1.0, self.done / self.total) if self.total else 0.0


def run_kc(sessions, tests, job: Job) -> list:
    """The K&C suite (``tests``, both modes) of each open model, as written by its tables;
    returns one :class:`~kcsusp.rig.KCResult` per session."""
    from .. import kc, rig

    tests = tuple(tests)
    results = []
    with tempfile.TemporaryDirectory(prefix="kcsusp-app-") as tmp:
        paths = []
        for i, s in enumerate(sessions):
            p = Path(tmp) / f"model_{i}.toml"
            p.write_text(s.text())
            paths.append(p)
        total = 0
        axle_tests = any(t in rig.AXLE_TESTS for t in tests)
        for s, p in zip(sessions, paths):
            vehicle = kc._vehicle(p)
            for mode in kc.MODES:
                corner = s.suspension(mode)
                # the count needs only whether there is an axle and a rack: the corner stands
                # in for the axle (as kcsusp kc counts), which is not built twice
                total += rig.points_in(tests, corner, corner if axle_tests else None, vehicle=vehicle)
        job.total = total
        for s, p in zip(sessions, paths):
            job.status = f"K&C of {s.name}"
            results.append(kc.run_model(p, tests=tests, progress=job))
    return results


def run_sensitivity(session, *, kinds, outputs, metrics: bool, job: Job):
    """The sensitivity table at the equilibrium under the session's inputs."""
    from ..errors import InputError
    from ..sensitivity import sensitivity

    job.status = "solving the equilibrium"
    eq = session.solve()
    if not eq.converged:
        raise InputError(f"no equilibrium under these inputs ({eq.status}): {eq.message}")
    job.status = "derivatives"
    return sensitivity(eq, params=tuple(kinds), outputs=outputs or None, spec=session.spec, metrics=metrics)


def parse_targets(text: str, source: str = "targets form"):
    """A targets problem from the TOML text of a targets file (docs/sensitivity.md)."""
    from ..errors import ModelFileError
    from ..targets import targets_from_dict

    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ModelFileError(f"not valid TOML: {exc}", source=source) from None
    return targets_from_dict(raw, source=source)


def run_optimisation(session, problem, *, method: str, max_iterations: int, job: Job):
    """Optimise the session's rates to the targets; every accepted or rejected evaluation
    goes to ``job.history`` as it happens; ``job.stop()`` ends the run (raises Stopped)."""
    from ..optimize import optimise

    modes = sorted({t.mode for t in problem.targets} | {"compliant"})
    susp = session.susp_by_mode(modes)
    job.status = "optimising"

    def on_evaluation(entry):
        job.history.append(dict(entry))
        job.done += 1
        if job.stopping:
            raise Stopped(f"stopped after {job.done} evaluations")

    return optimise(susp, problem, method=method, max_iterations=int(max_iterations), on_evaluation=on_evaluation)


def evaluate_targets(session, problem) -> list:
    """Each target's current value on the session's model: dicts output, unit, goal, value,
    miss, met (targets on compliance metrics read them at the target's load)."""
    from ..optimize import _inputs
    from ..rig import compliance_metrics_at
    from ..sensitivity import evaluate_outputs, output_catalogue
    from ..solve import solve

    rows = []
    for t in problem.targets:
        susp = session.suspension(t.mode)
        load, rack, travel = _inputs(t.load)
        eq = solve(susp, load=load, rack_travel=rack, wheel_travel=travel)
        unit, value = "", float("nan")
        if eq.converged:
            names = dict(output_catalogue(susp))
            if t.output in names:
                unit, value = names[t.output], float(evaluate_outputs(eq, [t.output])[0])
            else:
                ms = {m.name: m for m in compliance_metrics_at(eq, mode=t.mode)[0]}
                if t.output in ms:
                    unit, value = ms[t.output].unit, ms[t.output].value
        miss = t.distance(value) if value == value else float("nan")
        rows.append({"output": t.output, "unit": unit, "goal": t.goal, "value": value, "miss": miss,
                     "met": bool(abs(miss) <= t.met_tolerance) if miss == miss else False,
                     "load": ", ".join(f"{k}={v:g}" for k, v in t.load.items() if k != "load_point"),
                     "status": "" if eq.converged else f"{eq.status}: {eq.message}"})
    return rows
