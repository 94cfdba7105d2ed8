"""Every trial of a Table 2 multirun, in one CSV committed beside the table (the entry point of
:mod:`assemblycomplete.protocols.table2_trials`; see docs/reproduce.md).

    .venv/bin/python experiments/table2_trials.py multirun/table2/<stamp> [--out results/tables/table2_trials.csv]
"""

from __future__ import annotations

import sys

from assemblycomplete.protocols.table2_trials import main

if __name__ == "__main__":
    sys.exit(main())
