"""Sensitivities from the converged KKT system (kcsusp.sensitivity) against finite
differences of full re-solves, for every parameter kind and every output kind, both modes,
several topologies.

Reference: central differences of re-solved equilibria (tolerance 1e-12) of models with the
parameter moved by +/- h, h/2 and h/4, Richardson-extrapolated twice (truncation O(h^6));
h = 4 % of a rate, 0.16 mm of a hardpoint or the wheel radius, 0.16 mrad of an angle. Smaller
steps drown in the re-solves' round-off (reaction moments carry ~1e-9 N*m of it); plain
central differences at larger steps are too coarse where an output moves strongly
nonlinearly (the five-link's spring seat sits on its link's axis, held in torsion by the
bushings' 3 N*m/rad only). An entry counts as negligible when its effect (of 1 % of a rate or the
wheel radius, 1 mm of a hardpoint, 1 deg of an angle) is below 1 % of the largest such effect
in its output's row (over the checked parameters and every rate) or below 1e-6 of the output's size (+1 in its unit): there both the reference
and the directional derivative are dominated by the round-off of the output itself (a
reaction moment about its mount is a difference of moments about the origin).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import kcsusp
from kcsusp import sensitivity as S
from kcsusp.errors import InputError
from kcsusp.solve import SolveOptions, solve
from tests.conftest import FIVE_LINK_TOML, ROOT
from tests.derivative_checks import chart, fd_jacobian

TIGHT = SolveOptions(tolerance=1e-12)
TOL = 1e-5


def _reference(susp, spec, eq, p, names):
    """Central differences of re-solves at h, h/2, h/4, Richardson-extrapolated twice
    (truncation O(h^6)) [output unit / param unit]. Angles step 1.6 mrad, which keeps the
    re-solves' round-off (about 1e-13 m where a link's soft torsion leaves a point loosely
    held) three orders below the differences; coordinates 0.16 mm, since 1.6 mm off the link
    axis already tips the five-link's lower rear link over on its torsion bushing."""
    h = (4e-2 * p.si_value if p.kind in ("bushings", "spring")
         else 1.6e-3 if p.kind == "orientation" else 1.6e-4)

    def central(step):
        vals = []
        for sign in (1.0, -1.0):
            v = S.variant(susp, p, p.si_value + sign * step, spec=spec)
            e = solve(v, load=eq.inputs.load, rack_travel=eq.inputs.rack_travel,
                      wheel_travel=eq.inputs.wheel_travel, options=TIGHT)
            assert e.converged, e.message
            assert len(e.active_bounds) == len(eq.active_bounds)  # the same active set
            vals.append(S.evaluate_outputs(e, names))
        return (vals[0] - vals[1]) / (2 * step) * p.si_per_unit

    d1, d2, d4 = central(h), central(h / 2), central(h / 4)
    return (16 * (4 * d4 - d2) / 3 - (4 * d2 - d1) / 3) / 15


def _change(p) -> float:
    """A typical change of a parameter [its unit]: 1 % of a rate or of the wheel radius, 1 mm
    of a hardpoint coordinate, 1 deg of an angle."""
    return {"hardpoints": 1.0, "orientation": 1.0}.get(p.kind, abs(p.value) / 100.0)


def _effects(sens) -> np.ndarray:
    return sens.derivatives * np.array([_change(p) for p in sens.parameters])[None, :]


