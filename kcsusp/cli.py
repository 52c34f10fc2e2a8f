"""The ``kcsusp`` command line: ``solve``, ``sensitivity``, ``optimize``, ``build``, ``kc``,
``study``, ``models``, ``warmup``, ``new``, ``hardpoints``, ``view``, ``clearance`` and ``app``.

Global ISO 8855 frame (x forward, y left, z up). Flags and outputs are in engineering
units with the unit in the flag's help (mm, N, N*m, deg); loads are total loads at the
contact point, traction at the wheel centre (CONVENTIONS.md).

Exit codes: 0 success (a converged equilibrium); 2 a solve that did not converge (its
result is still printed, with ``converged = false`` and the reason); 1 bad input: a
one-line message on stderr that names the culprit, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

EXIT_OK = 0
EXIT_BAD_INPUT = 1
EXIT_NOT_CONVERGED = 2

PROG = "kcsusp"


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line and exits with the bad-input code
    (argparse's own code 2 is taken by "did not converge")."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


from .errors import InputError  # noqa: E402
from .kc_names import ALL_TESTS, OPTIONAL_TESTS  # noqa: E402  (light: not the rig itself)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Suspension kinematics and compliance (K&C) on Pinocchio.")
    p.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    s = sub.add_parser("solve", help="static equilibrium of one corner under a wheel load",
                       description="Static equilibrium of one corner. Loads are total loads in global axes "
                                   "at the contact point (Fz > 0 pushes the wheel up); traction at the wheel "
                                   "centre. Exit 0 converged, 2 not converged, 1 bad input.")
    _add_solve_flags(s)
    s.add_argument("--json", action="store_true", help="print one JSON object (mm, N, N*m, deg)")
    s.set_defaults(func=_cmd_solve)

    se = sub.add_parser("sensitivity", help="derivatives of every output w.r.t. rates, orientations, hardpoints",
                        description="Solve one equilibrium (the solve flags) and write the derivatives of its "
                                    "outputs (toe, camber, wheel centre, contact point, spring, hardpoints, "
                                    "bushings, chassis reactions) with respect to the model's parameters, from "
                                    "the converged KKT system: raw and normalised (change of the output for +1 "
                                    "% of the parameter) tables as CSV and Parquet, ranked per output, a heat "
                                    "map and ranked bar charts. The spring's sizing quantity (design load, "
                                    "preload or free length) is held fixed. Exit 0, 2 not converged, 1 bad input.")
    _add_solve_flags(se)
    se.add_argument("--params", metavar="LIST", default=None,
                    help="parameter kinds: bushings (six rates each), spring (rate), orientation (ZYX angles), "
                         "hardpoints (coordinates), wheel (radius), nonlinear (stop table factors and gaps, "
                         "bushing and spring table factors) (default all for a hardpoint file; "
                         "bushings,spring,nonlinear for a URDF)")
    se.add_argument("--outputs", metavar="PATTERNS", default=None,
                    help="comma-separated glob patterns over output names, e.g. 'toe_deg,wheel_centre_mm.*' "
                         "(default all)")
    se.add_argument("--metrics", action="store_true",
                    help="add the compliance metrics of metrics.csv (lateral force steer and camber, braking and "
                         "traction steer, wheel rate, ...) at this equilibrium; with --fz at the design load they "
                         "are those of 'kcsusp kc'")
    se.add_argument("--test", choices=SENSITIVITY_TESTS, default=None,
                    help="differentiate the metrics of this K&C test, as metrics.csv names them, at its reference "
                         "state (the rig holds the wheel centre at design height, or --wheel-travel; with load "
                         "flags and no --wheel-travel the compliance metrics at that load): bounce (bump steer, "
                         "camber gain, motion ratio, wheel rate, roll centre height, steer axis), lateral, "
                         "braking, traction, aligning, or compliance (all of the compliance metrics); "
                         "other outputs only with --outputs")
    se.add_argument("--out", metavar="DIR", default=None, help="write tables and plots to this folder")
    se.add_argument("--top", type=int, default=12, metavar="N", help="parameters per bar chart (default 12)")
    se.add_argument("--no-plots", action="store_true", help="tables only")
    se.add_argument("--json", action="store_true",
                    help="print one JSON object: outputs, parameters, derivatives[i][j], normalised[i][j]")
    se.set_defaults(func=_cmd_sensitivity)

    op = sub.add_parser("optimize", help="tune bushing and spring rates, hardpoints, bushing orientations, the wheel "
                                         "radius, stops and tables to K&C targets (goal attainment)",
                        description="Optimise the bushing and spring rates (and hardpoint coordinates, bushing "
                                    "orientation angles, the wheel radius, stop gaps and "
                                    "factors and table factors, when the targets file includes them) of a hardpoint "
                                    "file to meet the "
                                    "targets of a TOML file (see docs/sensitivity.md): Gembicki goal attainment "
                                    "(default) or weighted least squares, SLSQP in log-rates and log-factors (mm "
                                    "offsets for coordinates, gaps and the radius, deg offsets for angles) with exact "
                                    "gradients; every iterate a converged equilibrium. Writes the target and "
                                    "variable tables, the convergence history and the optimised model (hardpoint "
                                    "file and URDF) to --out. Exit 0 every target met, 2 not all met, 1 bad input.")
    op.add_argument("model", metavar="MODEL", help="hardpoint file (.toml)")
    op.add_argument("targets", metavar="TARGETS", help="targets file (.toml)")
    op.add_argument("--out", metavar="DIR", default="optimised", help="output folder (default ./optimised)")
    op.add_argument("--method", choices=("goal", "lsq"), default="goal",
                    help="goal attainment (default) or weighted least squares")
    op.add_argument("--no-plots", action="store_true", help="no convergence plot")
    op.add_argument("--json", action="store_true", help="print one JSON object")
    op.set_defaults(func=_cmd_optimize)

    b = sub.add_parser("build", help="write the URDF of a hardpoint file",
                       description="Turn a hardpoint file into a kcsusp URDF (SI units).")
    b.add_argument("spec", metavar="HARDPOINTS.toml", help="hardpoint file")
    b.add_argument("-o", "--output", metavar="OUT.urdf", default=None, help="output file (default stdout)")
    b.add_argument("--side", choices=("left", "right"), default=None,
                   help="build this side (default: the file's side)")
    b.set_defaults(func=_cmd_build)

    k = sub.add_parser("kc", help="K&C report: the standard tests and metrics, both modes",
                       description="The standard K&C tests (bounce, steer, lateral, braking, traction, "
                                   "aligning; roll and axle steer on the axle of a hardpoint file) in "
                                   "kinematic and compliant mode; writes tidy CSV and Parquet tables, "
                                   "metrics.csv/json, the compliance matrices, PNG plots, report.html, "
                                   "view.html and summary.txt. Two or more models: overlaid plots and a "
                                   "delta column against the first.")
    k.add_argument("model", metavar="MODEL", nargs="*", default=None,
                   help="hardpoint files (.toml) or .urdf (default: the shipped five_link.toml, see 'kcsusp models')")
    k.add_argument("--tests", metavar="LIST", default=",".join(ALL_TESTS),
                   help=f"comma-separated tests (default all: {','.join(ALL_TESTS)}; also, when named: "
                        f"{','.join(OPTIONAL_TESTS)}, the toe-link adjustment sweep of a rear axle)")
    k.add_argument("--out", metavar="DIR", default="kc_report", help="output folder (default ./kc_report)")
    k.add_argument("--quiet", action="store_true", help="no progress bar")
    k.add_argument("--no-plots", action="store_true", help="tables and metrics only")
    k.add_argument("--travel", type=float, default=None, metavar="MM",
                   help="bounce travel each way [mm] (default 0.25 x the wheel radius)")
    k.add_argument("--lateral", type=float, default=None, metavar="N",
                   help="largest lateral force each way [N] (default 0.8 x the design wheel load)")
    k.add_argument("--braking", type=float, default=None, metavar="N",
                   help="largest braking force [N] (default 0.8 x the design wheel load)")
    k.add_argument("--toe-link", type=float, default=None, metavar="MM",
                   help="toe-link mount travel each way [mm] for --tests toe_link (default 5, at most the "
                        "[rack] travel_limit)")
    k.add_argument("--load", default=None, metavar="KEY=N,...",
                   help="take the compliance metrics at the free equilibrium under this total load (fx, fy, fz [N] "
                        "at the contact point, mx, my, mz [N*m], traction [N]; e.g. fz=3500) instead of the "
                        "reference state (wheel centre held at design height, its rig force kept as a dead load)")
    k.add_argument("--delta", action="store_true",
                   help="plot every curve as its change from the reference state of its mode")
    k.add_argument("--targets", metavar="FILE", default=None,
                   help="targets file (the optimiser's, docs/sensitivity.md): pass/fail per target in "
                        "metrics.csv and the report, bands on the plots")
    k.add_argument("--force", action="store_true",
                   help="replace DIR when it holds an earlier kcsusp report (a folder holding anything else "
                        "is never replaced)")
    k.set_defaults(func=_cmd_kc)

    _add_study_parser(sub)

    m = sub.add_parser("models", help="list the shipped sample models",
                       description="List the sample models shipped with kcsusp (name, template, model name, "
                                   "file). Any of them runs as kcsusp kc $(kcsusp models --path NAME).")
    m.add_argument("--path", metavar="NAME", default=None, help="print only the file of the shipped model NAME")
    m.set_defaults(func=_cmd_models)

    w = sub.add_parser("warmup", help="compile the solver's kernels into their disk cache (once per install)",
                       description="Compile the solver's numba kernels for the argument types it uses and "
                                   "store them in numba's disk cache, so that the first K&C report, sweep or "
                                   "study after an install does not wait for the compiler (tens of seconds of CPU, "
                                   "once; a warm cache loads in about half a second). 'kcsusp solve' does not use the "
                                   "kernels. Prints each kernel, whether it was compiled or found cached, and "
                                   "the cache folder.")
    w.set_defaults(func=_cmd_warmup)

    h = sub.add_parser("hardpoints", help="convert a hardpoint table: model file, CSV or Adams/Car .sub",
                       description="Read the hardpoints of a model file (.toml), a CSV table (name,x_mm,y_mm,z_mm) "
                                   "or an Adams/Car subsystem file (.sub: [UNITS] and the hardpoint table; "
                                   "Adams/Car frame x rearward, y right, z up) and write them as CSV, as an "
                                   "Adams-style .sub hardpoint block or as a [hardpoints] block for a model file. "
                                   "Inside: the left corner in the ISO frame (x forward, y left, z up).")
    h.add_argument("source", metavar="FILE", help="model file (.toml), CSV (.csv) or Adams/Car subsystem (.sub)")
    h.add_argument("--to", choices=("csv", "sub", "toml"), default="toml", help="output format (default toml)")
    h.add_argument("--length-unit", choices=("mm", "m", "cm", "in"), default="mm",
                   help="length unit of the output (default mm)")
    h.add_argument("--frame", choices=("adams_car", "iso"), default="adams_car",
                   help="frame of the numbers in a .sub input (default adams_car)")
    h.add_argument("--csv-unit", choices=("mm", "m", "cm", "in"), default=None,
                   help="length unit of a CSV input whose header says name,x,y,z without one")
    h.add_argument("-o", "--output", metavar="OUT", default=None, help="output file (default stdout)")
    h.set_defaults(func=_cmd_hardpoints)

    bu = sub.add_parser("bushing", help="convert a bushing: Adams bushing property file (.bus) <-> model file block",
                        description="Read an Adams-style bushing property file (.bus: [UNITS] and the six curves "
                                    "[FX_CURVE] ... [TZ_CURVE]) and write a [bushings.NAME] block for a model file "
                                    "(mm, N, deg, N*mm/rad: the rates at zero deflection, and the curves as tables "
                                    "unless they are straight lines); or write the bushing NAME of a model file "
                                    "(.toml) as a .bus file. Directions are the bushing frame's.")
    bu.add_argument("source", metavar="FILE", help="bushing property file (.bus) or model file (.toml)")
    bu.add_argument("--name", required=True, help="bushing name: of the block to write, or of the model's bushing")
    bu.add_argument("--linear", action="store_true", help="rates only, no tables (from a .bus)")
    bu.add_argument("-o", "--output", metavar="OUT", default=None, help="output file (default stdout)")
    bu.set_defaults(func=_cmd_bushing)

    n = sub.add_parser("new", help="write an annotated starter model file for a template",
                       description="Write an annotated model file for TEMPLATE (five_link, four_link, "
                                   "integral_link, double_wishbone, macpherson, generic) or a shipped model's "
                                   "name: a complete sample with every key explained, which loads and solves "
                                   "as written. Edit the numbers, then kcsusp solve FILE.")
    n.add_argument("template", metavar="TEMPLATE", help="template or shipped model name")
    n.add_argument("--out", metavar="FILE", default=None, help="output file (default stdout)")
    n.add_argument("--force", action="store_true", help="overwrite FILE when it exists")
    n.set_defaults(func=_cmd_new)

    v = sub.add_parser("view", help="3D view of a suspension in Meshcat (live, or a standalone HTML file)",
                       description="Open the suspension in Meshcat: bodies, wheel and tyre, spring, bushings "
                                   "with their frames, force arrows. With --test, a sweep plays as an animation "
                                   "(a slider picks the point) over a ghost of the design pose. With --out, a "
                                   "standalone HTML file that opens without a server.")
    v.add_argument("model", metavar="MODEL", help="hardpoint file (.toml) or kcsusp model (.urdf)")
    v.add_argument("--test", choices=("bounce", "steer", "lateral", "roll"), default=None,
                   help="animate a sweep: bounce (rig holds the wheel centre, -80..+80 mm), steer (rack "
                        "travel over +/-0.8 of its limit at design height), lateral (Fy -3..+3 kN at the "
                        "contact point, design load held) or roll (the axle of a hardpoint file, -3..+3 deg "
                        "at constant total load) (default: the design pose)")
    v.add_argument("--out", metavar="FILE.html", default=None,
                   help="write a standalone HTML file (default: serve live from a meshcat server)")
    v.add_argument("--labels", action="store_true", help="name every hardpoint in the scene")
    v.add_argument("--no-browser", action="store_true", help="do not open a browser")
    v.add_argument("--no-forces", action="store_true", help="no force arrows")
    v.add_argument("--closest", action="store_true",
                   help="colour the closest pair of bodies not joined directly (see 'clearance') and draw the gap")
    v.add_argument("--mode", choices=("kinematic", "compliant"), default="compliant",
                   help="rigid joints or bushings (default compliant)")
    v.add_argument("--side", choices=("left", "right"), default=None,
                   help="build this side from a hardpoint file (default: the file's side)")
    v.set_defaults(func=_cmd_view)

    c = sub.add_parser("clearance", help="minimum distance between bodies over a bounce x steer grid",
                       description="Sweep the wheel envelope over a grid of wheel travel (rig holds the wheel "
                                   "centre) and rack travel, and report for every pair of bodies not joined "
                                   "directly the minimum distance and where it occurs (distance <= 0: contact). "
                                   "Links are capsules, the tyre and the spring cylinders. Ranges are "
                                   "start:stop:step in mm (stop included) or a,b,c lists. Grid points without "
                                   "an equilibrium are listed, not fatal.")
    c.add_argument("model", metavar="MODEL", help="hardpoint file (.toml) or kcsusp model (.urdf)")
    c.add_argument("--travel", metavar="mm", default="-80:80:10",
                   help="wheel travels [mm], + bump (default -80:80:10)")
    c.add_argument("--steer", metavar="mm", default="-40:40:10",
                   help="rack travels [mm], the rack's displacement along its axis, +y by default "
                        "(default -40:40:10; 0 for a model without a rack)")
    c.add_argument("--csv", metavar="FILE", default=None, help="write the pair table as CSV")
    c.add_argument("--quiet", action="store_true", help="no progress bar")
    c.add_argument("--link-radius", type=float, default=12.0, metavar="mm",
                   help="capsule radius of links and arms [mm] (default 12)")
    c.add_argument("--knuckle-radius", type=float, default=20.0, metavar="mm",
                   help="capsule radius of the knuckle [mm] (default 20)")
    c.add_argument("--tyre-width", type=float, default=225.0, metavar="mm",
                   help="tyre envelope width [mm] (default 225)")
    c.add_argument("--spring-radius", type=float, default=60.0, metavar="mm",
                   help="spring envelope radius [mm] (default 60)")
    c.add_argument("--mode", choices=("kinematic", "compliant"), default="kinematic",
                   help="rigid joints or bushings (default kinematic)")
    c.add_argument("--side", choices=("left", "right"), default=None,
                   help="build this side from a hardpoint file (default: the file's side)")
    c.set_defaults(func=_cmd_clearance)

    a = sub.add_parser("app", help="the interactive K&C workbench in the browser (needs kcsusp[app])",
                       description="Serve the K&C workbench on a local web page: the model tables with units "
                                   "(edits checked by the loader, undo, save), solve with status and reactions "
                                   "and the 3D view, the K&C tests with interactive plots and metrics, "
                                   "sensitivities and the rate optimisation. Needs the optional extra: "
                                   "pip install 'kcsusp[app]'. Ctrl-C stops it.")
    a.add_argument("model", metavar="MODEL", nargs="*", default=None,
                   help="hardpoint files (.toml) to open (default: the shipped five_link.toml)")
    a.add_argument("--port", type=int, default=8765, metavar="N", help="port (default 8765)")
    a.add_argument("--host", default="127.0.0.1", metavar="ADDR",
                   help="address to listen on (default 127.0.0.1: this machine only)")
    a.add_argument("--no-browser", action="store_true", help="do not open a browser")
    a.set_defaults(func=_cmd_app)
    return p


SENSITIVITY_TESTS = ("bounce", "lateral", "braking", "traction", "aligning", "compliance")


def _add_solve_flags(s):
    """MODEL and the load, travel, mode and side flags of ``solve`` (shared by ``sensitivity``)."""
    s.add_argument("model", metavar="MODEL", help="hardpoint file (.toml) or kcsusp model (.urdf)")
    for name, unit, what in (("fx", "N", "longitudinal force"), ("fy", "N", "lateral force"),
                             ("fz", "N", "vertical force (> 0 pushes the wheel up)"),
                             ("mx", "N*m", "moment about x"), ("my", "N*m", "moment about y"),
                             ("mz", "N*m", "moment about z (aligning torque)")):
        s.add_argument(f"--{name}", type=float, default=0.0, metavar=unit,
                       help=f"{what} at the contact point [{unit}] (default 0)")
    s.add_argument("--traction", type=float, default=0.0, metavar="N",
                   help="traction force +x at the wheel centre [N] (default 0)")
    s.add_argument("--rack", type=float, default=0.0, metavar="mm",
                   help="rack travel [mm], the rack's displacement along its axis, +y unless [rack].axis "
                        "says otherwise (default 0)")
    s.add_argument("--wheel-travel", type=float, default=None, metavar="mm",
                   help="rig holds the wheel centre this far above design [mm] (default: no rig)")
    s.add_argument("--mode", choices=("kinematic", "compliant"), default="compliant",
                   help="rigid joints or bushings (default compliant)")
    s.add_argument("--load-point", choices=("moving", "fixed"), default="moving",
                   help="load at the current contact point (moving, a rig's pad) or at the knuckle "
                        "point that was the contact point at design (fixed) (default moving)")
    s.add_argument("--side", choices=("left", "right"), default=None,
                   help="build this side from a hardpoint file (default: the file's side)")


def _solve_from_flags(args):
    """The equilibrium the ``solve`` flags ask for."""
    from .loads import WheelLoad
    from .model import load_model
    from .solve import solve

    susp = load_model(args.model, mode=args.mode, side=args.side)
    print_model_warnings(susp.warnings)
    load = WheelLoad.from_engineering(fx=args.fx, fy=args.fy, fz=args.fz, mx=args.mx, my=args.my, mz=args.mz,
                                      traction=args.traction, load_point=args.load_point)
    return solve(susp, load=load, rack_travel_mm=args.rack, wheel_travel_mm=args.wheel_travel)


def print_model_warnings(warnings) -> None:
    """The model-level warnings (:attr:`kcsusp.Suspension.warnings`) on stderr, one
    ``kcsusp: warning: ...`` line each."""
    for w in warnings:
        print(f"{PROG}: warning: {w}", file=sys.stderr)


def _version() -> str:
    from . import __version__

    return __version__


# ---------------------------------------------------------------------- solve

def _cmd_solve(args) -> int:
    from .batched import numpy_path

    with numpy_path():  # one solve: the numpy path is done before numba would have loaded its kernels
        res = _solve_from_flags(args)
        d = res.to_dict()
    if args.json:
        print(json.dumps(json_safe(d), indent=2, allow_nan=False))
    else:
        print(format_equilibrium(d))
    if not res.converged:
        print(f"{PROG}: not converged ({res.status}): {res.message}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    return EXIT_OK


def _cmd_sensitivity(args) -> int:
    import time

    from .sensitivity import sensitivity
    from .sensitivity_report import write_report

    given = args.params or ("bushings,spring,orientation,hardpoints,wheel,nonlinear"
                            if str(args.model).lower().endswith(".toml") else "bushings,spring,nonlinear")
    kinds = tuple(k.strip() for k in given.split(",") if k.strip())
    outputs = [o.strip() for o in args.outputs.split(",") if o.strip()] if args.outputs else None
    which = args.metrics
    if args.test is not None:
        loaded = any(getattr(args, k) for k in ("fx", "fy", "fz", "mx", "my", "mz", "traction"))
        if args.wheel_travel is None and (args.test == "bounce" or not loaded):
            args.wheel_travel = 0.0  # the reference state
        which = "bounce" if args.test == "bounce" else "compliance"
        if outputs is None:
            outputs = []
    res = _solve_from_flags(args)
    if not res.converged:
        print(f"{PROG}: not converged ({res.status}): {res.message}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    t0 = time.perf_counter()
    sens = sensitivity(res, params=kinds, outputs=outputs, metrics=which)
    if args.test not in (None, "bounce", "compliance"):
        sens = sens.select([f"{args.test}_*"] + (outputs or []))
    elapsed = time.perf_counter() - t0
    if args.out is not None:
        paths = write_report(sens, args.out, top=args.top, plots=not args.no_plots)
        print(f"{PROG}: wrote {len(paths)} files to {Path(args.out).resolve()}", file=sys.stderr)
    if args.json:
        print(json.dumps(json_safe({**sens.to_dict(), "model_warnings": list(res.suspension.warnings)}),
                         allow_nan=False))
    else:
        print(f"{len(sens.outputs)} outputs x {len(sens.parameters)} parameters of {res.suspension.name} "
              f"({res.suspension.mode} mode) in {elapsed:.2f} s; spring: {sens.spring_sizing}")
        ranked = sens.ranked()
        for name in [n for n, _ in sens.outputs][:10]:
            r = ranked[ranked["output"] == name].head(3)
            top = ", ".join(f"{p} {v:+.4g}" for p, v in zip(r["parameter"], r["normalised"]))
            print(f"  {name:<24} per +1 %: {top}")
    return EXIT_OK


def _cmd_optimize(args) -> int:
    from .optimize import format_result, run

    result, model_file = run(args.model, args.targets, args.out, method=args.method, plots=not args.no_plots)
    warnings = list(getattr(result.suspension, "warnings", []))  # of the tuned model: hardpoints may have moved
    print_model_warnings(warnings)
    if args.json:
        print(json.dumps(json_safe({**result.to_dict(model_file), "model_warnings": warnings}), allow_nan=False))
    else:
        print(format_result(result))
        print(f"\noptimised model: {model_file} (kcsusp kc {model_file})")
    return EXIT_OK if result.converged else EXIT_NOT_CONVERGED


def json_safe(obj):
    """``obj`` with numpy scalars and arrays made plain and non-finite floats made ``None``
    (strict JSON has no NaN or Infinity)."""
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else None
    return obj


def format_equilibrium(d: dict) -> str:
    """A readable summary of ``Equilibrium.to_dict()``."""

    def vec(v, fmt="{:10.3f}"):
        return " ".join(fmt.format(x) for x in v)

    state = "converged" if d["converged"] else f"NOT CONVERGED ({d['status']})"
    lines = [f"{d['model']} ({d['mode']} mode, {d['side']} side): {state}, {d['iterations']} iterations",
             f"  {d['message']}"]
    for w in d.get("warnings", []):
        lines.append(f"  warning: {w}")
    if not d["converged"]:
        lines.append(f"  below: the last equilibrium reached ({100 * d.get('reached_fraction', 0.0):.2f} % of the way "
                     "from the design state), with the requested inputs")
    al = d["applied_load"]
    lines.append(f"load             F [N]   {vec(al['force_N'], '{:10.1f}')}   at {al['load_point']} point "
                 f"[mm] {vec(al['point_mm'], '{:.3f}')}")
    lines.append(f"                 M [N*m] {vec(al['moment_Nm'], '{:10.2f}')}")
    lines.append(f"rack travel      {d['rack_mm']:.3f} mm" +
                 ("" if d["wheel_travel_mm"] is None else
                  f";  rig holds the wheel centre at {d['wheel_travel_mm']:+.3f} mm, rig force "
                  f"{d['rig_force_N']:.1f} N"))
    lines += ["",
              f"{'':17}{'x':>10} {'y':>10} {'z':>10}",
              f"wheel centre [mm]{vec(d['wheel_centre_mm'])}",
              f"  from design    {vec(d['wheel_centre_displacement_mm'])}",
              f"contact pt   [mm]{vec(d['contact_point_mm'])}",
              "",
              f"toe            {d['toe_deg']:+.4f} deg  (+ toe-in)",
              f"camber         {d['camber_deg']:+.4f} deg  (+ top outboard)",
              f"spring         length {d['spring_length_mm']:.3f} mm, force {d['spring_force_N']:.1f} N "
              "(+ compression)",
              "",
              "chassis reactions: load on the chassis, global axes, moment about the attachment point"]
    hdr = f"  {'joint':<20}{'Fx [N]':>11}{'Fy [N]':>11}{'Fz [N]':>11}{'Mx [N*m]':>11}{'My [N*m]':>11}{'Mz [N*m]':>11}"
    lines.append(hdr)
    total = [0.0, 0.0, 0.0]
    for r in d["chassis_reactions"]:
        f, m = r["force_N"], r["moment_Nm"]
        total = [a + b for a, b in zip(total, f)]
        lines.append(f"  {str(r['joint']):<20}" + "".join(f"{x:11.1f}" for x in f) + "".join(f"{x:11.2f}" for x in m))
    lines.append(f"  {'sum':<20}" + "".join(f"{x:11.1f}" for x in total))
    if d["bushings"]:
        lines += ["", "bushings: deflection in the bushing frame I"]
        lines.append(f"  {'bushing':<20}{'|d| [mm]':>10}{'|theta| [deg]':>15}{'|F| [N]':>10}")
        for name, b in d["bushings"].items():
            flag = "  ROTATION > 10 deg (beyond the linear range)" if b.get("rotation_beyond_10deg") else ""
            lines.append(f"  {name:<20}{_norm(b['deflection_mm']):10.3f}{_norm(b['rotation_deg']):15.3f}"
                         f"{_norm(b['force_N']):10.1f}{flag}")
    if d.get("stops"):
        lines += ["", "stops: compression beyond contact, clearance still open"]
        lines.append(f"  {'stop':<20}{'kind':>8}{'compr. [mm]':>13}{'clear. [mm]':>13}{'F [N]':>10}")
        for st in d["stops"]:
            lines.append(f"  {st['name']:<20}{st['kind']:>8}{st['compression_mm']:13.2f}{st['clearance_mm']:13.2f}"
                         f"{st['force_N']:10.1f}{'  engaged' if st['engaged'] else ''}")
    return "\n".join(lines)


def _norm(v) -> float:
    return math.sqrt(sum(x * x for x in v))


# ---------------------------------------------------------------------- build, kc

def _cmd_build(args) -> int:
    from .spec import load_spec
    from .topologies import build_urdf

    urdf = build_urdf(load_spec(args.spec, side=args.side))
    from .errors import KcsuspError
    from .model import suspension_from_urdf

    try:  # the model-level warnings of what was built; a model that cannot load says so when it is used
        print_model_warnings(suspension_from_urdf(urdf, mode="kinematic", source=str(args.spec)).warnings)
    except KcsuspError:
        pass
    if args.output is None:
        sys.stdout.write(urdf if urdf.endswith("\n") else urdf + "\n")
    else:
        out = Path(args.output)
        out.write_text(urdf)
        print(f"{PROG}: wrote {out}", file=sys.stderr)
    return EXIT_OK


def _cmd_kc(args) -> int:
    from .kc import default_model_path, run_kc

    models = [Path(m) for m in args.model] if args.model else [default_model_path()]
    tests = tuple(t.strip() for t in args.tests.split(",") if t.strip())
    unknown = [t for t in tests if t not in ALL_TESTS + OPTIONAL_TESTS]
    if unknown:
        raise InputError(f"--tests: unknown test(s) {', '.join(unknown)} "
                         f"(known: {', '.join(ALL_TESTS + OPTIONAL_TESTS)})")
    out = Path(args.out)
    results = run_kc(models, out, tests=tests, quiet=args.quiet, plots=not args.no_plots, force=args.force,
                     travel_mm=args.travel, lateral=args.lateral, braking=args.braking, toe_link_mm=args.toe_link,
                     load=args.load,
                     targets=args.targets, delta=args.delta)
    for r in results:
        print_model_warnings(f"{r.model}: {w}" for w in r.model_warnings)
    n_failed = sum(len(r.failed_points()) for r in results)
    note = f" ({n_failed} points did not converge: see summary.txt)" if n_failed else ""
    print(f"K&C report of {', '.join(str(m) for m in models)} written to {out.resolve()}{note}")
    return EXIT_OK


def _add_study_parser(sub):
    st = sub.add_parser("study", help="design study: DOE / Monte Carlo over hardpoints and rates, on Dask",
                        description="Run the variants of a study file (docs/study.md: base model, varied "
                                    "parameters and their distributions, sampler, tests and metrics to record, "
                                    "target bands) on a Dask LocalCluster, a running scheduler, or this process; "
                                    "writes results.parquet (one row per variant: parameters, metrics, status, "
                                    "reason), chunks as they finish, summary.html and sobol.csv. Exit 0 when "
                                    "every variant ran (failed variants are rows with their reason), 1 bad input.")
    st.add_argument("study", metavar="STUDY.toml", help="the study file")
    st.add_argument("--out", metavar="DIR", required=True, help="output folder (new or empty; or the study's own "
                                                                 "folder with --resume)")
    st.add_argument("--scheduler", metavar="ADDRESS", default=None,
                    help="a running Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: a LocalCluster)")
    st.add_argument("--workers", type=int, default=2, metavar="N",
                    help="LocalCluster worker processes, one thread each (default 2; 0: run in this process)")
    st.add_argument("--resume", action="store_true", help="continue the study in DIR: compute only the "
                                                           "variants it lacks")
    st.add_argument("--small-signal", action="store_true",
                    help="predict the compliance metrics from the exact sensitivities at nominal and check them "
                         "against full solves of [small_signal].check variants")
    st.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    st.set_defaults(func=_cmd_study)


def _cmd_study(args) -> int:
    from .study import run_study

    if args.workers < 0:
        raise InputError(f"--workers must be >= 0, got {args.workers}")
    res = run_study(args.study, args.out, scheduler=args.scheduler, workers=args.workers, resume=args.resume,
                    small_signal=args.small_signal)
    s = res.summary
    print_model_warnings(s.get("model_warnings", []))
    if args.json:
        print(json.dumps(s, default=str))
        return EXIT_OK
    print(f"study '{s['name']}': {s['variants']} variants ({s['ok']} ok, {s['failed']} failed), "
          f"{s['computed_this_run']} computed in this run, {s['wall_s']:.3g} s; results in {Path(args.out).resolve()}")
    for w in s.get("per_worker", []):
        print(f"  {w['worker']}: {w['variants']} variants, {w['variants_per_cpu_s']:.3g} variants per CPU second")
    if "small_signal" in s:
        ss = s["small_signal"]
        print(f"  small-signal: {ss['variants_per_s']:.4g} variants/s (sensitivities {ss['sensitivity_s']:.3g} s); "
              f"error against {ss['checked']} full solves:")
        for e in ss["errors"]:
            print(f"    {e['metric']}: max {e['max_abs_error']:.3g}, rms {e['rms_error']:.3g} "
                  f"({e['max_error_over_spread']:.3g} x the spread, {100 * e['max_error_over_nominal']:.3g} % of nominal)")
    if s.get("violating_variants"):
        print(f"  {s['violating_variants']} variants outside a target band (violations.csv)")
    return EXIT_OK


def _cmd_models(args) -> int:
    from .shipped import describe_models, model_path

    if args.path is not None:
        print(model_path(args.path))
        return EXIT_OK
    rows = describe_models()
    width = max(len(r[0]) for r in rows)
    for stem, template, name, path in rows:
        print(f"{stem:<{width}}  {template:<16} {name:<28} {path}")
    return EXIT_OK


def _write_output(text: str, output) -> int:
    """Write a command's text to the file ``output``, or to standard output when None."""
    if output is None:
        sys.stdout.write(text)
    else:
        Path(output).write_text(text)
        print(f"{PROG}: wrote {output}", file=sys.stderr)
    return EXIT_OK


