"""Examples are tests: every notebook's code cells run, in order, in one namespace (no
Jupyter needed), and its own assertions hold."""

import json
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs(path):
    nb = json.loads(path.read_text())
    namespace = {"__name__": "__notebook__"}
    ran = 0
    for cell in nb["cells"]:
        if cell["cell_type"] != "code":
            continue
        src = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
        exec(compile(src, f"{path.name}[{ran}]", "exec"), namespace)
        ran += 1
    assert ran >= 3
    assert namespace["res"].converged
    if path.name == "five_link_tour.ipynb":
        assert len(namespace["df"]) == 7
    if path.name == "your_own_suspension.ipynb":
        assert namespace["dof"]["free"] == 1  # the mobility the notebook checks
        assert set(namespace["results"]) == {"kinematic", "compliant"}
        assert all(r.converged for r in namespace["results"].values())
        assert all(not t.failed and len(t.rows) == 13 for t in namespace["sweeps"].values())


def test_your_own_suspension_is_committed_with_its_figure():
    """The committed notebook holds its executed outputs, the bounce plot as an image."""
    nb = json.loads((NOTEBOOKS[0].parent / "your_own_suspension.ipynb").read_text())
    kinds = [k for c in nb["cells"] if c["cell_type"] == "code" for o in c.get("outputs", [])
             for k in o.get("data", {})]
    assert "image/png" in kinds


def test_there_is_a_notebook():
    assert NOTEBOOKS, "notebooks/ holds no example"
