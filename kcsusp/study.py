"""Design studies: DOE and Monte Carlo over hardpoints and rates, serial or on Dask.

Front door: :func:`run_study` (and ``kcsusp study STUDY.toml --out DIR``). A study file
(:mod:`kcsusp.study_spec`, docs/study.md) names the base model, the parameters that vary,
the sampler and what to record. Each variant is the K&C tests and metrics the file asks for
on the model built once per worker and varied in place (:mod:`kcsusp.study_model`). The
variants run on ``dask.distributed`` (a ``LocalCluster`` by default, any scheduler by
address) or in this process (``workers=0``). Results are one row per variant: the
parameters, every recorded metric, ``status`` (``ok`` / ``failed``) and ``reason``; they are
written to Parquet in chunks as they finish, so a stopped study resumes (``resume=True``)
with only the missing variants computed. A variant that fails (cannot be built, no
equilibrium, fold, lock-up) is a row with its reason.

Small-signal mode predicts the compliance metrics of every variant from the exact
sensitivities at the nominal design (:mod:`kcsusp.sensitivity`) and checks the prediction
against full solves on a sample. Columns carry their units in their names (mm, deg, N/mm,
N*mm/rad, the metric's own unit); ISO axes (x forward, y left, z up).
"""

from __future__ import annotations

import fnmatch
import json
import math
import os
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import InputError, KcsuspError

RESULTS = "results.parquet"
CHUNKS = "chunks"
#: errors a variant turns into a failed row (never a crash of the study)
_VARIANT_ERRORS = (KcsuspError, np.linalg.LinAlgError, ValueError, FloatingPointError, ZeroDivisionError)


def unit_suffix(unit: str) -> str:
    """A column-name suffix for an engineering unit: ``deg/kN`` -> ``deg_per_kN``."""
    u = unit.replace("(100 N*m)", "100Nm").replace("N*mm", "Nmm").replace("N*m", "Nm").replace("%", "pct")
    u = u.replace("/", "_per_").replace("-", "").replace(" ", "")
    return re.sub(r"[^A-Za-z0-9_]", "", u)


def parameter_column(p) -> str:
    """The results column of a study parameter: ``hardpoints.upper_front_inner.x_mm``."""
    return f"{p.name}_{unit_suffix(p.unit)}"


def metric_column(mode: str, name: str, unit: str) -> str:
    """The results column of a recorded metric: ``compliant.lateral_force_steer_deg_per_kN``."""
    suffix = unit_suffix(unit)
    return f"{mode}.{name}" + (f"_{suffix}" if suffix else "")


# ---------------------------------------------------------------------- one variant (runs on a worker)

@dataclass(frozen=True)
class _Job:
    """Everything a worker needs, picklable: the spec, the varied parameters, what to record."""

    token: str
    spec: object
    parameters: tuple  # of kcsusp.variants.Parameter (nominal values)
    modes: tuple
    tests: tuple
    metrics: tuple
    vehicle: dict = field(default_factory=dict)


_WORKER_MODELS: dict = {}


def _variant_model(job: _Job):
    """The worker's model of ``job`` (built on the first variant it evaluates, then reused)."""
    from .study_model import VariantModel

    vm = _WORKER_MODELS.get(job.token)
    if vm is None:
        vm = _WORKER_MODELS[job.token] = VariantModel(job.spec, modes=job.modes)
    return vm


def evaluate_variant(job: _Job, values) -> dict:
    """The recorded metrics of one variant (parameter ``values`` in their units):
    ``{"metrics": {(mode, name): (value, unit)}, "status", "reason", "failed_points"}``."""
    from . import rig

    vm = _variant_model(job)
    out = {"metrics": {}, "status": "ok", "reason": "", "failed_points": 0}
    reasons = []
    with vm.lock:
        try:
            models = vm.apply(job.parameters, values)
        except _VARIANT_ERRORS as exc:
            out.update(status="failed", reason=f"cannot build the variant: {_one_line(exc)}")
            return out
        corner_tests = tuple(t for t in job.tests if t != "compliance")
        for mode in job.modes:
            susp = models[mode]
            try:
                tests, metrics, _, notes = rig.run_suite(susp, tests=corner_tests, vehicle=job.vehicle)
            except _VARIANT_ERRORS as exc:
                reasons.append(f"{mode}: {_one_line(exc)}")
                continue
            for m in metrics:
                if not m.corner and any(fnmatch.fnmatchcase(m.name, p) for p in job.metrics):
                    out["metrics"][(mode, m.name)] = (float(m.value), m.unit)
            reasons += [n if n.startswith(f"{mode}:") else f"{mode}: {n}" for n in notes]
            for t in tests.values():
                out["failed_points"] += len(t.failed)
                if t.failed:
                    reasons.append(f"{t.name}: {len(t.failed)} point(s) without equilibrium ({t.failed[0]['message']})")
    out["reason"] = "; ".join(dict.fromkeys(reasons))
    return out


