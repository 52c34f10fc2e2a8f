"""The workbench (``kcsusp app``) in a real browser: the server started as the CLI starts it,
headless Chromium (the system's /usr/bin/chromium, never a downloaded browser) driven by
Playwright. Skipped only when /usr/bin/chromium is absent (or the ``app`` extra and
Playwright are not installed).

What is checked against independent numbers: the toe change that a bushing-rate edit makes
under a lateral load equals the change ``kcsusp solve`` gives for the edited file, and the
saved file solves to the toe the page shows; the bounce plot's toe at +50 mm equals a solve
of the rig holding the wheel centre there; the optimisation reaches a goal that a known rate
produces, with that rate. A bad entry shows the loader's own message and changes nothing.
The time from a rate edit to the redrawn metrics table is measured in the browser and
printed (a figure, not a pass/fail: the machine is shared)."""

from __future__ import annotations

import json
import math
import os
import re
import socket
import statistics
import subprocess
import sys
import time
import tomllib
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from conftest import FIVE_LINK_TOML, ROOT

CHROMIUM = Path("/usr/bin/chromium")
pytestmark = pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium is not installed")
try:  # the 'app' extra: without it the tests fail (with Chromium there), they never skip silently
    import nicegui  # noqa: F401
    import plotly  # noqa: F401
    from playwright import sync_api
    MISSING = None
except ImportError as exc:
    MISSING = f"{exc}: pip install -e '.[test,app]'"

RATE = "f-bushings.lower_rear_inner.k_trans.1"  # lateral rate of the lower rear link's inner bushing [N/mm]
FY = 2000.0  # [N] lateral load at the contact point, on the design load
TOE_DIGITS = 6  # the page shows toe to 1e-6 deg


def _sel(testid: str) -> str:
    return f'[data-testid="{testid}"]'


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _cli_toe(capsys, path: Path, *, fy: float, fz: float = 4000.0) -> float:
    """Toe [deg] that ``kcsusp solve PATH --fy FY --fz FZ --json`` prints."""
    from kcsusp.cli import main

    capsys.readouterr()
    assert main(["solve", str(path), "--fy", str(fy), "--fz", str(fz), "--json"]) == 0
    return json.loads(capsys.readouterr().out)["toe_deg"]


def _with_rate(tmp: Path, name: str, ky: float) -> Path:
    text = FIVE_LINK_TOML.read_text()
    old = "k_trans = [3200.0, 420.0, 250.0]"
    assert old in text
    p = tmp / name
    p.write_text(text.replace(old, f"k_trans = [3200.0, {ky!r}, 250.0]"))
    return p


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    if MISSING:
        pytest.fail(f"the workbench's extra is not installed ({MISSING})")
    port = _free_port()
    cwd = tmp_path_factory.mktemp("app")
    # the server is a user's process, not a test: NiceGUI would take pytest's variable for its own test mode
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_")}
    proc = subprocess.Popen([sys.executable, "-m", "kcsusp.cli", "app", str(FIVE_LINK_TOML), "--no-browser",
                             "--port", str(port)], cwd=cwd, env={**env, "PYTHONPATH": str(ROOT)},
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}/"
    deadline = time.monotonic() + 120
    while True:
        try:  # a missing scene answers 404 at once: the server is up (the page itself solves first)
            urllib.request.urlopen(url + "kcsusp/scene/none", timeout=5)
        except urllib.error.HTTPError:
            break
        except OSError:
            if proc.poll() is not None or time.monotonic() > deadline:
                proc.kill()
                pytest.fail(f"the app did not start: {proc.stdout.read().decode(errors='replace')[-2000:]}")
            time.sleep(0.3)
    yield url, cwd
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()


