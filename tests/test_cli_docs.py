"""docs/cli.md is generated from the argument parser and cannot drift from it: the committed
page equals the generated text, every command and flag of the parser is on it, and every
hand-written example parses with the parser into the command it is listed under."""

import argparse

import pytest

from kcsusp import cli, cli_docs

from conftest import ROOT


def _commands(parser):
    return {name: sub for name, _, sub in cli_docs._subcommands(parser)}


def test_committed_page_is_the_generated_one():
    committed = (ROOT / "docs" / "cli.md").read_text()
    assert committed == cli_docs.generate(), "docs/cli.md is out of date: run python -m kcsusp.cli_docs --write"


def test_every_command_and_flag_is_on_the_page():
    text = cli_docs.generate()
    commands = _commands(cli._parser())
    assert {"solve", "kc", "build", "new", "models"} <= set(commands)
    for name, sub in commands.items():
        assert f"## kcsusp {name}\n" in text
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            for flag in action.option_strings:
                assert f"`{flag}" in text or f", {flag}" in text, f"{name} {flag} missing from docs/cli.md"


def test_a_new_command_is_picked_up():
    """A command added to the parser appears on the generated page with its flags."""
    parser = cli._parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    extra = sub.add_parser("probe", help="a command the page has not seen", description="Probe description.")
    extra.add_argument("--depth", metavar="mm", type=float, default=3.0, help="how deep [mm] (default 3)")
    text = cli_docs.generate(parser)
    assert "## kcsusp probe\n" in text and "`--depth mm` | how deep [mm] (default 3) |" in text
    assert "[`probe`](#kcsusp-probe)" in text


def test_every_command_has_examples():
    missing = set(_commands(cli._parser())) - set(cli_docs.EXAMPLES)
    assert not missing, f"add examples for {sorted(missing)} to kcsusp/cli_docs.py EXAMPLES"
    assert set(cli_docs.EXAMPLES) <= set(_commands(cli._parser())), "examples for a command the parser lacks"


@pytest.mark.parametrize("command,line", [(c, line) for c, exs in cli_docs.EXAMPLES.items() for _, line in exs])
def test_example_parses(command, line):
    argv = cli._join_range_values(cli_docs.example_argv(line))
    args = cli._parser().parse_args(argv)
    assert args.command == command


def test_check_flag_detects_a_stale_page(tmp_path, monkeypatch):
    page = tmp_path / "cli.md"
    page.write_text(cli_docs.generate() + "stale line\n")
    monkeypatch.setattr(cli_docs, "docs_path", lambda: page)
    assert cli_docs.main(["--check"]) == 1
    assert cli_docs.main(["--write"]) == 0
    assert cli_docs.main(["--check"]) == 0