def _one_line(exc) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def evaluate_chunk(job: _Job, ids, values) -> list:
    """Evaluate the variants ``ids`` (rows of ``values``): one dict per variant with its
    metrics, status, reason, the worker that ran it and its CPU time [s] (thread time)."""
    worker = _worker_name()
    rows = []
    t0 = time.thread_time()
    _variant_model(job)  # built once per worker: its cost is the worker's set-up, not a variant's
    setup = time.thread_time() - t0
    for vid, x in zip(ids, values):
        t0 = time.thread_time()
        res = evaluate_variant(job, x)
        res.update(variant=int(vid), worker=worker, cpu_s=time.thread_time() - t0, setup_cpu_s=setup)
        setup = 0.0
        rows.append(res)
    return rows


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"local:{os.getpid()}"


# ---------------------------------------------------------------------- tables

class _Columns:
    """The column layout of a study's results, fixed by the nominal variant."""

    def __init__(self, study, params, nominal: dict):
        self.params = [parameter_column(p) for p in params]
        wanted = [(m, n) for m in study.modes for n in _ordered(nominal["metrics"], m)]
        self.metrics = [(m, n, nominal["metrics"][(m, n)][1]) for m, n in wanted]
        self.metric_names = [metric_column(m, n, u) for m, n, u in self.metrics]

    def frame(self, rows, values_by_id):
        import pandas as pd

        data = {"variant": np.array([r["variant"] for r in rows], np.int64)}
        X = np.array([values_by_id[r["variant"]] for r in rows], float).reshape(len(rows), len(self.params))
        for j, c in enumerate(self.params):
            data[c] = X[:, j]
        for (m, n, _), c in zip(self.metrics, self.metric_names):
            data[c] = np.array([r["metrics"].get((m, n), (math.nan,))[0] for r in rows], float)
        status, reason = [], []
        for r in rows:
            missing = [c for (m, n, _), c in zip(self.metrics, self.metric_names)
                       if not math.isfinite(r["metrics"].get((m, n), (math.nan,))[0])]
            st, why = r["status"], r["reason"]
            if st == "ok" and missing:
                st = "failed"
                why = why or f"no value for {', '.join(missing[:3])}"
            status.append(st)
            reason.append(why if st != "ok" else r["reason"])
        data["status"] = status
        data["reason"] = reason
        data["failed_points"] = np.array([r.get("failed_points", 0) for r in rows], np.int64)
        data["worker"] = [r.get("worker", "") for r in rows]
        data["cpu_s"] = np.array([r.get("cpu_s", math.nan) for r in rows], float)
        data["setup_cpu_s"] = np.array([r.get("setup_cpu_s", 0.0) for r in rows], float)
        return pd.DataFrame(data)


def _ordered(metrics: dict, mode: str) -> list:
    return [n for (m, n) in metrics if m == mode]


def _write_parquet_atomic(df, path: Path):
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    df.to_parquet(tmp, index=False)
    os.replace(tmp, path)


def read_chunks(out: Path):
    """Every finished chunk of a study folder as one DataFrame (None when there is none);
    a chunk that was being written when a study stopped (``*.tmp``) is not a chunk."""
    import pandas as pd

    files = sorted((out / CHUNKS).glob("part-*.parquet")) if (out / CHUNKS).is_dir() else []
    if not files:
        return None
    return pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)


# ---------------------------------------------------------------------- the front door

@dataclass
class StudyResult:
    """A finished study: the results table and what the run measured."""

    out: Path
    results: object  # DataFrame, one row per variant, sorted by variant
    computed: int  # variants computed by this run (a resumed run: only the missing)
    wall_s: float
    per_worker: list  # [{"worker", "variants", "cpu_s", "variants_per_cpu_s"}]
    summary: dict = field(default_factory=dict)
    #: {metric column: (nominal, d metric / d parameter)} of the small-signal view, when computed
    linear: dict | None = None

    @property
    def failed(self):
        """The result rows of the variants whose status is not ``ok``."""
        return self.results[self.results["status"] != "ok"]


