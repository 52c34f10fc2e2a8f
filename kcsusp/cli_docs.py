"""The command-line reference ``docs/cli.md``, generated from the ``kcsusp`` argument parser.

Every command, argument and flag comes from :func:`kcsusp.cli._parser` itself (whatever
commands it holds), so the page cannot drift from the parser; the worked examples per
command are written here, in :data:`EXAMPLES`, and each must parse with that parser.

    python -m kcsusp.cli_docs            # print the page
    python -m kcsusp.cli_docs --write    # write docs/cli.md (in a checkout)
    python -m kcsusp.cli_docs --check    # exit 1 when docs/cli.md differs from the parser
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

#: hand-written examples per command: (what it does, the command line). Paths are relative
#: to a checkout of the repository; ``kcsusp models --path NAME`` gives a shipped model's file
#: in an installed package.
EXAMPLES: dict[str, list[tuple[str, str]]] = {
    "solve": [
        ("the design load of the five-link corner (4 kN up at the contact point), compliant mode, "
         "as a readable table", "kcsusp solve models/five_link.toml --fz 4000"),
        ("4 kN vertical plus 3 kN lateral (+y, to the left) as one JSON object in mm, N, N*m, deg",
         "kcsusp solve models/five_link.toml --fz 4000 --fy 3000 --json"),
        ("the rig holds the wheel centre 40 mm in bump, rigid joints, rack 10 mm to +y",
         "kcsusp solve models/five_link.toml --wheel-travel 40 --rack 10 --mode kinematic --json"),
        ("2 kN of braking at the contact point (-x) on the right-hand corner built from a left-side file",
         "kcsusp solve models/double_wishbone.toml --fz 4000 --fx -2000 --side right"),
        ("a load the spring cannot carry: exit 2, status fold, the last equilibrium reached is printed",
         "kcsusp solve models/five_link.toml --fz 12000"),
    ],
    "sensitivity": [
        ("every output with respect to every parameter at 5 kN up: CSV and Parquet tables, heat map, "
         "ranked bar charts in sens/", "kcsusp sensitivity models/five_link.toml --fz 5000 --out sens"),
        ("toe against the bushing rates, with the compliance metrics, as JSON",
         "kcsusp sensitivity models/five_link.toml --fz 4000 --params bushings --outputs toe_deg --metrics --json"),
        ("the bounce test's metrics (bump steer, camber gain, wheel rate, ...) against the spring rate "
         "and the hardpoints", "kcsusp sensitivity models/five_link.toml --test bounce --params spring,hardpoints "
         "--no-plots --out sens_bounce"),
    ],
    "optimize": [
        ("tune the bushing rates of the five-link corner to its toe, camber and wheel-centre targets",
         "kcsusp optimize models/five_link.toml models/five_link_targets.toml --out optimised"),
        ("the same as weighted least squares, without the convergence plot, as JSON",
         "kcsusp optimize models/five_link.toml models/five_link_targets.toml --method lsq "
         "--no-plots --json --out optimised_lsq"),
    ],
    "build": [
        ("regenerate the shipped URDF of the five-link corner from its hardpoint file",
         "kcsusp build models/five_link.toml -o models/urdf/five_link.urdf"),
        ("the right-hand corner's URDF on standard output",
         "kcsusp build models/macpherson.toml --side right"),
    ],
    "kc": [
        ("the full K&C report of the shipped five-link corner into kc_report/",
         "kcsusp kc --out kc_report"),
        ("two models overlaid, with a delta column against the first; replace an earlier report",
         "kcsusp kc models/five_link.toml models/four_link.toml --out kc_compare --force"),
        ("only the bounce and lateral tests, tables and metrics without plots",
         "kcsusp kc models/double_wishbone.toml --tests bounce,lateral --no-plots --quiet --out kc_dw"),
    ],
    "models": [
        ("list the shipped sample models (name, template, model name, file)", "kcsusp models"),
        ("the file of one shipped model, to pass to another command", "kcsusp models --path macpherson"),
    ],
    "warmup": [
        ("after installing: compile the solver's kernels once (tens of seconds), so that the first "
         "'kcsusp kc' starts at once", "kcsusp warmup"),
    ],
    "hardpoints": [
        ("the hardpoints of a model file as a CSV table in mm", "kcsusp hardpoints models/five_link.toml --to csv"),
        ("the same as an Adams/Car-style .sub hardpoint block in metres",
         "kcsusp hardpoints models/five_link.toml --to sub --length-unit m -o five_link.sub"),
        ("an Adams/Car subsystem's hardpoints as a [hardpoints] block for a model file",
         "kcsusp hardpoints five_link.sub --to toml"),
    ],
    "bushing": [
        ("an Adams bushing property file as a [bushings.lower_rear_inner] block (rates and curves)",
         "kcsusp bushing lower_rear_inner.bus --name lower_rear_inner"),
        ("only its rates at zero deflection, into a file", "kcsusp bushing mount.bus --name uca_front --linear -o uca_front.toml"),
        ("a model's bushing written as a .bus property file",
         "kcsusp bushing models/five_link_stops.toml --name lower_rear_inner -o lower_rear_inner.bus"),
    ],
    "new": [
        ("an annotated double-wishbone starter file", "kcsusp new double_wishbone --out my_corner.toml"),
        ("a generic-layout starter file on standard output", "kcsusp new generic"),
        ("overwrite an earlier starter file", "kcsusp new macpherson --out my_corner.toml --force"),
    ],
    "view": [
        ("open the corner in a live Meshcat viewer with a bounce animation and hardpoint labels (serves until Ctrl-C)",
         "kcsusp view models/five_link.toml --test bounce --labels"),
        ("a roll animation of the axle as a standalone HTML file",
         "kcsusp view models/five_link.toml --test roll --out roll.html --no-browser"),
        ("a steer sweep with the closest pair of bodies coloured",
         "kcsusp view models/five_link.toml --test steer --out steer.html --no-browser --closest"),
    ],
    "study": [
        ("the shipped tolerance study of the five-link (1000 Monte Carlo variants) on a 2-worker LocalCluster",
         "kcsusp study models/studies/five_link_study.toml --out study_five_link"),
        ("continue a stopped study: only the variants it lacks are computed",
         "kcsusp study models/studies/five_link_study.toml --out study_five_link --resume"),
        ("the same study on a running Dask scheduler",
         "kcsusp study models/studies/five_link_study.toml --out study_remote --scheduler tcp://10.0.0.5:8786"),
        ("the small-signal prediction from the exact sensitivities, checked against full solves, in this process",
         "kcsusp study models/studies/five_link_study.toml --out study_small --small-signal --workers 0"),
    ],
    "app": [
        ("the workbench on the shipped five-link, opened in the browser at http://127.0.0.1:8765", "kcsusp app"),
        ("two models side by side on another port, without opening a browser",
         "kcsusp app models/five_link.toml models/four_link.toml --port 8800 --no-browser"),
    ],
    "clearance": [
        ("minimum distance between bodies over bounce x rack travel, as a table and a CSV file",
         "kcsusp clearance models/five_link.toml --travel -80:80:10 --steer -40:40:10 --csv clearance.csv"),
        ("a corner without a rack, fatter links, compliant mode",
         "kcsusp clearance models/generic_semi_trailing.toml --steer 0 --link-radius 20 --mode compliant --quiet"),
    ],
}

INTRO = """\
# Command line reference

