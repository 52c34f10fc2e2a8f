"""The workbench page, built with NiceGUI (imported only by ``kcsusp app``).

Four tabs: **Model & solve** (the model tables in the file's units, checked in place; the
solve inputs; status and message of the solve; key outputs, compliance metrics, reactions
and bushing deflections; the Meshcat scene of the equilibrium), **K&C** (the standard tests
of every open model, overlaid interactive plots, metrics with targets pass/fail, a slider
scrubbing the bounce sweep in 3D), **Sensitivity** (ranked table and heat map at the
current equilibrium) and **Optimisation** (targets form, live convergence, stop, apply,
save). Long runs go to a worker thread (:mod:`kcsusp.app.jobs`); a timer reads their
progress, so the page keeps answering.

Every element a test or a user script reads carries a ``data-testid``. Units: the tables in
the model file's units, solve inputs and results in N, N*m, mm, deg (CONVENTIONS.md).
"""

from __future__ import annotations

import asyncio
import itertools
import json
import math
import sys
import time

from nicegui import app, background_tasks, ui
from nicegui import run as worker
from starlette.responses import HTMLResponse, Response

from .. import schema
from ..errors import KcsuspError
from . import jobs
from .session import INPUTS, ModelSession, format_number, warning_lines

SCENES: dict = {}  # key -> standalone Meshcat page
MAX_SCENES = 24
_scene_ids = itertools.count(1)
FPS = 12.0  # frame rate of the animated sweep scene (kcsusp.viz default)

#: the K&C slider's handler, in the browser: seek the bounce scene to the frame nearest the
#: slider's travel [mm] (``window.kcsusp_kc_frames``: the travel of each frame, set with the scene)
_SCRUB_JS = ("(v) => { const fr = window.kcsusp_kc_frames; if (!fr || !fr.length || typeof v !== 'number') return; "
             "let i = 0; for (let k = 1; k < fr.length; k++) if (Math.abs(fr[k] - v) < Math.abs(fr[i] - v)) i = k; "
             "const f = document.getElementById('kc-scene'); "
             "if (f && f.contentWindow) f.contentWindow.postMessage({kcsusp_seek: i / %r}, '*'); }" % FPS)

#: the ranked-table outputs of the sensitivity tab (glob patterns over output names)
SENS_OUTPUTS = "toe_deg,camber_deg,wheel_centre_mm.*,contact_point_mm.*,spring_length_mm,spring_force_N"


class Workbench:
    """The open models (shared by every browser tab of this server)."""

    def __init__(self, sessions):
        self.sessions = list(sessions)
        self.kc_results = None  # list of KCResult, one per session at run time
        self.kc_names = []


BENCH: Workbench | None = None


def _err(exc) -> str:
    return " ".join(str(exc).split())


def _timed(fn):
    """``(fn(), CPU seconds of this thread)``; a refusal (KcsuspError) is returned, not raised."""
    c0 = time.thread_time()
    try:
        out = fn()
    except KcsuspError as exc:
        out = exc
    return out, time.thread_time() - c0


def _fmt(v, digits=6) -> str:
    try:
        x = float(v)
    except (TypeError, ValueError):
        return str(v)
    return "—" if not math.isfinite(x) else f"{x:.{digits}g}"


def _store_scene(text: str) -> str:
    from .scene import scene_page

    key = f"s{next(_scene_ids)}"
    SCENES[key] = scene_page(text, key)[0]
    while len(SCENES) > MAX_SCENES:
        SCENES.pop(next(iter(SCENES)))
    return key


@app.get("/kcsusp/scene/{key}")
def _scene(key: str):
    text = SCENES.get(key)
    if text is None:
        return Response("scene expired", status_code=404)
    return HTMLResponse(text)


def _table(columns, *, testid: str, row_key: str = "name"):
    cols = [{"name": c, "label": label, "field": c, "align": "left" if i == 0 else "right"}
            for i, (c, label) in enumerate(columns)]
    t = ui.table(columns=cols, rows=[], row_key=row_key, pagination={"rowsPerPage": 0})
    t.props(f"dense flat bordered hide-bottom data-testid={testid}").classes("w-full")
    return t


def _boundary(classes: str = "w-full gap-1"):
    """A container that is its own Vue component (Quasar's card section, without padding):
    a change of an element inside it re-renders this container only, not the whole tab
    (NiceGUI renders a native element's children in the nearest enclosing component)."""
    return ui.element("q-card-section").classes(f"nicegui-column {classes}").style("padding: 0")


