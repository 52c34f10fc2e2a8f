"""Sensitivities to the parameters of the nonlinear elements (kcsusp.variants, kind
``nonlinear``): a stop's table factor and free gap, a bushing table's ordinate factor, a table
spring's ordinate factor (with its free length or its design force held), against central
differences of full re-solves (Richardson-extrapolated), with each stop engaged.

Global ISO frame; engineering units at the edges (mm, N, deg; factors dimensionless).
"""

from __future__ import annotations

import numpy as np
import pytest

import kcsusp
from kcsusp import sensitivity as S
from kcsusp.solve import SolveOptions, solve
from tests.conftest import ROOT

MODELS = ROOT / "models"
TIGHT = SolveOptions(tolerance=1e-12)
W = kcsusp.WheelLoad.from_engineering
GEOMETRIC = ["toe_deg", "camber_deg", "wheel_centre_mm.*", "spring_length_mm", "spring_force_N"]
SPRING = 'rate = 90.0            # N/mm\ndesign_load = 4000.0   # N vertical at the contact point that holds the design position'


def _reference(susp, p, load, names, h):
    def central(step):
        v = [S.evaluate_outputs(solve(S.variant(susp, p, p.si_value + sg * step), load=load, options=TIGHT), names)
             for sg in (1.0, -1.0)]
        return (v[0] - v[1]) / (2 * step) * p.si_per_unit

    d1, d2 = central(h), central(h / 2)
    return (4 * d2 - d1) / 3


def _check(susp, load, *, expect_engaged):
    eq = solve(susp, load=load, options=TIGHT)
    assert eq.converged, eq.message
    engaged = {s["name"] for s in eq.to_dict()["stops"] if s["engaged"]}
    assert engaged == expect_engaged
    params = S.parameters(susp, kinds=("nonlinear",))
    sens = S.sensitivity(eq, params=params, outputs=GEOMETRIC + ["chassis_reactions.*.force_N.*"])
    names = [n for n, _ in sens.outputs]
    geo = np.array([S._is_geometric(n) for n in names])
    rx = ~geo
    checked = set()
    for j, p in enumerate(params):
        an = sens.derivatives[:, j]
        stop = p.name.split(".")[1] if p.name.startswith("stops.") else None
        if stop is not None and stop not in engaged:
            # an open stop acts on nothing: every derivative is exactly zero
            assert np.all(an == 0.0), p.name
            continue
        ref = _reference(susp, p, load, names, 1e-3 * (p.si_value or p.si_per_unit))
        big = geo & (np.abs(ref) > 1e-6 * np.abs(ref[geo]).max())
        err = np.abs(an[big] - ref[big]) / np.abs(ref[big])
        assert err.max() <= 1e-5, (p.name, np.array(names)[big][np.argmax(err)], err.max())
        # a reaction's derivative is the small difference of a state part and an explicit
        # part that nearly cancel; both are exact to ~1e-8 of their own size, so compare to
        # the size of the reactions' derivatives as a whole (and their balance: the load
        # at the contact point does not change, so the reaction forces' derivatives sum to 0)
        scale = np.abs(ref[rx]).max()
        assert np.abs(an[rx] - ref[rx]).max() <= 1e-5 * scale, p.name
        fz = [i for i, n in enumerate(names) if n.endswith("force_N.z") and n.startswith("chassis")]
        assert abs(an[fz].sum()) <= 1e-9 * scale
        checked.add(p.name.rsplit(".", 1)[-1].split("_")[0])
    return checked


def test_stop_and_bushing_table_parameters_match_resolves_bump_stop_engaged():
    susp = kcsusp.load_model(MODELS / "five_link_stops.toml", mode="compliant")
    assert _check(susp, W(fz=9000.0), expect_engaged={"bump_stop"}) == {"factor", "gap", "scale"}


def test_stop_parameters_match_resolves_rebound_stop_engaged_double_wishbone():
    susp = kcsusp.load_model(MODELS / "double_wishbone_stops.toml", mode="compliant")
    assert _check(susp, W(fz=-1500.0), expect_engaged={"rebound_stop"}) >= {"factor", "gap"}


@pytest.mark.parametrize("sizing", ["design_load = 4000.0", "free_length = 700.0"])
def test_table_spring_factor_matches_resolves_with_its_sizing_held(tmp_path, sizing):
    """``spring.scale`` of a progressive table spring: with a design load the free length
    follows the factor so the spring force at the design length stays; with a free length
    the free length stays. Either way its derivatives match re-solves. On the five-link's
    original layout, whose spring length the table and the free length were sized for."""
    path = tmp_path / "prog.toml"
    # the table and the 700 mm free length were sized on the five-link's original layout
    # (a 538 mm design spring length; the shipped one has a short 235 mm spring)
    text = (ROOT / "tests" / "data" / "five_link_original_layout.toml").read_text()
    assert SPRING in text
    path.write_text(text.replace(SPRING, "table = [[0.0, 0.0], [30.0, 2400.0], [60.0, 5400.0], [90.0, 9500.0], "
                                         f"[150.0, 20000.0]]\n{sizing}"))
    susp = kcsusp.load_model(path, mode="kinematic")
    params = S.parameters(susp, kinds=("nonlinear",))
    assert [p.name for p in params] == ["spring.scale"]
    load = W(fz=4500.0)
    eq = solve(susp, load=load, options=TIGHT)
    sens = S.sensitivity(eq, params=params, outputs=GEOMETRIC)
    names = [n for n, _ in sens.outputs]
    ref = _reference(susp, params[0], load, names, 1e-3)
    big = np.abs(ref) > 1e-6 * np.abs(ref).max()
    assert (np.abs(sens.derivatives[big, 0] - ref[big]) / np.abs(ref[big])).max() <= 1e-5
    # the design force is held by a design-load sizing: the scaled spring pushes with the
    # same force at the design length
    scaled = S.variant(susp, params[0], 1.2)
    L_d = S._design_spring_length(susp, susp.spring)
    f0 = susp.spring.curve.value(susp.spring.free_length - L_d)[0]
    f1 = scaled.spring.curve.value(scaled.spring.free_length - L_d)[0]
    if sizing.startswith("design_load"):
        assert f1 == pytest.approx(f0, rel=1e-9)
    else:
        assert scaled.spring.free_length == susp.spring.free_length and f1 == pytest.approx(1.2 * f0, rel=1e-12)


def test_geometric_sensitivities_refuse_a_variant_that_is_not_its_hardpoint_table():
    """Hardpoint (orientation, wheel-radius) partials are taken on models rebuilt from the
    model file's hardpoint table; on a variant with another stop gap or spring rate than its
    file they would be the file's model's, so they are refused with a message; on the
    file's own model they are not."""
    from kcsusp.errors import InputError

    susp = kcsusp.load_model(MODELS / "five_link_stops.toml", mode="compliant")
    spec = S.model_spec(susp)
    (hp,) = [p for p in S.parameters(susp, kinds=("hardpoints",), spec=spec) if p.name == "hardpoints.spring_lower.z"]
    gap = next(p for p in S.parameters(susp, kinds=("nonlinear",)) if p.name == "stops.bump_stop.gap")
    load = W(fz=9000.0)
    S.sensitivity(solve(susp, load=load), params=[hp], outputs=["toe_deg"], spec=spec)
    for variant in (S.variant(susp, gap, 24e-3), S.with_rates(susp, {"spring": 80e3})):
        with pytest.raises(InputError, match="differs from its hardpoint table"):
            S.sensitivity(solve(variant, load=load), params=[hp], outputs=["toe_deg"], spec=spec)