`kcsusp COMMAND [options]`. Generated by `python -m kcsusp.cli_docs --write` from the
command's own argument parser; the examples are kept beside it in `kcsusp/cli_docs.py` and
each is checked to parse. `kcsusp COMMAND --help` prints the same flags.

Global ISO 8855 frame (x forward, y left, z up). Flags are in engineering units with the
unit in their help (mm, N, N*m, deg); loads are total loads in global axes at the contact
point (`--fz` > 0 pushes the wheel up), traction at the wheel centre
(`docs/conventions.md`). Example paths are relative to a checkout; in an installed package
`kcsusp models --path NAME` gives a shipped model's file.

Exit codes: **0** success (for the solving commands: a converged equilibrium); **2** a
solve that did not converge (its result is still printed, with `converged = false` and the
status and reason, `docs/statuses.md`), or for `optimize` a target not met; **1** bad input:
one line on stderr naming the culprit (`kcsusp: error: ...`), never a traceback. A usage
error (an unknown flag, a missing argument) is bad input too: exit 1.
"""


def _subcommands(parser: argparse.ArgumentParser):
    """(name, one-line help, sub-parser) of every command, in the parser's order."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help for a in action._choices_actions}
            return [(name, helps.get(name) or "", sub) for name, sub in action.choices.items()]
    return []


def _expand(action: argparse.Action, prog: str) -> str:
    """The help text as ``--help`` prints it (argparse's %-expansion of ``%(default)s``...)."""
    text = action.help or ""
    if "%" not in text:
        return text
    params = dict(vars(action), prog=prog)
    if params.get("choices") is not None:
        params["choices"] = ", ".join(map(str, params["choices"]))
    return text % params