@pytest.fixture(scope="module")
def page(server):
    url, _ = server
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=["--no-sandbox", "--disable-gpu"])
        pg = browser.new_page(viewport={"width": 1600, "height": 1000})
        pg.set_default_timeout(60_000)
        pg.set_default_navigation_timeout(120_000)
        pg.goto(url)
        # the 3D view's address arrives over the page's websocket: once it is there, edits reach the server
        pg.wait_for_function(f"!!document.querySelector('{_sel('scene')}').getAttribute('src')", timeout=120_000)
        yield pg
        browser.close()


def _text(pg, testid) -> str:
    return pg.inner_text(_sel(testid)).strip()


def _toe(pg) -> float:
    return float(_text(pg, "out-toe"))


def _enter(pg, testid, value):
    loc = pg.locator(_sel(testid))
    loc.fill(str(value))
    loc.press("Enter")


def _wait_toe_change(pg, old: str):
    pg.wait_for_function(f"document.querySelector('{_sel('out-toe')}').innerText.trim() !== {json.dumps(old)}")


def test_bad_entry_shows_the_loaders_message_and_changes_nothing(page):
    """'abc' and a negative rate are refused in place with the message the loader gives for
    the same tables; the model file and the solve stay as they were."""
    from kcsusp.errors import ModelFileError
    from kcsusp.spec import read_toml, spec_from_dict

    before_text = _text(page, "model-text")
    before_toe = _text(page, "out-toe")
    for bad in ("abc", "-5"):
        _enter(page, RATE, bad)
        raw = read_toml(FIVE_LINK_TOML)
        raw["bushings"]["lower_rear_inner"]["k_trans"][1] = bad if bad == "abc" else float(bad)
        with pytest.raises(ModelFileError) as exc:
            spec_from_dict(raw, source=str(FIVE_LINK_TOML))
        expected = " ".join(str(exc.value).split())
        page.wait_for_function(f"document.body.innerText.includes({json.dumps(expected)})")
        assert _text(page, "model-text") == before_text
        assert _text(page, "out-toe") == before_toe
    _enter(page, RATE, "420")  # back to the file's value: accepted, nothing to redo
    page.wait_for_function(f"!document.body.innerText.includes({json.dumps(expected)})")
    assert _text(page, "model-text") == before_text