def _nominal_warnings(study) -> list:
    """The warnings of the study's nominal model (``Suspension.warnings``: a spring seat off
    its body, ...), as ``kcsusp solve`` prints them for the model file."""
    from .model import suspension_from_urdf
    from .topologies import build_urdf

    return list(suspension_from_urdf(build_urdf(study.spec), mode="kinematic", source=study.spec.source).warnings)


def _job(study, params) -> _Job:
    token = f"{study.digest()}:{','.join(study.modes)}"
    return _Job(token, study.spec, tuple(params), study.modes, tuple(study.tests), tuple(study.metrics),
                dict(study.spec.extra.get("vehicle", {})))


def study_parameters(study) -> list:
    """The :class:`~kcsusp.variants.Parameter` of each study parameter (nominal values)."""
    from .study_model import VariantModel

    by_name = {p.name: p for p in VariantModel.model_parameters(study.spec)}
    return [by_name[sp.name] for sp in study.parameters]


def _client(scheduler, workers):
    """(client, cluster-or-None) on ``scheduler`` or a new LocalCluster of ``workers``."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError("distributed studies need dask.distributed: pip install 'kcsusp[study]' "
                         "(or run in this process with --workers 0)") from None
    import logging

    if scheduler:
        try:
            return Client(scheduler, timeout="20s"), None
        except (OSError, TimeoutError) as exc:
            raise InputError(f"cannot reach the Dask scheduler at {scheduler}: {_one_line(exc)}") from None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                           silence_logs=logging.ERROR)
    return Client(cluster), cluster


def _execute(job, ids, X, *, chunk, client, on_rows):
    """Evaluate the variants ``ids`` in chunks; ``on_rows(rows)`` as each chunk finishes."""
    groups = [ids[i:i + chunk] for i in range(0, len(ids), chunk)]
    if client is None:
        for g in groups:
            on_rows(evaluate_chunk(job, g, X[g]))
        return
    from distributed import KilledWorker, as_completed

    # the job travels with each chunk (a few kB): nothing is lost with a worker
    futures = [client.submit(evaluate_chunk, job, g, X[g], pure=False) for g in groups]
    for fut in as_completed(futures):
        try:
            rows = fut.result()
        except KilledWorker as exc:
            raise InputError(f"the Dask workers died again and again on a chunk ({_one_line(exc)}); the finished "
                             "chunks are on disk: run again with --resume") from None
        on_rows(rows)
        fut.release()


def run_study(study, out_dir, *, scheduler: str | None = None, workers: int = 2, resume: bool = False,
              small_signal: bool = False, client=None, on_chunk=None, report: bool = True) -> StudyResult:
    """Run a design study (a path to a study file, or a :class:`~kcsusp.study_spec.Study`)
    into the folder ``out_dir``.

    ``scheduler``: a Dask scheduler address (``tcp://host:8786``); otherwise a LocalCluster
    of ``workers`` processes (one thread each), or this process when ``workers = 0``;
    ``client``: an existing ``distributed.Client`` to use instead. ``resume``: continue the
    study in ``out_dir`` (same study file and model), computing only the variants it lacks.
    ``small_signal``: predict the compliance metrics from the exact sensitivities at nominal
    and check them on ``[small_signal].check`` full solves. ``on_chunk(n_done, n_total)`` is
    called after each chunk is on disk."""
    from .study_spec import Study, load_study

    study = study if isinstance(study, Study) else load_study(study)
    out = Path(out_dir)
    _prepare_folder(out, study, resume=resume)
    params = study_parameters(study)
    X = study.samples()
    nominal_x = np.array([p.value for p in params], float)
    job = _job(study, params)
    t0 = time.perf_counter()
    nominal = evaluate_variant(job, nominal_x)
    if nominal["status"] != "ok":
        raise InputError(f"the nominal design fails: {nominal['reason']}")
    model_warnings = _nominal_warnings(study)
    cols = _Columns(study, params, nominal)
    if not cols.metrics:
        raise InputError(f"[record].metrics {list(study.metrics)} match no metric of the recorded tests "
                         f"({', '.join(study.tests)})")
    _write_meta(out, study, params, cols, X)
    values_by_id = {i: X[i] for i in range(len(X))}
    own_client, cluster = None, None
    try:
        if small_signal:
            if client is None and (scheduler or workers):
                client, cluster = _client(scheduler, workers)
                own_client = client
            from .study_small_signal import run_small_signal

            res = run_small_signal(study, job, params, X, cols, nominal, out, client=client,
                                   execute=_execute, values_by_id=values_by_id)
            res.summary["model_warnings"] = model_warnings
            res.wall_s = time.perf_counter() - t0
            if report:
                from .study_report import write_report

                write_report(res, study, params, cols, nominal)
            return res
        existing = read_chunks(out)
        done = set() if existing is None else set(existing["variant"].tolist())
        missing = [i for i in range(len(X)) if i not in done]
        part = _next_part(out)
        counter = {"done": len(done), "part": part, "computed": 0}

        def on_rows(rows):
            df = cols.frame(rows, values_by_id)
            _write_parquet_atomic(df, out / CHUNKS / f"part-{counter['part']:06d}.parquet")
            counter["part"] += 1
            counter["done"] += len(rows)
            counter["computed"] += len(rows)
            if on_chunk is not None:
                on_chunk(counter["done"], len(X))

        t_run = time.perf_counter()
        if missing:
            if client is None and (scheduler or workers):
                client, cluster = _client(scheduler, workers)
                own_client = client
            _execute(job, np.array(missing, int), X, chunk=study.chunk, client=client, on_rows=on_rows)
        wall = time.perf_counter() - t_run
    finally:
        if own_client is not None:
            own_client.close()
        if cluster is not None:
            cluster.close()
    df = read_chunks(out)
    df = df.sort_values("variant", kind="stable").reset_index(drop=True)
    dup = df["variant"].duplicated()
    if dup.any():  # never expected: each variant is computed once and written once
        raise InputError(f"{out}: variants {df.loc[dup, 'variant'].tolist()[:5]} were written twice")
    if len(df) != len(X):
        raise InputError(f"{out}: {len(X) - len(df)} variants have no result")
    _write_parquet_atomic(df, out / RESULTS)
    res = StudyResult(out, df, counter["computed"], wall, _per_worker(df, computed_ids=set(missing)),
                      summary={"model_warnings": model_warnings})
    if report:
        from .study_report import write_report

        write_report(res, study, params, cols, nominal)
    return res


def _per_worker(df, *, computed_ids) -> list:
    """Variants and CPU seconds per worker of the variants this run computed."""
    sub = df[df["variant"].isin(computed_ids)] if computed_ids else df.iloc[:0]
    out = []
    for w, g in sub.groupby("worker", sort=True):
        cpu = float(g["cpu_s"].sum())
        out.append({"worker": w, "variants": int(len(g)), "cpu_s": cpu, "setup_cpu_s": float(g["setup_cpu_s"].sum()),
                    "variants_per_cpu_s": len(g) / cpu if cpu > 0 else math.nan})
    return out


def _next_part(out: Path) -> int:
    parts = [int(p.stem.split("-")[1]) for p in (out / CHUNKS).glob("part-*.parquet")]
    return max(parts, default=-1) + 1


def _prepare_folder(out: Path, study, *, resume: bool):
    meta = out / "study.json"
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise InputError(f"{out} is not a folder")
    if resume:
        if not meta.is_file():
            raise InputError(f"{out} holds no study to resume (no study.json); run without --resume")
        old = json.loads(meta.read_text())
        if old.get("digest") != study.digest():
            raise InputError(f"{out} holds another study ('{old.get('name')}', or the study or model file "
                             "changed since): resume needs the same study file and model")
    elif out.exists() and any(out.iterdir()):
        what = "a study" if meta.is_file() else "other files"
        raise InputError(f"{out} is not empty (it holds {what}): use --resume to continue a study, or a new folder")
    (out / CHUNKS).mkdir(parents=True, exist_ok=True)
    for stale in (out / CHUNKS).glob("*.tmp"):  # a chunk cut off while being written: computed again
        stale.unlink()


def _write_meta(out: Path, study, params, cols, X):
    import pandas as pd

    meta = {"name": study.name, "digest": study.digest(), "model": study.model, "sampler": study.sampler,
            "n_variants": int(len(X)), "seed": study.seed, "modes": list(study.modes), "tests": list(study.tests),
            "parameters": [{"name": sp.name, "unit": sp.unit, "column": parameter_column(p), "nominal": p.value,
                            "distribution": sp.distribution.kind, "low": sp.distribution.low,
                            "high": sp.distribution.high}
                           for sp, p in zip(study.parameters, params)],
            "metrics": [{"mode": m, "name": n, "unit": u, "column": c} for (m, n, u), c in
                        zip(cols.metrics, cols.metric_names)],
            "study_file": study.raw}
    (out / "study.json").write_text(json.dumps(meta, indent=1, default=str))
    design = pd.DataFrame(X, columns=cols.params)
    design.insert(0, "variant", np.arange(len(X), dtype=np.int64))
    _write_parquet_atomic(design, out / "variants.parquet")


#: the public API of this module (docs/python-api.md)
__all__ = [
    "run_study", "StudyResult"
]
