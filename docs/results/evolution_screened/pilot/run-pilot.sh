#!/usr/bin/env bash
# The pilot of docs/results/evolution_screened/README.md: three screened evolutions, two at a
# time, one local worker each (the same result with any number), then their top 3 bodies and
# issue 34's pilot d_plain's learned again with seeds 201-202. Run again, it resumes.
# Usage: run-pilot.sh COORDINATOR
set -euo pipefail
coordinator=$1
here=$(cd "$(dirname "$0")" && pwd)
declare -A options=(
    [s10x20_p3]="--rung 10x20 --promote 1/3"
    [s10x20_p5]="--rung 10x20 --promote 1/5"
    [s20x20_p3]="--rung 20x20 --promote 1/3"
)
names=(s10x20_p3 s10x20_p5 s20x20_p3)
resume() { [[ -f $1 ]] && echo --resume || true; }
job() {
    # shellcheck disable=SC2086 # the options are words
    "$coordinator" evolve --target 20 --bodies 10 --offspring 5 --body-generations 100 \
        --max-simulated-seconds 122000 \
        --infancy-evaluations 50 --learner bo --seed 1 --local-workers 1 ${options[$1]} \
        --out "$here/$1" $(resume "$here/$1/evolve.toml") >> "$here/$1.log" 2>&1
}
for name in "${names[@]}"; do
    while (( $(jobs -rp | wc -l) >= 2 )); do wait -n; done
    job "$name" &
done
wait
evolutions=(--evolution "plain=$here/../../evolution_robust/pilot/d_plain")
for name in "${names[@]}"; do evolutions+=(--evolution "$here/$name"); done
"$coordinator" relearn --top 3 --seeds 201-202 --target 20 --infancy-evaluations 50 --local-workers 2 \
    "${evolutions[@]}" --out "$here/relearn" $(resume "$here/relearn/relearn.toml") >> "$here/relearn.log" 2>&1
