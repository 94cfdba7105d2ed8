"""The main job, composed from the packages: match, complete, analyse, write.

Both ``assemblycomplete complete`` and ``experiments/complete.py`` call :func:`run_completion`
and :func:`write_outputs`."""

from .complete import CompletionResult, run_completion
from .complete_config import CompletionError
from .outputs import FILES, default_out_dir, write_outputs
from .target import Reference

__all__ = [
    "FILES",
    "CompletionError",
    "CompletionResult",
    "Reference",
    "default_out_dir",
    "run_completion",
    "write_outputs",
]
