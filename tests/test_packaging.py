"""Packaging: the built wheel carries the shipped models as package data, and from an
install of that wheel alone (no source checkout on the path) ``kcsusp models`` lists them
and ``kcsusp kc`` with no model runs the default one."""

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from conftest import ROOT
from kcsusp.shipped import model_files


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """``pip wheel . --no-deps`` of a copy of the project (no network: the build backend of
    the running environment)."""
    src = tmp_path_factory.mktemp("src")
    for name in ("kcsusp", "models"):
        shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "--no-build-isolation",
                    "--no-index", "-q", "-w", str(out)], check=True, capture_output=True, timeout=300)
    (whl,) = out.glob("kcsusp-*.whl")
    return whl


def test_wheel_holds_every_shipped_model(wheel):
    """Every models/*.toml and models/urdf/*.urdf is in the wheel as kcsusp/models/..., byte
    for byte."""
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        expected = [p.relative_to(ROOT / "models") for p in (ROOT / "models").rglob("*")
                    if p.suffix in (".toml", ".urdf")]
        assert len(expected) >= 16
        for rel in expected:
            member = f"kcsusp/models/{rel.as_posix()}"
            assert member in names, member
            assert z.read(member) == (ROOT / "models" / rel).read_bytes(), member


def test_installed_wheel_runs_the_default_model(wheel, tmp_path):
    """Installed from the wheel into an empty folder and run from elsewhere: ``kcsusp models``
    lists the installed files and ``kcsusp kc`` (no MODEL) writes a complete report."""
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-index", "-q", "--target",
                    str(target), str(wheel)], check=True, capture_output=True, timeout=300)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(target)
    # a fresh install has no compiled-kernel cache and compiling it takes minutes on a small
    # machine; this test is about packaging (the kernels are tested against their numpy
    # reference elsewhere), so it runs them uncompiled
    env["NUMBA_DISABLE_JIT"] = "1"
    work = tmp_path / "work"
    work.mkdir()

    def run(*args):
        return subprocess.run([sys.executable, "-m", "kcsusp.cli", *args], cwd=work, env=env,
                              capture_output=True, text=True, timeout=600)

    listing = run("models")
    assert listing.returncode == 0, listing.stderr
    assert str(target / "kcsusp" / "models" / "five_link.toml") in listing.stdout
    assert len(listing.stdout.strip().splitlines()) == len(model_files(ROOT / "models"))
    report = run("kc", "--tests", "bounce", "--no-plots", "--quiet", "--out", "r")
    assert report.returncode == 0, report.stderr
    assert str(target / "kcsusp" / "models" / "five_link.toml") in report.stdout
    assert (work / "r" / "manifest.json").is_file() and (work / "r" / "tables" / "bounce_compliant.csv").is_file()