def _cmd_bushing(args) -> int:
    from . import adams_bushing as ab

    src = Path(args.source)
    kind = src.suffix.lower()
    if kind == ".bus":
        text = ab.bushing_toml(ab.read_adams_bushing(src), args.name, tables=False if args.linear else None)
    elif kind == ".toml":
        from .spec import load_spec

        spec = load_spec(src, side="left")
        if args.name not in spec.bushings:
            raise InputError(f"{src}: no bushing '{args.name}' (bushings: {', '.join(spec.bushings) or 'none'})")
        b = spec.bushings[args.name]
        if "radial" in b.tables:
            raise InputError(f"{src}: bushing '{args.name}' has a radial table, which a .bus file's six curves "
                             "cannot hold")
        text = ab.adams_bushing_text(b.k_trans, b.k_rot, curves=b.tables,
                                     title=f"bushing {args.name} of {src.name}")
    else:
        raise InputError(f"{src}: give a .bus or a .toml file (the suffix says which)")
    return _write_output(text, args.output)


def _cmd_hardpoints(args) -> int:
    from . import interchange as ic

    src = Path(args.source)
    kind = src.suffix.lower()
    if kind == ".toml":
        points = ic.model_hardpoints(src)
    elif kind == ".csv":
        points = ic.read_csv(src, length_unit=args.csv_unit)
    elif kind == ".sub":
        points = ic.read_adams_sub(src, frame=args.frame)
    else:
        raise InputError(f"{src}: give a .toml, .csv or .sub file (the suffix says which)")
    if args.to == "csv":
        text = ic.csv_text(points, length_unit=args.length_unit)
    elif args.to == "sub":
        unit = {"mm": "mm", "m": "meter", "cm": "cm", "in": "inch"}[args.length_unit]
        text = ic.adams_sub_text(points, length_unit=unit, title=f"hardpoints of {src.name}")
    else:
        text = ic.hardpoints_toml(points, length_unit=args.length_unit)
    return _write_output(text, args.output)


