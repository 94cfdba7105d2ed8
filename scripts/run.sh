#!/usr/bin/env bash
# The main job on its built-in defaults (README). Until the completion pipeline exists
# (next milestone) it runs the finished stages on the bundled examples:
# convert, compare, stability analysis, library matching. Outputs go to outputs/demo/.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/bootstrap.sh
export MPLBACKEND=Agg
exec .venv/bin/assemblycomplete demo "$@"
