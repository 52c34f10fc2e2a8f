"""Small-signal design studies: compliance metrics of every variant predicted from the exact
sensitivities at the nominal design, and the prediction checked against full solves.

At the nominal design-load equilibrium of each recorded mode, :func:`kcsusp.sensitivity.sensitivity`
gives ``D = d metric / d parameter`` of the compliance metrics (lateral force steer, wheel
rate, ...) for every study parameter, from the KKT system (no re-solve per parameter). A
variant ``x`` is then predicted as ``m(x0) + D (x - x0)``: first order in the parameter
changes, exact in the derivatives. The check solves the first ``[small_signal].check``
variants in full and reports the prediction error per metric. Parameters and metrics in
their engineering units (mm, deg, N/mm, N*mm/rad; the metric's unit).
"""

from __future__ import annotations

import math
import time

import numpy as np

from .errors import InputError


def linear_model(job, params, cols, spec) -> dict:
    """``{metric column: (nominal value, derivative row [metric unit per parameter unit])}``
    for every recorded metric with an exact sensitivity (the compliance metrics and the bounce
    test's first-order metrics, at the reference state)."""
    from .sensitivity import sensitivity
    from .solve import solve
    from .study import _variant_model

    vm = _variant_model(job)
    out = {}
    with vm.lock:
        models = vm.apply(params, [p.value for p in params])
        for mode in job.modes:
            susp = models[mode]
            # the reference state (the rig holds the wheel centre at design height), where the
            # K&C suite takes its compliance and bounce metrics
            eq = solve(susp, wheel_travel=0.0)
            if not eq.converged:
                raise InputError(f"no nominal {mode} reference state: {eq.message}")
            # a kinematic model has rigid joints for bushings: their rates do not act (derivative 0)
            acting = [j for j, p in enumerate(params) if p.kind != "bushings" or susp.bushings]
            wanted = {n for (m, n, _) in cols.metrics if m == mode}
            for which in ("compliance", "bounce"):
                sens = sensitivity(eq, params=[params[j] for j in acting], outputs=[], metrics=which, spec=spec)
                index = {n: i for i, (n, _) in enumerate(sens.outputs)}
                if not wanted & set(index):
                    continue
                for (m, n, _), c in zip(cols.metrics, cols.metric_names):
                    if m == mode and n in index and c not in out:
                        row = np.zeros(len(params))
                        row[acting] = sens.derivatives[index[n]]
                        out[c] = (float(sens.values[index[n]]), row)
    return out


def run_small_signal(study, job, params, X, cols, nominal, out, *, client, execute, values_by_id):
    """Predict every variant, solve the check sample in full, write ``results.parquet`` (the
    predictions) and ``small_signal_check.csv`` / ``.parquet``; returns a StudyResult whose
    ``summary["small_signal"]`` holds the errors."""
    import pandas as pd

    from .study import RESULTS, StudyResult, _per_worker, _write_parquet_atomic

    t0 = time.perf_counter()
    c0 = time.process_time()
    lin = linear_model(job, params, cols, study.spec)
    missing = [c for c in cols.metric_names if c not in lin]
    if missing:
        raise InputError("small-signal mode predicts metrics with exact sensitivities only (the compliance "
                         "metrics and the bounce test's first-order metrics, not roll centre migration); "
                         f"[record] also asks for {', '.join(missing[:6])}"
                         + (" ..." if len(missing) > 6 else "") + ": narrow [record].metrics or tests")
    t_sens = time.perf_counter() - t0
    x0 = np.array([p.value for p in params], float)
    dX = X - x0
    t1 = time.perf_counter()
    data = {"variant": np.arange(len(X), dtype=np.int64)}
    for j, c in enumerate(cols.params):
        data[c] = X[:, j]
    for c in cols.metric_names:
        v0, d = lin[c]
        data[c] = v0 + dX @ d
    t_pred = time.perf_counter() - t1
    cpu = time.process_time() - c0
    df = pd.DataFrame(data)
    df["status"] = "ok"
    df["reason"] = "small-signal prediction"
    df["failed_points"] = np.zeros(len(X), np.int64)
    df["worker"] = "small-signal"
    df["cpu_s"] = cpu / max(len(X), 1)
    df["setup_cpu_s"] = 0.0
    _write_parquet_atomic(df, out / RESULTS)

    n_check = min(study.small_signal_check, len(X))
    rows = []
    if n_check:
        execute(job, np.arange(n_check), X, chunk=study.chunk, client=client, on_rows=rows.extend)
    full = cols.frame(sorted(rows, key=lambda r: r["variant"]), values_by_id) if rows else None
    errors = []
    if full is not None:
        check = pd.DataFrame({"variant": full["variant"]})
        ok = (full["status"] == "ok").to_numpy()
        for c in cols.metric_names:
            pred = df[c].to_numpy()[:n_check]
            solved = full[c].to_numpy()
            check[f"{c}.predicted"], check[f"{c}.solved"] = pred, solved
            err = np.abs(pred - solved)[ok]
            spread = float(np.std(solved[ok])) if ok.sum() > 1 else math.nan
            errors.append({"metric": c, "max_abs_error": float(err.max()) if err.size else math.nan,
                           "rms_error": float(np.sqrt(np.mean(err ** 2))) if err.size else math.nan,
                           "nominal": lin[c][0], "spread_std": spread,
                           "max_error_over_nominal": float(err.max()) / abs(lin[c][0])
                           if err.size and lin[c][0] != 0 else math.nan,
                           "max_error_over_spread": float(err.max()) / spread if err.size and spread > 0
                           else math.nan})
        check.to_csv(out / "small_signal_check.csv", index=False)
        _write_parquet_atomic(check, out / "small_signal_check.parquet")
    res = StudyResult(out, df, len(X), 0.0, _per_worker(full, computed_ids=set(range(n_check)))
                      if full is not None else [])
    res.linear = lin
    res.summary["small_signal"] = {"sensitivity_s": t_sens, "predict_s": t_pred, "cpu_s": cpu,
                                   "variants_per_s": len(X) / max(t_sens + t_pred, 1e-12),
                                   "checked": n_check,
                                   "failed_checks": int((full["status"] != "ok").sum()) if full is not None else 0,
                                   "errors": errors}
    return res
