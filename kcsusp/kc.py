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
              load=None, corners=None) -> rig.KCResult:
    """Every requested test and metric of one model file in both modes. ``ranges``: a
    :class:`~kcsusp.rig.Ranges` (default scaled to the model); ``load``: the compliance
    metrics at this load instead of the reference state (:func:`compliance_load`);
    ``corners``, a dict, receives the loaded corner Suspension of each mode."""
    result, loaded = _run_model(path, tests=tests, progress=progress, ranges=ranges, load=load)
    if corners is not None:
        corners.update(loaded)
    return result

def wheel_rate_metrics(eq, mode: str, state_note: str = "") -> list:
    """The wheel rate at ``eq`` split by contributor (:func:`kcsusp.linearize.wheel_rate_split`)
    as metrics ``wheel_rate_part.<contributor>`` [N/mm]; the parts sum to ``wheel_rate``."""
    from .linearize import wheel_rate_split

    parts = wheel_rate_split(eq)
    total = sum(v for _, _, v in parts)
    out = []
    for name, kind, v in parts:
        what = {"spring": "the spring", "bushing": f"bushing {name}", "anti_roll_bar": "the anti-roll bar",
                "load": "the applied load (its direction fixed while the wheel moves)",
                "constraints": "the forces in the links and joints (geometric stiffness)"}.get(kind, name)
        out.append(rig.Metric(f"wheel_rate_part.{name}", v * 1e-3, "N/mm",
                              f"share of the wheel rate carried by {what}: u^T H_part u for unit WC travel of the "
                              "free corner; the parts sum to wheel_rate; + resists bump",
                              "compliance", mode, note=f"{100.0 * v / total:.1f} % of the wheel rate"
                              + (f"; {state_note}" if state_note else "")))
    return out


def _run_model(path, *, tests=rig.ALL_TESTS, progress=None, ranges=None, load=None) -> tuple:
    """(KCResult, {mode: corner Suspension}) of one model file."""
    path = Path(path)
    tests = tuple(tests)
    vehicle = _vehicle(path)
    load = compliance_load(load)
    result = None
    corners = {}
    axle_text = None  # the axle's URDF, built once for both modes (what load_axle builds)
    for mode in MODES:
        corner = load_model(path, mode=mode)
        corners[mode] = corner
        axle = None
        if any(t in rig.AXLE_TESTS for t in tests):
            if path.suffix.lower() == ".toml":
                from .axle import axle_urdf
                from .model import suspension_from_urdf

                if axle_text is None:
                    axle_text = axle_urdf(path)
                axle = suspension_from_urdf(axle_text, mode=mode, source=str(path))
        if result is None:
            result = rig.KCResult(corner.name, "", model_warnings=list(corner.warnings))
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
        try:
            ms, _, eq = rig.compliance_metrics(corner, mode=mode, load=load)
            result.metrics += wheel_rate_metrics(eq, mode, ms[0].note if ms else "")
        except KcsuspError as exc:
            result.notes.append(f"{mode}: wheel rate split not available: {exc}")
    result.description = "; ".join(parts)
    return result, corners


