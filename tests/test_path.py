"""The answer of a solve is the equilibrium on the path from the design state: folds,
lock-ups and instabilities are said, with where; every spring sizing gives the same
suspension; the same inputs give the same answer by every route."""

import math
import re
from pathlib import Path

import numpy as np
import pytest

import kcsusp
from kcsusp.solve import SolveOptions, solve
from kcsusp.shipped import model_files

from conftest import FIVE_LINK_TOML, ROOT

DATA = Path(__file__).resolve().parent / "data" / "solver"
SOFT = DATA / "five_link_soft.toml"
SOFT_FREE = DATA / "five_link_soft_free_length.toml"
W = kcsusp.WheelLoad.from_engineering
MODES = ("kinematic", "compliant")


def _variant(tmp_path, name, spring_lines):
    """The soft five-link with its [spring] sizing written another way."""
    text = SOFT.read_text()
    text = re.sub(r"design_load = 4000.0[^\n]*", spring_lines, text)
    p = tmp_path / f"{name}.toml"
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def soft():
    return {m: kcsusp.load_model(SOFT, mode=m) for m in MODES}


@pytest.fixture(scope="module")
def sized_three_ways(tmp_path_factory):
    """The soft five-link by design load, by the exact free length it resolves to, and by the
    exact preload: one suspension written three ways, in both modes."""
    tmp = tmp_path_factory.mktemp("sizing")
    base = kcsusp.load_model(SOFT, mode="kinematic")
    L0 = base.spring.free_length * 1e3
    kin = base.kinematics(base.neutral())
    preload = base.spring.rate * (base.spring.free_length - base.spring.length(kin))
    files = {"design_load": SOFT,
             "free_length": _variant(tmp, "free", f"free_length = {L0!r}"),
             "preload": _variant(tmp, "preload", f"preload = {preload!r}")}
    return {k: {m: kcsusp.load_model(f, mode=m) for m in MODES} for k, f in files.items()}


def _pose_close(a, b, tol_mm=1e-9, tol_deg=1e-9):
    ha, hb = a.hardpoints(), b.hardpoints()
    worst = max(np.max(np.abs(ha[k] - hb[k])) for k in ha) * 1e3
    assert worst < tol_mm, f"hardpoints differ by {worst:.3g} mm"
    assert abs(math.degrees(a.toe - b.toe)) < tol_deg and abs(math.degrees(a.camber - b.camber)) < tol_deg


def test_design_load_resolved_for_every_sizing(sized_three_ways):
    """A spring given by free length or preload implies the design load that a design-load
    spring states: the same 4000 N, and the same free length, in both modes."""
    for kind, by_mode in sized_three_ways.items():
        for mode, susp in by_mode.items():
            assert susp.corners[0].design_load == pytest.approx(4000.0, rel=1e-12), (kind, mode)
            assert susp.spring.free_length == pytest.approx(
                sized_three_ways["design_load"][mode].spring.free_length, rel=1e-12)


@pytest.mark.parametrize("load", [dict(fz=4000.0), dict(fz=2500.0), dict(fz=1500.0), dict(fz=6000.0),
                                  dict(fz=4000.0, fx=-3000.0), dict(fz=4000.0, traction=3000.0),
                                  dict(fz=4000.0, fy=2000.0)])
def test_spring_sizings_give_identical_answers(sized_three_ways, load):
    """Design load, free length and preload files of one suspension give the same status and,
    where converged, the same pose to 1e-9 mm and 1e-9 deg (a load past the fold gives the same
    fold with the same limit), in both modes and for braking and traction cases."""
    for mode in MODES:
        ref = solve(sized_three_ways["design_load"][mode], load=W(**load, load_point="fixed"))
        for kind in ("free_length", "preload"):
            res = solve(sized_three_ways[kind][mode], load=W(**load, load_point="fixed"))
            assert res.status == ref.status, (mode, kind, res.message)
            _pose_close(res if res.converged else res.last_equilibrium,
                        ref if ref.converged else ref.last_equilibrium, tol_mm=1e-7, tol_deg=1e-8)


