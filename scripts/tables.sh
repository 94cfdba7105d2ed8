#!/usr/bin/env bash
# Regenerate the paper's tables and figures and the ablation, one Hydra multirun each:
#   bash scripts/tables.sh                      # all of them, in the order below
#   bash scripts/tables.sh table1 table3        # some of them
#   bash scripts/tables.sh table3 -- complete.time_limit=1200   # Hydra overrides for every run
# table1            paper Table 1 + Fig. 4     results/tables/table1.{md,csv}, results/figures/fig4_completions.png
# table2            paper Table 2              results/tables/table2.{md,csv}
# missing_features  the paper's Fig. 5         results/figures/missing_features.{md,csv,png}, missing_features_sheet.png
# ablation_masks    beyond the paper           results/tables/ablation_masks.{md,csv}
# table3            paper Table 3              results/tables/table3.{md,csv}
# agents            beyond the paper           results/tables/agents.{md,csv} (needs the committed PPO checkpoint)
# matching          the matching benchmark (not in the default set: 33 min, every query)
# completion_truth  completions judged against the withheld original (not in the default set: 50 min; docs/evaluation.md)
# inventory         the agents under tight inventories (not in the default set: 29 min; docs/agents.md)
# Each multirun's jobs print their own lines; this script prints one line per table with its
# elapsed time. See docs/reproduce.md for what each takes on a 2-core machine.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export MPLBACKEND=Agg
PY=.venv/bin/python
if [ ! -x "$PY" ]; then
    echo "[tables] no .venv here: run 'bash scripts/bootstrap.sh' first" >&2
    exit 2
fi

declare -A ENTRY=(
    [table1]=experiments/complete.py [table3]=experiments/complete.py
    [missing_features]=experiments/complete.py [ablation_masks]=experiments/complete.py
    [table2]=experiments/align.py [matching]=experiments/match_accuracy.py [agents]=experiments/complete.py
    [completion_truth]=experiments/completion_truth.py [inventory]=experiments/inventory.py
)
DEFAULT=(table1 table2 missing_features ablation_masks table3 agents)

names=()
overrides=()
while [ $# -gt 0 ]; do
    case "$1" in
        --) shift; overrides=("$@"); break ;;
        -h|--help) sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *)
            if [ -z "${ENTRY[$1]+x}" ]; then
                echo "[tables] unknown table '$1' (known: ${!ENTRY[*]})" >&2
                exit 2
            fi
            names+=("$1"); shift ;;
    esac
done
[ ${#names[@]} -gt 0 ] || names=("${DEFAULT[@]}")

start_all=$SECONDS
n=${#names[@]}
i=0
for name in "${names[@]}"; do
    i=$((i + 1))
    echo "[tables] ($i/$n) $name: $PY ${ENTRY[$name]} experiment=$name ${overrides[*]:-} (started $(date +%H:%M:%S))"
    start=$SECONDS
    "$PY" "${ENTRY[$name]}" "experiment=$name" "${overrides[@]}"
    echo "[tables] ($i/$n) $name: done in $((SECONDS - start)) s"
done
echo "[tables] all done in $((SECONDS - start_all)) s"
