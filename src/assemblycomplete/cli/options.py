"""Checks of the command line that hold for every subcommand, applied once by
:func:`assemblycomplete.cli.main.build_parser`.

An empty value (``--reference ''``, ``--out ''``, ``--store ''``, an empty ``IN``) never means
"the default": each option or argument that takes a value refuses ``''`` through argparse, so
the command stops with its usage line before any work (a ``type=Path`` option would otherwise
turn ``''`` into ``.``, the current folder).
"""

from __future__ import annotations

import argparse


def _non_empty(convert):
    def parse(text: str):
        if text == "":
            raise argparse.ArgumentTypeError("must not be empty")
        return text if convert is None else convert(text)

    parse.__name__ = getattr(convert, "__name__", "value")
    return parse


def refuse_empty_values(parser: argparse.ArgumentParser) -> None:
    """Make every option and argument of ``parser`` and its subcommands that takes a value
    refuse the empty string (see the module docstring)."""
    seen: set[int] = set()
    todo = [parser]
    while todo:
        p = todo.pop()
        if id(p) in seen:
            continue
        seen.add(id(p))
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                todo.extend(action.choices.values())
                continue
            if action.nargs == 0 or isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
                continue
            if action.dest == "overrides":  # Hydra overrides are Hydra's to check
                continue
            if getattr(action.type, "_refuses_empty", False):
                continue
            action.type = _non_empty(action.type)
            action.type._refuses_empty = True
