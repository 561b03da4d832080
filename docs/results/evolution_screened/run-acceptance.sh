#!/usr/bin/env bash
# The acceptance of docs/results/evolution_screened/README.md (pre-registered there): a
# reproduction check of issue 34's plain_s1, two more plain evolutions and five screened ones
# (two at a time, one local worker each, plain_sN beside screened_sM so that their costs are
# measured side by side), then the re-learning of every final population's top 3 and the
# hand-made robots, seeds 101-110. Run again, it resumes what has begun.
# Usage: run-acceptance.sh COORDINATOR
set -euo pipefail
coordinator=$1
here=$(cd "$(dirname "$0")" && pwd)
robust=$here/../evolution_robust
# The ladder the pilot chose (README.md, "Pilot: result").
ladder="--rung 10x20 --promote 1/5"
common="--target 20 --bodies 20 --offspring 10 --body-generations 100 --infancy-evaluations 50 --learner bo --local-workers 1"
declare -A options=(
    [plain]="--inheritance darwinian --max-evaluations 8000"
    [screened]="--inheritance darwinian --max-simulated-seconds 488000 $ladder"
    [reproduce]="--inheritance darwinian --max-evaluations 1000"
)
resume() { [[ -f $1 ]] && echo --resume || true; }
job() {
    local name=$1 kind=${1%_s*} seed=${1##*_s}
    # shellcheck disable=SC2086 # the options are words
    "$coordinator" evolve $common --seed "$seed" ${options[$kind]} \
        --out "$here/$name" $(resume "$here/$name/evolve.toml") >> "$here/$name.log" 2>&1
}
runs=(plain_s4 screened_s1 plain_s5 screened_s2 screened_s3 screened_s4 screened_s5 reproduce_s1)
for name in "${runs[@]}"; do
    while (( $(jobs -rp | wc -l) >= 2 )); do wait -n || true; done
    job "$name" &
done
wait
# issue 34's plain_s1, generation 0, by this build: its bodies and every infancy byte for byte.
{
    diff <(head -n 21 "$robust/plain_s1/bodies.csv") <(head -n 21 "$here/reproduce_s1/bodies.csv") && echo "bodies.csv generation 0: equal"
    for run in "$here"/reproduce_s1/infancy/*/; do
        name=$(basename "$run")
        cmp <(gunzip -c "$robust/plain_s1/infancy/$name/evaluations.csv.gz") "$run/evaluations.csv" && echo "$name evaluations.csv: equal"
    done
} > "$here/reproduce_s1.txt" 2>&1 || true
evolutions=()
for name in plain_s1 plain_s2 plain_s3; do evolutions+=(--evolution "plain=$robust/$name"); done
for name in plain_s4 plain_s5; do evolutions+=(--evolution "plain=$here/$name"); done
for seed in 1 2 3 4 5; do evolutions+=(--evolution "screened=$here/screened_s$seed"); done
"$coordinator" relearn --top 3 --seeds 101-110 --target 20 --infancy-evaluations 50 --local-workers 2 \
    "${evolutions[@]}" --handmade --out "$here/relearn" $(resume "$here/relearn/relearn.toml") >> "$here/relearn.log" 2>&1
