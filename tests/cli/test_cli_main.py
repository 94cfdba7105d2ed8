"""The console script wires every subcommand."""

from __future__ import annotations

import subprocess
import sys

from assemblycomplete.cli.main import SUBCOMMANDS, build_parser


def test_every_subcommand_is_registered():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert set(sub.choices) == set(SUBCOMMANDS)


def test_console_script_help_runs():
    out = subprocess.run(
        [sys.executable, "-m", "assemblycomplete.cli.main", "--help"], capture_output=True, text=True, check=True
    )
    for name in SUBCOMMANDS:
        assert name in out.stdout


def test_complete_takes_its_choices_from_the_packages():
    from assemblycomplete.agents import AGENTS
    from assemblycomplete.env.config import STABILITY_MODES

    from assemblycomplete.cli.main import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    options = {a.dest: a for a in sub.choices["complete"]._actions}
    assert tuple(options["agent"].choices) == AGENTS and tuple(options["stability"].choices) == STABILITY_MODES