def _metavar(action: argparse.Action) -> str:
    if action.metavar is not None:
        return str(action.metavar)
    if action.choices is not None:
        return "{" + ",".join(map(str, action.choices)) + "}"
    return action.dest.upper() if action.option_strings else action.dest


def _takes_value(action: argparse.Action) -> bool:
    return action.nargs != 0


def _spelling(action: argparse.Action) -> str:
    """``--out DIR`` / ``-o, --output OUT.urdf`` / ``MODEL``."""
    if not action.option_strings:
        return _metavar(action)
    mv = f" {_metavar(action)}" if _takes_value(action) else ""
    return ", ".join(f"{o}{mv}" for o in action.option_strings)


def _usage_part(action: argparse.Action) -> str:
    if not action.option_strings:
        mv = _metavar(action)
        if action.nargs == "*":
            return f"[{mv} ...]"
        if action.nargs == "+":
            return f"{mv} [{mv} ...]"
        if action.nargs == "?":
            return f"[{mv}]"
        return mv
    flag = action.option_strings[-1]
    text = f"{flag} {_metavar(action)}" if _takes_value(action) else flag
    return text if action.required else f"[{text}]"


def _visible(parser: argparse.ArgumentParser):
    return [a for a in parser._actions
            if not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction)) and a.help != argparse.SUPPRESS]


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _arguments(parser: argparse.ArgumentParser, prog: str) -> list:
    lines = ["| argument | meaning |", "|---|---|"]
    for a in _visible(parser):
        help_text = _expand(a, prog)
        if a.option_strings and a.choices is not None and a.metavar is not None:
            help_text += f" (one of: {', '.join(map(str, a.choices))})"
        if not a.option_strings and a.nargs == "*":
            help_text += " (zero or more)"
        elif not a.option_strings and a.nargs == "+":
            help_text += " (one or more)"
        lines.append(f"| `{_spelling(a)}` | {_cell(help_text)} |")
    return lines


def generate(parser: argparse.ArgumentParser | None = None) -> str:
    """The text of ``docs/cli.md`` for ``parser`` (default: the ``kcsusp`` parser)."""
    if parser is None:
        from .cli import _parser

        parser = _parser()
    commands = _subcommands(parser)
    out = [INTRO]
    out.append("## Commands\n")
    out += [f"- [`{name}`](#kcsusp-{name}): {_cell(help_text)}" for name, help_text, _ in commands]
    globals_ = _visible(parser)
    if globals_:
        out += ["", "Options before the command:", ""] + _arguments(parser, parser.prog)
    for name, help_text, sub in commands:
        usage = " ".join([parser.prog, name] + [_usage_part(a) for a in _visible(sub) if a.option_strings]
                         + [_usage_part(a) for a in _visible(sub) if not a.option_strings])
        out += ["", f"## kcsusp {name}", ""]
        out.append(_cell(sub.description or help_text))
        out += ["", "```text", usage, "```", ""]
        out += _arguments(sub, f"{parser.prog} {name}")
        examples = EXAMPLES.get(name, [])
        if examples:
            out += ["", "Examples:", "", "```bash"]
            for what, line in examples:
                out += [f"# {what}", line]
            out.append("```")
    return "\n".join(out) + "\n"


def example_argv(line: str) -> list:
    """The argument list of an example line ``kcsusp ...`` (without ``kcsusp``)."""
    words = shlex.split(line)
    if not words or words[0] != "kcsusp":
        raise ValueError(f"an example must start with 'kcsusp': {line!r}")
    return words[1:]


def docs_path() -> Path:
    return Path(__file__).resolve().parents[1] / "docs" / "cli.md"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m kcsusp.cli_docs", description=__doc__.splitlines()[0])
    g = p.add_mutually_exclusive_group()
    g.add_argument("--write", action="store_true", help="write docs/cli.md of this checkout")
    g.add_argument("--check", action="store_true", help="exit 1 when docs/cli.md differs from the parser")
    args = p.parse_args(argv)
    text = generate()
    path = docs_path()
    if args.write:
        path.write_text(text)
        print(f"wrote {path}", file=sys.stderr)
    elif args.check:
        if not path.is_file() or path.read_text() != text:
            print(f"{path} is out of date: run python -m kcsusp.cli_docs --write", file=sys.stderr)
            return 1
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