def _check(model, mode, chosen, *, load, rack=0.0, travel=None):
    susp = kcsusp.load_model(model if isinstance(model, Path) else ROOT / "models" / model, mode=mode)
    spec = S.model_spec(susp)
    eq = solve(susp, load=load, rack_travel=rack, wheel_travel=travel, options=TIGHT)
    assert eq.converged, eq.message
    allp = {p.name: p for p in S.parameters(susp, spec=spec)}
    params = [allp[n] for n in chosen]
    sens = S.sensitivity(eq, params=params, spec=spec)
    # the largest effects come from rates and geometry alike: the row scale spans both
    rates = S.sensitivity(eq, params=("bushings", "spring"), spec=spec)
    names = [n for n, _ in sens.outputs]
    rowmax = np.maximum(np.abs(_effects(sens)).max(axis=1), np.abs(_effects(rates)).max(axis=1))
    checked_kinds = set()
    worst = 0.0
    for j, p in enumerate(params):
        ref = _reference(susp, spec, eq, p, names)
        got = sens.derivatives[:, j]
        effect = np.abs(ref) * _change(p)
        big = effect > np.maximum(1e-2 * rowmax, 1e-6 * (np.abs(sens.values) + 1.0))
        err = np.abs(got - ref)[big] / np.abs(ref)[big]
        tol = np.full(len(names), TOL)[big]
        if err.size:
            i = int(np.argmax(err / tol))
            worst = max(worst, float(err[i]))
            assert err[i] <= tol[i], (p.name, [n for n, b in zip(names, big) if b][i], got[big][i], ref[big][i])
        checked_kinds |= {n.split(".")[0] if not n.startswith(("bushings.", "chassis_reactions."))
                          else n.split(".")[0] + "." + n.split(".")[2] for n, b in zip(names, big) if b}
    return sens, checked_kinds, worst


FIVE_LINK_PARAMS = ["bushings.lower_rear_inner.k_trans.y", "bushings.upper_front_inner.k_rot.z",
                    "spring.rate", "bushings.lower_rear_inner.orientation_zyx.x",
                    "hardpoints.tierod_outer.x", "hardpoints.spring_lower.z", "wheel.radius"]


def test_five_link_compliant_every_parameter_kind_and_output_kind_match_resolves():
    """Five-link, compliant, 5 kN up + 1 kN lateral + 0.5 kN braking at the moving contact
    point: bushing rates (both kinds), spring rate (design load held), orientation angles,
    hardpoints (incl. the spring seat), wheel radius; every output kind is checked."""
    load = kcsusp.WheelLoad.from_engineering(fz=5000.0, fy=1000.0, fx=-500.0)
    sens, kinds, worst = _check("five_link.toml", "compliant", FIVE_LINK_PARAMS, load=load)
    assert kinds >= {"toe_deg", "camber_deg", "wheel_centre_mm", "contact_point_mm", "spring_length_mm",
                     "spring_force_N", "hardpoints_mm", "bushings.force_N", "bushings.moment_Nm",
                     "bushings.deflection_mm", "bushings.rotation_deg", "chassis_reactions.force_N",
                     "chassis_reactions.moment_Nm"}
    assert "design_load" in sens.spring_sizing


def test_five_link_kinematic_with_rig_and_rack_match_resolves():
    """Kinematic mode, rig holding the wheel centre 30 mm up, rack 5 mm, 2 kN lateral: the
    rig and rack rows' multipliers carry the reactions; hardpoints move the rig target too."""
    load = kcsusp.WheelLoad.from_engineering(fz=4000.0, fy=2000.0)
    params = ["spring.rate", "hardpoints.tierod_inner.y", "hardpoints.wheel_centre.z", "wheel.radius"]
    _, kinds, _ = _check("five_link.toml", "kinematic", params, load=load, rack=0.005, travel=0.03)
    assert kinds >= {"toe_deg", "camber_deg", "wheel_centre_mm", "contact_point_mm", "hardpoints_mm",
                     "chassis_reactions.force_N"}


@pytest.mark.parametrize("model, params", [
    ("double_wishbone.toml", ["spring.rate", "hardpoints.uca_outer.z", "hardpoints.tierod_inner.x",
                              "bushings.lca_rear.orientation_zyx.y"]),
    ("macpherson.toml", ["hardpoints.strut_top.y", "hardpoints.lca_outer.x"]),
])
def test_other_topologies_match_resolves(model, params):
    """Double wishbone (A-arm pivots on bushings) and MacPherson (strut line closure),
    compliant, 4 kN up and 1.5 kN lateral."""
    susp = kcsusp.load_model(ROOT / "models" / model)
    names = {p.name for p in S.parameters(susp)}
    params = [p for p in params if p in names]
    rates = [p.name for p in S.parameters(susp, kinds=("bushings",))][3:5]
    load = kcsusp.WheelLoad.from_engineering(fz=4000.0, fy=1500.0)
    _check(model, "compliant", sorted(set(params + rates)), load=load)