def run_kc(model_paths, out_dir, *, tests=rig.ALL_TESTS, quiet: bool = False, plots: bool = True,
           force: bool = False, travel=None, lateral=None, braking=None, load=None, targets=None, toe_link=None,
           delta: bool = False, travel_mm=None, toe_link_mm=None) -> list:
    """Run the K&C suite on each model file and write the report into the folder ``out_dir``.

    The report is written into a temporary folder beside ``out_dir`` and moved into place
    when complete, with a ``manifest.json`` (:mod:`kcsusp.outdir`). ``out_dir`` may be new or
    empty; one that holds an earlier report is replaced only with ``force``; one that
    holds anything else, or symlinks, is refused (:class:`~kcsusp.errors.InputError`).

    ``travel_mm`` [mm] (bounce travel each way), ``lateral`` [N] (largest lateral force each
    way), ``braking`` [N] (largest braking force): test ranges, default scaled to each
    model (:class:`~kcsusp.rig.Ranges`); ``toe_link_mm`` [mm]: the toe-link sweep's mount
    travel each way (the sweep runs when ``tests`` names ``toe_link``); ``travel`` and
    ``toe_link`` are deprecated names of the same, in mm. ``load``: take the compliance
    metrics at the free equilibrium under this total load (``{"fz": 3500}``, or
    ``"fz=3500"``) instead of the reference state; each metric's note says which.
    ``targets``: a targets file (the optimiser's, :mod:`kcsusp.targets`) or a loaded
    :class:`~kcsusp.targets.Problem`: each target is evaluated on every model
    (:mod:`kcsusp.kc_targets`), ``metrics.csv`` and the report gain a pass/fail column, and
    the plots shade the bands. ``delta``: the plots show each curve's change from its
    reference state.

    Returns the :class:`~kcsusp.rig.KCResult` of each model (``.tests[name].to_dataframe()``,
    ``.metrics_dataframe()``, ``.plot(test, column)``)."""
    from .outdir import ReportFolder

    for old, new, name in ((travel, travel_mm, "travel"), (toe_link, toe_link_mm, "toe_link")):
        if old is not None and new is not None:
            raise InputError(f"give {name}_mm [mm] (or its deprecated name {name}), not both")
    travel_mm = travel if travel_mm is None else travel_mm
    toe_link_mm = toe_link if toe_link_mm is None else toe_link_mm
    ranges = rig.Ranges(travel_mm=travel_mm, lateral_N=lateral, braking_N=braking, toe_link_mm=toe_link_mm)
    load = compliance_load(load)

    if isinstance(model_paths, (str, Path)):
        model_paths = [model_paths]
    paths = [Path(p) for p in model_paths]
    folder = ReportFolder(out_dir, force=force)
    folder.check()  # before the suite: a refused folder should not cost a run
    problem = None
    if targets is not None:
        from .targets import Problem, load_targets

        problem = targets if isinstance(targets, Problem) else load_targets(targets)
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
    results, corners = [], []
    try:
        for p in paths:
            c = {}
            results.append(run_model(p, tests=tests, progress=bar, ranges=ranges, load=load, corners=c))
            corners.append(c if c else {m: load_model(p, mode=m) for m in MODES})
    finally:
        if bar is not None:
            bar.close()
    target_rows = None
    if problem is not None:
        from . import kc_targets

        target_rows = kc_targets.evaluate(problem, results, corners)
    t_suite = time.perf_counter() - t0
    stage = folder.stage()
    try:
        write_report(results, paths, stage, plots=plots, suite_seconds=t_suite, corners=corners,
                     targets=(problem, target_rows) if problem is not None else None, delta=delta)
        n_failed = sum(len(r.failed_points()) for r in results)
        folder.commit(models=paths, status="complete" if not n_failed else f"complete, {n_failed} points "
                      "without equilibrium (listed in summary.txt)",
                      extra={"model_names": [r.model for r in results], "tests": list(tests)})
    finally:
        folder.discard()
    return results


# ---------------------------------------------------------------------- writing

#: a table value whose magnitude is below TABLE_ZERO_RELATIVE x the largest finite magnitude of
#: its column (in that table, all models) is round-off and is written as exactly 0
TABLE_ZERO_RELATIVE = 1e-12


def zero_round_off(df):
    """``df`` with round-off written as data: in every float column, a value whose magnitude
    is below :data:`TABLE_ZERO_RELATIVE` of the column's largest finite magnitude becomes 0
    (and -0 becomes 0); a column of genuinely small values (all of one small order) keeps
    them. Changes ``df`` in place and returns it."""
    import numpy as np

    cols = [c for c, dt in df.dtypes.items() if dt.kind == "f"]
    if not cols:
        return df
    v = df[cols].to_numpy(dtype=float)  # one block for every float column
    a = np.abs(v)
    with np.errstate(invalid="ignore"):
        scale = np.max(np.where(np.isfinite(a), a, 0.0), axis=0)
        small = (a < TABLE_ZERO_RELATIVE * scale) | (v == 0.0)  # round-off, and -0
    for j in np.flatnonzero((small & ((a > 0) | np.signbit(v))).any(axis=0)):  # columns with a value to change
        col = v[:, j].copy()
        col[small[:, j]] = 0.0
        df[cols[j]] = col
    return df


