"""``kcsusp kc --out DIR``: the report is staged beside DIR and moved into place whole, with
a manifest; DIR is never written through a symlink, a model name never leaves DIR, a
folder holding anything but an earlier report is never replaced, and an earlier report is
replaced only with --force."""

import json
import os
from pathlib import Path

import pytest

from kcsusp.cli import main
from kcsusp.outdir import safe_slug, sha256_of

from conftest import FIVE_LINK_TOML

QUICK = ["--tests", "bounce", "--quiet", "--no-plots"]


def kc(capsys, model, out, *extra):
    code = main(["kc", str(model), "--out", str(out), *QUICK, *extra])
    captured = capsys.readouterr()
    return code, captured.err


def leftovers(parent: Path) -> list:
    return [p.name for p in parent.iterdir() if ".partial-" in p.name or ".old-" in p.name]


@pytest.fixture(scope="module")
def evil_model(tmp_path_factory):
    """The shipped five-link named 'sub/../../outside/escaped'."""
    d = tmp_path_factory.mktemp("evil")
    p = d / "evil_name.toml"
    p.write_text(FIVE_LINK_TOML.read_text().replace('name = "five_link_example"',
                                                    'name = "sub/../../outside/escaped"'))
    return p


@pytest.fixture(scope="module")
def bounce_result():
    import kcsusp.kc as kcmod

    return kcmod.run_model(FIVE_LINK_TOML, tests=("bounce",))


@pytest.fixture
def quick_suite(monkeypatch, bounce_result):
    """The folder tests need a report, not new physics: the suite returns one earlier
    result and the 3D view is left out."""
    import copy

    import kcsusp.kc as kcmod
    import kcsusp.viz as viz

    monkeypatch.setattr(kcmod, "run_model", lambda path, **kw: copy.deepcopy(bounce_result))

    def no_view(*a, **kw):
        raise ImportError("3D view left out in this test")

    monkeypatch.setattr(viz, "export_html", no_view)


def test_slugs_are_plain_file_names():
    """Slugs hold only letters, digits, - and _: no separators, no dots, never empty."""
    for name in ("sub/../../outside/escaped", "..", "/", "R&D corner", "a\\b", "-x-", "", "ü"):
        s = safe_slug(name)
        assert s and all(c.isascii() and (c.isalnum() or c in "-_") for c in s), (name, s)
    assert safe_slug("sub/../../outside/escaped") == "sub_outside_escaped"


def test_report_stays_inside_and_has_a_manifest(capsys, tmp_path, evil_model):
    """A model name with ../ writes only inside DIR; the manifest lists the model's SHA-256,
    the version, the status and every file with its hash, and nothing is left beside DIR."""
    out = tmp_path / "D"
    code, err = kc(capsys, evil_model, out)
    assert code == 0, err
    inside = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert {p.name for p in tmp_path.iterdir()} == {"D"}
    assert "compliance_sub_outside_escaped_corner_kinematic.csv" in inside
    doc = json.loads((out / "manifest.json").read_text())
    assert doc["format"] == "kcsusp-report" and doc["status"] == "complete"
    assert doc["models"] == [{"path": str(evil_model.resolve()), "sha256": sha256_of(evil_model)}]
    assert doc["model_names"] == ["sub/../../outside/escaped"] and doc["tests"] == ["bounce"]
    listed = {f["path"]: f["sha256"] for f in doc["files"]}
    assert set(listed) == inside - {"manifest.json"}
    for path, digest in listed.items():
        assert sha256_of(out / path) == digest


def test_existing_report_needs_force(capsys, tmp_path, quick_suite):
    """A second run into a report folder is refused (the report unchanged); with --force it
    is replaced whole (no file of the old report survives)."""
    out = tmp_path / "A"
    assert kc(capsys, FIVE_LINK_TOML, out)[0] == 0
    before = (out / "manifest.json").read_text()
    (out / "tables" / "stale.csv").write_text("old\n")  # as if from an older report
    code, err = kc(capsys, FIVE_LINK_TOML, out)
    assert code == 1 and err.count("\n") == 1 and "--force" in err
    assert (out / "manifest.json").read_text() == before
    code, err = kc(capsys, FIVE_LINK_TOML, out, "--force")
    assert code == 0, err
    assert not (out / "tables" / "stale.csv").exists()
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"
    assert leftovers(tmp_path) == []


def test_folder_with_other_files_is_never_replaced(capsys, tmp_path):
    """A folder of hand-edited files (not a report) is refused, with or without --force, and
    left exactly as it was."""
    out = tmp_path / "A"
    out.mkdir()
    (out / "metrics.csv").write_text("precious hand-edited metrics\n")
    (out / "notes.txt").write_text("my notes\n")
    for extra in ((), ("--force",)):
        code, err = kc(capsys, FIVE_LINK_TOML, out, *extra)
        assert code == 1 and "not a kcsusp report" in err and err.count("\n") == 1
    assert sorted(p.name for p in out.iterdir()) == ["metrics.csv", "notes.txt"]
    assert (out / "metrics.csv").read_text() == "precious hand-edited metrics\n"


def test_symlinks_are_refused(capsys, tmp_path):
    """Symlinks inside DIR (to a file, dangling, to a folder) or DIR itself a symlink: refused,
    nothing written through them."""
    outside = tmp_path / "outside"
    (outside / "tables_target").mkdir(parents=True)
    (outside / "victim.txt").write_text("victim content\n")
    b = tmp_path / "B"
    b.mkdir()
    os.symlink(outside / "victim.txt", b / "metrics.csv")
    os.symlink(outside / "created_through_dangling_link.txt", b / "summary.txt")
    os.symlink(outside / "tables_target", b / "tables")
    code, err = kc(capsys, FIVE_LINK_TOML, b, "--force")
    assert code == 1 and "symlinks" in err
    c = tmp_path / "C"
    os.symlink(outside / "tables_target", c)
    code, err = kc(capsys, FIVE_LINK_TOML, c)
    assert code == 1 and "is a symlink" in err
    assert (outside / "victim.txt").read_text() == "victim content\n"
    assert not (outside / "created_through_dangling_link.txt").exists()
    assert list((outside / "tables_target").iterdir()) == []


def test_interrupted_run_leaves_nothing(capsys, tmp_path, monkeypatch, quick_suite):
    """Ctrl-C while the report is written: DIR is not created and no partial folder is left."""
    import kcsusp.kc as kcmod

    def interrupted(results, paths, out, **kw):
        (out / "metrics.csv").write_text("half\n")
        raise KeyboardInterrupt

    monkeypatch.setattr(kcmod, "write_report", interrupted)
    out = tmp_path / "R"
    code = main(["kc", str(FIVE_LINK_TOML), "--out", str(out), *QUICK])
    assert code == 130
    assert not out.exists() and leftovers(tmp_path) == []


def test_empty_folder_is_used(capsys, tmp_path, quick_suite):
    """An existing empty folder is an acceptable target (for example one made by mktemp)."""
    out = tmp_path / "E"
    out.mkdir()
    code, err = kc(capsys, FIVE_LINK_TOML, out)
    assert code == 0, err
    assert (out / "manifest.json").is_file()