def test_geometric_output_jacobian_matches_finite_differences_in_the_tangent(compliant):
    """The exact d(output)/dv of toe, camber, wheel centre, contact point, spring and
    hardpoints equals central differences of the outputs over the tangent chart."""
    eq = solve(compliant, load=kcsusp.WheelLoad.from_engineering(fz=5000.0, fy=2000.0))
    names = [n for n, _ in S.select_outputs(eq) if S._is_geometric(n)]
    G = S.geometric_jacobian(eq, names)

    def outputs(v):
        import dataclasses

        return S.evaluate_outputs(dataclasses.replace(eq, q=chart(compliant, eq.q, v)), names)

    F = fd_jacobian(outputs, compliant.nv, h=1e-6)
    assert np.max(np.abs(G - F)) <= 1e-6 * np.max(np.abs(F))


def test_spring_rate_with_free_length_held_differs_from_design_load_held(compliant):
    """With the design load held the free length follows the rate (a stiffer spring is
    shorter free); with the free length held it stays. Both derivatives match re-solves of
    their own variants, and they differ."""
    import dataclasses

    from kcsusp.elements import CoilSpring

    load = kcsusp.WheelLoad.from_engineering(fz=5000.0)
    sp = compliant.spring
    fixed = CoilSpring(sp.name, frame1=sp.frame1, frame2=sp.frame2, joint_a=sp.joint_a, joint_b=sp.joint_b,
                       rate=sp.rate, free_length=sp.free_length, mount=sp.mount,
                       sizing={"free_length": sp.free_length})
    by_length = dataclasses.replace(compliant, elements=tuple(fixed if e is sp else e for e in compliant.elements),
                                    corners=(dataclasses.replace(compliant.corners[0], spring=fixed),),
                                    _support_cache={})
    outs = ["wheel_centre_mm.z", "spring_force_N", "toe_deg"]
    derivs = []
    for susp, shorter in ((compliant, True), (by_length, False)):
        eq = solve(susp, load=load, options=TIGHT)
        p = S.parameters(susp, kinds=("spring",))[0]
        stiff = S.variant(susp, p, p.si_value * 1.1)
        assert (stiff.spring.free_length < susp.spring.free_length) is shorter
        sens = S.sensitivity(eq, params=[p], outputs=outs)
        ref = _reference(susp, None, eq, p, [n for n, _ in sens.outputs])
        assert np.allclose(sens.derivatives[:, 0], ref, rtol=1e-6, atol=0)
        derivs.append(sens.derivatives[:, 0])
    assert "free_length" in S.spring_sizing(by_length)
    assert not np.allclose(derivs[0], derivs[1], rtol=1e-2)
    # the variant's free length is the one loading the file with that rate gives
    from kcsusp.model import suspension_from_urdf
    from kcsusp.topologies import build_urdf

    spec = S.model_spec(compliant)
    rebuilt = suspension_from_urdf(build_urdf(dataclasses.replace(
        spec, spring=dataclasses.replace(spec.spring, rate=spec.spring.rate * 1.1))), mode="compliant")
    assert S.with_rates(compliant, {"spring": sp.rate * 1.1}).spring.free_length == pytest.approx(
        rebuilt.spring.free_length, rel=1e-12)


def test_tables_rank_by_normalised_effect_and_json_has_the_documented_shape(compliant):
    """The ranked table puts the largest |normalised| first per output; normalised =
    derivative * value / 100; the JSON object has one row per output, one column per parameter."""
    eq = solve(compliant, load=kcsusp.WheelLoad.from_engineering(fz=5000.0))
    sens = S.sensitivity(eq, params=("bushings", "spring"), outputs=["toe_deg", "wheel_centre_mm.*"])
    ranked = sens.ranked("toe_deg")
    assert list(ranked["rank"]) == list(range(1, len(sens.parameters) + 1))
    assert np.all(np.diff(np.abs(ranked["normalised"].to_numpy())) <= 0)
    values = np.array([p.value for p in sens.parameters])
    assert np.allclose(sens.normalised, sens.derivatives * values / 100.0)
    d = sens.to_dict()
    assert d["converged"] is True and d["mode"] == "compliant"
    assert len(d["derivatives"]) == len(d["outputs"]) == 4
    assert all(len(row) == len(d["parameters"]) == 25 for row in d["derivatives"])
    assert d["parameters"][0] == {"name": "bushings.upper_front_inner.k_trans.x", "unit": "N/mm", "value": 2200.0}
    table = sens.table(normalised=True)
    assert table.loc["toe_deg", ranked["parameter"][0]] == pytest.approx(ranked["normalised"][0])


