"""The K&C report's writing: round-off written as 0 in the sweep tables, the plot set drawn
in parallel equal to the one drawn in one process, and the cached text rasterisation equal
to matplotlib's own text drawing. Synthetic sweeps (no solve): these test the writing only."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from kcsusp import kc, plots, rig


def _sweep(model="m", mode="compliant", n=9, toe_tiny=5e-31, small=1e-6):
    x = np.linspace(-80.0, 80.0, n)
    rows = []
    for i, xi in enumerate(x):
        rows.append({"converged": True, "status": "ok", "message": "converged", "wheel_travel_mm": float(xi),
                     # order 1 with one round-off value at the reference point
                     "toe_deg": toe_tiny if xi == 0.0 else 0.01 * xi + 0.3,
                     "camber_deg": -0.02 * xi if xi != 0.0 else -0.0,
                     # genuinely small everywhere: kept
                     "caster_deg": small * (1.0 + 0.1 * i),
                     "track_change_mm": 0.05 * xi if i != 2 else math.nan,
                     "rig_force_N": 4000.0 + 30.0 * xi, "wheel_rate_N_per_mm": 30.0 + 0.01 * xi,
                     "case": f"p{i}"})
    return rig.TestResult(f"bounce_{mode}", "bounce", mode, model, "wheel_travel_mm", rows)


def _result(model="m"):
    r = rig.KCResult(model, "synthetic sweep")
    for mode in kc.MODES:
        r.tests[f"bounce_{mode}"] = _sweep(model, mode)
    return r


def test_round_off_rule():
    """5e-31 beside values of order 1 is written 0, -0 becomes +0; a column whose values are
    all ~1e-6 (real, small) is kept exactly; nan stays nan; other dtypes untouched."""
    df = pd.DataFrame({"a": [1.0, 5e-31, -0.7, math.nan], "b": [1e-6, 1.1e-6, -1.3e-6, 1.2e-6],
                       "c": [-0.0, 2.0, 3.0, 4.0], "n": [1, 2, 3, 4], "s": ["x", "y", "z", "w"],
                       "edge": [1.0, 0.99e-12, 1.01e-12, 0.0]})
    out = kc.zero_round_off(df.copy())
    assert out["a"].tolist()[:3] == [1.0, 0.0, -0.7] and math.isnan(out["a"].iloc[3])
    assert out["b"].tolist() == df["b"].tolist()
    assert not np.signbit(out["c"].iloc[0])
    assert out["n"].tolist() == [1, 2, 3, 4] and out["s"].tolist() == ["x", "y", "z", "w"]
    # the threshold is TABLE_ZERO_RELATIVE x the column's largest magnitude (1.0 here)
    assert kc.TABLE_ZERO_RELATIVE == 1e-12
    assert out["edge"].tolist() == [1.0, 0.0, 1.01e-12, 0.0]


def test_tables_write_round_off_as_zero(tmp_path):
    """In the written CSV and Parquet the round-off toe at the reference point reads 0, the
    small caster column reads its values, and both files hold the same numbers."""
    written = kc._tables([_result("one"), _result("two")], tmp_path)
    assert written == ["bounce_compliant", "bounce_kinematic"]
    csv = pd.read_csv(tmp_path / "tables" / "bounce_compliant.csv")
    pq = pd.read_parquet(tmp_path / "tables" / "bounce_compliant.parquet")
    assert list(csv.columns) == list(pq.columns) and csv.columns[0] == "model"
    assert csv["model"].tolist() == ["one"] * 9 + ["two"] * 9
    at0 = csv["wheel_travel_mm"] == 0.0
    assert (csv.loc[at0, "toe_deg"] == 0.0).all() and (pq.loc[at0, "toe_deg"] == 0.0).all()
    expect = [1e-6 * (1.0 + 0.1 * i) for i in range(9)] * 2
    np.testing.assert_array_equal(csv["caster_deg"].to_numpy(), expect)  # CSV round-trips doubles
    np.testing.assert_array_equal(pq["caster_deg"].to_numpy(), expect)
    num = csv.select_dtypes("number").columns
    np.testing.assert_array_equal(csv[num].to_numpy(float), pq[num].to_numpy(float))
    assert pq["converged"].dtype == bool and pq["case"].tolist() == csv["case"].tolist()
    assert csv["track_change_mm"].isna().sum() == 2  # a missing value stays missing


def _pixels(path):
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def test_parallel_plot_set_equals_serial(tmp_path):
    """Two forked plot processes write the same files, pixel for pixel, in the same order,
    as drawing them in this process; the PNGs are opaque RGB at 100 dpi."""
    results = [_result("one"), _result("two")]
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    serial = plots.standard_plots(results, tmp_path / "a", workers=1)
    parallel = plots.standard_plots(results, tmp_path / "b", workers=2)
    assert [(t, p.name) for t, p in serial] == [(t, p.name) for t, p in parallel]
    assert {p.name for _, p in serial} == {"bounce_toe_camber_caster.png", "bounce_wheel_rate.png"}
    for (_, a), (_, b) in zip(serial, parallel):
        assert np.array_equal(_pixels(a), _pixels(b))
        im = Image.open(a)
        assert im.mode == "RGB" and round(im.info["dpi"][0]) == plots.DPI >= 100
        assert im.size[0] == 12 * plots.DPI and im.size[1] in (340, 600)  # 12 in wide; 1 or 2 rows


def test_plot_job_draws_here_when_the_pool_breaks(tmp_path, monkeypatch):
    """A plot process that dies is made up for in this process: the files are all there."""
    from concurrent.futures.process import BrokenProcessPool

    job = plots.start_standard_plots([_result()], tmp_path, workers=2)

    class Broken:
        def result(self):
            raise BrokenProcessPool("a plot process died")

    job._close()
    job._pool, job._futures = None, [Broken()]
    figs = job.result()
    assert [p.name for _, p in figs] == ["bounce_toe_camber_caster.png", "bounce_wheel_rate.png"]
    assert all(p.stat().st_size > 5000 for _, p in figs)


def test_cached_text_matches_matplotlib_text():
    """The cached text bitmaps draw what matplotlib's own text drawing draws: in the region
    of each text (a title, an x label; a rotated label is left to matplotlib) the same ink to 3 % at the same
    place to 1.5 px (whole-string rasterising places glyphs to the pixel, matplotlib 3.11 to
    the sub-pixel: they differ by under a pixel), and the cache is in use on this matplotlib."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    def draw(canvas_class):
        fig = Figure(figsize=(4, 2), dpi=100)
        canvas_class(fig)
        ax = fig.add_axes((0.15, 0.3, 0.8, 0.55))
        ax.plot([0, 1], [0, 1])
        ax.set_title("toe [deg], + toe-in", fontsize=9)
        ax.set_xlabel("wheel travel [mm], + bump", fontsize=8)
        fig.text(0.02, 0.5, "rotated", rotation=90)
        fig.canvas.draw()
        return 255.0 - np.asarray(fig.canvas.buffer_rgba())[..., :3].mean(axis=2)

    plots._TEXT_BITMAPS.clear()
    ours = draw(plots._canvas_class())
    assert len(plots._TEXT_BITMAPS) >= 3, "the text cache is in use"
    stock = draw(FigureCanvasAgg)

    def ink(z):
        yy, xx = np.indices(z.shape)
        w = z.sum()
        return w, (yy * z).sum() / w, (xx * z).sum() / w

    for region in (np.s_[5:30, 60:], np.s_[150:200, 60:], np.s_[:, 0:25]):  # title, x label, rotated
        (wa, ya, xa), (wb, yb, xb) = ink(ours[region]), ink(stock[region])
        assert wb > 1000, "the region holds text"
        assert wa == pytest.approx(wb, rel=0.03)
        assert abs(ya - yb) < 1.5 and abs(xa - xb) < 1.5
    assert np.array_equal(ours[:, 0:25], stock[:, 0:25])  # the rotated label: matplotlib's own


def test_view_packer_writes_meshcat_bytes():
    """The 3D view's commands packed by the compiled msgpack are byte for byte what meshcat's
    own umsgpack packs (the page decodes them): every command of a corner's static scene."""
    umsgpack = pytest.importorskip("umsgpack")
    from conftest import FIVE_LINK_TOML
    from kcsusp import viz
    from kcsusp.model import load_model

    v = viz.build_view(load_model(FIVE_LINK_TOML, mode="compliant"))
    cmds = v.vis.window.commands
    assert len(cmds) > 10
    for c in cmds:
        assert viz._packb(c.lower()) == umsgpack.packb(c.lower())
