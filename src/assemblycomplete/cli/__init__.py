"""The ``assemblycomplete`` command line: the one place besides ``experiments/`` that composes packages."""
