#!/usr/bin/env bash
# The acceptance experiment of docs/results/evolution_robust/README.md: seven evolutions, two
# at a time, one local worker each (the same result with any number), then their top 3 bodies,
# the nine hand-made robots and 20 random bodies learned again with seeds 101-105. Run again,
# it resumes what has begun (on a fresh clone, first `gunzip -kf` the committed
# infancy/*/evaluations.csv.gz and dispatch.csv.gz: a commit keeps them compressed).
# Usage: run-acceptance.sh COORDINATOR
set -euo pipefail
coordinator=$1
here=$(cd "$(dirname "$0")" && pwd)
# The pilot's verdict (README.md, "Pilot: result, and the acceptance it fixes"): Darwinian
# inheritance, whose best configuration was plain (mu + lambda); so plain and the robust
# configuration in that mode, 3 seeds each, and the robust configuration of the other mode.
robust="--remeasure-cap 3 --remeasure-best 3 --distinct --selection age_fitness"
declare -A options=(
    [plain]="--inheritance darwinian"
    [robust]="--inheritance darwinian $robust"
    [other]="--inheritance lamarckian --scratch-infancy --selection-reads all $robust"
)
runs=(plain_s1 robust_s1 plain_s2 robust_s2 plain_s3 robust_s3 other_s1)
resume() { [[ -f $1 ]] && echo --resume || true; }
job() {
    local name=$1 kind=${1%_s*} seed=${1##*_s}
    # shellcheck disable=SC2086 # the options are words
    "$coordinator" evolve --target 20 --bodies 20 --offspring 10 --body-generations 100 --max-evaluations 8000 \
        --infancy-evaluations 50 --learner bo --seed "$seed" --local-workers 1 ${options[$kind]} \
        --out "$here/$name" $(resume "$here/$name/evolve.toml") >> "$here/$name.log" 2>&1
}
for name in "${runs[@]}"; do
    while (( $(jobs -rp | wc -l) >= 2 )); do wait -n || true; done
    job "$name" &
done
wait
evolutions=()
for name in "${runs[@]}"; do evolutions+=(--evolution "${name%_s*}=$here/$name"); done
"$coordinator" relearn --top 3 --seeds 101-105 --target 20 --infancy-evaluations 50 --local-workers 2 \
    "${evolutions[@]}" --handmade --random 20 --out "$here/relearn" $(resume "$here/relearn/relearn.toml") >> "$here/relearn.log" 2>&1