def _cmd_new(args) -> int:
    from .shipped import starter_text

    text = starter_text(args.template)
    if args.out is None:
        sys.stdout.write(text)
        return EXIT_OK
    out = Path(args.out)
    if (out.exists() or out.is_symlink()) and not args.force:
        raise InputError(f"--out {out}: exists; give --force to overwrite it")
    if out.is_symlink() or (out.exists() and not out.is_file()):
        raise InputError(f"--out {out}: is not a regular file")
    out.write_text(text)
    print(f"{PROG}: wrote {out} (template {args.template}); try: {PROG} solve {out} --fz 4000", file=sys.stderr)
    return EXIT_OK


# ---------------------------------------------------------------------- view, clearance

def _cmd_view(args) -> int:
    from .model import load_model
    from .viz import view

    if args.test == "roll":
        if not str(args.model).lower().endswith(".toml"):
            raise InputError("--test roll builds the axle from a hardpoint file (.toml)")
        from .axle import load_axle

        susp = load_axle(args.model, mode=args.mode)
    else:
        susp = load_model(args.model, mode=args.mode, side=args.side)
    v = view(susp, out=args.out, open_browser=not args.no_browser, test=args.test, labels=args.labels,
             forces=not args.no_forces, closest=args.closest)
    for msg in v.failed:
        print(f"{PROG}: view: left out (no equilibrium): {msg}", file=sys.stderr)
    if v.closest is not None:
        a, b, d = v.closest
        print(f"{PROG}: closest pair: {a} - {b}, {d * 1e3:.2f} mm" + (" (CONTACT)" if d <= 0 else ""),
              file=sys.stderr)
    if args.out is not None:
        what = f"{v.frames}-frame {args.test} animation" if v.frames > 1 else "design pose"
        print(f"{PROG}: wrote {Path(args.out).resolve()} ({what} of {susp.name}; opens without a server)")
    return EXIT_OK


