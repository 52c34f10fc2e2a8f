"""What the K&C report page shows besides the metrics: the inputs (hardpoints and their
change between models, springs, bushings, tyre, vehicle, reference state), comparison
plots (colour = model, line style = mode, legend outside, change from the reference state),
targets from the optimiser's targets file (pass/fail, bands on the plots) and the wheel
rate split by contributor."""

import copy
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import kcsusp
from kcsusp import kc, kc_inputs, kc_targets, plots
from kcsusp.axle import load_axle
from kcsusp.conventions import rotation_zyx
from kcsusp.linearize import Linearization, wheel_rate_split
from kcsusp.loads import WheelLoad
from kcsusp.shipped import model_path
from kcsusp.solve import solve
from kcsusp.targets import targets_from_dict

FIVE = model_path("five_link")
# the report's targets, their pass/fail pattern and the moved hardpoint were set on the
# five-link's original layout (the shipped one has since moved its spring, toe link and
# upper inner points): the report fixture runs on that copy
FIVE_ORIG = Path(__file__).resolve().parent / "data" / "five_link_original_layout.toml"
ORIG = "five_link_original_layout"

TARGETS = """
[[target]]
output = "bump_steer"          # compliant: -24.4 deg/m on the original layout
band = [-30.0, -20.0]
[[target]]
output = "lateral_force_steer" # compliant: -0.103 deg/kN
band = [0.0, 0.05]
[[target]]
output = "wheel_rate"          # compliant: 30.3 N/mm
band = [25.0, 40.0]
sense = "at_least"
[[target]]
output = "camber_gain"
mode = "kinematic"             # -1.0 deg/m
band = [-2.0, 0.0]
[[target]]
output = "toe_deg"             # an equilibrium output under a load, as the optimiser reads it
load = { fz = 5000.0 }
goal = -0.925
weight = 0.1
"""


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    d = tmp_path_factory.mktemp("page")
    moved = d / "moved.toml"
    text = FIVE_ORIG.read_text()
    text = text.replace("tierod_inner      = [-150.0, 330.0, 20.0]", "tierod_inner      = [-149.0, 332.0, 17.0]")
    text = text.replace(f'name = "{ORIG}"', 'name = "five_link_moved"')
    assert "[-149.0, 332.0, 17.0]" in text and 'name = "five_link_moved"' in text
    moved.write_text(text)
    tfile = d / "targets.toml"
    tfile.write_text(TARGETS)
    out = d / "report"
    results = kc.run_kc([FIVE_ORIG, moved], out, tests=("bounce", "lateral", "braking", "traction", "aligning", "roll"),
                         quiet=True, targets=tfile)
    return out, results


def test_input_tables_match_the_file(report):
    out, _ = report
    hp = pd.read_csv(out / "inputs" / "hardpoints.csv")
    wc = hp[(hp.model == ORIG) & (hp.hardpoint == "wheel_centre")].iloc[0]
    assert (wc.x_mm, wc.y_mm, wc.z_mm) == (0.0, 750.0, 0.0)
    b = pd.read_csv(out / "inputs" / "bushings.csv").set_index(["model", "bushing"])
    row = b.loc[(ORIG, "lower_rear_inner")]
    assert (row.k_x_N_per_mm, row.k_y_N_per_mm, row.k_z_N_per_mm) == (3200.0, 420.0, 250.0)
    assert (row.k_rx_Nmm_per_rad, row.k_ry_Nmm_per_rad, row.k_rz_Nmm_per_rad) == (16000.0, 3000.0, 3000.0)
    assert row.orientation_z_deg == row.orientation_y_deg == row.orientation_x_deg == 0.0
    sp = pd.read_csv(out / "inputs" / "springs.csv").set_index(["model", "element"])
    assert sp.loc[(ORIG, "spring"), "rate"] == "90.0"
    assert float(sp.loc[(ORIG, "anti_roll_bar"), "rate"]) == 400000.0  # N*mm/rad as written
    veh = pd.read_csv(out / "inputs" / "vehicle.csv").set_index(["model", "key"])
    assert float(veh.loc[(ORIG, "wheelbase"), "value"]) == 2800.0
    w = pd.read_csv(out / "inputs" / "wheel.csv").iloc[0]
    assert (w.radius_mm, w.tyre_rate_N_per_mm) == (330.0, 250.0)


