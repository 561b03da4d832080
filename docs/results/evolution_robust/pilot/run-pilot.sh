#!/usr/bin/env bash
# The pilot of docs/results/evolution_robust/README.md: five evolutions, two at a time, one
# local worker each (the same result with any number), then their top 3 bodies learned again
# with seeds 201-202. Run again, it resumes what has begun.
# Usage: run-pilot.sh COORDINATOR
set -euo pipefail
coordinator=$1
here=$(cd "$(dirname "$0")" && pwd)
robust="--remeasure-cap 3 --remeasure-best 3 --distinct"
declare -A options=(
    [d_plain]="--inheritance darwinian"
    [l_plain]="--inheritance lamarckian"
    [d_remeasure]="--inheritance darwinian $robust"
    [d_robust]="--inheritance darwinian $robust --selection age_fitness"
    [l_robust]="--inheritance lamarckian --scratch-infancy --selection-reads all $robust --selection age_fitness"
)
names=(d_plain l_plain d_remeasure d_robust l_robust)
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
evolutions=()
for name in "${names[@]}"; do evolutions+=(--evolution "$here/$name"); done
"$coordinator" relearn --top 3 --seeds 201-202 --target 20 --infancy-evaluations 50 --local-workers 2 \
    "${evolutions[@]}" --out "$here/relearn" $(resume "$here/relearn/relearn.toml") >> "$here/relearn.log" 2>&1
