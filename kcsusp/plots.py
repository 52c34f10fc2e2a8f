"""The standard K&C plot set (matplotlib, imported lazily; Agg canvas, no pyplot state).

Every axis label carries its unit and sign convention; kinematic and compliant curves of
every model are overlaid (solid: compliant, dashed: kinematic), failed points are gaps.
"""

from __future__ import annotations

import math

import numpy as np

LABELS = {
    "wheel_travel_mm": "wheel travel [mm], + bump",
    "toe_deg": "toe [deg], + toe-in",
    "camber_deg": "camber [deg], + top outboard",
    "caster_deg": "caster [deg], + top rearward",
    "kpi_deg": "KPI [deg], + top inboard",
    "scrub_radius_mm": "scrub radius [mm]",
    "mechanical_trail_mm": "mechanical trail [mm]",
    "rig_force_N": "vertical load (rig) [N]",
    "wheel_rate_N_per_mm": "wheel rate [N/mm]",
    "bump_stop_force_N": "bump stop force [N], + pushing",
    "rebound_stop_force_N": "rebound stop force [N], + pulling",
    "damper_motion_ratio": "damper motion ratio [-], d compression / d z_wc",
    "bump_stop_wheel_rate_N_per_mm": "bump stop share of the wheel rate [N/mm], k MR^2",
    "rebound_stop_wheel_rate_N_per_mm": "rebound stop share of the wheel rate [N/mm], k MR^2",
    "roll_centre_height_mm": "kinematic roll centre height [mm], above ground",
    "track_change_mm": "track change [mm], + outward",
    "lateral_force_N": "lateral force Fy at CP [N]",
    "braking_force_N": "braking force at CP [N]",
    "traction_force_N": "traction force Fx at WC [N]",
    "aligning_torque_Nm": "aligning torque Mz [N*m]",
    "rack_mm": "rack travel [mm], + rack to +y",
    "roll_deg": "roll angle [deg], + left wheel up",
    "wc_dx_mm": "WC dx [mm], + forward",
    "wc_dy_mm": "WC dy [mm], + left",
    "left_toe_deg": "left toe [deg], + toe-in",
    "right_toe_deg": "right toe [deg], + toe-in",
    "left_camber_deg": "left camber [deg], + top outboard",
    "right_camber_deg": "right camber [deg], + top outboard",
    "roll_moment_Nm": "roll moment [N*m]",
    "left_steer_deg": "left steer angle [deg], + left",
    "left_wc_dy_mm": "left WC dy [mm], + left",
    "left_wc_dx_mm": "left WC dx [mm], + forward",
    "right_wc_dx_mm": "right WC dx [mm], + forward",
    "right_steer_deg": "right steer angle [deg], + left",
    "ackermann_percent": "Ackermann [%]",
}


def _figure(nrows, ncols, size=(11, 7)):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def plot_test(test, y, *, ax=None, label=None):
    """Plot column(s) ``y`` of a :class:`~kcsusp.rig.TestResult` against its swept column."""
    ys = [y] if isinstance(y, str) else list(y)
    if ax is None:
        fig, axes = _figure(1, 1, (6, 4))
        ax = axes[0][0]
    x = np.array([r[test.x] for r in test.rows], float)
    groups = sorted({r.get("arrangement", "") for r in test.rows})
    for col in ys:
        y = test.column(col)
        for grp in groups:
            sel = np.array([r.get("arrangement", "") == grp for r in test.rows])
            tag = f" {grp}" if grp else ""
            ax.plot(x[sel], y[sel], "-" if test.mode == "compliant" else "--", marker="." if grp != "opposed" else "x",
                    label=(label or f"{test.model} {test.mode} {col}") + tag)
        ax.set_ylabel(LABELS.get(col, col))
    ax.set_xlabel(LABELS.get(test.x, test.x))
    ax.grid(True, alpha=0.3)
    return ax