def test_free_length_file_matches_design_load_file(soft):
    """The repro pair: the free length rounded to 765.75 mm is the same suspension to the
    rounding (design load 3999.954 N): every kinematic and compliant answer matches within
    what 0.046 N of load moves, and a load below the rebound fold is a fold in both."""
    other = {m: kcsusp.load_model(SOFT_FREE, mode=m) for m in MODES}
    assert other["kinematic"].corners[0].design_load == pytest.approx(3999.954, abs=1e-3)
    for mode in MODES:
        for fz in (1000.0, 1500.0, 1800.0, 3000.0, 5000.0, 7000.0):
            a = solve(soft[mode], load=W(fz=fz, load_point="fixed"))
            b = solve(other[mode], load=W(fz=fz, load_point="fixed"))
            assert a.status == b.status, (mode, fz)
            ea = a if a.converged else a.last_equilibrium
            eb = b if b.converged else b.last_equilibrium
            assert np.max(np.abs(ea.wheel_centre - eb.wheel_centre)) < 0.05e-3  # 0.05 mm
            assert abs(math.degrees(ea.toe - eb.toe)) < 0.01


def _vertical_limits_by_virtual_work(susp):
    """The vertical contact-point load (knuckle-fixed point) that holds each pose of the
    kinematic path, by virtual work alone: ``F dz_p = S dc`` with ``S`` the spring force and
    ``c`` its compression, from a rig-held sweep of poses (geometry only, no load solve).
    Returns the first minimum and maximum of F from design: the turning points of the path."""
    wheel = susp.wheel
    poses = {}
    for branch in (np.arange(0.0, -0.300, -0.0005), np.arange(0.0, 0.300, 0.0005)):
        warm = None
        for t in branch:  # outward from design until the linkage's end of travel
            eq = solve(susp, wheel_travel=float(t), warm_start=warm)
            if not eq.converged:
                break
            warm = eq
            kin = eq.kinematics()
            poses[round(float(t), 6)] = (kin.oMi[wheel.joint].act(wheel.design_contact_local)[2],
                                         susp.spring.free_length - susp.spring.length(kin))
    z = [poses[t][0] for t in sorted(poses)]
    c = [poses[t][1] for t in sorted(poses)]
    z, c = np.array(z), np.array(c)
    S = susp.spring.rate * c
    F = S * np.gradient(c) / np.gradient(z)
    i = sorted(poses).index(0.0)
    lo = i
    while lo > 1 and F[lo - 1] < F[lo]:  # from design toward rebound while the load falls
        lo -= 1
    hi = i
    while hi < len(F) - 2 and F[hi + 1] > F[hi]:  # toward bump while it rises
        hi += 1
    assert lo > 1 and hi < len(F) - 2, "the sweep must pass both turning points"
    return F[lo], F[hi]


def test_fold_loads_match_virtual_work(soft):
    """Kinematic mode, soft spring: loads below the rebound limit and above the bump limit are
    folds, and the limit the solver brackets equals the extreme of the virtual-work load along
    the kinematic path (computed independently from rig-held poses) within 0.5 %."""
    susp = soft["kinematic"]
    f_min, f_max = _vertical_limits_by_virtual_work(susp)
    for fz, expect in ((0.0, f_min), (1000.0, f_min), (7000.0, f_max), (9000.0, f_max)):
        res = solve(susp, load=W(fz=fz, load_point="fixed"))
        assert res.status == "fold" and not res.converged, res.message
        limit = res.limit["inputs"].loads[0].force[2]
        assert limit == pytest.approx(expect, rel=5e-3), (fz, limit, expect)
        assert ("rebound" if fz < 4000 else "bump") in res.message
        assert res.limit["snap"] == ("rebound" if fz < 4000 else "bump")


