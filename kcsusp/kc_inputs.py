"""The inputs of a K&C report, as tables: hardpoints (and their change between the models
of a comparison), springs and anti-roll bar, bushings (rates and orientation), tyre and
wheel, rack, vehicle data, and the reference state of each mode (its vertical load and
pose).

Each table is a list of row dicts with unit-suffixed keys (mm, N, N/mm, N*mm/rad, deg;
global ISO 8855 frame, x forward, y left, z up, the side the file builds). A hardpoint file
(.toml) gives every table as written; a kcsusp URDF gives what the model holds (hardpoints
at its neutral pose, bushing rates, spring rate and free length, wheel radius).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

#: what each mode means, for the report page
MODE_TEXT = {
    "kinematic": "kinematic: rigid links and ideal joints, bushings locked; only the spring (and the anti-roll "
                 "bar on the axle) deflects",
    "compliant": "compliant: every bushing a linear 6-DoF spring at its hardpoint (rates and orientation below); "
                 "the links rigid",
}

#: the tables in report order: name -> title
TITLES = {
    "hardpoints": "Hardpoints [mm]",
    "hardpoint_delta": "Hardpoint change against the first model [mm]",
    "springs": "Spring, anti-roll bar, rack",
    "bushings": "Bushings: rates in the bushing frame, its orientation to global (ZYX Euler angles)",
    "wheel": "Wheel and tyre",
    "vehicle": "Vehicle data",
    "reference_state": "Reference state of each mode (wheel centre at design height, rack centred, no other load)",
}

_VEHICLE_UNITS = {"wheelbase": ("mm", 1e3), "cg_height": ("mm", 1e3), "track": ("mm", 1e3),
                  "rack_ratio": ("mm/rad", 1e3)}


def _zyx_deg(R) -> tuple:
    """ZYX Euler angles [deg] of a rotation ``R = Rz(z) Ry(y) Rx(x)`` (the file's
    ``orientation_zyx``)."""
    R = np.asarray(R, float)
    y = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    z = math.atan2(R[1, 0], R[0, 0])
    x = math.atan2(R[2, 1], R[2, 2])
    return tuple(math.degrees(a) + 0.0 for a in (z, y, x))


def _clean(v: float) -> float:
    """Round-off of a unit conversion removed (12 significant digits), -0 as 0."""
    return float(f"{v:.12g}") + 0.0


def model_inputs(path, corner) -> dict:
    """The input tables of one model file ``path``; ``corner`` is its loaded
    :class:`~kcsusp.model.Suspension` (any mode). Returns ``{table: [row, ...]}``."""
    path = Path(path)
    name = corner.name
    if path.suffix.lower() == ".toml":
        from .spec import load_spec

        spec = load_spec(path)
        return _from_spec(name, spec)
    return _from_model(name, corner)


def _from_spec(name, spec) -> dict:
    out = {k: [] for k in ("hardpoints", "springs", "bushings", "wheel", "vehicle")}
    for hp, p in spec.hardpoints.items():
        out["hardpoints"].append({"model": name, "hardpoint": hp, "x_mm": _clean(p[0] * 1e3),
                                  "y_mm": _clean(p[1] * 1e3), "z_mm": _clean(p[2] * 1e3)})
    sp = spec.spring
    sizing = ("design_load_N", sp.design_load) if sp.design_load is not None else \
        ("free_length_mm", sp.free_length * 1e3) if sp.free_length is not None else ("preload_N", sp.preload)
    out["springs"].append({"model": name, "element": "spring", "on": sp.body,
                           "rate": "table" if sp.rate is None else _clean(sp.rate * 1e-3), "rate_unit": "N/mm",
                           "sizing": sizing[0], "sizing_value": _clean(sizing[1])})
    arb = spec.extra.get("anti_roll_bar")
    if arb:
        out["springs"].append({"model": name, "element": "anti_roll_bar", "on": arb.get("point", "spring_lower"),
                               "rate": _clean(arb["rate"] * 1e3), "rate_unit": "N*mm/rad",
                               "sizing": "lever_mm", "sizing_value": _clean(arb["lever"] * 1e3)})
    rk = spec.rack
    out["springs"].append({"model": name, "element": "rack", "on": "rack",
                           "rate": "rigid" if rk.stiffness is None else _clean(rk.stiffness * 1e-3),
                           "rate_unit": "" if rk.stiffness is None else "N/mm",
                           "sizing": "travel_limit_mm", "sizing_value": _clean(rk.travel_limit * 1e3)})
    for b in spec.bushings.values():
        out["bushings"].append(_bushing_row(name, b.name, b.k_trans, b.k_rot, b.rotation,
                                            ", ".join(sorted(b.tables)) if b.tables else ""))
    w = spec.wheel
    out["wheel"].append({"model": name, "side": spec.side, "radius_mm": _clean(w.radius * 1e3),
                         "tyre_rate_N_per_mm": math.nan if w.tyre_rate is None else _clean(w.tyre_rate * 1e-3),
                         "static_toe_deg": _clean(math.degrees(w.toe)),
                         "static_camber_deg": _clean(math.degrees(w.camber))})
    for key, v in spec.extra.get("vehicle", {}).items():
        unit, f = _VEHICLE_UNITS.get(key, ("-" if not isinstance(v, str) else "", 1.0))
        out["vehicle"].append({"model": name, "key": key, "value": v if isinstance(v, str) else _clean(v * f),
                               "unit": unit})
    return out


def _from_model(name, susp) -> dict:
    out = {k: [] for k in ("hardpoints", "springs", "bushings", "wheel", "vehicle")}
    kin = susp.kinematics(susp.neutral())
    for hp, fid in susp.hardpoints.items():
        p = kin.oMf[fid].translation
        out["hardpoints"].append({"model": name, "hardpoint": hp, "x_mm": _clean(p[0] * 1e3),
                                  "y_mm": _clean(p[1] * 1e3), "z_mm": _clean(p[2] * 1e3)})
    for c in susp.corners:
        sp = c.spring
        out["springs"].append({"model": name, "element": "spring", "on": c.name, "rate": _clean(sp.rate * 1e-3),
                               "rate_unit": "N/mm", "sizing": "free_length_mm",
                               "sizing_value": _clean(sp.free_length * 1e3)})
        out["wheel"].append({"model": name, "side": c.name, "radius_mm": _clean(c.wheel.radius * 1e3),
                             "tyre_rate_N_per_mm": math.nan, "static_toe_deg": math.nan,
                             "static_camber_deg": math.nan})
    for b in susp.bushings:
        out["bushings"].append(_bushing_row(name, b.name, b.k_trans, b.k_rot, kin.oMf[b.frame_i].rotation, ""))
    return out


def hardpoint_delta(tables: list) -> list:
    """Rows of every hardpoint that differs between the first model and each other one
    (or is in only one of them): dx, dy, dz and the distance moved [mm]."""
    if len(tables) < 2:
        return []
    base = {r["hardpoint"]: r for r in tables[0]["hardpoints"]}
    rows = []
    for t in tables[1:]:
        other = {r["hardpoint"]: r for r in t["hardpoints"]}
        for hp in list(dict.fromkeys([*base, *other])):
            a, b = base.get(hp), other.get(hp)
            model = (t["hardpoints"][0]["model"] if t["hardpoints"] else "")
            if a is None or b is None:
                rows.append({"model": model, "hardpoint": hp, "dx_mm": math.nan, "dy_mm": math.nan, "dz_mm": math.nan,
                             "moved_mm": math.nan, "note": "only in " + (model if a is None else
                                                                      tables[0]["hardpoints"][0]["model"])})
                continue
            d = [b[k] - a[k] for k in ("x_mm", "y_mm", "z_mm")]
            dist = math.sqrt(sum(v * v for v in d))
            if dist > 1e-6:  # [mm]: below the file's written precision
                rows.append({"model": model, "hardpoint": hp, "dx_mm": _clean(d[0]), "dy_mm": _clean(d[1]),
                             "dz_mm": _clean(d[2]), "moved_mm": _clean(dist), "note": ""})
    return rows


def reference_state(result) -> list:
    """One row per mode of a :class:`~kcsusp.rig.KCResult`: the bounce test's row at zero
    wheel travel (the reference state): its vertical rig load [N], wheel-centre position
    [mm], toe and camber [deg], spring force [N]."""
    rows = []
    for mode in ("kinematic", "compliant"):
        t = result.tests.get(f"bounce_{mode}")
        ref = None
        if t is not None:
            ref = next((r for r in t.rows if r.get("converged") and abs(r.get("wheel_travel_mm", 1.0)) < 1e-12), None)
        if ref is None:
            rows.append({"model": result.model, "mode": mode, "vertical_load_N": math.nan,
                         "note": "no converged bounce point at zero travel"})
            continue
        rows.append({"model": result.model, "mode": mode, "vertical_load_N": ref.get("rig_force_N", math.nan),
                     "wc_x_mm": ref.get("wc_x_mm", math.nan), "wc_y_mm": ref.get("wc_y_mm", math.nan),
                     "wc_z_mm": ref.get("wc_z_mm", math.nan), "toe_deg": ref.get("toe_deg", math.nan),
                     "camber_deg": ref.get("camber_deg", math.nan),
                     "spring_force_N": ref.get("spring_force_N", math.nan), "note": ""})
    return rows


def report_inputs(results, paths, corners) -> dict:
    """Every input table of a report: ``{table: [row, ...]}`` over all models (rows carry
    their model), with ``hardpoint_delta`` when two or more models are compared and
    ``reference_state`` from the bounce tests."""
    per = [model_inputs(p, c) for p, c in zip(paths, corners)]
    out = {k: [row for t in per for row in t[k]] for k in ("hardpoints", "springs", "bushings", "wheel", "vehicle")}
    out["hardpoint_delta"] = hardpoint_delta(per)
    out["reference_state"] = [row for r in results for row in reference_state(r)]
    return {k: out[k] for k in TITLES}


def write_inputs(inputs: dict, out_dir) -> list:
    """Write each non-empty table as ``inputs/<table>.csv``; returns the file names."""
    import pandas as pd

    d = Path(out_dir) / "inputs"
    d.mkdir(exist_ok=True)
    written = []
    for name, rows in inputs.items():
        if rows:
            pd.DataFrame(rows).to_csv(d / f"{name}.csv", index=False)
            written.append(f"inputs/{name}.csv")
    return written


def inputs_html(inputs: dict) -> str:
    """The input tables as HTML (escaped), one ``<h3>`` per table."""
    import html

    esc = html.escape
    parts = ["<h2>Inputs</h2>", "<p>Modes: " + "; ".join(esc(t) for t in MODE_TEXT.values()) + ".</p>"]
    for name, rows in inputs.items():
        if not rows:
            continue
        cols = list(dict.fromkeys(k for r in rows for k in r))
        parts.append(f"<h3>{esc(TITLES[name])}</h3><table><tr>" + "".join(f"<th class='l'>{esc(c)}</th>" for c in cols)
                     + "</tr>")
        for r in rows:
            cells = []
            for c in cols:
                v = r.get(c, "")
                if isinstance(v, float):
                    cells.append(f"<td>{'' if math.isnan(v) else f'{v:.6g}'}</td>")
                else:
                    cells.append(f"<td class='l'>{esc(str(v))}</td>")
            parts.append("<tr>" + "".join(cells) + "</tr>")
        parts.append("</table>")
    return "\n".join(parts)


def _bushing_row(model, bushing, k_trans, k_rot, R, tables) -> dict:
    """One row of the bushings table: rates [N/m, N*m/rad] as N/mm and N*mm/rad, the frame's
    ZYX angles [deg] from its rotation ``R`` (bushing frame I in global axes)."""
    z, y, x = _zyx_deg(R)
    row = {"model": model, "bushing": bushing}
    for a, v in zip("xyz", k_trans):
        row[f"k_{a}_N_per_mm"] = _clean(v * 1e-3)
    for a, v in zip("xyz", k_rot):
        row[f"k_r{a}_Nmm_per_rad"] = _clean(v * 1e3)
    row.update({"orientation_z_deg": _clean(z), "orientation_y_deg": _clean(y), "orientation_x_deg": _clean(x),
                "tables": tables})
    return row