def test_bad_requests_are_clear_errors(compliant):
    """Unknown kinds and outputs, a non-converged point and geometry without a hardpoint
    file are one-line InputErrors."""
    eq = solve(compliant, load=kcsusp.WheelLoad.from_engineering(fz=5000.0))
    with pytest.raises(InputError, match="unknown parameter kind"):
        S.sensitivity(eq, params=("bushing",))
    with pytest.raises(InputError, match="no output matches"):
        S.sensitivity(eq, params=("spring",), outputs=["toe"])
    import dataclasses

    folded = dataclasses.replace(eq, converged=False, status="fold", message="no equilibrium past 40 %")
    with pytest.raises(InputError, match="converged equilibrium"):
        S.sensitivity(folded)
    urdf = kcsusp.load_model(ROOT / "models" / "urdf" / "five_link.urdf")
    eq_u = solve(urdf, load=kcsusp.WheelLoad.from_engineering(fz=5000.0))
    assert S.sensitivity(eq_u, params=("spring",)).derivatives.shape[1] == 1
    with pytest.raises(InputError, match="hardpoint file"):
        S.sensitivity(eq_u, params=("hardpoints",))


def test_cli_json_matches_python_and_report_files_are_written(tmp_path, capsys, compliant):
    """``kcsusp sensitivity --json`` prints the documented object with the same numbers as
    the Python front door; ``--out`` writes CSV, Parquet, the heat map and bar charts; a bad
    kind is a one-line error with exit 1."""
    import json

    import pandas as pd

    from kcsusp.cli import main

    code = main(["sensitivity", str(FIVE_LINK_TOML), "--fz", "5000", "--fy", "1000", "--params", "bushings,spring",
                 "--outputs", "toe_deg,camber_deg,wheel_centre_mm.*", "--out", str(tmp_path), "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert [o["name"] for o in d["outputs"]] == ["toe_deg", "camber_deg", "wheel_centre_mm.x", "wheel_centre_mm.y",
                                                 "wheel_centre_mm.z"]
    eq = solve(compliant, load=kcsusp.WheelLoad.from_engineering(fz=5000.0, fy=1000.0))
    sens = S.sensitivity(eq, params=("bushings", "spring"), outputs=["toe_deg", "camber_deg", "wheel_centre_mm.*"])
    assert np.allclose(np.array(d["derivatives"]), sens.derivatives, rtol=1e-9, atol=1e-15)
    assert np.allclose(np.array(d["normalised"]), sens.normalised, rtol=1e-9, atol=1e-15)
    ranked = pd.read_parquet(tmp_path / "ranked.parquet")
    assert set(ranked["output"]) == {o["name"] for o in d["outputs"]}
    assert pd.read_csv(tmp_path / "derivatives.csv").shape == (5, 1 + 25)
    assert (tmp_path / "heatmap.png").stat().st_size > 10_000
    assert (tmp_path / "bars" / "toe_deg.png").exists()
    assert main(["sensitivity", str(FIVE_LINK_TOML), "--params", "bushing"]) == 1
    assert "unknown parameter kind" in capsys.readouterr().err


def test_compliance_metric_derivatives_match_resolved_metrics(compliant):
    """Derivatives of the compliance metrics (lateral force steer and camber, wheel rate,
    braking and traction steer, ...) at the design-load equilibrium, from central differences
    of the exact tangent along dq/dp, against the metrics of re-solved variants. These are
    rates of a nearly singular linearisation (links held in torsion by 3 N*m/rad); every
    part of their derivative is Richardson-extrapolated, so 1e-5 holds as for the outputs."""
    from kcsusp.rig import compliance_metrics_at

    spec = S.model_spec(compliant)
    eq = solve(compliant, load=kcsusp.WheelLoad.from_engineering(fz=4000.0), options=TIGHT)
    chosen = ["bushings.lower_rear_inner.k_trans.y", "spring.rate", "hardpoints.tierod_outer.x",
              "bushings.lower_front_inner.orientation_zyx.z", "wheel.radius"]
    allp = {p.name: p for p in S.parameters(compliant, spec=spec)}
    params = [allp[n] for n in chosen]
    sens = S.sensitivity(eq, params=params, outputs=[], metrics=True, spec=spec)
    rates = S.sensitivity(eq, params=("bushings", "spring"), outputs=[], metrics=True)
    names = [n for n, _ in sens.outputs]
    assert {"lateral_force_steer", "lateral_force_camber", "wheel_rate", "braking_steer"} <= set(names)
    rowmax = np.maximum(np.abs(_effects(sens)).max(axis=1), np.abs(_effects(rates)).max(axis=1))

    def metrics(e):
        return np.array([m.value for m in compliance_metrics_at(e, mode="compliant")[0]])

    checked = []
    for j, p in enumerate(params):
        h = 4e-2 * p.si_value if p.kind in ("bushings", "spring") else 1.6e-4

        def central(step):
            v = [metrics(solve(S.variant(compliant, p, p.si_value + sg * step, spec=spec), load=eq.inputs.load,
                               options=TIGHT)) for sg in (1.0, -1.0)]
            return (v[0] - v[1]) / (2 * step) * p.si_per_unit

        d1, d2, d4 = central(h), central(h / 2), central(h / 4)
        ref = (16 * (4 * d4 - d2) / 3 - (4 * d2 - d1) / 3) / 15
        big = np.abs(ref) * _change(p) > 1e-2 * rowmax
        if big.any():
            checked.append(p.kind)
            err = np.abs(sens.derivatives[big, j] - ref[big]) / np.abs(ref[big])
            assert err.max() <= TOL, (p.name, np.array(names)[big][np.argmax(err)], err.max())
    assert set(checked) == {"bushings", "spring", "hardpoints", "orientation", "wheel"}


@pytest.mark.parametrize("mode", ["compliant", "kinematic"])
def test_bounce_metric_derivatives_match_resolved_metrics(mode, compliant):
    """Derivatives of the bounce test's metrics (bump steer, camber gain, motion ratio, wheel
    rate along the test, roll centre height, steer axis) at the reference state (the rig
    holds the wheel centre at design height), against the same metrics of re-solved
    variants (Richardson-extrapolated central differences). Rates of the linearisation, as
    the compliance metrics: tolerance 1e-5 where the effect of a typical change is at least
    1 % of the largest one on that metric."""
    susp = compliant if mode == "compliant" else kcsusp.load_model(FIVE_LINK_TOML, mode=mode)
    spec = S.model_spec(susp)
    eq = solve(susp, wheel_travel=0.0, options=TIGHT)
    chosen = ["spring.rate", "hardpoints.upper_front_inner.z", "hardpoints.lower_rear_outer.y", "wheel.radius"]
    if mode == "compliant":
        chosen += ["bushings.lower_rear_inner.k_trans.z", "bushings.lower_rear_inner.orientation_zyx.y"]
    allp = {p.name: p for p in S.parameters(susp, spec=spec)}
    params = [allp[n] for n in chosen]
    sens = S.sensitivity(eq, params=params, outputs=[], metrics="bounce", spec=spec)
    # "significant" is judged within a group: the bushings' effects (1 % of a rate, 1 deg of an
    # orientation) are small beside a 1 mm hardpoint move, but are what a bushing study ranks
    geo = np.array([p.kind in ("hardpoints", "wheel") for p in params])
    rowmax_geo = np.abs(_effects(sens)[:, geo]).max(axis=1)
    rowmax_soft = rowmax_geo
    if mode == "compliant":
        soft = S.sensitivity(eq, params=("bushings", "spring", "orientation"), outputs=[], metrics="bounce", spec=spec)
        rowmax_soft = np.abs(_effects(soft)).max(axis=1)
    names = [n for n, _ in sens.outputs]
    assert {"bump_steer", "camber_gain", "spring_motion_ratio", "bounce_wheel_rate", "roll_centre_height",
            "caster", "kpi"} <= set(names)
    # the values are those of the K&C suite at design (its reference state)
    from kcsusp.rig import reference_metrics
    suite = {m.name: m.value for m in reference_metrics(susp, mode=mode)}
    assert "roll_centre_migration" in suite and "roll_centre_migration" not in names
    for n, v in zip(names, sens.values):
        assert v == pytest.approx(suite[n], rel=1e-9, abs=1e-9), n

    def metrics(e):
        return S._metric_values(e, "bounce", names)[2]

    checked = []
    for j, p in enumerate(params):
        h = 4e-2 * p.si_value if p.kind in ("bushings", "spring") else 1.6e-4

        def central(step):
            v = [metrics(solve(S.variant(susp, p, p.si_value + sg * step, spec=spec), wheel_travel=0.0,
                               options=TIGHT)) for sg in (1.0, -1.0)]
            return (v[0] - v[1]) / (2 * step) * p.si_per_unit

        d1, d2, d4 = central(h), central(h / 2), central(h / 4)
        ref = (16 * (4 * d4 - d2) / 3 - (4 * d2 - d1) / 3) / 15
        big = np.abs(ref) * _change(p) > 1e-2 * (rowmax_geo if geo[j] else rowmax_soft)
        if big.any():
            checked.append(p.kind)
            err = np.abs(sens.derivatives[big, j] - ref[big]) / np.abs(ref[big])
            assert err.max() <= TOL, (p.name, np.array(names)[big][np.argmax(err)], err.max())
    assert {"spring", "hardpoints", "wheel"} <= set(checked)
    if mode == "compliant":
        assert {"bushings", "orientation"} <= set(checked)


def test_bounce_metrics_need_a_point_of_the_bounce_test(compliant):
    eq = solve(compliant, load=kcsusp.WheelLoad.from_engineering(fz=4000.0))
    with pytest.raises(InputError, match="wheel_travel"):
        S.sensitivity(eq, params=("spring",), outputs=[], metrics="bounce")
    with pytest.raises(InputError, match="unknown metric set"):
        S.sensitivity(eq, params=("spring",), outputs=[], metrics="roll")


def test_left_and_right_corners_have_mirrored_sensitivities(compliant, compliant_right):
    """Mirror symmetry (y -> -y) under mirrored loads: toe, camber, wheel-centre x and z and
    bushing forces along x have the same derivatives on both sides w.r.t. every rate and the
    x, z hardpoint coordinates; w.r.t. a hardpoint's y (which is mirrored) they change sign;
    wheel-centre y derivatives change sign w.r.t. the rates."""
    outs = ["toe_deg", "camber_deg", "wheel_centre_mm.*", "bushings.lower_rear_inner.force_N.x"]
    chosen = ["hardpoints.tierod_outer.x", "hardpoints.tierod_outer.y", "hardpoints.upper_front_inner.z"]
    tables = []
    for susp, s in ((compliant, 1.0), (compliant_right, -1.0)):
        eq = solve(susp, load=kcsusp.WheelLoad.from_engineering(fz=5000.0, fy=s * 1500.0, fx=-800.0))
        allp = {p.name: p for p in S.parameters(susp)}
        params = S.parameters(susp, kinds=("bushings", "spring")) + [allp[n] for n in chosen]
        tables.append(S.sensitivity(eq, params=params, outputs=outs).table())
    left, right = tables
    same = ["toe_deg", "camber_deg", "wheel_centre_mm.x", "wheel_centre_mm.z", "bushings.lower_rear_inner.force_N.x"]
    flip_cols = ["hardpoints.tierod_outer.y"]
    keep_cols = [c for c in left.columns if c not in flip_cols]
    scale = np.abs(left.loc[same]).to_numpy().max(axis=1, keepdims=True)
    assert np.allclose(left.loc[same, keep_cols], right.loc[same, keep_cols], rtol=0, atol=1e-7 * scale)
    assert np.allclose(left.loc[same, flip_cols], -right.loc[same, flip_cols], rtol=0, atol=1e-7 * scale)
    rates = [c for c in left.columns if not c.startswith("hardpoints.")]
    y = "wheel_centre_mm.y"
    assert np.allclose(left.loc[y, rates], -right.loc[y, rates], rtol=0, atol=1e-7 * np.abs(left.loc[y, rates]).max())


def test_compliant_rack_against_its_stop_matches_resolves(tmp_path):
    """A compliant steering rack (20 N/mm) pushed onto its 1 mm stop by an aligning torque:
    the stop's row joins the KKT system and its multiplier's derivative carries the rack
    reaction."""
    text = (ROOT / "models" / "five_link.toml").read_text().replace(
        "travel_limit = 80.0", "travel_limit = 1.0\nstiffness = 20.0")
    path = tmp_path / "stopped.toml"
    path.write_text(text)
    load = kcsusp.WheelLoad.from_engineering(fz=4000.0, mz=60.0)
    eq = solve(kcsusp.load_model(path), load=load, options=TIGHT)
    assert eq.converged and eq.active_bounds
    _, kinds, _ = _check(path, "compliant", ["bushings.lower_rear_inner.k_trans.y", "spring.rate",
                                             "hardpoints.tierod_outer.x"], load=load)
    assert "chassis_reactions.force_N" in kinds


def test_cli_test_flag_differentiates_that_tests_metrics_at_the_reference_state(capsys, compliant):
    """``--test bounce``: the bounce metrics at the reference state (rig at design height);
    ``--test lateral``: only the lateral compliance metrics, at the reference state too."""
    import json

    from kcsusp.cli import main

    assert main(["sensitivity", str(FIVE_LINK_TOML), "--test", "bounce", "--params", "spring", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    eq = solve(compliant, wheel_travel=0.0)
    sens = S.sensitivity(eq, params=("spring",), outputs=[], metrics="bounce")
    assert [o["name"] for o in d["outputs"]] == [n for n, _ in sens.outputs]
    assert np.allclose(np.array(d["derivatives"]), sens.derivatives, rtol=1e-9, atol=1e-15)
    assert main(["sensitivity", str(FIVE_LINK_TOML), "--test", "lateral", "--params", "spring", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert {o["name"] for o in d["outputs"]} == {"lateral_force_compliance", "lateral_force_steer", "lateral_force_camber"}
    full = S.sensitivity(eq, params=("spring",), outputs=[], metrics=True)
    for o, row in zip(d["outputs"], d["derivatives"]):
        i = [n for n, _ in full.outputs].index(o["name"])
        assert o["value"] == pytest.approx(full.values[i], rel=1e-12)
        assert row[0] == pytest.approx(full.derivatives[i, 0], rel=1e-9)


@pytest.mark.parametrize("stem, mode", [("five_link", "compliant"), ("macpherson", "kinematic")])
def test_geometric_partials_on_the_model_varied_in_place_equal_rebuilt_models(stem, mode):
    """Hardpoint, bushing-angle and wheel-radius derivatives taken on one built model varied in
    place (several geometric parameters) equal those on models rebuilt from the varied
    hardpoint table (one at a time), to 1e-9 of the largest derivative of the same unit (the
    rebuilt models carry the URDF text's round-off); the in-place models stay apart (each
    parameter's kept models give its own explicit output derivatives)."""
    susp = kcsusp.load_model(ROOT / "models" / f"{stem}.toml", mode=mode)
    eq = solve(susp, load=kcsusp.WheelLoad.from_engineering(fz=4000.0, fy=1500.0))
    spec = S.model_spec(susp)
    geo = [p for p in S.parameters(susp, spec=spec) if p.kind in ("hardpoints", "orientation", "wheel")]
    params = geo[::5] + [geo[-1]]
    assert {p.kind for p in params} >= {"hardpoints", "orientation", "wheel"}
    assert S._in_place_builder(susp, spec, params) is not None
    fast = S.sensitivity(eq, params=params, spec=spec)
    was, S.IN_PLACE_FROM = S.IN_PLACE_FROM, 10 ** 9
    try:
        assert S._in_place_builder(susp, spec, params) is None
        ref = S.sensitivity(eq, params=params, spec=spec)
    finally:
        S.IN_PLACE_FROM = was
    units = np.array([u for _, u in ref.outputs])
    for u in set(units):
        rows = units == u
        scale = np.abs(ref.derivatives[rows]).max()
        assert scale > 0.0
        np.testing.assert_allclose(fast.derivatives[rows], ref.derivatives[rows], rtol=0.0, atol=1e-9 * scale)