def _overlay(results, test, cols, fname, out_dir, title):
    """One figure, one panel per column, every model and mode overlaid; returns the path or None."""
    curves = [(r, t) for r in results for name, t in r.tests.items() if t.test == test]
    if not any(col in row for _, t in curves for row in t.rows for col in cols):  # e.g. no stops
        return None
    n = len(cols)
    ncols = 2 if n > 1 else 1
    nrows = math.ceil(n / ncols)
    fig, axes = _figure(nrows, ncols, (11, 3.4 * nrows + 0.6))
    for k, col in enumerate(cols):
        ax = axes[k // ncols][k % ncols]
        for r, t in curves:
            if any(col in row for row in t.rows):
                plot_test(t, col, ax=ax, label=f"{r.model} ({t.mode})")
        ax.set_title(LABELS.get(col, col), fontsize=9)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    for k in range(n, nrows * ncols):
        axes[k // ncols][k % ncols].set_visible(False)
    fig.suptitle(title)
    path = out_dir / fname
    fig.savefig(path, dpi=110)
    return path


def standard_plots(results, out_dir) -> list:
    """Write the standard K&C plot set for the given :class:`~kcsusp.rig.KCResult` list;
    returns [(title, path)]."""
    specs = [
        ("bounce", ["toe_deg", "camber_deg", "caster_deg", "track_change_mm"], "bounce_toe_camber_caster.png",
         "Bounce: toe, camber, caster, track change vs wheel travel"),
        ("bounce", ["rig_force_N", "wheel_rate_N_per_mm"], "bounce_wheel_rate.png",
         "Bounce: vertical load and wheel rate vs wheel travel"),
        ("bounce", ["bump_stop_force_N", "rebound_stop_force_N", "bump_stop_wheel_rate_N_per_mm",
                    "damper_motion_ratio"], "bounce_stops.png",
         "Bounce: stop forces, the bump stop's share of the wheel rate, damper motion ratio"),
        ("bounce", ["roll_centre_height_mm", "kpi_deg", "scrub_radius_mm", "mechanical_trail_mm"],
         "bounce_roll_centre_steer_axis.png", "Bounce: roll centre migration and steer axis"),
        ("lateral", ["toe_deg", "camber_deg", "wc_dy_mm"], "lateral_toe_camber.png",
         "Lateral force: toe, camber, WC lateral displacement"),
        ("braking", ["toe_deg", "camber_deg", "wc_dx_mm"], "braking.png", "Braking force at CP"),
        ("traction", ["toe_deg", "camber_deg", "wc_dx_mm"], "traction.png", "Traction force at WC"),
        ("aligning", ["toe_deg", "camber_deg"], "aligning.png", "Aligning torque"),
        ("steer", ["toe_deg", "camber_deg", "caster_deg", "kpi_deg"], "steer.png", "Steer: rack lock to lock"),
        ("roll", ["left_toe_deg", "left_camber_deg", "roll_moment_Nm", "right_toe_deg"], "roll.png",
         "Roll: opposite wheel travel at constant total load"),
        ("roll", ["roll_centre_height_mm", "roll_centre_y_mm", "left_camber_ground_deg", "right_camber_ground_deg"],
         "roll_centre.png", "Roll: roll centre (above the ground line, + left) and camber to the ground"),
        ("axle_steer", ["inner_steer_deg", "outer_steer_deg", "ackermann_outer_steer_deg", "ackermann_error_deg"],
         "axle_steer.png", "Axle steer: inner and outer wheel, Ackermann outer angle and error (+ outer steers more)"),
        ("axle_lateral", ["left_toe_deg", "left_camber_deg", "left_wc_dy_mm", "right_toe_deg"], "axle_lateral.png",
         "Axle lateral force, parallel and opposed"),
        ("axle_braking", ["left_toe_deg", "left_wc_dx_mm", "right_toe_deg", "right_wc_dx_mm"], "axle_braking.png",
         "Axle braking force, parallel and opposed"),
    ]
    out = []
    for test, cols, fname, title in specs:
        p = _overlay(results, test, cols, fname, out_dir, title)
        if p is not None:
            out.append((title, p))
    return out