def _parquet(df, path: Path):
    """Write ``df`` as Parquet, the columns handed to pyarrow directly (no pandas
    metadata: the frame has a plain row index, which readers make again)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pa.table({str(c): pa.array(df[c].to_numpy(), from_pandas=True) for c in df.columns})
    except (pa.ArrowInvalid, pa.ArrowTypeError):  # a column pyarrow cannot type by itself
        df.to_parquet(path, index=False)
        return
    pq.write_table(table, path)


def _tables(results, out: Path) -> list:
    """tables/<test>.csv and .parquet: one row per point, a ``model`` column first, round-off
    written as 0 (:func:`zero_round_off`)."""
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
        df = zero_round_off(frames[0] if len(frames) == 1 else pd.concat(frames, ignore_index=True))
        df.to_csv(tdir / f"{name}.csv", index=False)
        _parquet(df, tdir / f"{name}.parquet")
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


def _write_metrics(results, out: Path, target_rows=None):
    """metrics.csv / .json: one row per metric, a value column per model, a delta column
    per model after the first; with targets a ``target`` column and a ``pass:<model>``
    column per model (True/False on the rows that have a target, empty elsewhere), and one
    row for each target that is not a metric of the report."""
    import pandas as pd

    keys, values, conv = _metrics_table(results)
    models = [r.model for r in results]
    by_metric = {}
    for tr in target_rows or ():
        by_metric.setdefault((tr["metric"], tr["mode"]), []).append(tr)
    used = set()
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
        if target_rows is not None:
            trs = by_metric.get((name, mode), []) if not corner else []
            trs = [tr for tr in trs if tr["source"] == "report metric"]
            row["target"] = "; ".join(tr["target"] for tr in trs)
            for mname in models:
                row[f"pass:{mname}"] = all(tr[f"pass:{mname}"] for tr in trs) if trs else None
            used.update(id(tr) for tr in trs)
        rows.append(row)
    for tr in target_rows or ():
        if id(tr) in used:
            continue
        row = {"metric": tr["metric"], "unit": tr["unit"], "mode": tr["mode"], "corner": ""}
        for mname in models:
            row[f"value:{mname}"] = tr[f"value:{mname}"]
        if len(models) > 1:
            for mname in models[1:]:
                row[f"delta:{mname}"] = tr[f"value:{mname}"] - tr[f"value:{models[0]}"]
        row.update({"convention": "as the targets file defines it (docs/sensitivity.md)", "test": "targets",
                    "note": tr["note"] or tr["source"], "target": tr["target"]})
        for mname in models:
            row[f"pass:{mname}"] = tr[f"pass:{mname}"]
        rows.append(row)
    df = pd.DataFrame(rows)
    df.to_csv(out / "metrics.csv", index=False)
    doc = {"models": models, "baseline": models[0],
           "model_warnings": {r.model: list(r.model_warnings) for r in results},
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


def write_report(results, paths, out: Path, *, plots=True, suite_seconds=float("nan"), corners=None,
                 targets=None, delta=False):
    """Write every file of the report into ``out``. ``corners``: {mode: Suspension} per
    model (loaded again when not given); ``targets``: (Problem, rows of
    :func:`kcsusp.kc_targets.evaluate`)."""
    from . import kc_inputs

    problem, target_rows = targets if targets is not None else (None, None)
    job = None
    t_plot = time.perf_counter()
    if plots:  # first: the figures are drawn by other processes while this one writes the rest
        from .plots import start_standard_plots

        bands = []
        if problem is not None:
            from .kc_targets import plot_bands

            bands = plot_bands(problem, target_rows)
        job = start_standard_plots(results, out, delta=delta, bands=bands)
    try:
        if corners is None:
            corners = [{m: load_model(p, mode=m) for m in MODES} for p in paths]
        tables = _tables(results, out)
        mdf = _write_metrics(results, out, target_rows)
        _write_compliance(results, out)
        inputs = kc_inputs.report_inputs(results, paths, [c["compliant"] for c in corners])
        kc_inputs.write_inputs(inputs, out)
        view = out / "view.html"
        if len(results) >= 1:
            try:
                from .viz import export_html

                bounce = results[0].tests.get("bounce_compliant")
                eqs = [e for e in (bounce.equilibria if bounce is not None else []) if e is not None]
                # the report's own bounce sweep when it has one (no second solve of the sweep)
                v = export_html(eqs if eqs else corners[0]["compliant"], view, **({} if eqs else {"test": "bounce"}))
                results[0].notes.append(f"3D view: view.html (compliant bounce, {v.frames} frames; opens in a "
                                        "browser without a server)")
            except ImportError as exc:
                results[0].notes.append(f"3D view not written: {exc}")
            except (KcsuspError, OSError, RuntimeError) as exc:
                results[0].notes.append(f"3D view not written: {exc}")
        figs = []
        if job is not None:
            figs = job.result()
            t_plot = time.perf_counter() - t_plot  # wall time of the whole writing, the plots in parallel
        else:
            t_plot = float("nan")
        (out / "summary.txt").write_text(summary_text(results, mdf, tables, suite_seconds, t_plot, target_rows))
        (out / "report.html").write_text(report_html(results, mdf, figs, view if view.exists() else None,
                                                     inputs=inputs, target_rows=target_rows, delta=delta))
    finally:
        if job is not None:  # an error on the way: no plot process outlives the call
            job.close()


def _pass_text(v) -> str:
    if v is True or (isinstance(v, (bool,)) and v):
        return "pass"
    if v is False:
        return "FAIL"
    try:
        import numpy as np

        if isinstance(v, np.bool_):
            return "pass" if v else "FAIL"
    except ImportError:  # pragma: no cover
        pass
    return ""


def summary_text(results, mdf, tables, suite_seconds, plot_seconds, target_rows=None) -> str:
    lines = ["kcsusp K&C report", "=================", "",
             "Frame: ISO 8855 (x forward, y left, z up); units in every column name; signs in the "
             "convention column of metrics.csv (CONVENTIONS.md).", ""]
    for r in results:
        lines.append(f"model: {r.description}")
    lines += ["", f"suite time: {suite_seconds:.2f} s for {len(results)} model(s), both modes"
              + (f"; report with plots {plot_seconds:.2f} s" if math.isfinite(plot_seconds) else ""), ""]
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
    if target_rows is not None:
        n_fail = sum(1 for tr in target_rows for m in models if not tr[f"pass:{m}"])
        lines.append(f"targets: {len(target_rows)} on {len(models)} model(s): {n_fail} of "
                     f"{len(target_rows) * len(models)} not met")
        for tr in target_rows:
            verdict = ", ".join(f"{m}: {tr[f'value:{m}']:.6g} {_pass_text(tr[f'pass:{m}'])}" for m in models)
            lines.append(f"  {tr['metric']} [{tr['unit']}] ({tr['mode']}): {tr['target']}: {verdict}"
                         + (f" ({tr['note']})" if tr["note"] else ""))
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
    lines.append(f"model warnings: {sum(len(r.model_warnings) for r in results)}")
    for r in results:
        for w in r.model_warnings:
            lines.append(f"  warning ({r.model}): {w}")
    for r in results:
        for note in r.notes:
            lines.append(f"note ({r.model}): {note}")
    return "\n".join(lines) + "\n"


def _img(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(path.name)}" src="data:image/png;base64,{data}" style="max-width:100%">'


def _wheel_rate_html(results) -> str:
    """The wheel rate split by contributor, one table per model and mode."""
    esc = html.escape
    parts = []
    for r in results:
        for mode in MODES:
            ms = [m for m in r.metrics if m.mode == mode and m.name.startswith("wheel_rate_part.")]
            if not ms:
                continue
            total = sum(m.value for m in ms)
            parts.append(f"<h3>{esc(r.model)}, {esc(mode)}: {total:.4g} N/mm</h3><table><tr><th class='l'>"
                         "contributor</th><th>N/mm</th><th>share</th></tr>")
            for m in ms:
                parts.append(f"<tr><td class='l'>{esc(m.name.split('.', 1)[1])}</td><td>{m.value:.4g}</td>"
                             f"<td>{100.0 * m.value / total:.1f} %</td></tr>")
            parts.append("</table>")
    if not parts:
        return ""
    return ("<h2>Wheel rate by contributor</h2><p>From the linearised equilibrium under the design load (free "
            "corner, tyre excluded): each contributor's share u<sup>T</sup> H<sub>part</sub> u for unit "
            "wheel-centre travel; the shares sum to the wheel rate 1/C<sub>zz</sub>. A bushing share is its "
            "rate times its deflection per mm of travel squared plus its force times the curvature.</p>"
            + "".join(parts))


def _targets_html(models, target_rows) -> str:
    esc = html.escape
    parts = ["<h2>Targets</h2><table><tr><th class='l'>target</th><th class='l'>mode</th>"
             "<th class='l'>allowed</th><th class='l'>unit</th>"]
    parts += [f"<th>{esc(m)}</th><th>{esc(m)}: met</th>" for m in models]
    parts.append("<th class='l'>note</th></tr>")
    for tr in target_rows:
        cells = "".join(f"<td>{tr[f'value:{m}']:.6g}</td><td class='{'' if tr[f'pass:{m}'] else 'fail'}'>"
                        f"{_pass_text(tr[f'pass:{m}'])}</td>" for m in models)
        parts.append(f"<tr><td class='l'>{esc(tr['metric'])}</td><td class='l'>{esc(tr['mode'])}</td>"
                     f"<td class='l'>{esc(tr['target'])}</td><td class='l'>{esc(tr['unit'])}</td>{cells}"
                     f"<td class='l'>{esc(tr['note'] or tr['source'])}</td></tr>")
    parts.append("</table>")
    return "".join(parts)


def report_html(results, mdf, figs, view, *, inputs=None, target_rows=None, delta=False) -> str:
    from .kc_inputs import inputs_html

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
    warned = [(r.model, w) for r in results for w in r.model_warnings]
    if warned:  # the model files' own warnings (Suspension.warnings), before any number
        parts.append(f"<h2>Model warnings ({len(warned)})</h2><ul>"
                     + "".join(f"<li class='fail'>{esc(m)}: {esc(w)}</li>" for m, w in warned) + "</ul>")
    if view is not None:
        parts.append(f"<p>3D view of the bounce test (Meshcat, opens without a server): "
                     f"<a href='{esc(view.name)}'>{esc(view.name)}</a></p>")
    if inputs:
        parts.append(inputs_html(inputs))
        parts.append("<p>The same tables as CSV: <code>inputs/*.csv</code>.</p>")
    if target_rows is not None:
        parts.append(_targets_html(models, target_rows))
    has_targets = "target" in mdf.columns
    parts.append("<h2>Metrics</h2><table><tr><th class='l'>metric</th><th class='l'>mode</th><th class='l'>corner</th>")
    parts += [f"<th>{esc(m)}</th>" for m in models]
    parts += [f"<th>delta {esc(m)}</th>" for m in models[1:]]
    if has_targets:
        parts.append("<th class='l'>target</th>")
        parts += [f"<th>{esc(m)}: met</th>" for m in models]
    parts.append("<th class='l'>unit</th><th class='l'>sign convention</th></tr>")
    for _, row in mdf.iterrows():
        cells = "".join(f"<td>{row[f'value:{m}']:.4g}</td>" for m in models)
        cells += "".join(f"<td>{row[f'delta:{m}']:+.4g}</td>" for m in models[1:])
        if has_targets:
            tgt = row["target"] if isinstance(row["target"], str) else ""
            cells += f"<td class='l'>{esc(tgt)}</td>"
            for m in models:
                txt = _pass_text(row[f"pass:{m}"])
                cells += f"<td class='{'fail' if txt == 'FAIL' else ''}'>{txt}</td>"
        parts.append(f"<tr><td class='l'>{esc(row['metric'])}</td><td class='l'>{esc(row['mode'])}</td>"
                     f"<td class='l'>{esc(row['corner'])}</td>{cells}<td class='l'>{esc(row['unit'])}</td>"
                     f"<td class='l'>{esc(row['convention'])}</td></tr>")
    parts.append("</table>")
    parts.append(_wheel_rate_html(results))
    parts.append("<h2>Plots</h2>")
    parts.append("<p>Colour: model; solid: compliant, dashed: kinematic; a cross marks the opposed arrangement "
                 "of the axle tests" + ("; every curve as its change from the reference state of its mode"
                                        if delta else "") + "; shaded: target bands.</p>")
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


#: the public API of this module (docs/python-api.md)
__all__ = [
    "run_kc", "run_model", "default_model_path"
]
