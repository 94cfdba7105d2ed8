"""``assemblycomplete bench``: every harness the registry names resolves to a callable that
takes the flags the command passes (nothing is run)."""

from __future__ import annotations

import importlib
import inspect

import pytest

from assemblycomplete.cli.bench import BENCHMARKS


@pytest.mark.parametrize("name", sorted(BENCHMARKS))
def test_every_named_harness_resolves_to_a_callable(name):
    target, help_text = BENCHMARKS[name]
    module_name, _, func_name = target.partition(":")
    assert module_name.startswith("assemblycomplete.benchmarks.") and func_name and help_text
    func = getattr(importlib.import_module(module_name), func_name)
    assert callable(func)
    params = inspect.signature(func).parameters
    assert "seed" in params and "repeats" in params
