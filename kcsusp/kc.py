"""The K&C report: the standard tests and metrics of one or more models, written as tidy
tables (CSV and Parquet), a metrics summary (CSV and JSON), the standard plot set (PNG)
and one self-contained HTML report.

Global ISO 8855 frame (x forward, y left, z up); every column and metric carries its unit
in its name, every metric its sign convention in words (CONVENTIONS.md). No physics here:
the tests and metrics come from :mod:`kcsusp.rig`. With two or more models the plots
overlay them and the metrics table gains a delta column against the first (the baseline).
A point that does not converge stays in its table, marked, with the solver's reason, and
the report lists it.
"""

from __future__ import annotations

import base64
import html
import json
import math
import time
from pathlib import Path

from . import rig
from .errors import InputError, KcsuspError
from .model import load_model

MODES = ("kinematic", "compliant")


def default_model_path() -> Path:
    """The shipped sample model ``five_link.toml`` (:func:`kcsusp.shipped.model_path`): in
    ``kcsusp/models`` of an installed package or ``models/`` of a source checkout. Raises
    :class:`~kcsusp.errors.InputError` naming both places when neither has it."""
    from .shipped import model_path

    return model_path()


def _vehicle(path: Path) -> dict:
    if path.suffix.lower() != ".toml":
        return {}
    from .spec import load_spec

    return load_spec(path).extra.get("vehicle", {})


def compliance_load(load):
    """The compliance metrics' load: None (the reference state), a
    :class:`~kcsusp.loads.WheelLoad`, a dict of ``WheelLoad.from_engineering`` keys [N,
    N*m], or text ``"fz=3500,fy=0"``."""
    from .loads import WheelLoad

    if load is None or isinstance(load, WheelLoad):
        return load
    if isinstance(load, str):
        parts = {}
        for item in filter(None, (x.strip() for x in load.split(","))):
            key, eq, value = item.partition("=")
            try:
                parts[key.strip().lower()] = float(value)
            except ValueError:
                raise InputError(f"--load: '{item}' is not KEY=NUMBER (keys fx, fy, fz [N] at the contact point, "
                                 "mx, my, mz [N*m], traction [N] at the wheel centre)") from None
        load = parts
    keys = ("fx", "fy", "fz", "mx", "my", "mz", "traction")
    bad = [k for k in load if k not in keys]
    if bad:
        raise InputError(f"--load: unknown key(s) {', '.join(bad)} (known: {', '.join(keys)})")
    return WheelLoad.from_engineering(**{k: float(v) for k, v in load.items()})


def run_model(path, *, tests=rig.ALL_TESTS, quiet: bool = True, progress=None, ranges=None,
              load=None) -> rig.KCResult:
    """Every requested test and metric of one model file in both modes. ``ranges``: a
    :class:`~kcsusp.rig.Ranges` (default scaled to the model); ``load``: the compliance
    metrics at this load instead of the reference state (:func:`compliance_load`)."""
    path = Path(path)
    tests = tuple(tests)
    vehicle = _vehicle(path)
    load = compliance_load(load)
    result = None
    for mode in MODES:
        corner = load_model(path, mode=mode)
        axle = None
        if any(t in rig.AXLE_TESTS for t in tests):
            if path.suffix.lower() == ".toml":
                from .axle import load_axle

                axle = load_axle(path, mode=mode)
            elif mode == MODES[0]:
                # noted once; the axle is built from a hardpoint file only
                pass
        if result is None:
            result = rig.KCResult(corner.name, "")
            parts = []
            if axle is None and any(t in rig.AXLE_TESTS for t in tests):
                result.notes.append("axle tests skipped: the axle is built from a hardpoint (.toml) file")
        parts.append(corner.describe())
        if mode == MODES[0]:
            parts.append("test ranges: " + (ranges or rig.DEFAULT_RANGES).describe(corner))
        t, m, c, notes = rig.run_suite(corner, axle=axle, tests=tests, vehicle=vehicle, progress=progress,
                                       ranges=ranges, load=load)
        result.tests.update(t)
        result.metrics += m
        result.compliance.update({f"{k}_{mode}": v for k, v in c.items()})
        result.notes += notes
    result.description = "; ".join(parts)
    return result


