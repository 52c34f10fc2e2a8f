"""The shipped example models are physically plausible.

Every ``models/*.toml``, in kinematic and in compliant mode:

- no two bodies touch at design and over +/-60 mm of wheel travel (the rig holds the wheel
  centre; rack at centre): the pair table of :func:`kcsusp.clearance.sweep` (what
  ``kcsusp clearance MODEL --travel -60:60:10 --steer 0`` prints) has no distance <= 0 and
  every grid point solves;
- the tyre envelope clears every coil spring, also where the clearance sweep skips the pair
  because the spring's seat rides on the knuckle (a strut, a semi-trailing arm, a sliding
  pillar);
- the design wheel rate (d rig force / d wheel-centre height at design, from the tangent)
  lies in the range the file's header states on its line ``design wheel rate: A to B N/mm``;
  except for peer data kept as published (``PEER_DATA``: a replica of another tool's model for
  a peer comparison, whose rates are that tool's), which is checked for contact only.

The contact threshold is the clearance module's own (distance <= 0); the models are laid out
with at least 7 mm everywhere, so a geometry slip of a few mm fails here, round-off never does.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import kcsusp
from kcsusp import rig
from kcsusp.clearance import SPRING, TYRE, collision_bodies, pair_distances, sweep
from kcsusp.solve import sweep_wheel_travel
from kcsusp.shipped import model_files

ROOT = Path(__file__).resolve().parents[1]
MODELS = model_files(ROOT / "models")
#: replicas of another tool's model, rates kept as published (their headers say so)
PEER_DATA = {"double_wishbone_chrono"}
RATED = [p for p in MODELS if p.stem not in PEER_DATA]
TRAVELS_M = [t * 1e-3 for t in range(-60, 61, 10)]  # the +/-60 mm envelope, every 10 mm
MODES = ("kinematic", "compliant")
RANGE = re.compile(r"design wheel rate:\s*([0-9.]+)\s*to\s*([0-9.]+)\s*N/mm")


def _stated_range(path: Path) -> tuple[float, float]:
    """``(low, high)`` [N/mm] from the header line ``design wheel rate: A to B N/mm``."""
    header = "".join(line for line in path.read_text().splitlines(keepends=True) if line.startswith("#"))
    m = RANGE.search(header)
    assert m, f"{path.name}: no 'design wheel rate: A to B N/mm' line in the header"
    lo, hi = float(m.group(1)), float(m.group(2))
    assert 0 < lo < hi, f"{path.name}: stated range {lo} to {hi} N/mm is empty"
    return lo, hi


def test_every_shipped_model_is_checked():
    assert len(MODELS) >= 10
    assert PEER_DATA <= {p.stem for p in MODELS}
    for p in RATED:
        _stated_range(p)
    for p in MODELS:
        if p.stem in PEER_DATA:
            assert "kept as published" in p.read_text(), f"{p.name}: peer data without the header saying so"


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("path", MODELS, ids=[p.stem for p in MODELS])
def test_no_contact_over_travel(path, mode):
    susp = kcsusp.load_model(path, mode=mode)
    result = sweep(susp, travels_m=TRAVELS_M, racks_m=[0.0])
    assert result.failed.empty, result.failed.to_string()
    t = result.table
    contacts = t[t["contact"]]
    assert contacts.empty, f"{path.name} ({mode}): contact\n{contacts.to_string()}"
    # every checked pair was measured at every grid point (13 points x pairs)
    assert len(result.distances) == len(TRAVELS_M) * len(t)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("path", MODELS, ids=[p.stem for p in MODELS])
def test_tyre_clears_spring(path, mode):
    susp = kcsusp.load_model(path, mode=mode)
    bodies = collision_bodies(susp)
    tyre = [b.name for b in bodies if b.kind == TYRE]
    springs = [b.name for b in bodies if b.kind == SPRING]
    assert tyre and springs
    pairs = [(a, b) for a in tyre for b in springs]
    ends = [-0.06, 0.0, 0.06]
    for t, res in zip(ends, sweep_wheel_travel(susp, ends)):
        assert res.converged, (t, res.message)
        for pair, (d, _, _) in pair_distances(susp, bodies, pairs, res.q).items():
            assert d > 0.0, f"{path.name} ({mode}) at {t * 1e3:+.0f} mm: {pair} overlap {-d * 1e3:.1f} mm"


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("path", RATED, ids=[p.stem for p in RATED])
def test_design_wheel_rate_in_stated_range(path, mode):
    lo, hi = _stated_range(path)
    susp = kcsusp.load_model(path, mode=mode)
    test = rig.bounce(susp, travels_mm=(-5.0, 0.0, 5.0))
    rate = {m.name: m.value for m in rig.bounce_metrics(susp, test, mode=mode)}["bounce_wheel_rate"]
    assert np.isfinite(rate)
    assert lo <= rate <= hi, f"{path.name} ({mode}): design wheel rate {rate:.2f} N/mm outside {lo} to {hi} N/mm"