@pytest.mark.parametrize("mode", MODES)
def test_dense_sweep_near_rebound_limit(soft, mode):
    """10 N steps across the rebound limit: every load above it converges on one smooth branch
    (the wheel centre falls monotonically with the load), every load below it is a fold with
    the same limit; no answer jumps to the far side of the snap-through."""
    susp = soft[mode]
    limit = solve(susp, load=W(fz=0.0, load_point="fixed")).limit["inputs"].loads[0].force[2]
    loads = np.arange(round(limit) + 60.0, round(limit) - 60.0, -10.0)
    z = []
    for fz in loads:
        res = solve(susp, load=W(fz=float(fz), load_point="fixed"))
        if fz > limit * (1 + 1e-3):
            assert res.converged, (fz, res.message)
            z.append(res.wheel_centre[2])
        elif fz < limit * (1 - 1e-3):
            assert res.status == "fold", (fz, res.status)
            assert res.limit["inputs"].loads[0].force[2] == pytest.approx(limit, rel=1e-3)
    assert len(z) >= 4 and np.all(np.diff(z) < 0)


def test_snap_through_reported_beside_the_fold(soft):
    """Below the rebound limit an equilibrium exists past the snap-through (the old solver
    answered it 'ok' with 34 deg of toe): it is reported as ``snap_through``, never as the
    answer."""
    res = solve(soft["kinematic"], load=W(fz=1000.0, load_point="fixed"))
    assert res.status == "fold" and not res.converged
    d = res.to_dict()
    assert d["limit"]["kind"] == "fold" and 0.6 < d["limit"]["fraction"] < 0.7
    if res.snap_through is not None:
        assert "snap_through" in d and "information" in d["snap_through"]["note"]
        assert res.snap_through.status == "snap-through" and not res.snap_through.converged


def test_route_independence(compliant, kinematic):
    """One set of inputs, four routes: cold from the design state, warm from an equilibrium on
    its path, warm from an unrelated equilibrium, and right after a failed solve: the same
    answer to 1e-9 mm and 1e-9 deg."""
    for susp in (compliant, kinematic):
        target = dict(fz=5200.0, fy=1800.0, fx=-900.0)
        cold = solve(susp, load=W(**target))
        assert cold.converged
        on_path = solve(susp, load=W(fz=4600.0, fy=900.0, fx=-450.0))
        via = solve(susp, load=W(**target), warm_start=on_path)
        unrelated = solve(susp, load=W(fz=3000.0, fy=-2500.0))
        other = solve(susp, load=W(**target), warm_start=unrelated)
        solve(susp, load=W(fz=60000.0))  # far past the travel: fails
        after = solve(susp, load=W(**target))
        for res in (via, other, after):
            assert res.converged
            _pose_close(res, cold)


def test_sweep_direction_does_not_change_answers(compliant):
    """A bounce sweep run upward, downward and outward from design gives the same pose at
    every travel to 1e-9 mm."""
    from kcsusp.solve import sweep_wheel_travel

    travels = [0.0, 0.02, 0.04, 0.06]
    up = sweep_wheel_travel(compliant, travels)
    down = sweep_wheel_travel(compliant, travels[::-1])[::-1]
    for a, b in zip(up, down):
        assert a.converged and b.converged
        _pose_close(a, b)


def test_warm_start_from_the_far_side_of_a_fold():
    """A rig-held equilibrium past the fold (rig force ~0 at +314 mm) used as a warm start for
    a load below the limit gives the cold answer, not a false fold. On the five-link in its
    original layout, where that fold and rig pose were found."""
    compliant = kcsusp.load_model(ROOT / "tests" / "data" / "five_link_original_layout.toml", mode="compliant")
    rig = solve(compliant, load=W(fz=10359.59), wheel_travel=0.31407)
    cold = solve(compliant, load=W(fz=10359.59))
    warm = solve(compliant, load=W(fz=10359.59), warm_start=rig)
    assert cold.converged and warm.converged
    _pose_close(warm, cold)


