"""The object library: procedurally generated, stable, part-labelled LEGO objects."""

from .objects import CATEGORIES, generate, ground_truth, incomplete_pair, make_incomplete, rotate

__all__ = ["CATEGORIES", "generate", "ground_truth", "incomplete_pair", "make_incomplete", "rotate"]
