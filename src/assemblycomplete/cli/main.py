"""Entry point of the ``assemblycomplete`` console script.

Each subcommand lives in its own module ``assemblycomplete.cli.<name>`` exposing
``register(subparsers)``, which adds its parser and sets ``func(args) -> int``.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from assemblycomplete.geometry.errors import AssemblyError

from .common import CliError

SUBCOMMANDS = ("complete", "train", "convert", "similarity", "stability", "library", "match", "bench", "replay", "demo")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="assemblycomplete",
        description="Infer, complete and analyse LEGO assemblies (AssemblyComplete).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in SUBCOMMANDS:
        importlib.import_module(f"assemblycomplete.cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    extra = None
    if "--" in argv:  # everything after `--` is Hydra overrides (argparse would reject them after options)
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1 :]
    args = parser.parse_args(argv)
    if extra is not None:
        if not hasattr(args, "overrides"):
            parser.error(f"{args.command} takes no arguments after --")
        args.overrides = list(args.overrides or []) + extra
    try:
        return int(args.func(args) or 0)
    except (AssemblyError, CliError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"error: {exc.filename}: no such file", file=sys.stderr)
        return 2
    except IsADirectoryError as exc:
        print(f"error: {exc.filename}: is a directory", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
