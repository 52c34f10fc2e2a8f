"""The ``kcsusp`` command line: the JSON contract of ``solve`` and the physics in it, exit
codes (0 converged, 2 not converged, 1 bad input with a one-line message naming the
culprit), the ``python -m`` entry point, ``build``, and the ``kc`` report's files."""

import json
import math
import subprocess
import sys
import tomllib

import numpy as np
import pandas as pd
import pytest

from kcsusp.cli import main

from conftest import FIVE_LINK_TOML, ROOT

DESIGN = tomllib.loads(FIVE_LINK_TOML.read_text())
DESIGN_WC_MM = np.array(DESIGN["hardpoints"]["wheel_centre"])

TOP_KEYS = {"converged", "message", "iterations", "wheel_centre_mm", "contact_point_mm", "toe_deg",
            "camber_deg", "spring_length_mm", "spring_force_N", "hardpoints_mm", "chassis_reactions",
            "bushings", "applied_load"}


def _solve_json(capsys, *args):
    code = main(["solve", str(FIVE_LINK_TOML), *args, "--json"])
    out = capsys.readouterr().out
    return code, json.loads(out)


@pytest.fixture(scope="module")
def design_json():
    """``kcsusp solve models/five_link.toml --fz 4000 --json`` (compliant) as parsed JSON."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["solve", str(FIVE_LINK_TOML), "--fz", "4000", "--json"])
    return code, json.loads(buf.getvalue())


def _moment_about_origin(point_mm, force_n, moment_nm):
    return np.asarray(moment_nm) + np.cross(np.asarray(point_mm) * 1e-3, force_n)


def test_solve_json_has_every_key(design_json):
    """The JSON object carries every documented key, and the nested records theirs."""
    code, d = design_json
    assert code == 0
    assert TOP_KEYS <= set(d)
    assert d["converged"] is True and isinstance(d["message"], str) and d["iterations"] >= 0
    assert len(d["wheel_centre_mm"]) == 3 and len(d["contact_point_mm"]) == 3
    assert set(DESIGN["hardpoints"]) <= set(d["hardpoints_mm"])
    assert d["chassis_reactions"]
    for r in d["chassis_reactions"]:
        assert {"joint", "point_mm", "force_N", "moment_Nm"} <= set(r)
    assert set(d["bushings"]) == set(DESIGN["bushings"])
    for b in d["bushings"].values():
        assert {"deflection_mm", "rotation_deg", "force_N", "moment_Nm"} <= set(b)
    assert {"force_N", "moment_Nm", "point_mm"} <= set(d["applied_load"])


def test_solve_json_chassis_balances_applied_load(design_json):
    """Global balance: the chassis reactions sum to the applied wheel load, forces to 1e-6 N
    and moments about the origin to 1e-6 N*m (the solve's tolerance is 1e-10 of the force scale)."""
    _, d = design_json
    al = d["applied_load"]
    np.testing.assert_allclose(al["force_N"], [0.0, 0.0, 4000.0], atol=1e-12)
    f_sum = np.sum([r["force_N"] for r in d["chassis_reactions"]], axis=0)
    np.testing.assert_allclose(f_sum, al["force_N"], atol=1e-6)
    m_sum = np.sum([_moment_about_origin(r["point_mm"], r["force_N"], r["moment_Nm"])
                    for r in d["chassis_reactions"]], axis=0)
    np.testing.assert_allclose(m_sum, _moment_about_origin(al["point_mm"], al["force_N"], al["moment_Nm"]),
                               atol=1e-6)


def test_solve_kinematic_design_load_holds_design_pose(capsys):
    """Kinematic mode under the design load (Fz = 4000 N) sits exactly at design: the wheel
    centre equals the file's wheel_centre to 1e-9 mm, toe and camber the file's, and the
    chassis reactions balance the load."""
    code, d = _solve_json(capsys, "--fz", "4000", "--mode", "kinematic")
    assert code == 0 and d["converged"]
    np.testing.assert_allclose(d["wheel_centre_mm"], DESIGN_WC_MM, atol=1e-9, rtol=0)
    assert d["toe_deg"] == pytest.approx(DESIGN["wheel"]["toe"], abs=1e-9)
    assert d["camber_deg"] == pytest.approx(DESIGN["wheel"]["camber"], abs=1e-9)
    assert d["bushings"] == {}
    f_sum = np.sum([r["force_N"] for r in d["chassis_reactions"]], axis=0)
    np.testing.assert_allclose(f_sum, [0.0, 0.0, 4000.0], atol=1e-6)


def test_solve_not_converged_exits_2_with_json(capsys):
    """A load past the mechanism's travel exits 2 and still prints strict JSON with
    converged=false and the solver's reason."""
    code = main(["solve", str(FIVE_LINK_TOML), "--fz", "20000", "--mode", "kinematic", "--json"])
    captured = capsys.readouterr()
    assert code == 2
    d = json.loads(captured.out, parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
    assert d["converged"] is False and d["message"]
    assert "not converged" in captured.err


def test_solve_text_summary(capsys):
    """Without --json a readable summary with the wheel centre, toe, camber, spring and the
    reactions table."""
    code = main(["solve", str(FIVE_LINK_TOML), "--fz", "4000", "--fy", "1000"])
    out = capsys.readouterr().out
    assert code == 0
    for word in ("wheel centre", "toe", "camber", "spring", "chassis reactions", "lower_rear_inner", "sum"):
        assert word in out


def test_python_m_entry_point(tmp_path):
    """``python -m kcsusp.cli`` runs the same main (exit code, JSON on stdout), from any
    working directory."""
    proc = subprocess.run([sys.executable, "-m", "kcsusp.cli", "solve", str(FIVE_LINK_TOML), "--fz", "4000",
                           "--mode", "kinematic", "--rack", "5", "--json"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    assert d["converged"] and d["rack_mm"] == pytest.approx(5.0)


def _bad(capsys, argv):
    code = main(argv)
    err = capsys.readouterr().err
    return code, err


def _variant(tmp_path, edit):
    text = FIVE_LINK_TOML.read_text()
    new = edit(text)
    assert new != text
    p = tmp_path / "variant.toml"
    p.write_text(new)
    return p


def test_bad_input_missing_hardpoint(tmp_path, capsys):
    """A file without hardpoint 'tierod_outer': exit 1, one line naming it, no traceback."""
    import re

    p = _variant(tmp_path, lambda t: re.sub(r"^tierod_outer .*\n", "", t, flags=re.M))
    code, err = _bad(capsys, ["solve", str(p), "--fz", "4000", "--json"])
    assert code == 1
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "tierod_outer" in err and "missing" in err


def test_bad_input_negative_bushing_rate(tmp_path, capsys):
    """A negative bushing rate: exit 1 naming the bushing and the rate."""
    p = _variant(tmp_path, lambda t: t.replace("k_trans = [3200.0, 420.0, 250.0]", "k_trans = [3200.0, -420.0, 250.0]"))
    code, err = _bad(capsys, ["solve", str(p)])
    assert code == 1 and err.count("\n") == 1
    assert "lower_rear_inner" in err and "k_trans" in err


@pytest.mark.parametrize("argv, culprit", [
    (["--mode", "sideways"], "sideways"),
    (["--fz", "lots"], "--fz"),
    (["--rack", "500"], "rack travel"),
    (["--side", "left", "--load-point", "nowhere"], "--load-point"),
])
def test_bad_input_flags(capsys, argv, culprit):
    """A bad flag value: exit 1 (not argparse's 2, which means 'not converged') and one line
    naming the flag or value."""
    code, err = _bad(capsys, ["solve", str(FIVE_LINK_TOML), *argv])
    assert code == 1 and err.count("\n") == 1
    assert culprit in err


def test_bad_input_missing_file(tmp_path, capsys):
    code, err = _bad(capsys, ["solve", str(tmp_path / "nothere.toml")])
    assert code == 1 and "nothere.toml" in err and "not found" in err


def test_build_writes_urdf_that_solves_like_the_toml(tmp_path, capsys):
    """``build`` to stdout and to -o give the same URDF, and solving that URDF gives the
    hardpoint file's equilibrium (same wheel centre to 1e-9 mm)."""
    assert main(["build", str(FIVE_LINK_TOML)]) == 0
    stdout_urdf = capsys.readouterr().out
    out = tmp_path / "five_link.urdf"
    assert main(["build", str(FIVE_LINK_TOML), "-o", str(out)]) == 0
    capsys.readouterr()
    assert out.read_text().strip() == stdout_urdf.strip()
    args = ["--fz", "5000", "--fy", "1000", "--json"]
    assert main(["solve", str(out), *args]) == 0
    from_urdf = json.loads(capsys.readouterr().out)
    assert main(["solve", str(FIVE_LINK_TOML), *args]) == 0
    from_toml = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(from_urdf["wheel_centre_mm"], from_toml["wheel_centre_mm"], atol=1e-9)


@pytest.fixture(scope="module")
def kc_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("kc") / "report"
    code = main(["kc", "--out", str(out), "--quiet"])
    return code, out


def test_kc_writes_every_file(kc_report):
    """``kc`` (default model) writes the tables, their Parquet copies, both plots and the summary;
    the default five-link is a rear axle ([vehicle] axle = "rear"): no steer or Ackermann
    table, and the summary says why."""
    code, out = kc_report
    assert code == 0
    names = ["summary.txt", "report.html", "metrics.csv", "metrics.json", "bounce_toe_camber_caster.png",
             "lateral_toe_camber.png", "bounce_wheel_rate.png", "bounce_roll_centre_steer_axis.png"]
    for test in ("bounce", "load_cases", "lateral", "braking", "traction", "aligning", "roll"):
        for mode in ("kinematic", "compliant"):
            names += [f"tables/{test}_{mode}.csv", f"tables/{test}_{mode}.parquet"]
    for name in names:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert not list((out / "tables").glob("*steer*"))
    summary = (out / "summary.txt").read_text()
    assert "steer test skipped" in summary and "rear axle" in summary
    for word in ("bump_steer", "camber_gain", "wheel_rate", "failed points", "deg/m", "N/mm"):
        assert word in summary


def test_kc_bounce_design_point(kc_report):
    """The kinematic bounce at 0 mm is the design pose: toe and camber equal the file's
    (0, 0) to 1e-9 deg, track change 0, and the rig carries the design load 4000 N."""
    _, out = kc_report
    b = pd.concat([pd.read_csv(out / "tables" / f"bounce_{m}.csv").assign(mode=m) for m in ("kinematic", "compliant")])
    assert len(b) == 2 * 33 and b["converged"].all()
    row = b[(b["mode"] == "kinematic") & (b["wheel_travel_mm"] == 0.0)].iloc[0]
    assert row["toe_deg"] == pytest.approx(DESIGN["wheel"]["toe"], abs=1e-9)
    assert row["camber_deg"] == pytest.approx(DESIGN["wheel"]["camber"], abs=1e-9)
    assert row["track_change_mm"] == pytest.approx(0.0, abs=1e-9)
    assert row["rig_force_N"] == pytest.approx(DESIGN["spring"]["design_load"], rel=1e-9)
    # the rig holds what it was asked to
    np.testing.assert_allclose(b["wc_z_mm"], DESIGN_WC_MM[2] + b["wheel_travel_mm"], atol=1e-6)


def test_kc_columns_carry_units(kc_report):
    """Every numeric column of both tables has a unit suffix; the Parquet copies equal the CSVs."""
    _, out = kc_report
    units = ("_mm", "_deg", "_N", "_Nm", "_N_per_mm", "_deg_per_m", "_mm_per_rad", "_percent", "_mm_per_m")
    for name in ("bounce_compliant", "load_cases_kinematic", "lateral_compliant", "roll_compliant"):
        csv = pd.read_csv(out / "tables" / f"{name}.csv")
        pq = pd.read_parquet(out / "tables" / f"{name}.parquet")
        assert list(csv.columns) == list(pq.columns)
        for col in csv.columns:
            if col in ("model", "mode", "case", "converged", "status", "message", "warnings", "load_point",
                       "motion_ratio"):
                continue
            assert col.endswith(units), f"{name}.csv column {col!r} has no unit"
        num = csv.select_dtypes("number").columns
        np.testing.assert_allclose(csv[num].to_numpy(float), pq[num].to_numpy(float), rtol=1e-12)


def test_kc_load_cases_balance_design(kc_report):
    """Load cases: ten per mode, all converged; the kinematic Fz4000 case is the design pose."""
    _, out = kc_report
    c = pd.concat([pd.read_csv(out / "tables" / f"load_cases_{m}.csv").assign(mode=m) for m in ("kinematic", "compliant")])
    assert len(c) == 20 and c["converged"].all()
    row = c[(c["mode"] == "kinematic") & (c["case"] == "Fz4000")].iloc[0]
    assert math.hypot(row["wc_dx_mm"], row["wc_dy_mm"], row["wc_dz_mm"]) < 1e-9


def test_kc_missing_model_is_bad_input(tmp_path, capsys):
    code, err = _bad(capsys, ["kc", str(tmp_path / "nothere.toml"), "--out", str(tmp_path / "r"), "--quiet"])
    assert code == 1 and "nothere.toml" in err


def test_kc_repo_root_is_findable():
    """default_model_path() finds the shipped model from the package location."""
    from kcsusp.kc import default_model_path

    assert default_model_path() == (ROOT / "models" / "five_link.toml").resolve()


def test_kc_default_model_absent_is_clear(tmp_path, monkeypatch, capsys):
    """A non-editable install has no models/ next to the package: ``kc`` without MODEL
    exits 1 with a message saying where it looked and to give the model explicitly."""
    import kcsusp

    monkeypatch.setattr(kcsusp, "__file__", str(tmp_path / "site-packages" / "kcsusp" / "__init__.py"))
    monkeypatch.chdir(tmp_path)
    code, err = _bad(capsys, ["kc", "--quiet"])
    assert code == 1 and err.count("\n") == 1
    assert "five_link.toml" in err and "kcsusp kc MODEL" in err


def test_kc_progress_on_stderr_report_path_on_stdout(tmp_path, capsys):
    """Without --quiet the progress bar goes to stderr; stdout says only where the report is."""
    out = tmp_path / "r"
    assert main(["kc", str(FIVE_LINK_TOML), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "pt/s" in captured.err and "kcsusp kc" in captured.err  # the tqdm bar: its unit and label
    assert captured.out.strip().splitlines() == [f"K&C report of {FIVE_LINK_TOML} written to {out.resolve()}"]


def test_kc_failed_point_is_data(tmp_path, monkeypatch):
    """A load case past the mechanism's travel stays in the table with converged=False, the
    solver's reason and NaN outputs; the run goes on and the summary and HTML list it."""
    import kcsusp.kc as kc
    import kcsusp.rig as rig

    monkeypatch.setattr(rig, "LOAD_CASES", {"Fz4000": dict(fz=4000.0), "Fz20000": dict(fz=20000.0),
                                            "Fy+3000": dict(fy=3000.0, fz=4000.0)})
    results = kc.run_kc(FIVE_LINK_TOML, tmp_path, tests=("load_cases",), quiet=True, plots=False)
    for mode in ("kinematic", "compliant"):
        cases = results[0].tests[f"load_cases_{mode}"].to_dataframe().set_index("case")
        bad = cases.loc["Fz20000"]
        assert not bad["converged"] and bad["status"] == "fold" and "fold" in bad["message"]
        assert math.isnan(bad.get("toe_deg", math.nan))
        assert cases.loc["Fy+3000", "converged"]
    summary = (tmp_path / "summary.txt").read_text()
    assert "failed points: 2" in summary and "load_cases_kinematic" in summary
    assert "no equilibrium on the design branch past" in (tmp_path / "report.html").read_text()
    assert len(pd.read_csv(tmp_path / "tables" / "load_cases_compliant.csv")) == 3
