"""Build a results table from a sweep's finished runs (the entry point of
:mod:`assemblycomplete.protocols.collect`; see docs/evaluation.md).

    .venv/bin/python experiments/collect.py --experiment table1 [--revision REV]
    .venv/bin/python experiments/collect.py multirun/table1/<stamp> --table table1
"""

from __future__ import annotations

import sys

from assemblycomplete.protocols.collect import main

if __name__ == "__main__":
    sys.exit(main())
