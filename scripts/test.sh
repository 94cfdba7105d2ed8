#!/usr/bin/env bash
# The test command (README; .ci/run calls exactly this): lint, import contracts, tests.
#   bash scripts/test.sh           default run: everything not marked slow (< 10 min)
#   bash scripts/test.sh --slow    only the long checks marked @pytest.mark.slow
# Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/bootstrap.sh
export MPLBACKEND=Agg
marker="not slow"
if [ "${1:-}" = "--slow" ]; then marker="slow"; shift; fi
echo "== ruff check"
.venv/bin/ruff check .
echo "== import-linter (the import directions of docs/architecture.md)"
.venv/bin/lint-imports
echo "== pytest -m '$marker'"
.venv/bin/python -m pytest -m "$marker" -n 2 "$@"
