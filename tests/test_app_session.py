"""The workbench's model session without a browser: the model-file writer, checked edits,
the no-rebuild rate path against loading the written file, bushings on/off, undo."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from kcsusp.app.session import ModelSession, model_text
from kcsusp.errors import ModelFileError
from kcsusp.loads import WheelLoad
from kcsusp.model import load_model
from kcsusp.shipped import shipped_models
from kcsusp.solve import solve
from kcsusp.spec import read_toml, spec_from_dict

from conftest import FIVE_LINK_TOML, FIVE_LINK_URDF


@pytest.mark.parametrize("name", sorted(shipped_models()))
def test_written_model_file_reads_back_to_the_same_spec(name):
    """Every shipped model's tables, written by the workbench, load to the same spec
    (hardpoints, rates, orientations, spring, wheel, rack, extra blocks) as the file."""
    path = shipped_models()[name]
    raw = read_toml(path)
    a = spec_from_dict(raw, source=str(path))
    b = spec_from_dict(tomllib.loads(model_text(raw)), source="written")
    assert a.template == b.template and a.name == b.name and a.side == b.side
    assert a.hardpoints.keys() == b.hardpoints.keys()
    for k in a.hardpoints:
        np.testing.assert_array_equal(a.hardpoints[k], b.hardpoints[k])
    assert a.bushings.keys() == b.bushings.keys()
    for k, ba in a.bushings.items():
        bb = b.bushings[k]
        np.testing.assert_array_equal(ba.k_trans, bb.k_trans)
        np.testing.assert_array_equal(ba.k_rot, bb.k_rot)
        np.testing.assert_allclose(ba.rotation, bb.rotation, atol=1e-15)
    assert a.spring == b.spring and a.wheel == b.wheel and a.rack == b.rack
    assert a.extra.keys() == b.extra.keys()


@pytest.fixture
def session():
    return ModelSession.open(FIVE_LINK_TOML)


def test_refused_edit_gives_the_loaders_message_and_keeps_the_model(session):
    """A non-number and a negative rate are refused with the loader's own message for the
    same tables; tables, revision and equilibrium stay as they were."""
    before = session.text()
    toe = session.solve().toe
    raw = read_toml(FIVE_LINK_TOML)
    raw["bushings"]["lower_rear_inner"]["k_trans"][1] = "abc"
    with pytest.raises(ModelFileError) as exc:
        spec_from_dict(raw, source=str(FIVE_LINK_TOML))
    msg = session.edit(("bushings", "lower_rear_inner", "k_trans", 1), "abc")
    assert msg == " ".join(str(exc.value).split())
    assert "must be a number" in session.edit(("spring", "rate"), "x")
    assert "must be positive" in session.edit(("bushings", "lower_rear_inner", "k_trans", 1), "-5")
    assert "outside" in session.edit(("wheel", "radius"), "20")
    assert session.text() == before and session.revision == 0 and not session.can_undo()
    assert session.solve().toe == toe


def test_rate_edit_equals_loading_the_written_file(session, tmp_path):
    """The no-rebuild rate path (element swap) gives the equilibrium of the written file,
    loaded and built from scratch: toe and wheel centre under Fy = 2 kN agree to the solver's
    tolerance (1e-9 rad, 1e-9 m), and the edit changes toe by more than 1e-3 deg."""
    session.inputs["fy"] = 2000.0
    toe0 = session.solve().toe
    assert session.edit(("bushings", "lower_rear_inner", "k_trans", 1), "840") is None
    assert session.edit(("spring", "rate"), "95") is None
    eq = session.solve()
    ref = solve(load_model(session.save(tmp_path / "edited.toml")),
                load=WheelLoad.from_engineering(fz=session.inputs["fz"], fy=2000.0))
    assert abs(math.degrees(eq.toe - toe0)) > 1e-3
    assert eq.toe == pytest.approx(ref.toe, abs=1e-9)
    np.testing.assert_allclose(eq.wheel_centre, ref.wheel_centre, atol=1e-9)


def test_bushing_off_is_the_rigid_joint_and_undo_restores(session, tmp_path):
    """Switching a bushing off solves as the file without that bushing; undo brings back
    the bushing and the equilibrium of before."""
    session.inputs["fy"] = 2000.0
    toe0 = session.solve().toe
    assert session.set_bushing("lower_rear_inner", False) is None
    off = session.solve()
    raw = read_toml(FIVE_LINK_TOML)
    del raw["bushings"]["lower_rear_inner"]
    path = tmp_path / "off.toml"
    path.write_text(model_text(raw))
    ref = solve(load_model(path), load=WheelLoad.from_engineering(fz=session.inputs["fz"], fy=2000.0))
    assert off.converged and off.toe == pytest.approx(ref.toe, abs=1e-9)
    assert abs(off.toe - toe0) > 1e-5
    assert "# [bushings.lower_rear_inner]" in session.text()
    assert session.undo()
    assert "lower_rear_inner" in session.raw["bushings"]
    assert session.solve().toe == pytest.approx(toe0, abs=1e-12)


def test_apply_rates_writes_file_units(session):
    """Rates in SI (as the optimiser returns them) land in the tables in N/mm and N*mm/rad."""
    k = session.raw["bushings"]["upper_front_inner"]
    rates = {"upper_front_inner": {"k_trans": [2.0e6, 2.2e6, 3.0e5], "k_rot": [6.0, 5.5, 5.5]}, "spring": 1.0e5}
    assert session.apply_rates(rates) is None
    k = session.raw["bushings"]["upper_front_inner"]
    assert k["k_trans"] == pytest.approx([2000.0, 2200.0, 300.0])
    assert k["k_rot"] == pytest.approx([6000.0, 5500.0, 5500.0])
    assert session.raw["spring"]["rate"] == pytest.approx(100.0)


def test_sensitivity_job_matches_a_central_difference_of_edits(session):
    """The Sensitivity tab's job: d toe / d k_y of the lower rear inner bushing under Fy = 2 kN
    [deg per N/mm] equals the central difference of two edited models (+/-0.5 % of the rate);
    the difference's truncation error is below 1e-4 relative for this smooth response."""
    from kcsusp.app import jobs

    session.inputs["fy"] = 2000.0
    sens = jobs.run_sensitivity(session, kinds=["bushings"], outputs=["toe_deg"], metrics=False, job=jobs.Job())
    d = sens.derivative("toe_deg", "bushings.lower_rear_inner.k_trans.y")
    toes = []
    for k in (420.0 * 1.005, 420.0 * 0.995):
        assert session.edit(("bushings", "lower_rear_inner", "k_trans", 1), repr(k)) is None
        toes.append(math.degrees(session.solve().toe))
    fd = (toes[0] - toes[1]) / (420.0 * 0.01)
    assert abs(d) > 1e-7
    assert d == pytest.approx(fd, rel=1e-4)


