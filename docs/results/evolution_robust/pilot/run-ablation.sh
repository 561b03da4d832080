#!/usr/bin/env bash
# The single-method screen of docs/results/evolution_robust/README.md ("One method at a time"):
# d_plain with one remedy each, the pilot's scale and seed, then their top 3 bodies and
# d_plain's learned again with the pilot's seeds 201-202. Run again, it resumes what has begun.
# Usage: run-ablation.sh COORDINATOR
set -euo pipefail
coordinator=$1
here=$(cd "$(dirname "$0")" && pwd)
declare -A options=(
    [d_infancies2]="--inheritance darwinian --infancies 2"
    [d_distinct]="--inheritance darwinian --distinct"
    [d_age]="--inheritance darwinian --selection age_fitness"
)
names=(d_infancies2 d_distinct d_age)
resume() { [[ -f $1 ]] && echo --resume || true; }
job() {
    # shellcheck disable=SC2086 # the options are words
    "$coordinator" evolve --target 20 --bodies 10 --offspring 5 --body-generations 100 --max-evaluations 2000 \
        --infancy-evaluations 50 --learner bo --seed 1 --local-workers 1 ${options[$1]} \
        --out "$here/$1" $(resume "$here/$1/evolve.toml") >> "$here/$1.log" 2>&1
}
for name in "${names[@]}"; do
    while (( $(jobs -rp | wc -l) >= 2 )); do wait -n; done
    job "$name" &
done
wait
evolutions=(--evolution "$here/d_plain")
for name in "${names[@]}"; do evolutions+=(--evolution "$here/$name"); done
"$coordinator" relearn --top 3 --seeds 201-202 --target 20 --infancy-evaluations 50 --local-workers 2 \
    "${evolutions[@]}" --out "$here/relearn_ablation" $(resume "$here/relearn_ablation/relearn.toml") >> "$here/relearn_ablation.log" 2>&1