def test_rate_edit_changes_toe_as_kcsusp_solve_does(page, server, tmp_path, capsys):
    """Under Fy = 2 kN on the design load, doubling the lower rear inner bushing's lateral
    rate changes toe by what ``kcsusp solve`` gives for the original and the edited file
    (each page value is rounded to 1e-6 deg, so the difference agrees within 1.5e-6 deg); the
    page's saved file solves to the page's toe. Prints the times from the Enter key of a rate
    edit to the redrawn metrics table, to the redrawn toe and to the 3D view's new pose
    (seven edits, each to a rate not used before); the 3D view is posed in place (its page is
    not reloaded) and gets the pose of every edit."""
    _, cwd = server
    old = _text(page, "out-toe")
    _enter(page, "in-fy", FY)
    _wait_toe_change(page, old)
    toe0 = _toe(page)
    page.wait_for_function(f"!!document.querySelector('{_sel('scene')}').dataset.posed")  # the Fy pose is in
    page.wait_for_timeout(500)
    src = page.get_attribute(_sel("scene"), "src")
    times, server = [], []
    for ky in (700.0, 630.0, 910.0, 560.0, 770.0, 490.0, 840.0):
        page.evaluate("""([table, toe, scene, rate]) => {
            const t = window.__t = {t0: null};
            const watch = (sel, key, opts, after) => {  // the pose of this edit comes after its toe
                const obs = new MutationObserver(() => {
                    if (t.t0 !== null && t[key] === undefined && (!after || t[after] !== undefined)) {
                        t[key] = performance.now() - t.t0; obs.disconnect(); }
                });
                obs.observe(document.querySelector(sel), opts);
            };
            const all = {subtree: true, childList: true, characterData: true};
            watch(table, 'metrics', all);
            watch(toe, 'toe', all);
            watch(scene, 'scene', {attributes: true, attributeFilter: ['data-posed']}, 'toe');
            document.querySelector(rate).addEventListener('keydown', e => {
                if (e.key === 'Enter') t.t0 = performance.now(); }, {capture: true, once: true});
        }""", [_sel("metrics-table"), _sel("out-toe"), _sel("scene"), _sel(RATE)])
        _enter(page, RATE, ky)
        page.wait_for_function("['metrics', 'toe', 'scene'].every(k => window.__t[k] !== undefined)")
        times.append(page.evaluate("window.__t"))
        server.append(_text(page, "edit-time"))
    toe1 = _toe(page)
    assert page.get_attribute(_sel("scene"), "src") == src  # posed in place, never reloaded
    med = {k: statistics.median(t[k] for t in times) for k in ("metrics", "toe", "scene")}
    each = ", ".join(f"{t['metrics']:.0f}" for t in times)
    with capsys.disabled():
        print("\nworkbench, rate edit (browser, wall time on a shared 2-core machine): Enter -> redrawn metrics "
              f"table {each} ms (median {med['metrics']:.0f} ms); -> redrawn toe median {med['toe']:.0f} ms; "
              f"-> 3D view posed median {med['scene']:.0f} ms; "
              "the page's own figures: " + "; ".join(server))
    ref0 = _cli_toe(capsys, FIVE_LINK_TOML, fy=FY)
    ref1 = _cli_toe(capsys, _with_rate(tmp_path, "edited.toml", 840.0), fy=FY)
    assert abs(ref1 - ref0) > 1e-3  # the edit matters: the comparison can fail
    assert toe1 - toe0 == pytest.approx(ref1 - ref0, abs=1.5e-6)
    _enter(page, "save-path", "saved.toml")
    page.click(_sel("save"))
    saved = cwd / "saved.toml"
    deadline = time.monotonic() + 30
    while not saved.exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert tomllib.loads(saved.read_text())["bushings"]["lower_rear_inner"]["k_trans"][1] == 840.0
    assert _cli_toe(capsys, saved, fy=FY) == pytest.approx(toe1, abs=1e-6)


def test_undo_restores_the_rate(page):
    """Undo takes back the last accepted edit: the rate field and the toe of before."""
    toe_840 = _text(page, "out-toe")
    _enter(page, RATE, "900")
    _wait_toe_change(page, toe_840)
    page.click(_sel("undo"))
    page.wait_for_function(f"document.querySelector('{_sel('out-toe')}').innerText.trim() === {json.dumps(toe_840)}")
    assert page.input_value(_sel(RATE)) == "840"


def test_model_warning_shows_above_the_numbers(page):
    """A spring seat moved 40 mm off its link: the page shows the loader's model warning
    above the numbers (as ``kcsusp solve`` prints it on stderr); undo takes it away."""
    hp = "f-hardpoints.spring_lower.2"
    _enter(page, hp, "-160")
    page.wait_for_function(f"document.querySelector('{_sel('warnings')}').innerText"
                           ".includes(\"model warning: spring 'spring': its lower seat is 54.7 mm\")")
    page.click(_sel("undo"))
    page.wait_for_function(f"document.querySelector('{_sel('warnings')}').innerText.trim() === ''")
    assert page.input_value(_sel(hp)) == "-120"