def test_hardpoint_delta_names_only_the_moved_point(report):
    out, _ = report
    d = pd.read_csv(out / "inputs" / "hardpoint_delta.csv")
    assert list(d.hardpoint) == ["tierod_inner"]
    r = d.iloc[0]
    assert (r.model, r.dx_mm, r.dy_mm, r.dz_mm) == ("five_link_moved", 1.0, 2.0, -3.0)
    assert r.moved_mm == pytest.approx(math.sqrt(14.0), rel=1e-11)  # tables keep 12 significant digits


def test_reference_state_is_the_bounce_point_at_design_height(report):
    """Kinematic mode: the rig force at design height is the file's design load (4000 N)."""
    out, results = report
    ref = pd.read_csv(out / "inputs" / "reference_state.csv").set_index(["model", "mode"])
    assert ref.loc[(ORIG, "kinematic"), "vertical_load_N"] == pytest.approx(4000.0, rel=1e-9)
    assert ref.loc[(ORIG, "kinematic"), "wc_z_mm"] == pytest.approx(0.0, abs=1e-9)
    comp = ref.loc[(ORIG, "compliant"), "vertical_load_N"]
    assert 3000.0 < comp < 5000.0  # what the bushings make of the design load


def test_bushing_orientation_round_trip():
    for angles in ([10.0, -20.0, 30.0], [0.0, 0.0, 0.0], [-170.0, 45.0, 5.0]):
        R = rotation_zyx(np.radians(angles))
        assert np.allclose(kc_inputs._zyx_deg(R), angles, atol=1e-12)


def test_targets_pass_and_fail(report):
    out, results = report
    m = pd.read_csv(out / "metrics.csv")
    row = lambda name, mode: m[(m.metric == name) & (m["mode"] == mode)].iloc[0]  # noqa: E731
    for model in (ORIG, "five_link_moved"):
        bs = row("bump_steer", "compliant")
        assert (-30.0 <= bs[f"value:{model}"] <= -20.0) == bool(bs[f"pass:{model}"])
        assert bool(bs[f"pass:{model}"])  # -24.4 deg/m: inside
        lfs = row("lateral_force_steer", "compliant")
        assert lfs[f"value:{model}"] < 0.0 and not bool(lfs[f"pass:{model}"])  # below the band
        assert bool(row("wheel_rate", "compliant")[f"pass:{model}"])  # at_least 25: 30 N/mm
        assert bool(row("camber_gain", "kinematic")[f"pass:{model}"])
        assert pd.isna(row("bump_steer", "kinematic")[f"pass:{model}"])  # no target there
    # the load target is evaluated as the optimiser does: the equilibrium under 5 kN
    toe = m[(m.metric == "toe_deg") & (m.test == "targets")].iloc[0]
    eq = solve(kcsusp.load_model(FIVE_ORIG, mode="compliant"), load=WheelLoad.from_engineering(fz=5000.0))
    assert toe[f"value:{ORIG}"] == pytest.approx(eq.to_dict()["toe_deg"], abs=1e-9)
    assert not bool(toe[f"pass:{ORIG}"])  # -0.938 vs -0.925 +/- 1e-4
    summary = (out / "summary.txt").read_text()
    assert "targets: 5 on 2 model(s): 4 of 10 not met" in summary  # lateral force steer and toe, on both
    html = (out / "report.html").read_text()
    assert "<h2>Targets</h2>" in html and "FAIL" in html


def test_target_verdicts_at_the_edges():
    p = targets_from_dict({"target": [
        {"output": "a", "band": [1.0, 2.0]},
        {"output": "a", "band": [1.0, 2.0], "sense": "at_most"},
        {"output": "a", "band": [1.0, 2.0], "sense": "at_least"},
        {"output": "a", "goal": 1.5, "weight": 1.0},  # tolerance 1e-3
    ]})
    t_band, t_most, t_least, t_goal = p.targets
    assert kc_targets.passes(t_band, 1.0) and kc_targets.passes(t_band, 2.0) and not kc_targets.passes(t_band, 2.0001)
    assert kc_targets.passes(t_most, -100.0) and not kc_targets.passes(t_most, 2.1)
    assert kc_targets.passes(t_least, 100.0) and not kc_targets.passes(t_least, 0.9)
    assert kc_targets.passes(t_goal, 1.5009) and not kc_targets.passes(t_goal, 1.502)
    assert not kc_targets.passes(t_band, math.nan)
    assert kc_targets.limits(t_most) == (-math.inf, 2.0) and kc_targets.limits(t_least) == (1.0, math.inf)


