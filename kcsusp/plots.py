"""The standard K&C plot set (matplotlib, imported lazily; Agg canvas, no pyplot state).

Every panel is titled with its quantity, unit and sign convention. Colour = model, line
style = mode (solid: compliant, dashed: kinematic; on the axle tests a cross marks the
opposed arrangement), one legend outside the axes; failed points are gaps. ``delta=True``
plots each curve's change from its reference state (the point of the sweep at zero
input: design height, zero force, rack centred, zero roll). Target bands
(:mod:`kcsusp.kc_targets`) are drawn on the panel of the quantity they bound.

Rendering is kept cheap: fixed margins, title and label places instead of a layout engine
(matplotlib would measure every tick label to place them), no markers on plain curves, one
figure per panel layout reused across the set, each distinct text string rasterised once per
process, opaque RGB PNGs at 100 dpi with fast zlib, and the figures of the set drawn by two
forked processes in parallel with the rest of the report (:func:`start_standard_plots`).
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
    "scrub_radius_mm": "scrub radius [mm], + axis meets the ground inboard of CP",
    "mechanical_trail_mm": "mechanical trail [mm], + axis meets the ground ahead of CP",
    "rig_force_N": "vertical load (rig) [N], + pushing the wheel up",
    "wheel_rate_N_per_mm": "wheel rate [N/mm], + resists bump",
    "bump_stop_force_N": "bump stop force [N], + pushing",
    "rebound_stop_force_N": "rebound stop force [N], + pulling",
    "damper_motion_ratio": "damper motion ratio [-], d compression / d z_wc",
    "bump_stop_wheel_rate_N_per_mm": "bump stop share of the wheel rate [N/mm], k MR^2",
    "rebound_stop_wheel_rate_N_per_mm": "rebound stop share of the wheel rate [N/mm], k MR^2",
    "roll_centre_height_mm": "kinematic roll centre height [mm], above ground",
    "track_change_mm": "track change [mm], + outward",
    "lateral_force_N": "lateral force Fy at CP [N], + toward +y",
    "braking_force_N": "braking force at CP [N], + braking (Fx = -value)",
    "traction_force_N": "traction force Fx at WC [N], + forward",
    "aligning_torque_Nm": "aligning torque Mz [N*m], + about +z",
    "rack_mm": "rack travel [mm], + rack to +y",
    "toe_link_mm": "toe-link inner mount travel [mm], + toward +y",
    "roll_deg": "roll angle [deg], + left wheel up",
    "wc_dx_mm": "WC dx [mm], + forward",
    "wc_dy_mm": "WC dy [mm], + left",
    "left_toe_deg": "left toe [deg], + toe-in",
    "right_toe_deg": "right toe [deg], + toe-in",
    "left_camber_deg": "left camber [deg], + top outboard",
    "right_camber_deg": "right camber [deg], + top outboard",
    "roll_moment_Nm": "roll moment [N*m], t/2 (F_left - F_right) of the rig forces",
    "left_steer_deg": "left steer angle [deg], + left",
    "left_wc_dy_mm": "left WC dy [mm], + left",
    "left_wc_dx_mm": "left WC dx [mm], + forward",
    "right_wc_dx_mm": "right WC dx [mm], + forward",
    "right_steer_deg": "right steer angle [deg], + left",
    "inner_steer_deg": "inner wheel steer angle [deg], + toward the turn",
    "outer_steer_deg": "outer wheel steer angle [deg], + toward the turn",
    "ackermann_outer_steer_deg": "Ackermann (ideal) outer angle [deg] for the inner angle",
    "ackermann_error_deg": "Ackermann error [deg], outer minus ideal; + outer steers more",
    "roll_centre_y_mm": "axle roll centre lateral position [mm], + left",
    "left_camber_ground_deg": "left camber to the ground [deg], + top outboard",
    "right_camber_ground_deg": "right camber to the ground [deg], + top outboard",
}


#: line style of each mode; colour comes from the model's place in the report
MODE_STYLE = {"compliant": "-", "kinematic": "--"}
COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")
DPI = 100
#: the x label's top below the axes [pt]: tick 3.5 + pad 3.5 + an 8 pt tick label + label pad 4,
#: where matplotlib's own placement puts it
_XLABEL_DROP_PT = 19.0


#: rasterised text strings, shared by every figure of the process (see :func:`_canvas_class`)
_TEXT_BITMAPS: dict = {}
_CANVAS = None


def _canvas_class():
    """An Agg canvas whose renderer rasterises each distinct text string once per process
    (font, size, dpi) and stamps the bitmap wherever the string appears again: tick labels,
    axis labels and legend entries repeat across the panels and figures of a report, and
    text is most of the drawing time. The bitmap is the whole string drawn by FreeType at
    once (kerned, hinted), as matplotlib up to 3.10 draws text; when this matplotlib's Agg
    internals differ, and for rotated text, matplotlib's own text drawing is used."""
    global _CANVAS
    if _CANVAS is not None:
        return _CANVAS
    from matplotlib.backends import backend_agg

    class Renderer(backend_agg.RendererAgg):
        cache_ok = True

        def draw_text(self, gc, x, y, s, prop, angle, ismath=False, mtext=None):
            if ismath or angle or not Renderer.cache_ok:  # rotated text: matplotlib's own glyph drawing
                return super().draw_text(gc, x, y, s, prop, angle, ismath=ismath, mtext=mtext)
            try:
                flags = backend_agg.get_hinting_flag()
                aa = bool(gc.get_antialiased())
                key = (s, hash(prop), prop.get_size_in_points(), self.dpi, aa, flags)
                hit = _TEXT_BITMAPS.get(key)
                if hit is None:
                    font = self._prepare_font(prop)
                    font.set_text(s, 0, flags=flags)
                    font.draw_glyphs_to_bitmap(antialiased=aa)
                    xo, yo = font.get_bitmap_offset()
                    hit = (font.get_image().copy(), xo / 64.0, yo / 64.0, font.get_descent() / 64.0)
                    if len(_TEXT_BITMAPS) > 4096:
                        _TEXT_BITMAPS.clear()
                    _TEXT_BITMAPS[key] = hit
                image, xo, yo, d = hit
                self._renderer.draw_text_image(image, round(x + xo), round(y + yo + d) + 1, 0, gc)
            except (AttributeError, TypeError, ValueError):  # other Agg internals: the stock path
                Renderer.cache_ok = False
                return super().draw_text(gc, x, y, s, prop, angle, ismath=ismath, mtext=mtext)

    class Canvas(backend_agg.FigureCanvasAgg):
        def get_renderer(self):
            w, h = self.get_width_height(physical=True)
            key = (w, h, self.figure.dpi)
            if getattr(self, "_lastKey", None) != key or not isinstance(getattr(self, "renderer", None), Renderer):
                self.renderer = Renderer(w, h, self.figure.dpi)
                self._lastKey = key
            return self.renderer

    _CANVAS = Canvas
    return Canvas