class Page:
    """One browser tab's page over the shared :class:`Workbench`."""

    def __init__(self, bench: Workbench):
        self.bench = bench
        self.active = 0
        self.fields = {}
        self._solve_wanted = self._solve_done = 0
        self._solving = False
        self._solve_started = (0.0, 0.0)
        self.scene_key = self.scene_structure = None
        self.model_tab_shown = True
        self.eq = None
        self.kc_job = self.sens_job = self.opt_job = None
        self.opt_result = None
        self.sens = None
        self.build()

    @property
    def session(self) -> ModelSession:
        return self.bench.sessions[self.active]

    # ------------------------------------------------------------------ layout

    def build(self):
        ui.page_title("kcsusp workbench")
        self.client = ui.context.client
        from .scene import PARENT_SCRIPT

        ui.add_body_html(PARENT_SCRIPT)
        with ui.header().classes("items-center gap-3 bg-slate-800 py-1"):
            ui.label("kcsusp workbench").classes("text-lg font-bold")
            self.model_select = ui.select(self._model_options(), value=0, on_change=self._switch_model) \
                .props("dense dark options-dense data-testid=model-select").classes("w-56")
            from ..shipped import shipped_models

            self.shipped = ui.select(list(shipped_models()), value=None, label="shipped model") \
                .props("dense dark data-testid=shipped-select").classes("w-48")
            ui.button("open", on_click=self._open_shipped).props("dense flat color=white")
            self.open_path = ui.input(placeholder="model file .toml").props("dense dark data-testid=open-path")
            ui.button("open file", on_click=self._open_file).props("dense flat color=white data-testid=open-file")
            ui.space()
            self.undo_button = ui.button("undo", on_click=self._undo).props("dense color=amber data-testid=undo")
            self.save_path = ui.input(placeholder="save as .toml").props("dense dark data-testid=save-path")
            ui.button("save", on_click=self._save).props("dense color=green data-testid=save")
        with ui.tabs(on_change=self._on_tab).classes("w-full") as tabs:
            t_model = ui.tab("Model & solve").props("data-testid=tab-model")
            t_kc = ui.tab("K&C").props("data-testid=tab-kc")
            t_sens = ui.tab("Sensitivity").props("data-testid=tab-sens")
            t_opt = ui.tab("Optimisation").props("data-testid=tab-opt")
        with ui.tab_panels(tabs, value=t_model).classes("w-full").props("keep-alive"):
            with ui.tab_panel(t_model).classes("p-1"):
                self.build_model_tab()
            with ui.tab_panel(t_kc):
                self.build_kc_tab()
            with ui.tab_panel(t_sens):
                self.build_sens_tab()
            with ui.tab_panel(t_opt):
                self.build_opt_tab()
        ui.timer(0.25, self._poll)
        self.refresh_all()

    def _on_tab(self, e):
        # a scene frame is loaded only while its tab shows (hidden, it would lay out its camera at
        # zero size): a scene built meanwhile is loaded when the tab is shown again
        name = getattr(e.value, "_props", {}).get("name", e.value)
        self.model_tab_shown = name == "Model & solve"
        if self.model_tab_shown and self.scene_key:
            key = self.scene_key
            ui.timer(0.4, lambda: self.scene_key == key and self.scene.props(
                f"src=/kcsusp/scene/{key}?shown={next(_scene_ids)}"), once=True)

    def _model_options(self):
        return {i: f"{s.name} ({s.path.name if s.path else 'unsaved'})" for i, s in enumerate(self.bench.sessions)}

    # ------------------------------------------------------------------ model & solve tab

    def build_model_tab(self):
        with ui.row().classes("w-full no-wrap items-start gap-2"):
            with ui.column().classes("w-1/3 gap-1").style("max-height: calc(100vh - 130px); overflow-y: auto"):
                self.editor = ui.column().classes("w-full gap-1")
                with ui.expansion("model file (as it would be saved)").classes("w-full"):
                    self.file_view = ui.label("").props("data-testid=model-text") \
                        .classes("w-full text-xs font-mono whitespace-pre overflow-x-auto")
            with ui.column().classes("w-1/3 gap-1"):
                ui.label("Solve: loads at the contact point (total), traction at the wheel centre").classes("font-bold")
                with _boundary(), ui.grid(columns=3).classes("w-full gap-1"):
                    self.input_fields = {}
                    for name, (unit, meaning) in INPUTS.items():
                        v = self.session.inputs[name]
                        inp = ui.input(f"{name} [{unit}]", value="" if v is None else format_number(v)) \
                            .props(f"dense data-testid=in-{name}").tooltip(meaning)
                        inp.on("keydown.enter", lambda e, n=name, i=inp: self._on_input(n, i))
                        inp.on("blur", lambda e, n=name, i=inp: self._on_input(n, i))
                        self.input_fields[name] = inp
                with _boundary(), ui.row().classes("items-center gap-2"):
                    self.mode_toggle = ui.toggle(["compliant", "kinematic"], value=self.session.mode,
                                                 on_change=self._on_mode).props("dense data-testid=mode")
                    self.point_toggle = ui.toggle(["moving", "fixed"], value=self.session.load_point,
                                                  on_change=self._on_point).props("dense data-testid=load-point")
                with _boundary():  # status, message and times: redrawn on every solve
                    self.status = ui.label("").props("data-testid=solve-status").classes("text-lg font-bold px-2 rounded")
                    self.status_msg = ui.label("").props("data-testid=solve-message").classes("text-sm")
                    self.edit_time = ui.label("").props("data-testid=edit-time").classes("text-xs text-gray-600")
                    self.scene_note = ui.label("").classes("text-sm text-red-700")
                    # the model's own warnings and the result's (what the CLI prints on stderr)
                    self.warn_label = ui.label("").props("data-testid=warnings") \
                        .classes("text-sm text-amber-900 bg-amber-100 px-2 whitespace-pre-line")
                with _boundary():
                    self.scene = ui.element("iframe").props("data-testid=scene sandbox=allow-scripts") \
                        .classes("w-full border").style("height: 430px")
            with ui.column().classes("w-1/3 gap-1"):
                with _boundary():
                    with ui.grid(columns=2).classes("w-full gap-0 text-sm") as self.outputs_grid:
                        self.outputs = {}
                        for key, label in (("toe", "toe [deg] (+ toe-in)"), ("camber", "camber [deg] (+ top outboard)"),
                                           ("wc", "wheel centre from design [mm] x, y, z"),
                                           ("spring", "spring length [mm], force [N]"), ("rig", "rig force [N]"),
                                           ("iterations", "Newton iterations, solve CPU time")):
                            ui.label(label)
                            self.outputs[key] = ui.label("—").props(f"data-testid=out-{key}").classes("font-mono")
                with _boundary():
                    ui.label("compliance metrics at the design load").classes("font-bold")
                    self.metrics_table = _table([("name", "metric"), ("value", "value"), ("unit", "unit")],
                                                testid="metrics-table")
                with _boundary():
                    ui.label("chassis reactions (load on the chassis, global) and joint forces").classes("font-bold")
                    self.reactions = _table([("name", "joint"), ("fx", "Fx [N]"), ("fy", "Fy [N]"), ("fz", "Fz [N]"),
                                             ("mx", "Mx [N*m]"), ("my", "My [N*m]"), ("mz", "Mz [N*m]")],
                                            testid="reactions-table")
                with _boundary():
                    ui.label("bushings: deflection in the bushing frame").classes("font-bold")
                    self.bushing_table = _table([("name", "bushing"), ("d", "|d| [mm]"), ("theta", "|theta| [deg]"),
                                                 ("f", "|F| [N]"), ("flag", "")], testid="bushings-table")

    def build_editor(self):
        s = self.session
        raw = s.raw
        u = schema.Units(raw["model"]["units"], s.source)
        self.fields = {}
        self.editor.clear()
        with self.editor:
            with ui.expansion(f"hardpoints [{u.label('length')}] (left corner, ISO: x fwd, y left, z up)",
                              value=True).classes("w-full"):
                with ui.grid(columns="10rem 1fr 1fr 1fr").classes("w-full gap-x-1 gap-y-0 items-center"):
                    for name, p in raw["hardpoints"].items():
                        ui.label(name).classes("text-xs")
                        for i, ax in enumerate("xyz"):
                            self._field(("hardpoints", name, i), p[i], ax)
            for block_name in ("wheel", "spring", "rack", "vehicle"):
                if block_name not in raw:
                    continue
                block = schema.BY_NAME[block_name]
                with ui.expansion(f"[{block_name}]", value=block_name in ("wheel", "spring")).classes("w-full"):
                    with ui.grid(columns=3).classes("w-full gap-1"):
                        for key in block.keys:
                            if key.name in raw[block_name] and key.kind in ("number", "choice"):
                                unit = u.label(key.unit) if key.unit else ""
                                self._field((block_name, key.name), raw[block_name][key.name],
                                            f"{key.name}" + (f" [{unit}]" if unit else ""), tip=key.meaning)
            names = list(raw.get("bushings", {})) + [n for n in s.disabled if n not in raw.get("bushings", {})]
            with ui.expansion("bushings (off: the mount is its rigid joint)", value=True).classes("w-full"):
                for name in names:
                    on = name in raw.get("bushings", {})
                    with ui.row().classes("items-center gap-2 w-full"):
                        ui.switch(name, value=on, on_change=lambda e, n=name: self._on_bushing(n, e.value)) \
                            .props(f"dense data-testid=on-{name}")
                    if not on:
                        continue
                    b = raw["bushings"][name]
                    with _boundary(), ui.grid(columns=3).classes("w-full gap-1"):
                        for what, kind in (("k_trans", "stiffness"), ("k_rot", "rot_stiffness"),
                                           ("orientation_zyx", "angle")):
                            if what not in b:
                                continue
                            axes = ("z", "y", "x") if what == "orientation_zyx" else ("x", "y", "z")
                            for i, ax in enumerate(axes):
                                self._field(("bushings", name, what, i), b[what][i],
                                            f"{what} {ax} [{u.label(kind)}]")

    def _field(self, path, value, label, tip=None):
        inp = ui.input(label, value=format_number(value)).props(
            f"dense data-testid=f-{'.'.join(map(str, path))}").classes("w-full")
        if tip:
            inp.tooltip(tip)
        inp.on("keydown.enter", lambda e, p=path, i=inp: self._on_edit(p, i))
        inp.on("blur", lambda e, p=path, i=inp: self._on_edit(p, i))
        self.fields[path] = inp
        return inp

    # ------------------------------------------------------------------ edits

    def _on_edit(self, path, inp):
        s = self.session
        from .session import _get

        current = format_number(_get(s.raw, path))
        if str(inp.value).strip() == current:
            inp.error = None
            return
        t0, c0 = time.perf_counter(), time.thread_time()
        err = s.edit(path, inp.value)
        if err:
            inp.error = err  # refused in place; the model keeps its value
            return
        inp.error = None
        self.after_change(rebuild_editor=False, started=(t0, time.thread_time() - c0))

    def _on_bushing(self, name, on):
        err = self.session.set_bushing(name, on)
        if err:
            ui.notify(err, type="negative", multi_line=True)
        self.after_change(rebuild_editor=True)

    def _on_input(self, name, inp):
        s = self.session
        old = s.inputs[name]
        err = s.set_input(name, inp.value)
        if err:
            inp.error = err
            return
        inp.error = None
        if s.inputs[name] != old:
            self.update_solve()

    def _on_mode(self, e):
        self.session.mode = e.value
        self.update_solve()

    def _on_point(self, e):
        self.session.load_point = e.value
        self.update_solve()

    def _undo(self):
        if not self.session.undo():
            ui.notify("nothing to undo")
            return
        self.after_change(rebuild_editor=True)

    def _save(self):
        path = str(self.save_path.value or "").strip()
        if not path:
            ui.notify("give a file name to save as", type="warning")
            return
        try:
            out = self.session.save(path)
        except (KcsuspError, OSError) as exc:
            ui.notify(f"not saved: {_err(exc)}", type="negative", multi_line=True)
            return
        ui.notify(f"saved {out}", type="positive")
        self.model_select.set_options(self._model_options(), value=self.active)

    def _open(self, path):
        try:
            s = ModelSession.open(path)
        except (KcsuspError, OSError) as exc:
            ui.notify(_err(exc), type="negative", multi_line=True)
            return
        self.bench.sessions.append(s)
        self.active = len(self.bench.sessions) - 1
        self.model_select.set_options(self._model_options(), value=self.active)
        self.refresh_all()

    def _open_shipped(self):
        from ..shipped import model_path

        if self.shipped.value:
            self._open(model_path(self.shipped.value))

    def _open_file(self):
        if self.open_path.value:
            self._open(self.open_path.value.strip())

    def _switch_model(self, e):
        if e.value is None or e.value == self.active:
            return
        self.active = int(e.value)
        self.refresh_all()

    def refresh_all(self):
        s = self.session
        for name, inp in self.input_fields.items():
            v = s.inputs[name]
            inp.value = "" if v is None else format_number(v)
            inp.error = None
        self.mode_toggle.value = s.mode
        self.point_toggle.value = s.load_point
        self.after_change(rebuild_editor=True)
        self._fill_targets_text()

    def after_change(self, *, rebuild_editor: bool, started=None):
        if rebuild_editor:
            self.build_editor()
        self.undo_button.set_enabled(self.session.can_undo())
        self.update_solve(started=started)

    # ------------------------------------------------------------------ solve

    def update_solve(self, *, started=None):
        """Re-solve the active model and redraw its results. The work runs in a worker thread
        (the page keeps answering); requests that come while it runs are merged: only the
        newest is solved and shown. ``started``: (perf_counter at the edit, CPU seconds the
        edit itself took), for the times shown under the status."""
        self._solve_wanted += 1
        self._solve_started = started or (time.perf_counter(), 0.0)
        if not self._solving:
            self._solving = True
            background_tasks.create(self._solve_loop(), name="kcsusp-solve")

    async def _solve_loop(self):
        try:
            while self._solve_done < self._solve_wanted:
                ticket = self._solve_wanted
                await self._solve_once(ticket)
                self._solve_done = ticket
        finally:
            self._solving = False

    async def _solve_once(self, ticket: int):
        """The metrics table first (the compliance metrics at the reference state: a solve and
        a linearisation), then the equilibrium under the inputs (status, outputs, reaction and
        bushing tables), then the 3D view. A newer request drops what is left of this one."""
        s = self.session
        (t0, edit_cpu) = self._solve_started
        ms, cpu_m = await worker.io_bound(_timed, s.metrics)
        if ticket != self._solve_wanted:
            return
        if isinstance(ms, KcsuspError):
            self.metrics_table.rows = [{"name": "not available", "value": "", "unit": _err(ms)}]
        else:
            self.metrics_table.rows = [{"name": m.name, "value": _fmt(m.value), "unit": m.unit} for m in ms]
        self.metrics_table.update()
        t_metrics = time.perf_counter() - t0
        eq, cpu_s = await worker.io_bound(_timed, s.solve)
        if ticket != self._solve_wanted:
            return
        elapsed = cpu_s  # the solve's own CPU time, as shown next to its iterations
        if isinstance(eq, KcsuspError):
            self._show_status(False, "INPUT REFUSED", _err(eq))
            eq = None
        elif eq.converged:
            self._show_status(True, f"CONVERGED ({eq.status})", eq.message)
        else:
            self._show_status(False, f"NOT CONVERGED ({eq.status})", eq.message)
        self.eq = eq if eq is not None and eq.converged else None
        self.warn_label.text = "\n".join(warning_lines(s, eq))
        self.warn_label.set_visibility(bool(self.warn_label.text))
        self._fill_outputs(self.eq, eq, elapsed)
        self.file_view.text = s.text()
        t_all = time.perf_counter() - t0
        self.edit_time.text = (f"server: metrics table after {t_metrics * 1e3:.0f} ms, all results after "
                               f"{t_all * 1e3:.0f} ms (CPU: edit {edit_cpu * 1e3:.0f} ms, metrics {cpu_m * 1e3:.0f} ms, "
                               f"solve {cpu_s * 1e3:.0f} ms)")
        self._schedule_scene(ticket)

    def _show_status(self, ok, head, message):
        self.status.text = head
        self.status.classes(replace="text-lg font-bold px-2 rounded " + ("bg-green-200 text-green-900" if ok
                                                                          else "bg-red-600 text-white"))
        self.status_msg.text = message

    def _fill_outputs(self, eq, attempt, elapsed):
        o = self.outputs
        if eq is None:  # no equilibrium: nothing is drawn or tabulated as if it were one
            for lab in o.values():
                lab.text = "—"
            if attempt is not None:
                o["iterations"].text = f"{attempt.iterations}, {elapsed * 1e3:.0f} ms"
            self.reactions.rows = []
            self.bushing_table.rows = []
            self.reactions.update()
            self.bushing_table.update()
            return
        d = eq.to_dict()
        o["toe"].text = f"{d['toe_deg']:+.6f}"
        o["camber"].text = f"{d['camber_deg']:+.6f}"
        o["wc"].text = ", ".join(f"{v:+.3f}" for v in d["wheel_centre_displacement_mm"])
        o["spring"].text = f"{d['spring_length_mm']:.3f}, {d['spring_force_N']:.1f}"
        o["rig"].text = "no rig" if d["rig_force_N"] is None else f"{d['rig_force_N']:.1f}"
        o["iterations"].text = f"{d['iterations']}, {elapsed * 1e3:.0f} ms"
        rows = []
        for r in d["chassis_reactions"]:
            f, m = r["force_N"], r["moment_Nm"]
            rows.append({"name": f"chassis: {r['joint']}", **{k: f"{v:.1f}" for k, v in zip(("fx", "fy", "fz"), f)},
                         **{k: f"{v:.2f}" for k, v in zip(("mx", "my", "mz"), m)}})
        for r in d["joint_reactions"]:
            rows.append({"name": f"joint: {r['joint']}",
                         **{k: f"{v:.1f}" for k, v in zip(("fx", "fy", "fz"), r["force_N"])},
                         "mx": "", "my": "", "mz": ""})
        self.reactions.rows = rows
        self.reactions.update()
        brows = []
        for name, b in d["bushings"].items():
            norm = lambda v: math.sqrt(sum(x * x for x in v))  # noqa: E731
            brows.append({"name": name, "d": f"{norm(b['deflection_mm']):.3f}",
                          "theta": f"{norm(b['rotation_deg']):.3f}", "f": f"{norm(b['force_N']):.1f}",
                          "flag": "ROTATION > 10 deg" if b.get("rotation_beyond_10deg") else ""})
        self.bushing_table.rows = brows
        self.bushing_table.update()

    def _schedule_scene(self, ticket: int):
        eq = self.eq
        if eq is None:
            self.scene_key = self.scene_structure = None
            self.scene.props(remove="src").style("display: none")
            self.scene_note.text = "no equilibrium: the 3D view shows none"
            return
        self.scene_note.text = ""
        background_tasks.create(self._scene(eq, ticket), name="kcsusp-scene")

    async def _scene(self, eq, ticket: int):
        """The 3D view of ``eq``, after the tables: the poses sent to the loaded page when its
        structure is that of ``eq`` (a few ms), else the scene built and the page reloaded."""
        from .scene import Structure, pose_transforms

        try:
            struct = await worker.io_bound(Structure, eq)
            if ticket != self._solve_wanted:
                return
            if self.scene_key is not None and struct.same(self.scene_structure):
                transforms = await worker.io_bound(pose_transforms, eq)
                if ticket != self._solve_wanted:
                    return
                pose = {"key": self.scene_key, "revision": ticket, "transforms": transforms}
                self.client.run_javascript(f"window.kcsusp_send_pose({json.dumps(pose)})")
                return
            await asyncio.sleep(0.15)  # a rebuild: newer edits coming meanwhile win
            if ticket != self._solve_wanted:
                return
            from ..viz import build_view

            text = await worker.io_bound(lambda: build_view(eq).html())
        except KcsuspError as exc:
            self.scene_note.text = f"3D view: {_err(exc)}"
            return
        if ticket == self._solve_wanted:
            self.scene_key = _store_scene(text)
            self.scene_structure = struct
            self.client.run_javascript("window.kcsusp_pose = null")
            self.scene.style("display: block")
            if self.model_tab_shown:
                self.scene.props(f"src=/kcsusp/scene/{self.scene_key}")

    # ------------------------------------------------------------------ K&C tab

    def build_kc_tab(self):
        from ..rig import ALL_TESTS

        with ui.row().classes("items-center gap-2"):
            self.kc_tests = ui.select(list(ALL_TESTS), value=["bounce", "lateral"], multiple=True,
                                      label="tests").props("dense use-chips data-testid=kc-tests").classes("w-96")
            ui.button("run K&C on every open model", on_click=self._run_kc).props("data-testid=kc-run")
            ui.button("stop", on_click=lambda: self.kc_job and self.kc_job.stop()).props("flat data-testid=kc-stop")
        self.kc_progress = ui.linear_progress(value=0, show_value=False).props("data-testid=kc-progress")
        self.kc_status = ui.label("").props("data-testid=kc-status")
        with ui.row().classes("w-full no-wrap items-start"):
            with ui.column().classes("w-1/2"):
                with ui.row().classes("gap-2"):
                    self.kc_test_sel = ui.select([], label="test", on_change=self._kc_test_changed) \
                        .props("dense data-testid=kc-test").classes("w-56")
                    self.kc_y_sel = ui.select([], label="y", on_change=lambda e: self._kc_plot()) \
                        .props("dense data-testid=kc-y").classes("w-64")
                self.kc_plot = ui.plotly({"data": [], "layout": {"height": 420}}).classes("w-full") \
                    .props("data-testid=kc-plot")
            with ui.column().classes("w-1/2"):
                ui.label("bounce sweep in 3D (compliant, first open model): wheel travel [mm]")
                self.kc_slider = ui.slider(min=-80, max=80, step=5, value=0) \
                    .props("label-always data-testid=kc-slider")
                # scrubbing is the browser's own: no round trip to the server per slider step
                self.kc_slider.on("update:model-value", js_handler=_SCRUB_JS)
                self.kc_scene = ui.element("iframe").props("id=kc-scene data-testid=kc-scene sandbox=allow-scripts") \
                    .classes("w-full border").style("height: 380px")
        ui.label("metrics (both modes) with the targets of the optimisation tab").classes("font-bold")
        self.kc_metrics = _table([("name", "metric"), ("mode", "mode"), ("unit", "unit"), ("values", "values"),
                                  ("delta", "delta vs first"), ("goal", "goal"), ("pass", "pass")],
                                 testid="kc-metrics", row_key="key")
        ui.label("targets on the active model (current tables)").classes("font-bold")
        with ui.row():
            ui.button("check targets", on_click=self._check_targets).props("dense data-testid=targets-check")
        self.targets_table = _table([("output", "output"), ("load", "load"), ("unit", "unit"), ("goal", "goal"),
                                     ("value", "value"), ("pass", "pass")], testid="targets-table", row_key="output")

    async def _run_kc(self):
        if self.kc_job is not None:
            ui.notify("a K&C run is going on")
            return
        tests = list(self.kc_tests.value or [])
        if not tests:
            ui.notify("choose at least one test", type="warning")
            return
        job = self.kc_job = jobs.Job(status="starting")
        sessions = list(self.bench.sessions)
        try:
            results = await worker.io_bound(jobs.run_kc, sessions, tests, job)
        except jobs.Stopped:
            self.kc_status.text = f"stopped after {job.done} of {job.total} points"
            return
        except KcsuspError as exc:
            self.kc_status.text = f"K&C refused: {_err(exc)}"
            return
        finally:
            self.kc_job = None
        self.bench.kc_results = results
        self.bench.kc_names = [s.name for s in sessions]
        n_failed = sum(len(r.failed_points()) for r in results)

        self.kc_status.text = (f"done: {len(results)} model(s), {job.done} points in "
                               f"{time.perf_counter() - job.started:.1f} s"
                               + (f"; {n_failed} points without equilibrium (left out of the plots)" if n_failed else ""))
        self.kc_progress.value = 1.0
        names = sorted({t for r in results for t in r.tests})
        self.kc_test_sel.set_options(names, value=next((n for n in names if n.startswith("bounce_compliant")),
                                                        names[0] if names else None))
        self._kc_metrics_table()
        await self._kc_bounce_scene(results[0])

    def _kc_test_changed(self, e):
        results = self.bench.kc_results or []
        tr = next((r.tests[e.value] for r in results if e.value in r.tests), None)
        if tr is None:
            return
        numeric = [c for c, v in tr.rows[0].items() if isinstance(v, float) and c != tr.x] if tr.rows else []
        default = "toe_deg" if "toe_deg" in numeric else (numeric[0] if numeric else None)
        self.kc_y_sel.set_options(numeric, value=default)
        self._kc_plot()

    def _kc_plot(self):
        import plotly.graph_objects as go

        test, y = self.kc_test_sel.value, self.kc_y_sel.value
        fig = go.Figure()
        for name, r in zip(self.bench.kc_names, self.bench.kc_results or []):
            tr = r.tests.get(test)
            if tr is None or y is None:
                continue
            fig.add_trace(go.Scatter(x=tr.column(tr.x).tolist(), y=tr.column(y).tolist(), mode="lines+markers",
                                     name=name))
            x_label = tr.x
        if fig.data:
            fig.update_layout(xaxis_title=x_label, yaxis_title=y, title=test, height=420,
                              margin=dict(l=50, r=10, t=40, b=40), hovermode="x unified")
        self.kc_plot.update_figure(fig)

    def _kc_metrics_table(self):
        results = self.bench.kc_results or []
        goals = self._target_goals()
        rows = {}
        for k, r in enumerate(results):
            for m in r.metrics:
                key = f"{m.name}|{m.mode}|{m.corner}"
                row = rows.setdefault(key, {"key": key, "name": m.name + (f" ({m.corner})" if m.corner else ""),
                                            "mode": m.mode, "unit": m.unit, "vals": [math.nan] * len(results)})
                row["vals"][k] = m.value
        out = []
        for row in rows.values():
            vals = row.pop("vals")
            row["values"] = ", ".join(_fmt(v, 5) for v in vals)
            row["delta"] = ", ".join(_fmt(v - vals[0], 4) for v in vals[1:])
            t = goals.get((row["name"], row["mode"]))
            if t is not None:
                miss = t.distance(vals[0]) if math.isfinite(vals[0]) else math.nan
                row["goal"] = _fmt(t.goal, 5)
                row["pass"] = "pass" if abs(miss) <= t.met_tolerance else "FAIL"
            else:
                row["goal"] = row["pass"] = ""
            out.append(row)
        self.kc_metrics.rows = out
        self.kc_metrics.update()

    def _target_goals(self) -> dict:
        try:
            problem = jobs.parse_targets(self.targets_text.value or "")
        except KcsuspError:
            return {}
        return {(t.output, t.mode): t for t in problem.targets if not t.load}

    async def _check_targets(self):
        try:
            problem = jobs.parse_targets(self.targets_text.value or "")
            rows = await worker.io_bound(jobs.evaluate_targets, self.session, problem)
        except KcsuspError as exc:
            ui.notify(_err(exc), type="negative", multi_line=True)
            return
        self.targets_table.rows = [{**r, "goal": _fmt(r["goal"]), "value": _fmt(r["value"]),
                                    "pass": ("pass" if r["met"] else f"FAIL ({_fmt(r['miss'], 4)})")
                                    + (f" {r['status']}" if r["status"] else "")} for r in rows]
        self.targets_table.update()

    async def _kc_bounce_scene(self, result):
        from ..viz import build_view

        tr = result.tests.get("bounce_compliant")
        if tr is None:
            self.kc_scene.style("display: none")
            return
        pairs = [(r[tr.x], e) for r, e in zip(tr.rows, tr.equilibria) if e is not None and e.converged]
        if not pairs:
            return
        self.kc_frames = [v for v, _ in pairs]
        text = await worker.io_bound(lambda: build_view([e for _, e in pairs]).html())
        self.kc_slider.props(f"min={min(self.kc_frames)} max={max(self.kc_frames)}")
        self.client.run_javascript(f"window.kcsusp_kc_frames = {json.dumps([float(v) for v in self.kc_frames])}")
        self.kc_scene.props(f"src=/kcsusp/scene/{_store_scene(text)}").style("display: block")

    # ------------------------------------------------------------------ sensitivity tab

    def build_sens_tab(self):
        ui.label("sensitivities at the equilibrium under the solve inputs of the Model & solve tab "
                 "(normalised: change of the output for +1 % of the parameter)")
        with ui.row().classes("items-center gap-2"):
            self.sens_kinds = ui.select(["bushings", "spring", "orientation", "hardpoints", "wheel"],
                                        value=["bushings", "spring"], multiple=True, label="parameters") \
                .props("dense use-chips").classes("w-96")
            self.sens_outputs = ui.input("outputs (patterns)", value=SENS_OUTPUTS).classes("w-96") \
                .props("dense data-testid=sens-outputs")
            self.sens_metrics = ui.checkbox("compliance metrics too")
            ui.button("compute", on_click=self._run_sens).props("data-testid=sens-run")
        self.sens_status = ui.label("").props("data-testid=sens-status")
        with ui.row().classes("w-full no-wrap items-start"):
            with ui.column().classes("w-1/2"):
                self.sens_out_sel = ui.select([], label="output", on_change=lambda e: self._sens_ranked()) \
                    .props("dense data-testid=sens-output").classes("w-64")
                self.sens_table = _table([("rank", "rank"), ("parameter", "parameter"), ("unit", "unit"),
                                          ("value", "value"), ("derivative", "d output / d parameter"),
                                          ("normalised", "per +1 %")], testid="sens-table", row_key="parameter")
            with ui.column().classes("w-1/2"):
                self.sens_heat = ui.plotly({"data": [], "layout": {"height": 500}}).classes("w-full") \
                    .props("data-testid=sens-heat")

    async def _run_sens(self):
        outputs = [p.strip() for p in (self.sens_outputs.value or "").split(",") if p.strip()]
        job = self.sens_job = jobs.Job(status="starting")
        self.sens_status.text = "computing ..."
        try:
            self.sens = await worker.io_bound(lambda: jobs.run_sensitivity(
                self.session, kinds=self.sens_kinds.value or ["bushings"], outputs=outputs,
                metrics=bool(self.sens_metrics.value), job=job))
        except KcsuspError as exc:
            self.sens_status.text = f"refused: {_err(exc)}"
            return
        finally:
            self.sens_job = None
        s = self.sens
        self.sens_status.text = f"{len(s.outputs)} outputs x {len(s.parameters)} parameters; {s.spring_sizing}"
        names = [n for n, _ in s.outputs]
        self.sens_out_sel.set_options(names, value=names[0] if names else None)
        self._sens_heatmap()

    def _sens_ranked(self):
        if self.sens is None or not self.sens_out_sel.value:
            return
        df = self.sens.ranked(self.sens_out_sel.value)
        self.sens_table.rows = [{"rank": int(r["rank"]), "parameter": r["parameter"], "unit": r["parameter_unit"],
                                 "value": _fmt(r["parameter_value"]), "derivative": _fmt(r["derivative"], 4),
                                 "normalised": _fmt(r["normalised"], 4)} for _, r in df.iterrows()]
        self.sens_table.update()

    def _sens_heatmap(self):
        import numpy as np
        import plotly.graph_objects as go

        s = self.sens
        norm = np.asarray(s.normalised)
        scale = np.max(np.abs(norm), axis=1, keepdims=True)
        rel = np.divide(norm, scale, out=np.zeros_like(norm), where=scale > 0)
        fig = go.Figure(go.Heatmap(z=rel.tolist(), x=[p.name for p in s.parameters], y=[f"{n} [{u}]" for n, u in s.outputs],
                                   customdata=norm.tolist(), colorscale="RdBu", zmid=0,
                                   hovertemplate="%{y}<br>%{x}<br>per +1 %%: %{customdata:.4g}<extra></extra>"))
        fig.update_layout(title="normalised sensitivity, each row scaled to its largest", height=520,
                          margin=dict(l=10, r=10, t=40, b=10), xaxis=dict(showticklabels=len(s.parameters) <= 40))
        self.sens_heat.update_figure(fig)

    # ------------------------------------------------------------------ optimisation tab

    def build_opt_tab(self):
        with ui.row().classes("w-full no-wrap items-start gap-4"):
            with ui.column().classes("w-1/3"):
                ui.label("targets (a targets file, docs/sensitivity.md)").classes("font-bold")
                self.targets_text = ui.textarea().props("outlined data-testid=targets-text input-class=font-mono") \
                    .classes("w-full").style("font-size: 12px")
                self.targets_text.props("rows=18")
                with ui.row().classes("items-center gap-2"):
                    self.opt_method = ui.toggle(["goal", "lsq"], value="goal").props("dense")
                    self.opt_iters = ui.number("max iterations", value=30, min=1, max=500, step=1) \
                        .props("dense data-testid=opt-iterations").classes("w-32")
                with ui.row().classes("gap-2"):
                    ui.button("run", on_click=self._run_opt).props("data-testid=opt-run")
                    ui.button("stop", on_click=lambda: self.opt_job and self.opt_job.stop()) \
                        .props("color=red data-testid=opt-stop")
                    ui.button("apply to model", on_click=self._apply_opt).props("color=amber data-testid=opt-apply")
                with ui.row().classes("gap-2 items-center"):
                    self.opt_save_path = ui.input(placeholder="save optimised model as .toml") \
                        .props("dense data-testid=opt-save-path")
                    ui.button("save", on_click=self._save_opt).props("dense color=green data-testid=opt-save")
            with ui.column().classes("w-2/3"):
                self.opt_status = ui.label("").props("data-testid=opt-status").classes("font-bold")
                self.opt_plot = ui.plotly({"data": [], "layout": {"height": 300}}).classes("w-full") \
                    .props("data-testid=opt-plot")
                ui.label("targets: initial and achieved").classes("font-bold")
                self.opt_targets = _table([("output", "output"), ("unit", "unit"), ("goal", "goal"),
                                           ("weight", "weight"), ("initial", "initial"), ("achieved", "achieved"),
                                           ("met", "met")], testid="opt-targets", row_key="output")
                ui.label("rates: initial and optimised").classes("font-bold")
                self.opt_vars = _table([("name", "rate"), ("unit", "unit"), ("initial", "initial"),
                                        ("optimised", "optimised"), ("lower", "lower"), ("upper", "upper"),
                                        ("bound", "")], testid="opt-variables")
        self._opt_seen = 0

    def _fill_targets_text(self):
        from ..shipped import models_dir

        folder = models_dir()
        stem = self.session.path.stem if self.session.path else ""
        cand = folder / f"{stem}_targets.toml" if folder else None
        if cand is not None and cand.is_file():
            self.targets_text.value = cand.read_text()
        elif not self.targets_text.value:
            self.targets_text.value = ('[[target]]\noutput = "toe_deg"\nload = { fz = 4000.0, fy = 1000.0 }\n'
                                       'goal = 0.0\nweight = 0.1\n\n[variables]\ninclude = ["bushings.*.k_trans.*"]\n'
                                       'bounds = { relative = [0.1, 10.0] }\n')

    async def _run_opt(self):
        if self.opt_job is not None:
            ui.notify("an optimisation is going on")
            return
        try:
            problem = jobs.parse_targets(self.targets_text.value or "")
        except KcsuspError as exc:
            self.opt_status.text = f"targets refused: {_err(exc)}"
            return
        job = self.opt_job = jobs.Job(status="starting")
        self._opt_seen = 0
        self.opt_result = None
        self.opt_status.text = "optimising ..."
        self.opt_plot.update_figure({"data": [], "layout": {"height": 300}})
        session = self.session
        try:
            res = await worker.io_bound(lambda: jobs.run_optimisation(
                session, problem, method=self.opt_method.value, max_iterations=int(self.opt_iters.value or 30),
                job=job))
        except jobs.Stopped as exc:
            self.opt_status.text = f"{exc}; nothing to apply"
            return
        except KcsuspError as exc:
            self.opt_status.text = f"refused: {_err(exc)}"
            return
        finally:
            self._opt_history(job)
            self.opt_job = None
        self.opt_result = (session, res)
        self.opt_status.text = (f"{'CONVERGED' if res.converged else 'NOT CONVERGED'}: {res.message} "
                                f"({res.iterations} iterations, {res.evaluations} evaluations, "
                                f"{res.rejected} rejected, {res.elapsed:.1f} s)")
        self.opt_targets.rows = [{"output": t["output"], "unit": t["unit"], "goal": _fmt(t["goal"]),
                                  "weight": _fmt(t["weight"]), "initial": _fmt(t["initial"]),
                                  "achieved": _fmt(t["achieved"]), "met": "yes" if t["met"] else
                                  f"NO ({_fmt(t['miss'], 4)})"} for t in res.targets]
        self.opt_targets.update()
        self.opt_vars.rows = [{"name": v["name"], "unit": v["unit"], "initial": _fmt(v["initial"]),
                               "optimised": _fmt(v["optimised"]), "lower": _fmt(v["lower"], 4),
                               "upper": _fmt(v["upper"], 4), "bound": "at bound" if v["at_bound"] else ""}
                              for v in res.variables]
        self.opt_vars.update()

    def _opt_history(self, job):
        import plotly.graph_objects as go

        hist = list(job.history)
        if len(hist) == self._opt_seen:
            return
        self._opt_seen = len(hist)
        acc = [h for h in hist if h.get("accepted") and "objective" in h]
        rej = [h for h in hist if not h.get("accepted")]
        fig = go.Figure()
        fig.add_trace(go.Scatter(x=[h["evaluation"] for h in acc], y=[max(h["objective"], 1e-16) for h in acc],
                                 mode="lines+markers", name="objective (max weighted miss or sum of squares)"))
        if rej:
            fig.add_trace(go.Scatter(x=[h["evaluation"] for h in rej], y=[1.0] * len(rej), mode="markers",
                                     marker=dict(symbol="x", color="red"), name="rejected (no equilibrium)"))
        fig.update_layout(yaxis_type="log", xaxis_title="evaluation", yaxis_title="objective", height=300,
                          margin=dict(l=50, r=10, t=20, b=40))
        self.opt_plot.update_figure(fig)

    def _apply_opt(self):
        if self.opt_result is None:
            ui.notify("no optimisation result to apply", type="warning")
            return
        session, res = self.opt_result
        err = session.apply_rates(res.rates)
        if err:
            ui.notify(err, type="negative", multi_line=True)
            return
        ui.notify(f"optimised rates applied to {session.name} (undo to go back)", type="positive")
        if session is self.session:
            self.after_change(rebuild_editor=True)

    def _save_opt(self):
        if self.opt_result is None:
            ui.notify("no optimisation result to save", type="warning")
            return
        path = str(self.opt_save_path.value or "").strip()
        if not path:
            ui.notify("give a file name", type="warning")
            return
        session, res = self.opt_result
        copy_ = ModelSession(session.raw, source=session.source, path=session.path)
        err = copy_.apply_rates(res.rates)
        try:
            if err:
                raise KcsuspError(err)
            out = copy_.save(path)
        except (KcsuspError, OSError) as exc:
            ui.notify(f"not saved: {_err(exc)}", type="negative", multi_line=True)
            return
        ui.notify(f"saved {out}", type="positive")

    # ------------------------------------------------------------------ progress

    def _poll(self):
        job = self.kc_job
        if job is not None:
            self.kc_progress.value = job.fraction
            self.kc_status.text = f"{job.status}: {job.done} of {job.total} points"
        if self.opt_job is not None:
            self.opt_status.text = f"optimising: {self.opt_job.done} evaluations"
            self._opt_history(self.opt_job)


def run(sessions, *, host: str, port: int, open_browser: bool):
    """Serve the workbench over ``sessions`` until Ctrl-C."""
    global BENCH
    BENCH = Workbench(sessions)

    def root():
        Page(BENCH)

    url = f"http://{host}:{port}/"
    print(f"kcsusp: workbench at {url} ({', '.join(s.name for s in sessions)}); Ctrl-C stops it",
          file=sys.stderr)
    ui.run(root, host=host, port=port, reload=False, show=open_browser, title="kcsusp workbench",
           show_welcome_message=False, uvicorn_logging_level="warning", favicon="🛞",
           reconnect_timeout=60.0)  # a busy machine must not cost the page its state
