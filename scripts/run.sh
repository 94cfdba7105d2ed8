#!/usr/bin/env bash
# The main job on its built-in defaults (README): complete the bundled incomplete chair
# (examples/chair_no_backrest.ldr): match it against the object library, build the missing
# part brick by brick under the action masks (greedy agent, lazy stability rule), analyse the
# result's stability and write the outputs to outputs/complete/chair_no_backrest/.
# Extra arguments go to `assemblycomplete complete`, e.g. `bash scripts/run.sh --json`.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/bootstrap.sh
export MPLBACKEND=Agg
exec .venv/bin/assemblycomplete complete examples/chair_no_backrest.ldr "$@"