def test_sensitivity_tab_ranks_as_kcsusp_sensitivity(page, server, capsys):
    """The sensitivity tab at the page's equilibrium (the saved model, Fy = 2 kN on the design
    load): the ranked table's top parameter for toe, its derivative and normalised value (4
    significant digits shown: 1e-3 relative) are those of ``kcsusp sensitivity --json`` for
    the same file and load; the heat map has one row per output, scaled to +-1 at each row's
    largest entry."""
    from kcsusp.cli import main

    _, cwd = server
    page.click(_sel("tab-sens"))
    page.fill(_sel("sens-outputs"), "toe_deg,camber_deg")
    page.click(_sel("sens-run"))
    page.wait_for_function(f"/outputs x/.test(document.querySelector('{_sel('sens-status')}').innerText)")
    assert "toe_deg" in _text(page, "sens-output")
    page.wait_for_function(f"document.querySelectorAll('{_sel('sens-table')} tbody tr').length > 1")
    top = re.split(r"\s+", page.locator(f"{_sel('sens-table')} tbody tr").all_inner_texts()[0].strip())
    capsys.readouterr()
    assert main(["sensitivity", str(cwd / "saved.toml"), "--fy", str(FY), "--fz", "4000", "--params", "bushings,spring",
                 "--outputs", "toe_deg,camber_deg", "--json", "--no-plots"]) == 0
    ref = json.loads(capsys.readouterr().out)
    assert [o["name"] for o in ref["outputs"]] == ["toe_deg", "camber_deg"]
    norm = ref["normalised"][0]
    j = max(range(len(norm)), key=lambda k: abs(norm[k]))
    assert abs(norm[j]) > 1e-4  # a real ranking: the top entry stands out of the noise
    assert top[0] == "1" and top[1] == ref["parameters"][j]["name"]
    assert float(top[-1]) == pytest.approx(norm[j], rel=1e-3)
    assert float(top[-2]) == pytest.approx(ref["derivatives"][0][j], rel=1e-3)
    z = page.evaluate(f"document.querySelector('{_sel('sens-heat')}').data[0].z")
    assert len(z) == 2 and len(z[0]) == len(ref["parameters"])
    assert z[0][j] == pytest.approx(math.copysign(1.0, norm[j]), abs=1e-12)
    assert max(abs(v) for v in z[0]) == pytest.approx(1.0, abs=1e-12)
    page.click(_sel("tab-model"))


def test_bounce_test_plot(page, server):
    """The bounce test runs from the page; its plot is the toe of the compliant sweep over
    -80..+80 mm, and its value at +50 mm is the toe of a solve with the rig holding the wheel
    centre there (the saved, edited model), within the solver tolerance."""
    from kcsusp.model import load_model
    from kcsusp.solve import solve

    _, cwd = server
    page.click(_sel("tab-kc"))
    page.click(_sel("kc-run"))
    page.wait_for_function(f"document.querySelector('{_sel('kc-status')}').innerText.startsWith('done')",
                           timeout=120_000)
    page.wait_for_function("(() => { const g = document.querySelector('%s');"
                           " return !!(g && g.data && g.data.length > 0); })()" % _sel("kc-plot"))
    data = page.evaluate(f"document.querySelector('{_sel('kc-plot')}').data.map(t => ({{x: t.x, y: t.y, name: t.name}}))")
    assert [t["name"] for t in data] == ["five_link_example"]
    x, y = data[0]["x"], data[0]["y"]
    assert x[0] == -80.0 and x[-1] == 80.0 and len(x) == 33
    eq = solve(load_model(cwd / "saved.toml"), wheel_travel=0.05)
    assert eq.converged
    assert y[x.index(50.0)] == pytest.approx(eq.toe * 180.0 / 3.141592653589793, abs=1e-6)
    assert "bump_steer" in _text(page, "kc-metrics")


def _frame(page, src: str, timeout: float = 60.0):
    """The frame that shows the page ``src`` (a sandboxed frame is replaced on navigation)."""
    deadline = time.monotonic() + timeout
    while True:
        frames = [f for f in page.frames if f.url.endswith(src)]
        if frames:
            return frames[-1]
        assert time.monotonic() < deadline, f"no frame shows {src}"
        page.wait_for_timeout(100)


def _knuckle_in_scene(frame) -> list:
    """The knuckle node's position [m] in a scene page (its joint placement)."""
    return frame.evaluate("(() => { const p = viewer.scene_tree.find(['meshcat', 'kcsusp', 'pose', 'knuckle'])"
                          ".object.position; return [p.x, p.y, p.z]; })()")