def _figure(nrows, ncols, size=(11, 7), *, layout=True):
    """A new Agg figure (no pyplot state) with a grid of axes; ``layout=False`` leaves the
    margins to the caller (cheaper than a layout engine)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, constrained_layout=layout)
    _canvas_class()(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def reference_value(test, col) -> float:
    """The value of ``col`` at the test's reference state: the converged row whose swept
    input is zero (nan when there is none)."""
    for r in test.rows:
        if r.get("converged") and abs(float(r.get(test.x, math.nan))) < 1e-12 and not r.get("arrangement") == "opposed":
            return float(r.get(col, math.nan))
    return math.nan


def _curve(test, col, *, delta=False):
    """(x, y, group) per arrangement of one column of a test; y relative to the reference
    state with ``delta``."""
    x = np.array([r.get(test.x, math.nan) for r in test.rows], float)
    y = test.column(col)
    if delta:
        y = y - reference_value(test, col)
    groups = list(dict.fromkeys(r.get("arrangement", "") for r in test.rows))
    out = []
    for grp in groups:
        sel = np.array([r.get("arrangement", "") == grp for r in test.rows])
        out.append((x[sel], y[sel], grp))
    return out


def plot_test(test, y, *, ax=None, label=None, color=None, delta=False):
    """Plot column(s) ``y`` of a :class:`~kcsusp.rig.TestResult` against its swept column
    (line style: the mode; ``delta``: change from the reference state). Returns the Axes."""
    ys = [y] if isinstance(y, str) else list(y)
    if ax is None:
        fig, axes = _figure(1, 1, (6, 4))
        ax = axes[0][0]
    for col in ys:
        for x, yy, grp in _curve(test, col, delta=delta):
            tag = f" {grp}" if grp else ""
            ax.plot(x, yy, MODE_STYLE.get(test.mode, "-"), color=color, lw=1.3,
                    marker="x" if grp == "opposed" else None, ms=4,
                    label=(label or f"{test.model} {test.mode} {col}") + tag)
        ax.set_ylabel(_label(col, delta))
    ax.set_xlabel(LABELS.get(test.x, test.x))
    ax.grid(True, alpha=0.3)
    return ax


def _label(col, delta=False) -> str:
    text = LABELS.get(col, col)
    if not delta:
        return text
    name, _, rest = text.partition(" [")
    return f"{name} change from reference [{rest}" if rest else f"{name} change from reference"


def _draw_band(ax, band, x, y0):
    """Shade a target band on ``ax``: ``level`` (a value range at the reference state,
    drawn across the panel) or ``slope`` (a rate range: the wedge through the reference
    point ``y0`` at x = 0). Returns the artist for the legend."""
    lo, hi = band["lo"], band["hi"]
    x = np.array([np.nanmin(x), np.nanmax(x)]) if np.isfinite(x).any() else np.array([-1.0, 1.0])
    kw = dict(color="0.45", alpha=0.18, lw=0, label=band["label"], zorder=0)
    line = dict(color="0.35", ls=":", lw=1.2, label=band["label"], zorder=0)
    two_sided = math.isfinite(lo) and math.isfinite(hi) and hi > lo
    if band["kind"] == "level":
        if two_sided:
            return ax.axhspan(lo, hi, **kw)
        arts = [ax.axhline(v, **line) for v in (lo, hi) if math.isfinite(v)]
        return arts[0] if arts else None
    s = band["scale"]  # plotted y unit per plotted x unit, per metric unit
    xs = np.linspace(x[0], x[1], 9)
    if two_sided:
        a, b = y0 + lo * s * xs, y0 + hi * s * xs
        return ax.fill_between(xs, np.minimum(a, b), np.maximum(a, b), **kw)
    arts = [ax.plot(xs, y0 + v * s * xs, **line)[0] for v in (lo, hi) if math.isfinite(v)]
    return arts[0] if arts else None


class _Canvas:
    """Figures reused across the plot set, one per panel layout: clearing the artists of an
    existing figure is cheaper than building its axes and ticks anew."""

    def __init__(self):
        self._figs = {}

    def get(self, nrows, ncols):
        key = (nrows, ncols)
        if key not in self._figs:
            from matplotlib.ticker import MaxNLocator

            h = 2.6 * nrows + 0.8  # [in]
            fig, axes = _figure(nrows, ncols, (12.0, h), layout=False)
            from matplotlib.transforms import ScaledTranslation

            below = ScaledTranslation(0.0, -_XLABEL_DROP_PT / 72.0, fig.dpi_scale_trans)
            for row in axes:
                for ax in row:  # fewer tick labels: text is most of the drawing time
                    ax.xaxis.set_major_locator(MaxNLocator(6))
                    ax.yaxis.set_major_locator(MaxNLocator(5))
                    # fixed label places: matplotlib would otherwise measure every tick label of
                    # every panel on each draw to place them
                    ax.xaxis.set_label_coords(0.5, 0.0, transform=ax.transAxes + below)
                    ax.yaxis.set_label_coords(-0.1, 0.5)
                    ax.tick_params(labelsize=8)  # once per figure: it restyles every tick
                    ax.grid(True, alpha=0.3)
            fig.subplots_adjust(left=0.06, right=0.72, bottom=0.5 / h, top=1 - 0.62 / h, wspace=0.22, hspace=0.5)
            self._figs[key] = (fig, axes)
            return fig, axes
        fig, axes = self._figs[key]
        for leg in list(fig.legends):
            leg.remove()
        for row in axes:
            for ax in row:
                for art in list(ax.lines) + list(ax.collections) + list(ax.patches):
                    art.remove()
                if ax.get_legend() is not None:
                    ax.get_legend().remove()
                ax.set_visible(True)
                ax.relim()
                ax.autoscale(True)
        return fig, axes


def _overlay(results, test, cols, fname, out_dir, title, *, delta=False, bands=(), canvas=None):
    """One figure, one panel per column, every model and mode overlaid; returns the path or None."""
    curves = [(k, r, t) for k, r in enumerate(results) for name, t in r.tests.items() if t.test == test]
    cols = [c for c in cols if any(c in row for _, _, t in curves for row in t.rows)]
    if not cols:  # e.g. no stops
        return None
    n = len(cols)
    ncols = 2 if n > 1 else 1
    nrows = math.ceil(n / ncols)
    fig, axes = (canvas or _Canvas()).get(nrows, ncols)
    handles = {}
    for k, col in enumerate(cols):
        ax = axes[k // ncols][k % ncols]
        xs = []
        for i, r, t in curves:
            if not any(col in row for row in t.rows):
                continue
            for x, yy, grp in _curve(t, col, delta=delta):
                lab = f"{r.model} ({t.mode}{', ' + grp if grp else ''})"
                (ln,) = ax.plot(x, yy, MODE_STYLE.get(t.mode, "-"), color=COLOURS[i % len(COLOURS)], lw=1.3,
                                marker="x" if grp == "opposed" else None, ms=4, markevery=2, label=lab)
                handles.setdefault(lab, ln)
                xs.append(x)
        for band in bands:
            if band["test"] == test and band["column"] == col:
                ref = [t for _, _, t in curves if t.mode == band["mode"]]
                y0 = 0.0 if delta or not ref else reference_value(ref[0], col)
                if band["kind"] == "level" and delta and ref:
                    y0r = reference_value(ref[0], col)
                    band = dict(band, lo=band["lo"] - y0r, hi=band["hi"] - y0r)
                art = _draw_band(ax, band, np.concatenate(xs) if xs else np.array([math.nan]), y0)
                if art is not None:
                    handles.setdefault(band["label"], art)
        ax.set_title(_label(col, delta), fontsize=9, y=1.0)  # fixed: no top tick labels to clear
        ax.set_ylabel("")
        ax.set_xlabel(LABELS.get(curves[0][2].x, curves[0][2].x), fontsize=8)
    for k in range(n, nrows * ncols):
        axes[k // ncols][k % ncols].set_visible(False)
    import textwrap

    fig.legend(list(handles.values()), [textwrap.fill(k, 40) for k in handles], loc="upper left",
               bbox_to_anchor=(0.735, 1 - 0.5 / fig.get_figheight()), fontsize=8, frameon=False)
    fig.suptitle(title + (" (change from the reference state)" if delta else ""), fontsize=11, x=0.39,
                 y=1 - 0.12 / fig.get_figheight(), va="top")
    path = out_dir / fname
    _save_png(fig, path)
    return path


def _save_png(fig, path, dpi=None):
    """Write ``fig`` as an RGB PNG at ``dpi`` (default :data:`DPI`): drawn once on its Agg
    canvas, no alpha channel (the report's figures are opaque) and zlib level 1, a third of
    the default level's encode time for a file a few per cent larger."""
    from PIL import Image

    dpi = DPI if dpi is None else dpi
    if fig.dpi != dpi:
        fig.set_dpi(dpi)
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    Image.fromarray(np.ascontiguousarray(rgba[..., :3])).save(path, format="png", compress_level=1,
                                                              dpi=(dpi, dpi))


SPECS = [
    ("bounce", ["toe_deg", "camber_deg", "caster_deg", "track_change_mm"], "bounce_toe_camber_caster.png",
     "Bounce: toe, camber, caster, track change vs wheel travel (+ bump)"),
    ("bounce", ["rig_force_N", "wheel_rate_N_per_mm"], "bounce_wheel_rate.png",
     "Bounce: vertical load and wheel rate vs wheel travel (+ bump)"),
    ("bounce", ["bump_stop_force_N", "rebound_stop_force_N", "bump_stop_wheel_rate_N_per_mm",
                "damper_motion_ratio"], "bounce_stops.png",
     "Bounce: stop forces, the bump stop's share of the wheel rate, damper motion ratio vs wheel travel "
     "(+ bump)"),
    ("bounce", ["roll_centre_height_mm", "kpi_deg", "scrub_radius_mm", "mechanical_trail_mm"],
     "bounce_roll_centre_steer_axis.png", "Bounce: roll centre migration and steer axis vs wheel travel (+ bump)"),
    ("lateral", ["toe_deg", "camber_deg", "wc_dy_mm"], "lateral_toe_camber.png",
     "Lateral force Fy at the contact point (+ toward +y)"),
    ("braking", ["toe_deg", "camber_deg", "wc_dx_mm"], "braking.png",
     "Braking force at the contact point (+ braking, Fx = -value)"),
    ("traction", ["toe_deg", "camber_deg", "wc_dx_mm"], "traction.png",
     "Traction force Fx at the wheel centre (+ forward)"),
    ("aligning", ["toe_deg", "camber_deg"], "aligning.png", "Aligning torque Mz (+ about +z, turning the wheel left)"),
    ("steer", ["toe_deg", "camber_deg", "caster_deg", "kpi_deg"], "steer.png",
     "Steer: rack lock to lock (+ rack to +y)"),
    ("toe_link", ["toe_deg", "camber_deg", "wc_dx_mm", "wc_dy_mm"], "toe_link.png",
     "Toe-link adjustment at design height (+ inner mount toward +y)"),
    ("roll", ["left_toe_deg", "left_camber_deg", "roll_moment_Nm", "right_toe_deg"], "roll.png",
     "Roll: opposite wheel travel at constant total load (+ left wheel up)"),
    ("roll", ["roll_centre_height_mm", "roll_centre_y_mm", "left_camber_ground_deg", "right_camber_ground_deg"],
     "roll_centre.png", "Roll: roll centre (above the ground line, + left) and camber to the ground "
     "(+ left wheel up)"),
    ("axle_steer", ["inner_steer_deg", "outer_steer_deg", "ackermann_outer_steer_deg", "ackermann_error_deg"],
     "axle_steer.png", "Axle steer: inner and outer wheel, Ackermann outer angle and error (+ outer steers more)"),
    ("axle_lateral", ["left_toe_deg", "left_camber_deg", "left_wc_dy_mm", "right_toe_deg"], "axle_lateral.png",
     "Axle lateral force, parallel (both + toward +y) and opposed (both + outward)"),
    ("axle_braking", ["left_toe_deg", "left_wc_dx_mm", "right_toe_deg", "right_wc_dx_mm"], "axle_braking.png",
     "Axle braking force, parallel and opposed (left braking, right driving)"),
]


def standard_plots(results, out_dir, *, delta: bool = False, bands=(), workers=None) -> list:
    """Write the standard K&C plot set for the given :class:`~kcsusp.rig.KCResult` list;
    returns [(title, path)]. ``delta``: every curve as its change from the reference state;
    ``bands``: target bands to shade (dicts from :func:`kcsusp.kc_targets.plot_bands`).
    ``workers``: processes drawing the figures (default: :func:`plot_workers`); see
    :func:`start_standard_plots`."""
    return start_standard_plots(results, out_dir, delta=delta, bands=bands, workers=workers).result()


def plot_workers() -> int:
    """Processes for the plot set: the CPUs this process may use, at most 2 (the figures
    are few; more processes cost more to start than they save), 1 where processes cannot be
    forked (then the figures are drawn in this process)."""
    import multiprocessing as mp
    import os
    import sys

    if not sys.platform.startswith("linux") or "fork" not in mp.get_all_start_methods():
        return 1
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover
        n = os.cpu_count() or 1
    return max(1, min(2, n))


#: the jobs of the plot processes by id: set before they are forked, so they inherit them (the
#: results are not pickled)
_JOBS: dict = {}


def _render(job_id, k):
    results, out_dir, delta, bands = _JOBS[job_id]
    test, cols, fname, title = SPECS[k]
    canvas = _render.canvas = getattr(_render, "canvas", None) or _Canvas()
    p = _overlay(results, test, cols, fname, out_dir, title, delta=delta, bands=bands, canvas=canvas)
    return None if p is None else str(p)


class PlotJob:
    """The plot set being drawn (:func:`start_standard_plots`); :meth:`result` waits for
    it and returns [(title, path)] in the order of :data:`SPECS`."""

    def __init__(self, results, out_dir, delta, bands, workers):
        from pathlib import Path

        self._job = (results, Path(out_dir), delta, tuple(bands))
        self._pool = None
        self._futures = None
        if workers > 1:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            # imported here, once: each forked process would otherwise import them itself
            import matplotlib.backends.backend_agg  # noqa: F401
            import matplotlib.figure  # noqa: F401
            import PIL.Image  # noqa: F401

            # the figures of both panel layouts made here, once, and inherited: building axes
            # and ticks, and matplotlib's first-use caches, would otherwise be paid by each
            _render.canvas = _Canvas()
            for layout in ((2, 2), (1, 2)):
                _render.canvas.get(*layout)
            _JOBS[id(self)] = self._job
            try:
                self._pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("fork"))
                self._futures = [self._pool.submit(_render, id(self), k) for k in range(len(SPECS))]
            except OSError:  # no process to be had: draw them here
                self._close()

    def close(self):
        """Stop the plot processes (figures not yet drawn are dropped); ``result()`` after
        this draws every figure in this process."""
        self._close()

    def _close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = None
        self._futures = None
        _JOBS.pop(id(self), None)

    def result(self) -> list:
        from concurrent.futures.process import BrokenProcessPool
        from pathlib import Path

        paths = None
        if self._futures is not None:
            try:
                paths = [f.result() for f in self._futures]
            except BrokenProcessPool:  # a plot process died (e.g. out of memory): draw them here
                paths = None
            finally:
                self._close()
        if paths is None:
            _JOBS[id(self)] = self._job
            try:
                paths = [_render(id(self), k) for k in range(len(SPECS))]
            finally:
                _JOBS.pop(id(self), None)
        return [(SPECS[k][3], Path(p)) for k, p in enumerate(paths) if p is not None]


def start_standard_plots(results, out_dir, *, delta: bool = False, bands=(), workers=None) -> PlotJob:
    """Start drawing the standard plot set (as :func:`standard_plots`) and return at once:
    with ``workers`` > 1 (default :func:`plot_workers`) the figures are drawn by that many
    forked processes while the caller writes the rest of the report; the returned
    :class:`PlotJob`'s ``result()`` waits for them. With one worker the figures are drawn
    in this process when ``result()`` is called. A plot process that dies is made up for
    in this process; an error raised while plotting is raised by ``result()``."""
    return PlotJob(results, out_dir, delta, bands, plot_workers() if workers is None else int(workers))
