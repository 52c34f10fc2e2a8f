"""Examples are tests: every notebook runs top to bottom in a Jupyter kernel (nbclient +
ipykernel, as Jupyter runs it), its own assertions hold, and a notebook that draws a figure
carries it as an image/png output (not a ``<Figure size ...>`` text repr)."""

import base64
import json
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
#: checks run in the kernel after the notebook's own cells, per notebook
AFTER = {"five_link_tour.ipynb": "assert res.converged\nassert len(df) == 7",
         "sensitivity_and_tuning.ipynb": "assert res.converged\nassert tuned.converged",
         "your_own_suspension.ipynb": "assert res.converged\n"
                                      "assert dof['free'] == 1  # the mobility the notebook checks\n"
                                      "assert set(results) == {'kinematic', 'compliant'}\n"
                                      "assert all(r.converged for r in results.values())\n"
                                      "assert all(not t.failed and len(t.rows) == 13 for t in sweeps.values())",
         "design_study.ipynb": "assert res.converged\nassert len(df) == 12"}
#: notebooks that draw a figure
PLOTS = {"five_link_tour.ipynb": 1, "your_own_suspension.ipynb": 1}


def _execute(path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    _, raw = nbformat.validator.normalize(json.loads(path.read_text()))  # cell ids added
    nb = nbformat.reads(json.dumps(raw), as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(AFTER[path.name]))
    env_path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = env_path  # the kernel imports this checkout's kcsusp
    try:
        client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                         resources={"metadata": {"path": str(path.parent)}})
        client.execute()
    finally:
        if old is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = old
    return nb


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs_and_renders(path):
    nb = _execute(path)  # a failing cell raises CellExecutionError, naming the cell
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert len(code) >= 4
    errors = [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    pngs = [o["data"]["image/png"] for c in code for o in c.get("outputs", [])
            if o.get("output_type") in ("execute_result", "display_data") and "image/png" in o.get("data", {})]
    assert len(pngs) >= PLOTS.get(path.name, 0)
    for png in pngs:
        raw = base64.b64decode(png)
        assert raw[:8] == b"\x89PNG\r\n\x1a\n" and len(raw) > 5000  # a real picture, not an empty canvas
    bare = [o for c in code for o in c.get("outputs", []) if "image/png" not in o.get("data", {})
            and "".join(o.get("data", {}).get("text/plain", "")).startswith("<Figure size")]
    assert not bare, "a figure rendered as its text repr only"


def test_there_is_a_notebook():
    assert NOTEBOOKS, "notebooks/ holds no example"


def test_every_notebook_has_its_checks():
    assert {p.name for p in NOTEBOOKS} <= set(AFTER), "add the new notebook's checks to AFTER"


def test_notebooks_are_stored_without_outputs():
    """Outputs are made by running; a stored one would go stale with the code."""
    for p in NOTEBOOKS:
        nb = json.loads(p.read_text())
        assert all(not c.get("outputs") for c in nb["cells"] if c["cell_type"] == "code"), p.name