def test_targets_are_evaluated_as_the_solver_gives_them(session):
    """Check targets: each target of the shipped five-link's targets file is read at its own
    load (5 kN vertical): toe and the wheel centre's z equal a direct solve."""
    from kcsusp.app import jobs
    from kcsusp.shipped import models_dir

    problem = jobs.parse_targets((models_dir() / "five_link_targets.toml").read_text())
    rows = {r["output"]: r for r in jobs.evaluate_targets(session, problem)}
    eq = solve(session.suspension("compliant"), load=WheelLoad.from_engineering(fz=5000.0))
    assert rows["toe_deg"]["value"] == pytest.approx(math.degrees(eq.toe), abs=1e-12)
    assert rows["wheel_centre_mm.z"]["value"] == pytest.approx(eq.wheel_centre[2] * 1e3, abs=1e-9)
    assert rows["toe_deg"]["unit"] == "deg" and not rows["toe_deg"]["met"]


def test_cli_app_refuses_bad_models_before_serving(tmp_path, capsys):
    """``kcsusp app`` checks its models before it starts a server: a missing file, a URDF
    and a bad port are bad input (exit 1, one line naming the culprit)."""
    from kcsusp.cli import main

    assert main(["app", str(tmp_path / "nothere.toml"), "--no-browser"]) == 1
    assert "nothere.toml" in capsys.readouterr().err
    assert main(["app", str(FIVE_LINK_URDF), "--no-browser"]) == 1
    assert "hardpoint files (.toml)" in capsys.readouterr().err
    assert main(["app", str(FIVE_LINK_TOML), "--port", "0", "--no-browser"]) == 1
    assert "--port" in capsys.readouterr().err


@pytest.mark.parametrize("stem, steers", [("five_link", False), ("double_wishbone", True)])
def test_kc_job_progress_total_is_the_points_it_solves(stem, steers):
    """The K&C tab's progress bar ends at its total: a rear axle (five-link: no steer test)
    and a front axle (double wishbone: steer and axle steer) each solve exactly the points
    counted before the run."""
    from kcsusp.app import jobs
    from kcsusp.shipped import models_dir

    s = ModelSession.open(models_dir() / f"{stem}.toml")
    job = jobs.Job()
    results = jobs.run_kc([s], ["bounce", "steer", "axle_steer", "roll"], job)
    assert job.total > 0 and job.done == job.total
    assert any(name.startswith("steer") for name in results[0].tests) == steers


def test_warning_lines_are_the_models_and_the_results(session, tmp_path):
    """The page's warning lines: none on the shipped five-link at its design load; a spring
    seat moved 40 mm off its link gives the warning the written file gives when loaded; a
    load that turns bushings past 10 deg adds the result's warnings, as a direct solve of
    the same file gives them; undo takes the model warning back."""
    from kcsusp.app.session import warning_lines

    assert warning_lines(session, session.solve()) == []
    assert session.edit(("hardpoints", "spring_lower", 2), "-160") is None
    path = session.save(tmp_path / "moved.toml")
    want = load_model(path).warnings
    assert len(want) == 1 and "spring 'spring'" in want[0] and "54.7 mm" in want[0]
    assert warning_lines(session, session.solve()) == [f"model warning: {w}" for w in want]
    session.undo()
    for name, value in (("fz", "8000"), ("fy", "4000")):
        assert session.set_input(name, value) is None
    eq = session.solve()
    direct = solve(load_model(FIVE_LINK_TOML), load=WheelLoad.from_engineering(fz=8000.0, fy=4000.0))
    assert eq.converged and direct.converged and len(direct.warnings) >= 1
    assert warning_lines(session, eq) == [f"warning: {w}" for w in direct.warnings]
