"""Design studies: the in-place variant model against a rebuild, samplers and distributions,
serial == distributed bit for bit on a 2-worker LocalCluster, resume without loss or
duplicates, failed variants as rows, a worker killed mid-study, a scheduler reached by
address, the small-signal mode's first-order error, and the Sobol estimators."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pinocchio as pin
import pytest

import kcsusp
from kcsusp import rig
from kcsusp.cli import main
from kcsusp.errors import KcsuspError, ModelFileError
from kcsusp.model import suspension_from_urdf
from kcsusp.spec import load_spec
from kcsusp.study import read_chunks, run_study
from kcsusp.study_model import VariantModel, varied_spec
from kcsusp.study_report import first_order_indices, linear_indices
from kcsusp.study_spec import load_study
from kcsusp.topologies import build_urdf

ROOT = Path(__file__).resolve().parents[1]
FIVE_LINK = ROOT / "models" / "five_link.toml"
#: columns that say where and how fast a variant ran, not what it is
RUN_COLUMNS = ["worker", "cpu_s", "setup_cpu_s"]

TINY = f"""
[study]
name = "tiny"
model = "{FIVE_LINK.as_posix()}"
chunk = 2

[sampler]
method = "latin_hypercube"
n = 10
seed = 3

[[parameter]]
name = "hardpoints.lower_rear_inner.*"
distribution = "normal"
tolerance = 2.0
truncate = true

[[parameter]]
name = "bushings.lower_rear_inner.k_trans.y"
relative = [-0.15, 0.15]

[record]
modes = ["compliant"]
tests = ["compliance"]
metrics = ["lateral_force_steer", "wheel_rate"]

[[target]]
metric = "lateral_force_steer"
band = [-0.11, 0.0]
"""

#: three spring-seat positions: the nominal one, unstable ones, and one on the upper seat, of
#: the five-link in its original layout (the seat levels are its spring_lower and spring_upper)
FIVE_LINK_ORIGINAL = ROOT / "tests" / "data" / "five_link_original_layout.toml"
FAILING = f"""
[study]
name = "failing"
model = "{FIVE_LINK_ORIGINAL.as_posix()}"
chunk = 2

[sampler]
method = "full_factorial"

[[parameter]]
name = "hardpoints.spring_lower.x"
levels = [-132.0, -60.0]
[[parameter]]
name = "hardpoints.spring_lower.y"
levels = [582.0, 520.0]
[[parameter]]
name = "hardpoints.spring_lower.z"
levels = [-110.0, 420.0]

