"""Entry point of the ``assemblycomplete`` console script.

Each subcommand lives in its own module ``assemblycomplete.cli.<name>`` (a ``-`` in the name is ``_`` in the module) exposing
``register(subparsers)``, which adds its parser and sets ``func(args) -> int``.

:func:`main` is the one place that turns failures into ``error: ...`` and an exit code
(``docs/architecture.md``, "Errors and interrupts"): the project's errors and any
``OSError`` exit 2, bad arguments exit 2 through argparse. A new subcommand only raises; it
never prints its own ``error:`` line. :func:`console` (the ``assemblycomplete`` script and
``python -m assemblycomplete.cli.main``) adds the signal handling: ``SIGTERM``/``SIGINT``/``SIGHUP``
stop the worker processes and exit 143/130/129. This module imports only the standard library,
:mod:`.signals` and :mod:`.options` (argparse only) at its top, so that the signals are blocked
before NumPy (and its BLAS threads) is loaded; everything else is imported by :func:`main`. A
reader of stdout that goes away (``| head -1``) ends the command quietly with exit 141
(:data:`CLOSED_STDOUT`).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from .options import refuse_empty_values
from .signals import install_signal_watcher, wait_if_stopping

SUBCOMMANDS = ("complete", "train", "convert", "similarity", "stability", "library", "match", "bench", "replay", "demo",
               "instructions", "runs", "train-recognizer")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="assemblycomplete",
        description="Infer, complete and analyse LEGO assemblies (AssemblyComplete).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in SUBCOMMANDS:
        importlib.import_module(f"assemblycomplete.cli.{name.replace('-', '_')}").register(sub)
    refuse_empty_values(parser)  # an empty value never means "the default" (cli/options.py)
    return parser


CLOSED_STDOUT = 141
"""The exit code when the reader of stdout went away (``| head -1``): 128 + SIGPIPE, what a
shell reports for a program killed by the broken pipe; no error line is printed."""


def _error(message: str) -> int:
    wait_if_stopping()  # a child killed by the signal watcher: its failure is not the story
    print(f"error: {message}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    """Run one command; its exit code (0 done, 1 a benchmark whose paths disagree, 2 bad input)."""
    from assemblycomplete.core.errors import AssemblyError, os_reason
    from assemblycomplete.core.limits import current_limits

    from .common import CliError

    try:
        bad = next((a for a in (argv or []) if "\x00" in a), None)
        if bad is not None:  # only possible in-process: a shell cannot pass a NUL byte
            raise CliError(f"{bad!r}: an argument must not contain a NUL byte")
        parser = build_parser()
        argv = sys.argv[1:] if argv is None else list(argv)
        extra = None
        if "--" in argv:  # everything after `--` is Hydra overrides (argparse would reject them after options)
            i = argv.index("--")
            argv, extra = argv[:i], argv[i + 1 :]
        try:
            args = parser.parse_args(argv)
            if extra is not None:
                if not hasattr(args, "overrides"):
                    parser.error(f"{args.command} takes no arguments after --")
                args.overrides = list(args.overrides or []) + extra
        except SystemExit as exc:  # argparse: usage error (2) or --help (0), already printed
            return exc.code if isinstance(exc.code, int) else 2
        current_limits()  # a bad ASSEMBLYCOMPLETE_MAX_* is reported before any work
        return int(args.func(args) or 0)
    except (AssemblyError, CliError) as exc:
        return _error(str(exc))
    except BrokenPipeError as exc:  # stdout closed by the reader (`| head -1`): end quietly
        if exc.filename is not None:
            return _error(f"{exc.filename}: {os_reason(exc)}")
        return CLOSED_STDOUT
    except OSError as exc:  # a file the command opened itself (the readers raise FileAccessError)
        where = exc.filename if exc.filename is not None else "i/o"
        return _error(f"{where}: {os_reason(exc)}")


def console() -> None:
    """The console script: signals first (``SIGTERM``/``SIGINT``/``SIGHUP`` stop the command
    and its workers, exit 143/130/129, nothing written), then :func:`main`."""
    install_signal_watcher()
    rc = main()
    wait_if_stopping()
    try:  # what is still buffered: a reader that went away is not an error (CLOSED_STDOUT)
        sys.stdout.flush()
    except BrokenPipeError:
        rc = CLOSED_STDOUT
    if rc == CLOSED_STDOUT:  # the interpreter's own flush at exit must not complain either
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError):
            pass
    sys.exit(rc)


if __name__ == "__main__":
    console()
