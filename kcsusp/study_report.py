"""The summary of a design study: metric histograms, scatter plots against the most
influential parameters, variance contributions and the variants outside the target bands,
written as ``summary.html`` (self-contained, plots embedded), ``summary.json``,
``sobol.csv`` and ``violations.csv``.

Variance contributions of each parameter to each metric, two ways, side by side:

- **from the samples**: the first-order Sobol index ``S_j = Var(E[Y | X_j]) / Var(Y)``
  estimated from the study's own variants by binning ``X_j`` (its full-factorial levels,
  or ``sqrt(n)`` equal-count bins), with the bias of the binned estimate removed
  (``(bins - 1) / n`` times the pooled within-bin variance) and clipped at 0. Needs no special
  design (Monte Carlo, Latin hypercube, Sobol or a grid); its noise falls as ``1/sqrt(n)``.
- **linear, from the exact sensitivities** at the nominal design:
  ``S_j = D_j^2 Var(X_j) / sum_k D_k^2 Var(X_k)`` (``D`` from :mod:`kcsusp.sensitivity`),
  for the metrics that have exact sensitivities (the compliance metrics). Where the two
  agree, the small-signal view holds; where the sample indices sum well below 1 or differ,
  the metric is nonlinear in the parameters or they interact.
"""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path

import numpy as np


def first_order_indices(X: np.ndarray, y: np.ndarray, *, levels=None) -> np.ndarray:
    """First-order Sobol indices [-] of ``y`` for each column of ``X`` from given data
    (the binned correlation ratio, bias-corrected, clipped to [0, 1]); NaN when ``y`` does
    not vary. ``levels[j]``: the number of distinct values of a gridded column (its bins)."""
    ok = np.isfinite(y)
    X, y = X[ok], y[ok]
    n = len(y)
    out = np.full(X.shape[1], math.nan)
    var = float(np.var(y))
    if n < 4 or not var > 0:
        return out
    for j in range(X.shape[1]):
        x = X[:, j]
        distinct = np.unique(x)
        if levels is not None and levels[j] or len(distinct) <= max(2, int(math.sqrt(n))):
            labels = np.searchsorted(distinct, x)
            nb = len(distinct)
        else:
            nb = max(2, int(math.sqrt(n)))
            order = np.argsort(x, kind="stable")
            labels = np.empty(n, int)
            labels[order] = np.arange(n) * nb // n
        counts = np.bincount(labels, minlength=nb).astype(float)
        sums = np.bincount(labels, weights=y, minlength=nb)
        used = counts > 0
        means = sums[used] / counts[used]
        between = float(np.sum(counts[used] * (means - y.mean()) ** 2) / n)
        within = float(np.sum((y - (sums / np.maximum(counts, 1))[labels]) ** 2) / max(n - used.sum(), 1))
        out[j] = min(1.0, max(0.0, (between - (used.sum() - 1) / n * within) / var))
    return out


def linear_indices(D: np.ndarray, variances: np.ndarray) -> np.ndarray:
    """``D_j^2 Var_j / sum_k D_k^2 Var_k`` [-] (NaN when the linear variance is 0)."""
    c = D ** 2 * variances
    s = float(np.sum(c))
    return c / s if s > 0 else np.full_like(c, math.nan)


def violations(df, targets, metric_columns) -> object:
    """Rows outside any target band (or without a value for it): variant, metric column,
    value, band."""
    import pandas as pd

    rows = []
    for t in targets:
        col = next((c for c in metric_columns if c == t.column or c.startswith(t.column + "_")), None)
        if col is None:
            continue
        v = df[col].to_numpy()
        bad = ~((v >= t.low) & (v <= t.high))
        for vid, val in zip(df["variant"].to_numpy()[bad], v[bad]):
            rows.append({"variant": int(vid), "metric": col, "value": float(val), "low": t.low, "high": t.high})
    return pd.DataFrame(rows, columns=["variant", "metric", "value", "low", "high"])