def run_kc(model_paths, out_dir, *, tests=rig.ALL_TESTS, quiet: bool = False, plots: bool = True,
           force: bool = False, travel=None, lateral=None, braking=None, load=None) -> list:
    """Run the K&C suite on each model file and write the report into the folder ``out_dir``.

    The report is written into a temporary folder beside ``out_dir`` and moved into place
    when complete, with a ``manifest.json`` (:mod:`kcsusp.outdir`). ``out_dir`` may be new or
    empty; one that holds an earlier report is replaced only with ``force``; one that
    holds anything else, or symlinks, is refused (:class:`~kcsusp.errors.InputError`).

    ``travel`` [mm] (bounce travel each way), ``lateral`` [N] (largest lateral force each
    way), ``braking`` [N] (largest braking force): test ranges, default scaled to each
    model (:class:`~kcsusp.rig.Ranges`). ``load``: take the compliance metrics at the free
    equilibrium under this total load (``{"fz": 3500}``, or ``"fz=3500"``) instead of the
    reference state; each metric's note says which.

    Returns the :class:`~kcsusp.rig.KCResult` of each model (``.tests[name].to_dataframe()``,
    ``.metrics_dataframe()``, ``.plot(test, column)``)."""
    from .outdir import ReportFolder

    ranges = rig.Ranges(travel_mm=travel, lateral_N=lateral, braking_N=braking)
    load = compliance_load(load)

    if isinstance(model_paths, (str, Path)):
        model_paths = [model_paths]
    paths = [Path(p) for p in model_paths]
    folder = ReportFolder(out_dir, force=force)
    folder.check()  # before the suite: a refused folder should not cost a run
    bar = None
    if not quiet:
        from tqdm import tqdm

        total = 0
        for p in paths:
            c = load_model(p, mode="kinematic")
            total += 2 * rig.points_in(tests, c, c if p.suffix.lower() == ".toml" else None, vehicle=_vehicle(p),
                                       ranges=ranges)
        bar = tqdm(total=total, desc="kcsusp kc", unit="pt", leave=False, delay=1.0)  # runs > 1 s only
    t0 = time.perf_counter()
    results = []
    try:
        for p in paths:
            results.append(run_model(p, tests=tests, progress=bar, ranges=ranges, load=load))
    finally:
        if bar is not None:
            bar.close()
    t_suite = time.perf_counter() - t0
    stage = folder.stage()
    try:
        write_report(results, paths, stage, plots=plots, suite_seconds=t_suite)
        n_failed = sum(len(r.failed_points()) for r in results)
        folder.commit(models=paths, status="complete" if not n_failed else f"complete, {n_failed} points "
                      "without equilibrium (listed in summary.txt)",
                      extra={"model_names": [r.model for r in results], "tests": list(tests)})
    finally:
        folder.discard()
    return results


# ---------------------------------------------------------------------- writing

def _tables(results, out: Path) -> list:
    import pandas as pd

    tdir = out / "tables"
    tdir.mkdir(exist_ok=True)
    names = sorted({n for r in results for n in r.tests})
    written = []
    for name in names:
        frames = []
        for r in results:
            if name in r.tests:
                df = r.tests[name].to_dataframe()
                df.insert(0, "model", r.model)
                frames.append(df)
        df = pd.concat(frames, ignore_index=True)
        df.to_csv(tdir / f"{name}.csv", index=False)
        df.to_parquet(tdir / f"{name}.parquet", index=False)
        written.append(name)
    return written


def _metrics_table(results):
    """Rows keyed (name, unit, mode, corner): one value column per model, a delta column."""
    keys = []
    values = {}
    conv = {}
    for r in results:
        for m in r.metrics:
            key = (m.name, m.unit, m.mode, m.corner)
            if key not in values:
                keys.append(key)
                values[key] = {}
                conv[key] = (m.convention, m.test, m.note)
            values[key][r.model] = m.value
    return keys, values, conv


