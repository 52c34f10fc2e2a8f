"""``kcsusp app``: the interactive K&C workbench in the browser.

One front door, :func:`serve`: it opens the model files (the shipped five-link by default)
and serves the workbench page on ``host:port`` (127.0.0.1 by default: the page edits and
writes files, so it is not offered to the network unless asked). The page is built with
NiceGUI (the optional extra ``kcsusp[app]``), imported here only when the app starts.

- :mod:`kcsusp.app.session`: one open model (tables in file units, checked edits, undo,
  solve, metrics, model-file writer), no web framework;
- :mod:`kcsusp.app.jobs`: the long runs (K&C suite, sensitivity, optimisation) as plain
  functions that report progress and can be stopped;
- :mod:`kcsusp.app.page`: the page.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError

DEFAULT_PORT = 8765


def serve(models=(), *, host: str = "127.0.0.1", port: int = DEFAULT_PORT, open_browser: bool = True):
    """Open ``models`` (hardpoint files; default the shipped five-link) and serve the
    workbench until Ctrl-C. Bad model files are refused before the server starts."""
    if not (0 < int(port) < 65536):
        raise InputError(f"--port must be 1..65535, got {port}")
    from ..shipped import model_path
    from .session import ModelSession

    paths = [Path(m) for m in models] or [model_path()]
    sessions = [ModelSession.open(p) for p in paths]
    try:
        import nicegui  # noqa: F401
        import plotly  # noqa: F401
    except ImportError as exc:
        raise InputError(f"the workbench needs the 'app' extra ({exc}): pip install 'kcsusp[app]'") from None
    from .page import run

    run(sessions, host=host, port=int(port), open_browser=open_browser)