def write_report(res, study, params, cols, nominal, *, top: int = 3):
    """Write the summary files of a finished study into ``res.out``; returns the summary dict."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    out = Path(res.out)
    df = res.results
    ok = df[df["status"] == "ok"]
    X = ok[cols.params].to_numpy(float)
    levels = [len(sp.distribution.levels) if sp.distribution.kind == "discrete" or study.sampler == "full_factorial"
              else 0 for sp in study.parameters]
    variances = np.var(X, axis=0) if len(X) else np.zeros(len(cols.params))
    from .study import _VARIANT_ERRORS, _job

    lin, lin_note = getattr(res, "linear", None), ""
    if lin is None:
        try:
            from .study_small_signal import linear_model

            lin = linear_model(_job(study, params), params, cols, study.spec)
        except _VARIANT_ERRORS as exc:  # the summary is written without the linear view, saying why
            lin, lin_note = {}, f"linear estimate not available: {' '.join(str(exc).split())}"
    sobol_rows, figures = [], []
    plots = out / "plots"
    plots.mkdir(exist_ok=True)
    for c in cols.metric_names:
        y = ok[c].to_numpy(float)
        S = first_order_indices(X, y, levels=levels)
        SL = linear_indices(lin[c][1], variances) if c in lin else np.full(len(cols.params), math.nan)
        for j, pc in enumerate(cols.params):
            sobol_rows.append({"metric": c, "parameter": pc, "sobol_first_order": S[j], "linear_estimate": SL[j]})
        rank = np.argsort(-np.nan_to_num(S, nan=-1.0), kind="stable")[:top]
        fig, axes = plt.subplots(1, 1 + len(rank), figsize=(3.2 * (1 + len(rank)), 2.8))
        axes = np.atleast_1d(axes)
        axes[0].hist(y[np.isfinite(y)], bins=max(5, int(math.sqrt(max(len(y), 1)))), color="#4a7bb7")
        axes[0].axvline(nominal["metrics"][next((m, n) for (m, n, _), cc in zip(cols.metrics, cols.metric_names)
                                                if cc == c)][0], color="k", lw=1, ls="--", label="nominal")
        axes[0].set_xlabel(c, fontsize=7)
        axes[0].set_ylabel("variants")
        lim = axes[0].get_xlim()
        for t in study.targets:  # the band's edges, where they fall near the data
            if c == t.column or c.startswith(t.column + "_"):
                for b in (t.low, t.high):
                    axes[0].axvline(b, color="#c0392b", lw=1)
                axes[0].set_xlim(min(lim[0], t.low) if t.low > lim[0] - (lim[1] - lim[0]) else lim[0],
                                 max(lim[1], t.high) if t.high < lim[1] + (lim[1] - lim[0]) else lim[1])
        for ax, j in zip(axes[1:], rank):
            ax.scatter(X[:, j], y, s=6, alpha=0.6, color="#2c3e50")
            ax.set_xlabel(cols.params[j], fontsize=7)
            ax.set_title(f"S = {S[j]:.2f}" + (f", linear {SL[j]:.2f}" if math.isfinite(SL[j]) else ""), fontsize=8)
        fig.tight_layout()
        path = plots / f"{_safe(c)}.png"
        fig.savefig(path, dpi=80)
        plt.close(fig)
        figures.append((c, path))
    sobol = pd.DataFrame(sobol_rows)
    sobol.to_csv(out / "sobol.csv", index=False)
    viol = violations(df, study.targets, cols.metric_names)
    viol.to_csv(out / "violations.csv", index=False)
    failed = df[df["status"] != "ok"][["variant", "status", "reason"]]
    summary = {"name": study.name, "variants": int(len(df)), "ok": int(len(ok)), "failed": int(len(failed)),
               "computed_this_run": int(res.computed), "wall_s": res.wall_s, "per_worker": res.per_worker,
               "violating_variants": int(viol["variant"].nunique()) if len(viol) else 0,
               "linear_estimate_note": lin_note, **res.summary}
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=_json_default))
    (out / "summary.html").write_text(_html(study, df, ok, cols, sobol, viol, failed, figures, summary))
    res.summary.update(summary)
    return summary


def _json_default(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    return str(x)


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "._-" else "_" for ch in name)


def _img(path: Path) -> str:
    return f'<img src="data:image/png;base64,{base64.b64encode(path.read_bytes()).decode()}">'


def _table(df, limit=50) -> str:
    if df is None or not len(df):
        return "<p>none</p>"
    more = f"<p>... {len(df) - limit} more (see the CSV)</p>" if len(df) > limit else ""
    return df.head(limit).to_html(index=False, float_format=lambda v: f"{v:.6g}", border=0) + more


def _html(study, df, ok, cols, sobol, viol, failed, figures, summary) -> str:
    import pandas as pd

    e = html.escape
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{e(study.name)}</title>",
             "<style>body{font-family:sans-serif;margin:1.5em;max-width:1200px}table{border-collapse:collapse;"
             "font-size:12px}td,th{padding:2px 8px;border-bottom:1px solid #ddd}img{max-width:100%}</style>",
             f"</head><body><h1>Design study: {e(study.name)}</h1>",
             f"<p>Model {e(str(study.model))}; sampler {e(study.sampler)} (seed {study.seed}); "
             f"{summary['variants']} variants: {summary['ok']} ok, {summary['failed']} failed; "
             f"modes {e(', '.join(study.modes))}; tests {e(', '.join(study.tests))}.</p>"]
    if summary.get("model_warnings"):
        parts.append("<p><b>Model warnings</b> (the nominal model):</p><ul>"
                     + "".join(f"<li>{e(w)}</li>" for w in summary["model_warnings"]) + "</ul>")
    if summary.get("per_worker"):
        pw = pd.DataFrame(summary["per_worker"])
        parts += ["<h2>Throughput</h2>", f"<p>{summary['computed_this_run']} variants computed in this run, "
                  f"{summary['wall_s']:.3g} s wall time; CPU time per worker (thread time of each variant):</p>",
                  _table(pw)]
    if "small_signal" in summary:
        ss = summary["small_signal"]
        parts += ["<h2>Small-signal prediction</h2>",
                  f"<p>Metrics predicted from the exact sensitivities at nominal ({ss['sensitivity_s']:.3g} s) for "
                  f"every variant ({ss['predict_s']:.3g} s); checked against {ss['checked']} full solves:</p>",
                  _table(pd.DataFrame(ss["errors"]))]
    parts += ["<h2>Variance contributions</h2>",
              "<p>First-order Sobol indices from the samples beside the linear estimate from the exact "
              "sensitivities at nominal (compliance and bounce metrics). Where they agree the small-signal view holds."
              + (f" {e(summary['linear_estimate_note'])}" if summary.get("linear_estimate_note") else "") + "</p>"]
    if len(sobol):
        top = sobol.sort_values(["metric", "sobol_first_order"], ascending=[True, False]).groupby("metric").head(5)
        parts.append(_table(top, limit=500))
    parts += ["<h2>Target bands</h2>"]
    if study.targets:
        parts.append("<p>" + "; ".join(f"{e(t.column)} in [{t.low:g}, {t.high:g}]" for t in study.targets) + "</p>")
        parts.append(f"<p>{summary['violating_variants']} variants violate a band.</p>" + _table(viol))
    else:
        parts.append("<p>no target bands in the study file</p>")
    parts += ["<h2>Failed variants</h2>", _table(failed)]
    parts += ["<h2>Metrics</h2><p>Histogram (dashed: nominal; red: target band) and the variants against the "
              "parameters with the largest first-order index.</p>"]
    for c, path in figures:
        parts += [f"<h3>{e(c)}</h3>", _img(path)]
    parts.append("</body></html>")
    return "\n".join(parts)