def test_sweep_slider_scrubs_the_3d_view(page, server):
    """The K&C tab's slider seeks the bounce sweep's animation: at +80 and -80 mm (PageUp,
    PageDown to the ends) the knuckle in the 3D view sits where a solve with the rig holding the wheel
    centre there (the saved model of the run) puts the knuckle joint, within 1 um (the
    animation's float32 keyframes)."""
    from kcsusp.bodies import KNUCKLE, suspension_bodies
    from kcsusp.model import load_model
    from kcsusp.solve import solve

    _, cwd = server
    susp = load_model(cwd / "saved.toml")
    joint = next(b.joint for b in suspension_bodies(susp).values() if b.kind == KNUCKLE)
    page.click(_sel("tab-kc"))
    page.wait_for_function(f"!!document.querySelector('{_sel('kc-scene')}').getAttribute('src')")
    src = page.get_attribute(_sel("kc-scene"), "src")
    frame = _frame(page, src)
    frame.wait_for_function("typeof viewer !== 'undefined' && !!viewer.animator")
    slider = page.locator(f"{_sel('kc-slider')} .q-slider__track-container")  # the slider's focusable part
    seen = []
    for key, travel in (("PageUp", 80.0), ("PageDown", -80.0)):
        slider.focus()
        for _ in range(4):  # 50 mm a press, to the end of the range
            slider.press(key)
        eq = solve(susp, wheel_travel_mm=travel)
        assert eq.converged
        want = eq.kinematics().oMi[joint].translation.tolist()
        # the sweep plays until the slider's first seek pauses it: a paused animation at the pose
        try:
            got = frame.wait_for_function("([w]) => { const p = viewer.scene_tree.find(['meshcat', 'kcsusp', "
                                          "'pose', 'knuckle']).object.position; return !viewer.animator.playing "
                                          "&& Math.hypot(p.x - w[0], p.y - w[1], p.z - w[2]) < 1e-6 "
                                          "&& [p.x, p.y, p.z]; }", arg=[want], timeout=20_000).json_value()
        except sync_api.TimeoutError:
            pytest.fail(f"slider at {page.get_attribute(_sel('kc-slider'), 'aria-valuenow')}: knuckle at "
                        f"{_knuckle_in_scene(frame)}, playing {frame.evaluate('viewer.animator.playing')}, want {want}")
        seen.append(got)
    assert seen[0][2] - seen[1][2] > 0.1, seen  # the slider moved the wheel through the sweep
    page.click(_sel("tab-model"))


def test_small_optimisation_reaches_a_known_goal(page, tmp_path, capsys):
    """Target: the toe under Fy = 2 kN that a lateral rate of 1260 N/mm gives (from
    ``kcsusp solve``), one variable (that rate, from 840 N/mm). The page shows the achieved
    toe within the target's tolerance (1e-3 x weight = 1e-4 deg) and the rate near 1260 N/mm;
    apply writes it into the table."""
    goal = _cli_toe(capsys, _with_rate(tmp_path, "goal.toml", 1260.0), fy=FY)
    page.click(_sel("tab-opt"))
    targets = (f'[[target]]\noutput = "toe_deg"\nload = {{ fz = 4000.0, fy = {FY} }}\ngoal = {goal!r}\n'
               'weight = 0.1\n\n[variables]\ninclude = ["bushings.lower_rear_inner.k_trans.y"]\n'
               'bounds = { relative = [0.2, 5.0] }\n')
    page.fill(_sel("targets-text"), targets)
    page.click(_sel("opt-run"))
    page.wait_for_function(f"/CONVERGED/.test(document.querySelector('{_sel('opt-status')}').innerText)",
                           timeout=120_000)
    assert _text(page, "opt-status").startswith("CONVERGED")
    rows = page.locator(f"{_sel('opt-targets')} tbody tr").all_inner_texts()
    cells = re.split(r"\s+", rows[0].strip())
    assert cells[0] == "toe_deg" and cells[-1] == "yes"
    achieved = float(cells[5])
    assert achieved == pytest.approx(goal, abs=1e-4)
    var = re.split(r"\s+", page.locator(f"{_sel('opt-variables')} tbody tr").all_inner_texts()[0].strip())
    assert float(var[3]) == pytest.approx(1260.0, rel=0.02)
    n_points = page.evaluate(f"document.querySelector('{_sel('opt-plot')}').data[0].x.length")
    assert n_points >= 2
    page.click(_sel("opt-apply"))
    page.click(_sel("tab-model"))
    # the editor is rebuilt with the applied rates: the field is briefly absent
    page.wait_for_function("(() => { const e = document.querySelector('%s'); "
                           "return !!e && Math.abs(parseFloat(e.value) - 1260) < 26; })()" % _sel(RATE))
    page.wait_for_function("(() => { const e = document.querySelector('%s'); "
                           "return !!e && Math.abs(parseFloat(e.innerText) - %r) < 2e-4; })()" % (_sel("out-toe"), goal))
    shot = os.environ.get("KCSUSP_APP_SCREENSHOT")  # docs/app.png is taken here
    if shot:
        page.wait_for_timeout(8000)  # the 3D frame reloads on the tab switch and draws
        page.screenshot(path=shot)