[record]
modes = ["compliant"]
metrics = ["wheel_rate"]
"""


def _write(tmp_path, text, name="study.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _same(a: pd.DataFrame, b: pd.DataFrame):
    cols = [c for c in a.columns if c not in RUN_COLUMNS]
    pd.testing.assert_frame_equal(a[cols].reset_index(drop=True), b[cols].reset_index(drop=True),
                                  check_exact=True)


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed")
    import logging

    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                       silence_logs=logging.ERROR)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def serial_tiny(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("serial")
    return run_study(_write(tmp, TINY), tmp / "out", workers=0, report=False).results


# ---------------------------------------------------------------------- the model varied in place

@pytest.mark.parametrize("path", ["five_link.toml", "macpherson.toml"])
def test_in_place_variant_equals_rebuilt_model(path):
    """Hardpoints, bushing angles, rates and the wheel radius written into the built model give
    the frames of a model built from the varied hardpoint table (to round-off of the URDF's
    rpy text, 1e-12 m) and its compliance metrics (to the Newton tolerance of the two solves,
    1e-8 relative), in both modes, also after other variants were applied first."""
    spec = load_spec(ROOT / "models" / path)
    params = VariantModel.model_parameters(spec)
    vm = VariantModel(spec)
    rng = np.random.default_rng(11)
    for _ in range(2):
        step = {"hardpoints": 1.0, "orientation": 0.1, "wheel": 3.0}
        values = [p.value + rng.uniform(-1, 1) * (step[p.kind] if p.kind in step else 0.05 * p.value) for p in params]
        out = vm.apply(params, values)
    ref_spec = varied_spec(spec, params, [v * p.si_per_unit for p, v in zip(params, values)])
    text = build_urdf(ref_spec)
    for mode in ("kinematic", "compliant"):
        ref, got = suspension_from_urdf(text, mode=mode), out[mode]
        assert got.corners[0].design_load == pytest.approx(ref.corners[0].design_load, rel=1e-12)
        assert got.spring.free_length == pytest.approx(ref.spring.free_length, abs=1e-12)
        q = pin.integrate(ref.model, pin.neutral(ref.model), rng.normal(size=ref.nv) * 0.05)
        d1, d2 = ref.model.createData(), got.model.createData()
        pin.framesForwardKinematics(ref.model, d1, q)
        pin.framesForwardKinematics(got.model, d2, q)
        err = max(np.max(np.abs(d1.oMf[i].homogeneous - d2.oMf[i].homogeneous)) for i in range(len(ref.model.frames)))
        assert err < 1e-12
        m_ref, _, _ = rig.compliance_metrics(ref, mode=mode)
        m_got, _, _ = rig.compliance_metrics(got, mode=mode)
        for a, b in zip(m_ref, m_got):
            assert b.name == a.name
            assert b.value == pytest.approx(a.value, rel=1e-8, abs=1e-10)


# ---------------------------------------------------------------------- samplers and distributions

def test_samplers_are_seeded_and_stratified(tmp_path):
    """Each sampler gives the same table for the same seed and another for another seed; a
    Latin hypercube puts exactly one variant in each of its n strata per parameter; a full
    factorial is the product of the levels; values stay inside their ranges and levels."""
    base = TINY.replace('method = "latin_hypercube"', 'method = "{m}"').replace("seed = 3", "seed = {s}")
    for method in ("monte_carlo", "latin_hypercube", "sobol"):
        a = load_study(_write(tmp_path, base.format(m=method, s=1))).samples()
        b = load_study(_write(tmp_path, base.format(m=method, s=1))).samples()
        c = load_study(_write(tmp_path, base.format(m=method, s=2))).samples()
        assert a.shape == (10, 4) and np.array_equal(a, b) and not np.array_equal(a, c)
        assert np.all(np.abs(a[:, :3] - np.array([-300.0, 360.0, -80.0])) <= 2.0 + 1e-9)  # truncated at the tolerance
        assert np.all((a[:, 3] >= 420.0 * 0.85 - 1e-9) & (a[:, 3] <= 420.0 * 1.15 + 1e-9))
    st = load_study(_write(tmp_path, base.format(m="latin_hypercube", s=5)))
    X = st.samples()
    rate = X[:, 3]
    strata = np.floor((rate - 420.0 * 0.85) / (420.0 * 0.3) * 10).astype(int)
    assert sorted(strata) == list(range(10))
    ff = load_study(_write(tmp_path, FAILING)).samples()
    assert ff.shape == (8, 3) and len({tuple(r) for r in ff}) == 8
    assert set(ff[:, 2]) == {-110.0, 420.0}


def test_normal_tolerance_is_sigmas_wide(tmp_path):
    """A normal distribution with tolerance T holds T = 3 sigma by default: the sample standard
    deviation of 4096 Monte Carlo draws is T/3 within 5 % (its standard error is 1.1 %)."""
    text = TINY.replace('"latin_hypercube"', '"monte_carlo"').replace("n = 10", "n = 4096").replace(
        "truncate = true", "")
    X = load_study(_write(tmp_path, text)).samples()
    assert np.std(X[:, 0]) == pytest.approx(2.0 / 3.0, rel=0.05)
    assert np.mean(X[:, 0]) == pytest.approx(-300.0, abs=0.05)


@pytest.mark.parametrize("change, message", [
    (('name = "bushings.lower_rear_inner.k_trans.y"', 'name = "bushings.nowhere.*"'), "matches no parameter"),
    (('name = "bushings.lower_rear_inner.k_trans.y"', 'name = "hardpoints.lower_rear_inner.x"'), "two [[parameter]]"),
    (('relative = [-0.15, 0.15]', 'relative = [0.15, -0.15]'), "must be below"),
    (('method = "latin_hypercube"', 'method = "halton"'), "[sampler].method"),
    (("[record]", "[record]\nspeed = 1"), "unknown key 'speed'"),
    (('tests = ["compliance"]', 'tests = ["roll"]'), "unknown test"),
    (("band = [-0.11, 0.0]", "band = [0.0, -0.11]"), "above high"),
])
def test_bad_study_file_is_one_clear_error(tmp_path, change, message):
    """A wrong study file is one ModelFileError naming the culprit."""
    with pytest.raises(ModelFileError) as err:
        load_study(_write(tmp_path, TINY.replace(*change)))
    assert message in str(err.value)


def test_cli_refuses_a_used_folder_without_resume(tmp_path, capsys):
    """``kcsusp study`` into a folder holding other files: exit 1 and one line, no traceback."""
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "notes.txt").write_text("mine")
    assert main(["study", str(_write(tmp_path, TINY)), "--out", str(tmp_path / "out"), "--workers", "0"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "not empty" in err


# ---------------------------------------------------------------------- running on Dask

def test_distributed_equals_serial_bit_for_bit(tmp_path, client, serial_tiny):
    """The same study on a 2-worker LocalCluster gives the serial table bit for bit, each
    variant once; both workers report their throughput."""
    res = run_study(_write(tmp_path, TINY), tmp_path / "out", client=client)
    _same(res.results, serial_tiny)
    assert res.results["variant"].tolist() == list(range(10))
    assert all(w["variants"] > 0 and w["variants_per_cpu_s"] > 0 for w in res.per_worker)
    assert sum(w["variants"] for w in res.per_worker) == 10
    html = (tmp_path / "out" / "summary.html").read_text()
    assert "Variance contributions" in html and "data:image/png;base64" in html
    sobol = pd.read_csv(tmp_path / "out" / "sobol.csv")
    assert set(sobol["parameter"]) == {"hardpoints.lower_rear_inner.x_mm", "hardpoints.lower_rear_inner.y_mm",
                                       "hardpoints.lower_rear_inner.z_mm",
                                       "bushings.lower_rear_inner.k_trans.y_N_per_mm"}
    viol = pd.read_csv(tmp_path / "out" / "violations.csv")
    col = "compliant.lateral_force_steer_deg_per_kN"
    outside = res.results.loc[(res.results[col] < -0.11) | (res.results[col] > 0.0), "variant"]
    assert sorted(viol["variant"]) == sorted(outside)


def test_resume_computes_only_the_missing_variants(tmp_path, client, serial_tiny):
    """A study stopped with two chunks lost (and one cut off while being written) resumes with
    exactly the missing variants computed: nothing lost, nothing twice, the same table."""
    study = _write(tmp_path, TINY)
    out = tmp_path / "out"
    run_study(study, out, workers=0, report=False)
    chunks = sorted((out / "chunks").glob("part-*.parquet"))
    lost = pd.concat([pd.read_parquet(c) for c in chunks[1:3]])["variant"].tolist()
    kept = {c.name: c.read_bytes() for c in chunks if c not in chunks[1:3]}
    for c in chunks[1:3]:
        c.unlink()
    (out / "chunks" / "part-000099.parquet.123.tmp").write_bytes(b"cut off")
    (out / "results.parquet").unlink()
    res = run_study(study, out, client=client, resume=True, report=False)
    assert res.computed == len(lost) == 4
    assert sorted(res.results.loc[res.results["variant"].isin(lost), "variant"]) == sorted(lost)
    _same(res.results, serial_tiny)
    assert read_chunks(out)["variant"].is_unique
    assert {c.name: c.read_bytes() for c in sorted((out / "chunks").glob("part-*.parquet")) if c.name in kept} == kept
    again = run_study(study, out, workers=0, resume=True, report=False)
    assert again.computed == 0
    with pytest.raises(KcsuspError, match="another study"):
        run_study(_write(tmp_path, TINY.replace("seed = 3", "seed = 4"), "other.toml"), out, workers=0, resume=True)


def test_failing_variant_is_a_row_with_its_reason(tmp_path, client):
    """A spring seat moved onto the upper seat cannot be built and seats moved far make the
    design pose unstable: those variants are rows with status 'failed' and the reason; the
    study finishes and the nominal variant is fine."""
    res = run_study(_write(tmp_path, FAILING), tmp_path / "out", client=client, report=False)
    df = res.results
    assert len(df) == 8 and df.loc[0, "status"] == "ok"
    assert df.loc[7, "status"] == "failed" and "coincide" in df.loc[7, "reason"]
    failed = df[df["status"] == "failed"]
    assert (failed["reason"].str.len() > 0).all()
    assert failed["compliant.wheel_rate_N_per_mm"].isna().all()
    assert failed["reason"].str.contains("equilibrium").any()


def test_worker_killed_mid_study_loses_no_finished_variant(tmp_path, client, serial_tiny):
    """One of the two workers is killed (SIGKILL) as soon as the first chunk is on disk: the
    study still finishes with every variant exactly once, equal to the serial table, and no
    chunk written before the kill changes."""
    pids = client.run(os.getpid)
    state = {"killed": False, "before": None, "remaining": None}
    out = tmp_path / "out"

    def on_chunk(done, total):
        if not state["killed"]:
            state["before"] = {c.name: c.read_bytes() for c in (out / "chunks").glob("part-*.parquet")}
            state["remaining"] = total - done
            os.kill(next(iter(pids.values())), signal.SIGKILL)
            state["killed"] = True

    res = run_study(_write(tmp_path, TINY), out, client=client, on_chunk=on_chunk, report=False)
    assert state["killed"] and state["remaining"] > 0
    _same(res.results, serial_tiny)
    assert read_chunks(out)["variant"].is_unique
    after = {c.name: c.read_bytes() for c in (out / "chunks").glob("part-*.parquet")}
    assert all(after[name] == data for name, data in state["before"].items())


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_scheduler_and_worker_as_separate_processes(tmp_path, serial_tiny):
    """`dask scheduler` and `dask worker` started as their own processes; the study is
    submitted by address (the command line's --scheduler) and gives the serial table."""
    pytest.importorskip("distributed")
    dask_cli = Path(sys.executable).with_name("dask")
    if not dask_cli.exists():
        pytest.skip("the dask command is not installed beside this Python")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    procs = [subprocess.Popen([str(dask_cli), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        procs.append(subprocess.Popen([str(dask_cli), "worker", address, "--nworkers", "1", "--nthreads", "1",
                                       "--no-nanny", "--no-dashboard"], env=env, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL))
        from distributed import Client

        deadline = time.time() + 60
        while True:
            try:
                with Client(address, timeout="5s") as c:
                    c.wait_for_workers(1, timeout=60)
                break
            except OSError:
                if time.time() > deadline:
                    raise
                time.sleep(0.5)
        out = tmp_path / "out"
        assert main(["study", str(_write(tmp_path, TINY)), "--out", str(out), "--scheduler", address]) == 0
        _same(pd.read_parquet(out / "results.parquet"), serial_tiny)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


# ---------------------------------------------------------------------- small signal and Sobol

def test_small_signal_error_is_second_order(tmp_path):
    """The small-signal prediction is first order in the parameter changes: shrinking the
    ranges 10x shrinks the largest prediction error against full solves ~100x (second-order
    remainder; asserted > 30x) while the spread shrinks ~10x; at +/-1.5 % of the rates and
    0.2 mm the error is below 5 % of the spread."""
    text = TINY.replace("n = 10", "n = 6").replace("[record]", "[small_signal]\ncheck = 6\n\n[record]")
    big = run_study(_write(tmp_path, text, "big.toml"), tmp_path / "big", workers=0, small_signal=True, report=False)
    small_text = text.replace("tolerance = 2.0", "tolerance = 0.2").replace("[-0.15, 0.15]", "[-0.015, 0.015]")
    small = run_study(_write(tmp_path, small_text, "small.toml"), tmp_path / "small", workers=0, small_signal=True,
                      report=False)
    for eb, es in zip(big.summary["small_signal"]["errors"], small.summary["small_signal"]["errors"]):
        assert eb["metric"] == es["metric"]
        assert eb["max_abs_error"] / es["max_abs_error"] > 30.0
        assert es["max_error_over_spread"] < 0.05
    check = pd.read_csv(tmp_path / "small" / "small_signal_check.csv")
    assert len(check) == 6


def test_sobol_estimators_on_a_known_function():
    """For Y = 3 X1 + X2 + 0 X3 (independent uniforms) the first-order indices are 0.9, 0.1
    and 0: the linear estimate is exact; the given-data estimate from 4000 samples is within
    0.03 (its noise at this n is about 0.01)."""
    rng = np.random.default_rng(0)
    X = rng.random((4000, 3))
    y = 3 * X[:, 0] + X[:, 1]
    assert np.allclose(linear_indices(np.array([3.0, 1.0, 0.0]), np.var(X, axis=0)), [0.9, 0.1, 0.0], atol=0.02)
    S = first_order_indices(X, y)
    assert np.allclose(S, [0.9, 0.1, 0.0], atol=0.03)
    y2 = X[:, 0] * X[:, 1]  # an interaction: the first-order indices sum below 1
    assert first_order_indices(X, y2).sum() < 0.95


def test_nominal_model_warnings_reach_the_summary_and_stderr(tmp_path, capsys):
    """A study of a model whose spring seat sits 40 mm off its link: ``kcsusp study --json``
    prints the loader's model warning on stderr and carries it as ``model_warnings`` in the
    summary (summary.json and summary.html too); the shipped five-link has none."""
    import json
    import re

    text = FIVE_LINK.read_text()
    moved, n = re.subn(r"(?m)^spring_lower\s*=\s*\[-160\.0, 545\.0, -120\.0\]",
                       "spring_lower = [-160.0, 545.0, -160.0]", text)
    assert n == 1
    model = tmp_path / "moved.toml"
    model.write_text(moved)
    want = kcsusp.load_model(model).warnings
    assert len(want) == 1 and "spring 'spring'" in want[0]
    study = TINY.replace(FIVE_LINK.as_posix(), model.as_posix()).replace("n = 10", "n = 2")
    assert main(["study", str(_write(tmp_path, study)), "--out", str(tmp_path / "out"), "--workers", "0",
                 "--json"]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["model_warnings"] == want
    assert f"kcsusp: warning: {want[0]}" in cap.err
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["model_warnings"] == want
    assert "Model warnings" in (tmp_path / "out" / "summary.html").read_text()
    res = run_study(_write(tmp_path, TINY.replace("n = 10", "n = 2"), "plain.toml"), tmp_path / "plain", workers=0,
                    report=False)
    assert res.summary["model_warnings"] == []