def _cmd_clearance(args) -> int:
    from .clearance import format_table, parse_range_mm, sweep
    from .errors import InputError
    from .model import load_model

    travels = parse_range_mm(args.travel, what="--travel")
    racks = parse_range_mm(args.steer, what="--steer")
    radii = {}
    for flag, key in (("link_radius", "link_radius"), ("knuckle_radius", "knuckle_radius"),
                      ("tyre_width", "tyre_width"), ("spring_radius", "spring_radius")):
        value = getattr(args, flag)
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"--{flag.replace('_', '-')} must be a positive length in mm, got {value:g}")
        radii[key] = value * 1e-3
    susp = load_model(args.model, mode=args.mode, side=args.side)
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        # every rack travel is swept from the travel nearest design both ways (+1 shared point)
        bar = tqdm(total=len(racks) * (len(travels) + 1), desc="kcsusp clearance", unit="pt", leave=False,
                   delay=1.0)  # shown only for runs longer than a second
    try:
        result = sweep(susp, travels_m=travels, racks_m=racks, progress=bar, **radii)
    finally:
        if bar is not None:
            bar.close()
    print(f"clearance of {susp.name} ({susp.mode} mode): {len(travels)} wheel travels x {len(racks)} rack "
          f"travels; links r={radii['link_radius'] * 1e3:g} mm, knuckle r={radii['knuckle_radius'] * 1e3:g} mm, "
          f"tyre {radii['tyre_width'] * 1e3:g} mm wide, spring r={radii['spring_radius'] * 1e3:g} mm")
    print(format_table(result))
    if args.csv is not None:
        out = Path(args.csv)
        result.table.to_csv(out, index=False)
        print(f"{PROG}: wrote {out}", file=sys.stderr)
    return EXIT_OK


def _cmd_warmup(args) -> int:
    from .warmup import format_status, warm_up

    print(format_status(*warm_up()))
    return EXIT_OK


def _cmd_app(args) -> int:
    from .app import serve

    serve(args.model or (), host=args.host, port=args.port, open_browser=not args.no_browser)
    return EXIT_OK


# ---------------------------------------------------------------------- entry

def main(argv=None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    from .errors import KcsuspError

    parser = _parser()
    try:
        args = parser.parse_args(_join_range_values(sys.argv[1:] if argv is None else list(argv)))
    except SystemExit as exc:  # --help, --version, usage errors
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    try:
        return args.func(args)
    except KcsuspError as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"{PROG}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


#: flags whose value may start with a minus sign ("-80:80:10"), which argparse would take
#: for an option: "--travel -80:80:10" becomes "--travel=-80:80:10" before parsing
_RANGE_FLAGS = ("--travel", "--steer")


def _join_range_values(argv: list) -> list:
    import re

    out = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in _RANGE_FLAGS and i + 1 < len(argv) and re.fullmatch(r"-[\d.][\d.:,eE+-]*", argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


if __name__ == "__main__":
    sys.exit(main())