def test_stop_buttons_end_long_runs_and_the_page_stays_usable(page):
    """Stop ends a running optimisation and a running K&C suite at their next step, with a
    stopped status and nothing to apply; the page then still solves an edit. The optimisation
    must outlast the click: eight toe and camber goals of 5 deg at four combined loads, out of
    reach of every rate of every bushing, take about 60 evaluations (13 s here, one solve and
    sensitivity per load each); a reachable goal ends in 8 evaluations (1.6 s), which a busy
    machine's click can miss."""
    page.click(_sel("tab-opt"))
    targets = "".join(
        f'[[target]]\noutput = "{out}"\nload = {{ fz = 4000.0, fy = {fy}, fx = {fx} }}\ngoal = 5.0\nweight = 0.01\n\n'
        for fy in (FY, -FY) for fx in (1500.0, -1500.0) for out in ("toe_deg", "camber_deg"))
    targets += ('[variables]\ninclude = ["bushings.*.k_trans.*", "bushings.*.k_rot.*"]\n'
                'bounds = { relative = [0.2, 5.0] }\n')
    page.fill(_sel("targets-text"), targets)
    page.fill(_sel("opt-iterations"), "500")
    page.click(_sel("opt-run"))
    page.wait_for_function(f"/optimising: [1-9]/.test(document.querySelector('{_sel('opt-status')}').innerText)")
    page.click(_sel("opt-stop"))
    page.wait_for_function(f"/^stopped after [0-9]+ evaluations; nothing to apply/"
                           f".test(document.querySelector('{_sel('opt-status')}').innerText)", timeout=30_000)
    page.click(_sel("opt-apply"))
    page.wait_for_function("document.body.innerText.includes('no optimisation result to apply')")

    page.click(_sel("tab-kc"))
    # every test of the suite (216 points on this rear axle, about 4 s here), not the default two (80 points, 1.4 s)
    page.click(_sel("kc-tests"))
    for name in ("steer", "braking", "traction", "aligning", "load_cases", "roll", "axle_lateral", "axle_braking"):
        page.locator(".q-menu .q-item", has_text=re.compile(f"^{name}$")).click()
    page.keyboard.press("Escape")
    page.click(_sel("kc-run"))
    page.wait_for_function(f"/: [1-9][0-9]* of [0-9]+ points/.test(document.querySelector('{_sel('kc-status')}').innerText)")
    page.click(_sel("kc-stop"))
    page.wait_for_function(f"/^stopped after [0-9]+ of [0-9]+ points/"
                           f".test(document.querySelector('{_sel('kc-status')}').innerText)", timeout=30_000)
    done, total = map(int, re.findall(r"[0-9]+", _text(page, "kc-status"))[:2])
    assert 0 < done < total

    page.click(_sel("tab-model"))
    old = _text(page, "out-toe")
    _enter(page, RATE, "1000")
    _wait_toe_change(page, old)