def _write_metrics(results, out: Path):
    import pandas as pd

    keys, values, conv = _metrics_table(results)
    models = [r.model for r in results]
    rows = []
    for key in keys:
        name, unit, mode, corner = key
        row = {"metric": name, "unit": unit, "mode": mode, "corner": corner}
        for mname in models:
            row[f"value:{mname}"] = values[key].get(mname, math.nan)
        if len(models) > 1:
            base = values[key].get(models[0], math.nan)
            for mname in models[1:]:
                row[f"delta:{mname}"] = values[key].get(mname, math.nan) - base
        row["convention"], row["test"], row["note"] = conv[key]
        rows.append(row)
    df = pd.DataFrame(rows)
    df.to_csv(out / "metrics.csv", index=False)
    doc = {"models": models, "baseline": models[0],
           "metrics": [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()}
                       for row in rows]}
    (out / "metrics.json").write_text(json.dumps(doc, indent=1))
    return df


def _write_compliance(results, out: Path):
    from .outdir import safe_slug, unique_slugs

    for r, slug in zip(results, unique_slugs(r.model for r in results)):
        for key, C in r.compliance.items():
            n = C.shape[0]
            labels = ["x_m", "y_m", "z_m", "rx_rad", "ry_rad", "rz_rad"] * (n // 6)
            if n == 12:
                labels = [f"{s}.{l}" for s in ("left", "right") for l in labels[:6]]
            head = "row," + ",".join(f"per_{l.replace('_m', '_N').replace('_rad', '_Nm')}" for l in labels)
            lines = [head] + [labels[i] + "," + ",".join(repr(float(x)) for x in C[i]) for i in range(n)]
            (out / f"compliance_{slug}_{safe_slug(key)}.csv").write_text("\n".join(lines) + "\n")


def write_report(results, paths, out: Path, *, plots=True, suite_seconds=float("nan")):
    tables = _tables(results, out)
    mdf = _write_metrics(results, out)
    _write_compliance(results, out)
    figs = []
    t_plot = float("nan")
    if plots:
        from .plots import standard_plots

        t = time.perf_counter()
        figs = standard_plots(results, out)
        t_plot = time.perf_counter() - t
    view = out / "view.html"
    if len(results) >= 1:
        try:
            from .viz import export_html

            v = export_html(load_model(paths[0], mode="compliant"), view, test="bounce")
            results[0].notes.append(f"3D view: view.html (compliant bounce, {v.frames} frames; opens in a "
                                    "browser without a server)")
        except ImportError as exc:
            results[0].notes.append(f"3D view not written: {exc}")
        except (KcsuspError, OSError, RuntimeError) as exc:
            results[0].notes.append(f"3D view not written: {exc}")
    (out / "summary.txt").write_text(summary_text(results, mdf, tables, suite_seconds, t_plot))
    (out / "report.html").write_text(report_html(results, mdf, figs, view if view.exists() else None))


def summary_text(results, mdf, tables, suite_seconds, plot_seconds) -> str:
    lines = ["kcsusp K&C report", "=================", "",
             "Frame: ISO 8855 (x forward, y left, z up); units in every column name; signs in the "
             "convention column of metrics.csv (CONVENTIONS.md).", ""]
    for r in results:
        lines.append(f"model: {r.description}")
    lines += ["", f"suite time: {suite_seconds:.2f} s for {len(results)} model(s), both modes"
              + (f"; plots {plot_seconds:.2f} s" if math.isfinite(plot_seconds) else ""), ""]
    lines.append("tables/: " + ", ".join(tables))
    lines.append("")
    models = [r.model for r in results]
    width = max(len(str(x)) for x in mdf["metric"]) if len(mdf) else 10
    lines.append(f"{'metric':{width}s} {'mode':10s} {'corner':6s} " + " ".join(f"{m[:18]:>18s}" for m in models)
                 + ("  " + " ".join(f"{'delta ' + m[:12]:>18s}" for m in models[1:]) if len(models) > 1 else "")
                 + "  unit")
    for _, row in mdf.iterrows():
        vals = " ".join(f"{row[f'value:{m}']:18.4f}" for m in models)
        deltas = ("  " + " ".join(f"{row[f'delta:{m}']:18.4f}" for m in models[1:])) if len(models) > 1 else ""
        lines.append(f"{row['metric']:{width}s} {row['mode']:10s} {row['corner']:6s} {vals}{deltas}  {row['unit']}")
    lines.append("")
    failed = [(r.model, name, row) for r in results for name, row in r.failed_points()]
    lines.append(f"failed points: {len(failed)}")
    for model, name, row in failed:
        x = {k: v for k, v in row.items() if k.endswith(("_mm", "_N", "_Nm", "_deg")) and isinstance(v, float)}
        lines.append(f"  {model} {name} {x}: {row['status']}: {row['message']}")
    warned = {}
    for r in results:
        for name, test in r.tests.items():
            for row in test.rows:
                for w in filter(None, str(row.get("warnings") or "").split("; ")):
                    warned.setdefault((r.model, name, w.split(" is rotated")[0]), []).append(w)
    lines.append(f"points with warnings: {sum(len(v) for v in warned.values())}")
    for (model, name, what), ws in warned.items():
        lines.append(f"  {model} {name}: {len(ws)} point(s): {ws[0]}")
    for r in results:
        for note in r.notes:
            lines.append(f"note ({r.model}): {note}")
    return "\n".join(lines) + "\n"


def _img(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(path.name)}" src="data:image/png;base64,{data}" style="max-width:100%">'


def report_html(results, mdf, figs, view) -> str:
    models = [r.model for r in results]
    esc = html.escape
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>kcsusp K&amp;C report</title>",
             "<style>body{font-family:sans-serif;margin:2em;max-width:1200px}table{border-collapse:collapse;"
             "font-size:12px}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
             "td.l,th.l{text-align:left}h2{margin-top:1.5em}.fail{color:#b00}</style></head><body>",
             "<h1>kcsusp K&amp;C report</h1>",
             "<p>Frame: ISO 8855 (x forward, y left, z up). Units are in every column name; the sign "
             "convention of each metric is stated beside it (CONVENTIONS.md).</p>", "<h2>Models</h2><ul>"]
    for r in results:
        parts.append(f"<li>{esc(r.description)}</li>")
    parts.append("</ul>")
    if view is not None:
        parts.append(f"<p>3D view of the bounce test (Meshcat, opens without a server): "
                     f"<a href='{esc(view.name)}'>{esc(view.name)}</a></p>")
    parts.append("<h2>Metrics</h2><table><tr><th class='l'>metric</th><th class='l'>mode</th><th class='l'>corner</th>")
    parts += [f"<th>{esc(m)}</th>" for m in models]
    parts += [f"<th>delta {esc(m)}</th>" for m in models[1:]]
    parts.append("<th class='l'>unit</th><th class='l'>sign convention</th></tr>")
    for _, row in mdf.iterrows():
        cells = "".join(f"<td>{row[f'value:{m}']:.4g}</td>" for m in models)
        cells += "".join(f"<td>{row[f'delta:{m}']:+.4g}</td>" for m in models[1:])
        parts.append(f"<tr><td class='l'>{esc(row['metric'])}</td><td class='l'>{esc(row['mode'])}</td>"
                     f"<td class='l'>{esc(row['corner'])}</td>{cells}<td class='l'>{esc(row['unit'])}</td>"
                     f"<td class='l'>{esc(row['convention'])}</td></tr>")
    parts.append("</table>")
    parts.append("<h2>Plots</h2>")
    for title, path in figs:
        parts.append(f"<h3>{esc(title)}</h3>{_img(path)}")
    failed = [(r.model, name, row) for r in results for name, row in r.failed_points()]
    parts.append(f"<h2>Failed points ({len(failed)})</h2><ul>")
    for model, name, row in failed:
        parts.append(f"<li class='fail'>{esc(model)} {esc(name)}: {esc(row['status'])}: {esc(row['message'])}</li>")
    parts.append("</ul>")
    notes = [(r.model, n) for r in results for n in r.notes]
    if notes:
        parts.append("<h2>Notes</h2><ul>" + "".join(f"<li>{esc(m)}: {esc(n)}</li>" for m, n in notes) + "</ul>")
    parts.append("</body></html>")
    return "\n".join(parts)
