"""K&C report of one corner: bounce sweeps and static load cases, both modes.

Global ISO 8855 frame (x forward, y left, z up). Every output is in mm, N, N*m or deg
with the unit in its column name (CONVENTIONS.md). This module has no physics of its
own: each point is one call of :func:`kcsusp.solve.solve` or
:func:`kcsusp.solve.sweep_wheel_travel`; what it adds is bookkeeping (tables, finite-
difference gradients of the sweep, plots, a text summary). A point that does not converge
stays in the tables with ``converged = False`` and the solver's reason, and the run goes on.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from .conventions import contact_point
from .loads import WheelLoad
from .model import Suspension, load_model

#: bounce sweep: wheel-centre travel from design [mm], positive in bump
BOUNCE_TRAVELS_MM = tuple(float(t) for t in range(-80, 81, 5))
#: half step of the central differences at design [mm]; a finite-difference estimate, not the
#: exact tangent derivative (CONVENTIONS.md checks gradients at +/-0.1 mm)
GRADIENT_HALF_STEP_MM = 5.0
DESIGN_FZ_N = 4000.0  # [N] the vertical load the other load cases sit on

#: static load cases: name -> WheelLoad.from_engineering keywords (N, N*m; at the contact
#: point, traction at the wheel centre)
LOAD_CASES = {
    "Fz2000": dict(fz=2000.0),
    "Fz4000": dict(fz=4000.0),
    "Fz6000": dict(fz=6000.0),
    "Fy+3000": dict(fy=3000.0, fz=DESIGN_FZ_N),
    "Fy-3000": dict(fy=-3000.0, fz=DESIGN_FZ_N),
    "Fx+3000": dict(fx=3000.0, fz=DESIGN_FZ_N),
    "Fx-3000": dict(fx=-3000.0, fz=DESIGN_FZ_N),
    "Mz+200": dict(mz=200.0, fz=DESIGN_FZ_N),
    "Mz-200": dict(mz=-200.0, fz=DESIGN_FZ_N),
    "traction3000": dict(traction=3000.0, fz=DESIGN_FZ_N),
}
REFERENCE_CASE = "Fz4000"

#: outputs of one equilibrium, in column order
OUTPUT_COLUMNS = (
    "wc_x_mm", "wc_y_mm", "wc_z_mm", "wc_dx_mm", "wc_dy_mm", "wc_dz_mm", "toe_deg", "camber_deg",
    "cp_x_mm", "cp_y_mm", "cp_z_mm", "track_change_mm", "spring_length_mm", "spring_force_N",
)
STATUS_COLUMNS = ("converged", "status", "message")
LOAD_COLUMNS = ("fx_N", "fy_N", "fz_N", "mx_Nm", "my_Nm", "mz_Nm", "traction_N", "load_point")


def default_model_path() -> Path:
    """The shipped sample model ``models/five_link.toml``.

    It lives in the repository next to the package (an editable install finds it there);
    a non-editable install does not ship it, so the ``models/`` folder of the current
    directory is tried next. Raises :class:`~kcsusp.errors.InputError` naming both places
    when neither has it.
    """
    import kcsusp
    from .errors import InputError

    candidates = [Path(kcsusp.__file__).resolve().parents[1] / "models" / "five_link.toml",
                  Path.cwd() / "models" / "five_link.toml"]
    for path in candidates:
        if path.is_file():
            return path
    raise InputError("the default model models/five_link.toml was not found (looked in "
                     f"{' and '.join(str(p) for p in candidates)}); give the model file explicitly: "
                     "kcsusp kc MODEL")


# ---------------------------------------------------------------------- one point

class _Design:
    """Design-pose references of a suspension: wheel centre and contact point [m]."""

    def __init__(self, susp: Suspension):
        kin = susp.kinematics(susp.neutral())
        self.wheel_centre = kin.oMf[susp.wheel.centre_frame].translation.copy()
        a = kin.oMi[susp.wheel.joint].rotation @ susp.wheel.spin_axis_local
        self.contact_point = contact_point(self.wheel_centre, a, susp.wheel.radius)
        self.s = susp.s


def point_record(res, design: _Design) -> dict:
    """The outputs of one solve as a flat row (mm, N, deg).

    Track change is the change of ``s * CP_y`` from design [mm], positive outward. A point
    that did not converge gets NaN outputs: its state is not an equilibrium of the inputs
    asked for (its ``message`` says how far the solver got).
    """
    row = {"converged": bool(res.converged), "status": res.status, "message": res.message}
    if not res.converged:
        row.update({c: math.nan for c in OUTPUT_COLUMNS})
        row["rig_force_N"] = math.nan
        return row
    wc = res.wheel_centre
    cp = res.contact_point
    dwc = (wc - design.wheel_centre) * 1e3
    row.update({
        "wc_x_mm": wc[0] * 1e3, "wc_y_mm": wc[1] * 1e3, "wc_z_mm": wc[2] * 1e3,
        "wc_dx_mm": dwc[0], "wc_dy_mm": dwc[1], "wc_dz_mm": dwc[2],
        "toe_deg": math.degrees(res.toe), "camber_deg": math.degrees(res.camber),
        "cp_x_mm": cp[0] * 1e3, "cp_y_mm": cp[1] * 1e3, "cp_z_mm": cp[2] * 1e3,
        "track_change_mm": design.s * (cp[1] - design.contact_point[1]) * 1e3,
        "spring_length_mm": res.spring_length * 1e3, "spring_force_N": res.spring_force,
    })
    rig = res.rig_force
    row["rig_force_N"] = math.nan if rig is None else float(rig)
    return row


# ---------------------------------------------------------------------- tests

def _ticking(values, bar):
    """Yield ``values``, advancing ``bar`` after each one has been used."""
    for v in values:
        yield v
        bar.update(1)


def bounce(susp: Suspension, travels_mm=None, *, bar=None) -> list:
    """Bounce test: the rig holds the wheel centre at each travel [mm], other loads zero.

    Swept outward from design in both directions (each half warm-started point to point
    by :func:`~kcsusp.solve.sweep_wheel_travel`), so every point is reached along the
    branch that passes through the design pose. Rows in ascending travel. Default travels:
    :data:`BOUNCE_TRAVELS_MM`.
    """
    from .solve import sweep_wheel_travel

    travels = sorted(float(t) for t in (BOUNCE_TRAVELS_MM if travels_mm is None else travels_mm))
    up = [t for t in travels if t >= 0.0]
    down = [t for t in reversed(travels) if t < 0.0]
    design = _Design(susp)
    rows = []
    for half in (up, down):
        if not half:
            continue
        seq = _ticking([t * 1e-3 for t in half], bar) if bar is not None else [t * 1e-3 for t in half]
        for t, res in zip(half, sweep_wheel_travel(susp, seq)):
            rows.append({"mode": susp.mode, "wheel_travel_mm": t, **point_record(res, design)})
    rows.sort(key=lambda r: r["wheel_travel_mm"])
    return rows


def load_cases(susp: Suspension, cases=None, *, bar=None) -> list:
    """Static load cases (no rig, rack centred): one row per case with its load and outputs."""
    from .solve import solve

    cases = LOAD_CASES if cases is None else cases
    design = _Design(susp)
    rows = []
    for name, kw in cases.items():
        load = WheelLoad.from_engineering(**kw)
        res = solve(susp, load=load)
        f, m = load.force, load.moment
        rows.append({"case": name, "mode": susp.mode,
                     "fx_N": f[0], "fy_N": f[1], "fz_N": f[2], "mx_Nm": m[0], "my_Nm": m[1], "mz_Nm": m[2],
                     "traction_N": load.traction, "load_point": load.load_point,
                     **point_record(res, design)})
        if bar is not None:
            bar.update(1)
    return rows


def design_gradients(bounce_df, *, half_step_mm=GRADIENT_HALF_STEP_MM):
    """Central differences of the bounce sweep at design, one row per mode.

    Bump steer ``d toe / d z_wc`` [deg/m], camber gain ``d camber / d z_wc`` [deg/m],
    track change rate [mm/m] and wheel rate ``d rig force / d z_wc`` [N/mm], from the
    points at +/- ``half_step_mm``: finite-difference estimates (NaN when either point
    failed or is missing).
    """
    import pandas as pd

    rows = []
    h = half_step_mm
    for mode, g in bounce_df.groupby("mode", sort=False):
        by = g.set_index("wheel_travel_mm")

        def diff(col):
            if h not in by.index or -h not in by.index:
                return math.nan
            return float(by.at[h, col] - by.at[-h, col]) / (2.0 * h)  # per mm

        at0 = by.loc[0.0] if 0.0 in by.index else None
        rows.append({
            "mode": mode,
            "bump_steer_deg_per_m": diff("toe_deg") * 1e3,
            "camber_gain_deg_per_m": diff("camber_deg") * 1e3,
            "track_change_rate_mm_per_m": diff("track_change_mm") * 1e3,
            "wheel_rate_N_per_mm": diff("rig_force_N"),
            "rig_force_at_design_N": math.nan if at0 is None else float(at0["rig_force_N"]),
            "half_step_mm": h,
        })
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------- report

def run_kc(model_path, out_dir, *, quiet: bool = False) -> dict:
    """Run the K&C report of ``model_path`` (hardpoint .toml or .urdf) into ``out_dir``.

    Kinematic and compliant bounce sweeps (-80..+80 mm, 5 mm steps, rig holds the wheel
    centre) and the :data:`LOAD_CASES` in both modes. Writes ``bounce.csv``/``.parquet``,
    ``load_cases.csv``/``.parquet``, ``bounce_toe_camber.png``, ``bounce_rig_force.png``
    and ``summary.txt``. Returns ``{"bounce", "load_cases", "gradients"}`` DataFrames.
    A progress bar goes to stderr unless ``quiet``.
    """
    import pandas as pd
    from tqdm import tqdm

    model_path = Path(model_path)
    out_dir = Path(out_dir)
    models = {mode: load_model(model_path, mode=mode) for mode in ("kinematic", "compliant")}
    total = len(models) * (len(BOUNCE_TRAVELS_MM) + len(LOAD_CASES))
    bounce_rows, case_rows = [], []
    with tqdm(total=total, desc="kcsusp kc", unit="solve", file=sys.stderr, disable=quiet,
              leave=False) as bar:
        for susp in models.values():
            bar.set_postfix_str(f"{susp.mode} bounce")
            bounce_rows += bounce(susp, bar=bar)
            bar.set_postfix_str(f"{susp.mode} load cases")
            case_rows += load_cases(susp, bar=bar)
    bounce_df = pd.DataFrame(bounce_rows, columns=["mode", "wheel_travel_mm", *STATUS_COLUMNS,
                                                   *OUTPUT_COLUMNS, "rig_force_N"])
    cases_df = pd.DataFrame(case_rows, columns=["case", "mode", *LOAD_COLUMNS, *STATUS_COLUMNS,
                                                *OUTPUT_COLUMNS])
    gradients = design_gradients(bounce_df)

    out_dir.mkdir(parents=True, exist_ok=True)
    bounce_df.to_csv(out_dir / "bounce.csv", index=False)
    cases_df.to_csv(out_dir / "load_cases.csv", index=False)
    bounce_df.to_parquet(out_dir / "bounce.parquet", index=False)
    cases_df.to_parquet(out_dir / "load_cases.parquet", index=False)
    plot_bounce(bounce_df, out_dir)
    (out_dir / "summary.txt").write_text(summary_text(model_path, models, bounce_df, cases_df, gradients))
    return {"bounce": bounce_df, "load_cases": cases_df, "gradients": gradients}


def plot_bounce(bounce_df, out_dir) -> None:
    """``bounce_toe_camber.png`` and ``bounce_rig_force.png``: both modes overlaid. Uses the
    Agg canvas directly (no pyplot), so a caller's interactive backend is left alone."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    out_dir = Path(out_dir)
    styles = {"kinematic": dict(color="C0", ls="-", marker="o", ms=3),
              "compliant": dict(color="C3", ls="--", marker="s", ms=3)}

    fig = Figure(figsize=(10, 4.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax_toe, ax_cam = fig.subplots(1, 2, sharex=True)
    for mode, g in bounce_df.groupby("mode", sort=False):
        ax_toe.plot(g["wheel_travel_mm"], g["toe_deg"], label=mode, **styles.get(mode, {}))
        ax_cam.plot(g["wheel_travel_mm"], g["camber_deg"], label=mode, **styles.get(mode, {}))
        _mark_failed(ax_toe, g)
        _mark_failed(ax_cam, g)
    ax_toe.set(xlabel="wheel travel [mm] (+ bump)", ylabel="toe [deg] (+ toe-in)", title="Bump steer")
    ax_cam.set(xlabel="wheel travel [mm] (+ bump)", ylabel="camber [deg] (+ top outboard)", title="Camber")
    for ax in (ax_toe, ax_cam):
        ax.grid(True, alpha=0.4)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.axvline(0.0, color="k", lw=0.6)
        ax.legend()
    fig.suptitle("Bounce: rig holds the wheel centre, other loads zero")
    fig.savefig(out_dir / "bounce_toe_camber.png", dpi=120)

    fig = Figure(figsize=(6, 4.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    for mode, g in bounce_df.groupby("mode", sort=False):
        ax.plot(g["wheel_travel_mm"], g["rig_force_N"], label=mode, **styles.get(mode, {}))
        _mark_failed(ax, g)
    ax.set(xlabel="wheel travel [mm] (+ bump)", ylabel="rig force at wheel centre [N] (+ up)",
           title="Bounce: vertical rig force")
    ax.grid(True, alpha=0.4)
    ax.axvline(0.0, color="k", lw=0.6)
    ax.legend()
    fig.savefig(out_dir / "bounce_rig_force.png", dpi=120)


def _mark_failed(ax, g):
    failed = g[~g["converged"].astype(bool)]
    for t in failed["wheel_travel_mm"]:
        ax.axvline(t, color="r", lw=0.8, alpha=0.5, ls=":")


def summary_text(model_path, models: dict, bounce_df, cases_df, gradients) -> str:
    """The human-readable ``summary.txt``."""
    import pandas as pd

    lines = ["kcsusp K&C report", "=================", f"model file: {model_path}"]
    lines += [f"  {s.describe()}" for s in models.values()]
    lines += ["", "Frame ISO 8855 (x forward, y left, z up). Toe + toe-in, camber + top outboard, "
              "wheel travel + bump,", "track change = change of s*CP_y (+ outward). Loads at the contact "
              "point (moving with the pose), traction at the wheel centre.", ""]

    h = GRADIENT_HALF_STEP_MM
    lines += ["Gradients at design (bounce test: rig holds the wheel-centre height, other loads zero)",
              f"  finite-difference estimates: central difference of the sweep points at +/-{h:g} mm,",
              "  not the exact tangent derivative (its error grows with the curvature of the curve, as h^2)"]
    g = gradients.set_index("mode")
    hdr = f"  {'':<11}{'bump steer':>15}{'camber gain':>15}{'track change':>15}{'wheel rate':>13}{'rig force @0':>15}"
    units = f"  {'':<11}{'[deg/m]':>15}{'[deg/m]':>15}{'[mm/m]':>15}{'[N/mm]':>13}{'[N]':>15}"
    lines += [hdr, units]
    for mode, r in g.iterrows():
        lines.append(f"  {mode:<11}{r['bump_steer_deg_per_m']:>15.3f}{r['camber_gain_deg_per_m']:>15.3f}"
                     f"{r['track_change_rate_mm_per_m']:>15.2f}{r['wheel_rate_N_per_mm']:>13.3f}"
                     f"{r['rig_force_at_design_N']:>15.1f}")
    lines += ["  (wheel rate = d rig force / d wheel travel, tyre excluded; the compliant gradients are taken",
              "   at the design wheel-centre height, where the rig force is the 'rig force @0' column)", ""]

    lines += ["Load cases (no rig, rack centred; outputs in mm and deg, deltas against the same mode's "
              f"{REFERENCE_CASE} case)"]
    lines += [_indent(_case_table(cases_df)), ""]

    failed = pd.concat([
        bounce_df.loc[~bounce_df["converged"], ["mode", "wheel_travel_mm", "status", "message"]]
        .assign(point=lambda d: d["wheel_travel_mm"].map(lambda t: f"bounce {t:+g} mm")),
        cases_df.loc[~cases_df["converged"], ["mode", "case", "status", "message"]]
        .assign(point=lambda d: "load case " + d["case"]),
    ], ignore_index=True)
    n_points = len(bounce_df) + len(cases_df)
    lines.append(f"Failed points: {len(failed)} of {n_points}")
    for _, r in failed.iterrows():
        lines.append(f"  {r['mode']:<10} {r['point']:<24} {r['status']}: {r['message']}")
    if failed.empty:
        lines.append("  none")
    return "\n".join(lines) + "\n"


def _case_table(cases_df) -> str:
    ref = cases_df[cases_df["case"] == REFERENCE_CASE].set_index("mode")
    rows = []
    for _, r in cases_df.iterrows():
        base = ref.loc[r["mode"]] if r["mode"] in ref.index else None
        d = (lambda c: r[c] - base[c]) if base is not None else (lambda c: math.nan)
        rows.append({
            "case": r["case"], "mode": r["mode"], "ok": "yes" if r["converged"] else "NO",
            "wc_dx_mm": r["wc_dx_mm"], "wc_dy_mm": r["wc_dy_mm"], "wc_dz_mm": r["wc_dz_mm"],
            "toe_deg": r["toe_deg"], "camber_deg": r["camber_deg"],
            "d_toe_deg": d("toe_deg"), "d_camber_deg": d("camber_deg"),
            "track_change_mm": r["track_change_mm"], "spring_force_N": r["spring_force_N"],
        })
    import pandas as pd

    table = pd.DataFrame(rows)
    fmt = {c: _fixed(4) for c in ("toe_deg", "camber_deg", "d_toe_deg", "d_camber_deg")}
    fmt.update({c: _fixed(3) for c in ("wc_dx_mm", "wc_dy_mm", "wc_dz_mm", "track_change_mm")})
    fmt["spring_force_N"] = _fixed(1)
    return table.to_string(index=False, formatters=fmt, na_rep="nan")


def _fixed(digits: int):
    """Fixed-point formatter that prints a value rounding to zero as 0, not -0."""
    return lambda x: "nan" if not math.isfinite(x) else f"{round(x, digits) + 0.0:.{digits}f}"


def _indent(text: str, n: int = 2) -> str:
    return "\n".join(" " * n + line for line in text.splitlines())