def test_unknown_target_output_is_one_line_error(tmp_path, capsys):
    from kcsusp.cli import main

    t = tmp_path / "t.toml"
    t.write_text('[[target]]\noutput = "no_such_metric"\nload = { fz = 4000.0 }\ngoal = 1.0\n')
    code = main(["kc", str(FIVE), "--tests", "bounce", "--no-plots", "--quiet", "--out", str(tmp_path / "r"),
                 "--targets", str(t)])
    err = capsys.readouterr().err.strip()
    assert code != 0 and "no_such_metric" in err and "\n" not in err


def _fig(canvas):
    return [f for f, _ in canvas._figs.values()][-1]


def test_bands_drawn_where_the_metric_lives(report):
    """The bump-steer band is the wedge of slopes through the compliant reference point."""
    _, results = report
    p = targets_from_dict({"target": [{"output": "bump_steer", "band": [-30.0, -20.0]}]})
    rows = kc_targets.evaluate(p, results[:1], [{}])
    bands = kc_targets.plot_bands(p, rows)
    canvas = plots._Canvas()
    import tempfile
    from pathlib import Path

    d = Path(tempfile.mkdtemp())
    plots._overlay(results[:1], "bounce", ["toe_deg", "camber_deg"], "x.png", d, "t", bands=bands, canvas=canvas)
    ax = _fig(canvas).axes[0]
    polys = [c for c in ax.collections if c.get_label().startswith("target")]
    assert len(polys) == 1
    verts = polys[0].get_paths()[0].vertices
    t = results[0].tests["bounce_compliant"]
    y0 = plots.reference_value(t, "toe_deg")
    at = np.unique(np.round(verts[np.isclose(verts[:, 0], 80.0)][:, 1], 12))
    assert list(at) == pytest.approx(sorted([y0 - 30e-3 * 80.0, y0 - 20e-3 * 80.0]), abs=1e-11)


@pytest.mark.parametrize("metric", sorted(kc_targets.PLOT_BANDS))
def test_band_scales_match_the_curves(report, metric):
    """Each band's place and scale: the plotted curve's slope at the reference state is the
    metric times the scale (a slope metric), or its value there is the metric (a level),
    on the compliant curves. Central differences of the sweep (one-sided where the sweep
    starts at zero); 30 %: a wrong scale is 10x off, a wrong sign 200 %."""
    _, results = report
    test, col, kind, scale = kc_targets.PLOT_BANDS[metric]
    r = results[0]
    t = r.tests.get(f"{test}_compliant")
    assert t is not None, f"{test} is one of the report's tests"
    value = r.metric(metric, "compliant").value  # every banded metric is in the report
    x = np.array([row[t.x] for row in t.rows], float)
    y = t.column(col)
    i0 = int(np.argmin(np.abs(x)))
    if kind == "level":
        assert y[i0] == pytest.approx(value, rel=0.3, abs=1e-6)
        return
    lo, hi = (i0 - 1, i0 + 1) if i0 > 0 else (i0, i0 + 1)
    slope = (y[hi] - y[lo]) / (x[hi] - x[lo])
    assert slope == pytest.approx(value * scale, rel=0.3, abs=1e-9)


def test_plot_style_colour_model_style_mode_legend_outside(report):
    _, results = report
    canvas = plots._Canvas()
    import tempfile
    from pathlib import Path

    plots._overlay(results, "bounce", ["toe_deg", "camber_deg"], "x.png", Path(tempfile.mkdtemp()), "t", canvas=canvas)
    fig = _fig(canvas)
    ax = fig.axes[0]
    by_model = {}
    for ln in ax.lines:
        model, mode = re.match(r"(\S+) \((\w+)", ln.get_label()).groups()
        by_model.setdefault(model, set()).add(ln.get_color())
        assert ln.get_linestyle() == ("-" if mode == "compliant" else "--")
    assert len(by_model) == 2 and all(len(c) == 1 for c in by_model.values())
    assert by_model[ORIG] != by_model["five_link_moved"]
    assert all(a.get_legend() is None for a in fig.axes) and len(fig.legends) == 1
    fig.canvas.draw()
    leg = fig.legends[0].get_window_extent()
    assert leg.x0 > max(a.get_window_extent().x1 for a in fig.axes if a.get_visible())
    assert "+ toe-in" in ax.get_title()


def test_delta_curves_start_at_zero(report):
    _, results = report
    for t in results[0].tests.values():
        if t.test not in ("bounce", "lateral", "braking", "traction", "aligning"):
            continue
        for x, y, _ in plots._curve(t, "toe_deg", delta=True):
            assert y[np.argmin(np.abs(x))] == 0.0
            full = t.column("toe_deg")
            assert np.allclose(y + plots.reference_value(t, "toe_deg"), full, equal_nan=True)


