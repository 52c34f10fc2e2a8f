"""Regenerate docs/view.png: the shipped five-link model (compliant, 4 kN at the contact
patch) in the Meshcat viewer with hardpoint labels and force arrows, rendered by headless
Chromium from the standalone HTML (needs /usr/bin/chromium).

    python scripts/view_png.py [OUT.png]
"""

import sys
import tempfile
from pathlib import Path

import kcsusp
from kcsusp import viz
from kcsusp.solve import solve

ROOT = Path(__file__).resolve().parents[1]


def main(out=ROOT / "docs" / "view.png"):
    susp = kcsusp.load_model(ROOT / "models" / "five_link.toml", mode="compliant")
    eq = solve(susp, load=kcsusp.WheelLoad.from_engineering(fz=4000.0)).raise_for_status()
    with tempfile.TemporaryDirectory() as tmp:
        page = viz.build_view(eq, labels=True, ghost=False).save(Path(tmp) / "view.html")
        viz.headless_screenshot(page, out, size=(1024, 768))
    print(f"wrote {out}")


if __name__ == "__main__":
    main(*sys.argv[1:])
