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


def test_there_is_a_notebook():
    assert NOTEBOOKS, "notebooks/ holds no example"