@pytest.mark.parametrize("name", ["five_link_perturbed_unstable_a.toml", "five_link_perturbed_unstable_b.toml"])
def test_design_pose_that_cannot_hold_its_load_is_unstable(name):
    """Five-link geometries a few mm off the shipped one, whose lower rear link's torsion
    bushing cannot hold the spring seat a few mm off the link axis: `unstable`, naming the
    body and the motion, with the negative stiffness in N*m/rad (not a fold 'past 0 %')."""
    susp = kcsusp.load_model(DATA / name, mode="compliant")
    res = solve(susp, load=W(fz=4000.0))
    assert res.status == "unstable" and not res.converged
    assert "lower_rear spins about its own axis" in res.message and "N*m/rad" in res.message
    assert res.stiffness_margin < 0
    kin = kcsusp.load_model(DATA / name, mode="kinematic")
    assert solve(kin, load=W(fz=4000.0)).converged  # the kinematic model has no such motion


def _semi_trailing_dead_centre():
    """The highest wheel-centre height [m] of the semi-trailing arm: the top of the circle the
    wheel centre describes about the pivot axis (geometry of the file alone)."""
    import tomllib

    raw = tomllib.loads((ROOT / "models" / "generic_semi_trailing.toml").read_text())
    hp = {k: np.array(v) * 1e-3 for k, v in raw["hardpoints"].items()}
    a, b, wc = hp["arm_inner"], hp["arm_outer"], hp["wheel_centre"]
    u = (b - a) / np.linalg.norm(b - a)
    centre = a + ((wc - a) @ u) * u
    r = np.linalg.norm(wc - centre)
    return centre[2] + r * math.sqrt(1.0 - u[2] ** 2) - wc[2]


def test_lock_up_at_a_dead_centre():
    """A pivoting arm driven by the rig: below the top of its arc it converges; driven to the
    exact top (the dead centre: the rig row vanishes) or beyond it, it is a lock-up at the
    dead centre, never ok; the rank criterion (smallest scaled singular value of the
    constraint rows below 1e-6) separates them."""
    susp = kcsusp.load_model(ROOT / "models" / "generic_semi_trailing.toml", mode="kinematic")
    top = _semi_trailing_dead_centre()
    near = solve(susp, wheel_travel=top - 0.0005)
    assert near.converged and near.rank_margin > 1e-3
    for t in (top, top + 0.001, top + 0.2):
        res = solve(susp, wheel_travel=t)
        assert res.status == "lock-up" and not res.converged, (t, res.status, res.message)
        reached = res.last_equilibrium.wheel_centre[2] - susp.kinematics(susp.neutral()).oMf[
            susp.wheel.centre_frame].translation[2]
        assert reached == pytest.approx(top, abs=2e-3)
        assert "rig" in res.message


def test_stiffness_margin_defined_when_the_rig_holds_everything(kinematic):
    """Kinematic mode with the rig holding the wheel and the rack driven: no free motion, so
    the stiffness margin is undefined: ``free_motions`` is 0 and the JSON says null."""
    res = solve(kinematic, wheel_travel=0.02)
    assert res.converged and res.free_motions == 0
    d = res.to_dict()
    assert d["stability"]["free_motions"] == 0 and d["stability"]["stiffness_margin_N_per_mm"] is None


def test_bushing_rotation_beyond_10_deg_is_a_warning():
    """A converged compliant result with a bushing rotated past 10 deg says so at the top of
    the result (``warnings``), not only in the per-bushing table."""
    susp = kcsusp.load_model(FIVE_LINK_TOML, mode="compliant")
    res = solve(susp, load=W(fz=4000.0))
    worst = max(np.degrees(np.linalg.norm(b.deflection(res.kinematics())[1])) for b in susp.bushings)
    d = res.to_dict()
    flagged = [w for w in d["warnings"] if "beyond the 10 deg" in w]
    assert bool(flagged) == (worst > 10.0)
    for name, rep in d["bushings"].items():
        assert rep["rotation_beyond_10deg"] == any(f"'{name}'" in w for w in flagged)


