"""The user guide stays true: the Python blocks of docs/python-api.md run, in order, in one
namespace, from the repository root (with their own assertions of balance and units); every
message template of docs/statuses.md is made of text the solver really writes; every page
the README lists exists."""

import ast
import os
import re

import pytest

from conftest import ROOT

DOCS = ROOT / "docs"


def python_blocks(path):
    """The ```python blocks of a Markdown file, in order."""
    return re.findall(r"^```python\n(.*?)^```", path.read_text(), flags=re.S | re.M)


def test_python_api_examples_run(monkeypatch):
    blocks = python_blocks(DOCS / "python-api.md")
    assert len(blocks) >= 10
    monkeypatch.chdir(ROOT)
    import matplotlib

    matplotlib.use("Agg")
    namespace = {"__name__": "__doc__"}
    for i, src in enumerate(blocks):
        exec(compile(src, f"python-api.md[block {i}]", "exec"), namespace)
    assert namespace["res"].converged and namespace["far"].status == "fold"


SOURCES = ("solve.py", "path.py", "stability.py", "model.py")
SENTINEL = "\x00"


def _literal_texts():
    """Every string literal of the solver modules, with each formatted field of an f-string
    replaced by a sentinel (so a template's fixed text can be found, field by field)."""
    out = []
    for name in SOURCES:
        tree = ast.parse((ROOT / "kcsusp" / name).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.JoinedStr):
                out.append("".join(v.value if isinstance(v, ast.Constant) else SENTINEL for v in node.values))
            elif isinstance(node, ast.Constant) and isinstance(node.value, str):
                out.append(node.value)
    return out


def _templates():
    text = (DOCS / "statuses.md").read_text()
    section = text[text.index("## The messages"):text.index("## Units: a common mistake")]
    spans = re.findall(r"`([^`]+)`", section)
    spans = [re.sub(r"\s+", " ", s) for s in spans]  # a template may wrap across lines
    return [s for s in spans if "<" in s or " " in s.strip()]


def test_status_message_templates_are_the_solvers():
    literals = _literal_texts()
    templates = _templates()
    assert len(templates) > 25
    missing = []
    for t in templates:
        for piece in re.split(r"<[^<>]*>", t):
            if len(piece.strip()) < 4:
                continue
            if not any(piece in lit for lit in literals):
                missing.append((t, piece))
    assert not missing, f"docs/statuses.md quotes text the solver does not write: {missing}"


def test_statuses_page_names_every_status():
    from kcsusp import path as P

    text = (DOCS / "statuses.md").read_text()
    import inspect

    src = inspect.getsource(P._classify)
    for status in set(re.findall(r'return "([a-z-]+)"', src)) | {"ok", "snap-through"}:
        assert f"`{status}`" in text, status


def test_readme_lists_the_user_guide():
    readme = (ROOT / "README.md").read_text()
    for page in ("install.md", "cli.md", "python-api.md", "statuses.md", "validation.md"):
        assert f"docs/{page}" in readme, page
        assert (DOCS / page).is_file(), page


def test_lazy_solver_names_in_a_fresh_interpreter():
    """``kcsusp.SolveOptions`` / ``Equilibrium`` / ``sweep_wheel_travel`` work before anything
    imported the solver (a fresh interpreter), and ``kcsusp.solve`` is the solver module."""
    import subprocess
    import sys

    code = ("import kcsusp, types; assert kcsusp.SolveOptions().path_step_mm == 10.0; "
            "assert callable(kcsusp.sweep_wheel_travel) and kcsusp.Equilibrium.__name__ == 'Equilibrium'; "
            "assert isinstance(kcsusp.solve, types.ModuleType) and callable(kcsusp.solve.solve)")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT)
    assert out.returncode == 0, out.stderr