def test_delta_plots_written(tmp_path):
    from kcsusp.cli import main

    code = main(["kc", str(FIVE), "--tests", "bounce", "--delta", "--quiet", "--out", str(tmp_path / "r")])
    assert code == 0
    assert (tmp_path / "r" / "bounce_toe_camber_caster.png").stat().st_size > 5000
    assert "change from the reference state" in (tmp_path / "r" / "report.html").read_text()


# ---------------------------------------------------------------------- wheel rate split

def _split_and_rate(susp, corner=None):
    if susp.is_axle:
        eq = solve(susp, load={c.name: WheelLoad.from_engineering(fz=c.design_load) for c in susp.corners})
    else:
        eq = solve(susp, load=WheelLoad.from_engineering(fz=susp.corners[0].design_load))
    assert eq.converged, eq.message
    C = Linearization(eq, corner=corner).compliance_matrix()
    i = 2 if corner in (None, "left") else 8
    return wheel_rate_split(eq, corner=corner), 1.0 / C[i, i]


@pytest.mark.parametrize("name", ["five_link", "double_wishbone", "macpherson"])
@pytest.mark.parametrize("mode", ["kinematic", "compliant"])
def test_wheel_rate_parts_sum_to_the_wheel_rate(name, mode):
    """u^T H u over the parts of the tangent is 1 / C_zz from the independent compliance
    solve: 1e-9 relative (both are one LU solve of the same KKT matrix, round-off ~1e-14)."""
    parts, rate = _split_and_rate(kcsusp.load_model(model_path(name), mode=mode))
    total = sum(v for _, _, v in parts)
    assert total == pytest.approx(rate, rel=1e-9)
    kinds = {k for _, k, _ in parts}
    assert "spring" in kinds
    assert ("bushing" in kinds) == (mode == "compliant")


def test_wheel_rate_split_on_the_axle_shows_the_bar():
    parts, rate = _split_and_rate(load_axle(FIVE, mode="compliant"), corner="left")
    assert sum(v for _, _, v in parts) == pytest.approx(rate, rel=1e-9)
    bar = [v for n, k, v in parts if k == "anti_roll_bar"]
    assert len(bar) == 1 and bar[0] > 0.0  # one wheel moving twists the bar


def test_stiff_bushing_carries_more_than_the_spring(tmp_path):
    """The lower rear inner bushing of the five-link with 3000x its rotational rates (a
    pivot bushing near-locked in torsion): it carries more of the wheel rate than the
    spring, and the parts still sum exactly."""
    text = FIVE.read_text().replace("[bushings.lower_rear_inner]\nk_trans = [3200.0, 420.0, 250.0]\n"
                                    "k_rot   = [16000.0, 3000.0, 3000.0]",
                                    "[bushings.lower_rear_inner]\nk_trans = [3200.0, 420.0, 250.0]\n"
                                    "k_rot   = [48000000.0, 9000000.0, 9000000.0]")
    assert "48000000.0" in text
    f = tmp_path / "stiff.toml"
    f.write_text(text)
    parts, rate = _split_and_rate(kcsusp.load_model(f, mode="compliant"))
    share = {n: v for n, _, v in parts}
    assert share["lower_rear_inner"] > share["spring"] > 0.0
    assert sum(share.values()) == pytest.approx(rate, rel=1e-9)


def test_wheel_rate_parts_in_the_report(report):
    out, results = report
    m = pd.read_csv(out / "metrics.csv")
    for mode in ("kinematic", "compliant"):
        parts = m[(m["mode"] == mode) & m.metric.str.startswith("wheel_rate_part.")]
        rate = m[(m["mode"] == mode) & (m.metric == "wheel_rate")].iloc[0]
        for model in (ORIG, "five_link_moved"):
            assert parts[f"value:{model}"].sum() == pytest.approx(rate[f"value:{model}"], rel=1e-9)
    assert "Wheel rate by contributor" in (out / "report.html").read_text()


def test_every_panel_and_figure_states_its_sign_convention():
    """Each plotted quantity's title says more than name and unit (its sign or its
    definition), and so does each figure's input (the x axis)."""
    for test, cols, _, title in plots.SPECS:
        for col in cols:
            label = plots.LABELS[col]
            assert "]" in label and label.split("]", 1)[1].strip(" ,"), col
        assert "(" in title, title
