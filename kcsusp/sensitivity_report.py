"""Sensitivity report files: CSV and Parquet tables, a heat map and ranked bar charts
(matplotlib, imported lazily; Agg canvas). Units as in :mod:`kcsusp.sensitivity`.
"""

from __future__ import annotations

import numpy as np

#: outputs drawn in the heat map and as bar charts (every output is in the tables)
HEADLINE = ("toe_deg", "camber_deg", "wheel_centre_mm.x", "wheel_centre_mm.y", "wheel_centre_mm.z",
            "contact_point_mm.x", "contact_point_mm.y", "contact_point_mm.z", "spring_length_mm", "spring_force_N",
            "lateral_force_steer", "lateral_force_camber", "braking_steer", "traction_steer", "wheel_rate")


def write_report(sens, out_dir, *, top: int = 12, plots: bool = True) -> list:
    """Write the tables (CSV and Parquet: ``derivatives``, ``normalised`` (outputs x
    parameters), ``ranked`` (tidy, ranked per output), ``outputs``, ``parameters``), a
    heat map of the normalised derivatives of the headline outputs (each row scaled by its
    largest entry) and one ranked bar chart per headline output (its ``top`` parameters).
    Returns the paths written."""
    from pathlib import Path

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    tables = {"derivatives": sens.table().reset_index(), "normalised": sens.table(normalised=True).reset_index(),
              "ranked": sens.ranked(), "outputs": sens.outputs_table(), "parameters": sens.parameters_table()}
    for name, df in tables.items():
        for ext in ("csv", "parquet"):
            path = out / f"{name}.{ext}"
            df.to_csv(path, index=False) if ext == "csv" else df.to_parquet(path, index=False)
            written.append(path)
    if plots:
        written += _plots(sens, out, top)
    return written


def _plots(sens, out, top) -> list:
    from .plots import _figure

    names = [n for n, _ in sens.outputs]
    rows = [names.index(h) for h in HEADLINE if h in names] or list(range(min(len(names), 12)))
    if not rows or not sens.parameters:
        return []
    norm = sens.normalised[rows]
    scale = np.max(np.abs(norm), axis=1, keepdims=True)
    rel = np.divide(norm, scale, out=np.zeros_like(norm), where=scale > 0)
    n_p = len(sens.parameters)
    fig, axes = _figure(1, 1, (max(6.0, 0.18 * n_p + 3.0), 0.35 * len(rows) + 2.8))
    ax = axes[0][0]
    im = ax.imshow(rel, cmap="RdBu_r", vmin=-1.0, vmax=1.0, aspect="auto", interpolation="nearest")
    ax.set_yticks(range(len(rows)), [f"{names[i]} [{sens.outputs[i][1]}]" for i in rows], fontsize=7)
    ax.set_xticks(range(n_p), [p.name for p in sens.parameters], rotation=90, fontsize=5 if n_p > 40 else 7)
    fig.colorbar(im, ax=ax, label="effect of +1 % of the parameter / largest effect on that output")
    ax.set_title(f"{sens.equilibrium.suspension.name} ({sens.equilibrium.suspension.mode}): normalised sensitivities")
    paths = [out / "heatmap.png"]
    fig.savefig(paths[0], dpi=110)
    bars = out / "bars"
    bars.mkdir(exist_ok=True)
    for i in rows:
        r = sens.ranked(names[i]).head(top)
        fig, axes = _figure(1, 1, (7.0, 0.32 * len(r) + 1.6))
        ax = axes[0][0]
        vals = r["normalised"].to_numpy()[::-1]
        ax.barh(range(len(r)), vals, color=["#c0392b" if v > 0 else "#2471a3" for v in vals])
        ax.set_yticks(range(len(r)), list(r["parameter"])[::-1], fontsize=7)
        ax.set_xlabel(f"change of {names[i]} for +1 % of the parameter [{sens.outputs[i][1]}]")
        ax.axvline(0.0, color="k", lw=0.6)
        ax.grid(True, axis="x", alpha=0.3)
        ax.set_title(f"{names[i]}: the {len(r)} parameters that matter most", fontsize=9)
        path = bars / f"{names[i].replace('.', '_')}.png"
        fig.savefig(path, dpi=110)
        paths.append(path)
    return paths