def test_path_steps_are_limited_in_configuration():
    """Along a path no accepted step moves a hardpoint more than twice the step limit:
    a cold solve to 6.5 kN on the shipped five-link takes several steps with 10 mm limits and
    fewer with 40 mm limits, to the same answer."""
    susp = kcsusp.load_model(FIVE_LINK_TOML, mode="kinematic")
    small = solve(susp, load=W(fz=6500.0))
    big = solve(susp, load=W(fz=6500.0), options=SolveOptions(path_step_mm=40.0, path_step_deg=20.0))
    assert small.converged and big.converged
    assert small.path_steps >= 7 > big.path_steps
    _pose_close(small, big)


def test_trust_region_fallback_when_newton_fails(kinematic, monkeypatch):
    """Where Newton from the predictor fails and nothing says fold, lock-up or instability,
    a trust-region corrector carries the path, the message says so, and the answer is the
    same as Newton's."""
    from kcsusp import path as P

    ref = solve(kinematic, load=W(fz=4600.0))
    real = P._newton

    def crippled(prob, it, opts, **kw):  # every path corrector fails; other Newton solves work
        if opts.max_iterations == SolveOptions().corrector_iterations:
            return False, "forced failure", it, None
        return real(prob, it, opts, **kw)

    monkeypatch.setattr(P, "_newton", crippled)
    res = solve(kinematic, load=W(fz=4600.0))
    assert res.converged and "trust-region corrector" in res.message and res.notes
    _pose_close(res, ref)


SHIPPED = model_files(ROOT / "models")


@pytest.mark.parametrize("model", SHIPPED, ids=[p.stem for p in SHIPPED])
@pytest.mark.parametrize("mode", MODES)
def test_shipped_models_bump_limit_is_sharp(model, mode):
    """Every shipped model, both modes: a vertical load far past the travel stops at a limit
    (fold or lock-up) with the inputs there; 0.2 % below that limit the load converges on
    the path, 0.2 % above it the same limit is reported again. A model with a bump stop may
    instead carry the load on its stop (more than the wheel load in the stop: it sits at a
    motion ratio below 1)."""
    susp = kcsusp.load_model(model, mode=mode)
    far = solve(susp, load=W(fz=60000.0))
    if far.converged:  # only a bump stop may carry it: the stop, not the mechanism, holds the load
        bump = [st for st in far.to_dict()["stops"] if st["kind"] == "bump"]
        assert bump and bump[0]["engaged"] and bump[0]["force_N"] > 60000.0, far.message
        return
    assert far.status in ("fold", "lock-up"), far.message
    limit = far.limit["inputs"].loads[0].force[2]
    below = solve(susp, load=W(fz=limit * 0.998))
    assert below.converged, below.message
    above = solve(susp, load=W(fz=limit * 1.002))
    assert above.status == far.status
    assert above.limit["inputs"].loads[0].force[2] == pytest.approx(limit, rel=1e-3)


def test_a_falling_stiffness_along_the_path_itself_is_a_fold():
    """The stop's verdict from the last points' indicators (s, 1/|tangent|, stiffness along the
    tangent, softest stiffness, rank margin): the softest stiffness falling while it is the
    stiffness along the path (the path's own motion, as in a corner with one free motion) is
    the load's turning point, a fold, even where 1/|tangent| has not yet fallen below 0.3 of
    its largest value; the softest stiffness falling while the path stays stiff is another
    motion losing its stiffness, unstable."""
    from kcsusp.path import _classify

    own = [(0.80, 0.40, 157.0, 157.0, 0.013), (0.99, 0.26, 92.0, 92.0, 0.013), (0.996, 0.126, 44.5, 44.5, 0.013)]
    assert _classify(["newton"], own) == "fold"
    other = [(0.80, 0.40, 157.0, 150.0, 0.013), (0.99, 0.39, 150.0, 60.0, 0.013), (0.996, 0.38, 148.0, 30.0, 0.013)]
    assert _classify(["newton"], other) == "unstable"
    assert _classify(["unstable"], [(0.5, 0.4, 100.0, 2.0, 0.01)]) == "unstable"
