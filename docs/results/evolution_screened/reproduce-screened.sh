#!/usr/bin/env bash
# That a later build still reproduces the acceptance's screened evolutions: screened_s1's own
# command (run-acceptance.sh), stopped after its generation 0 by the simulated time it spent
# there (82,000 s: 100 rungs of 10x20 s, 20 full infancies), on two local workers where the
# acceptance had one. Compared in reproduce_screened_s1.txt: generation 0's rows of bodies.csv
# and every infancy's evaluations.csv (the rungs' and the full ones'), byte for byte.
# Usage: reproduce-screened.sh COORDINATOR
set -euo pipefail
coordinator=$1
here=$(cd "$(dirname "$0")" && pwd)
out=$here/reproduce_screened_s1
resume=$([[ -f $out/evolve.toml ]] && echo --resume || true)
# shellcheck disable=SC2086 # $resume is one word or none
"$coordinator" evolve --target 20 --bodies 20 --offspring 10 --body-generations 100 \
    --infancy-evaluations 50 --learner bo --local-workers 2 --seed 1 --inheritance darwinian \
    --max-simulated-seconds 82000 --rung 10x20 --promote 1/5 --out "$out" $resume \
    >> "$out.log" 2>&1
{
    diff <(head -n 101 "$here/screened_s1/bodies.csv") <(head -n 101 "$out/bodies.csv") && echo "bodies.csv generation 0: equal"
    for run in "$out"/infancy/*/; do
        name=$(basename "$run")
        cmp <(gunzip -c "$here/screened_s1/infancy/$name/evaluations.csv.gz") "$run/evaluations.csv" && echo "$name evaluations.csv: equal"
    done
    echo "$(find "$out/infancy" -mindepth 1 -maxdepth 1 -type d | wc -l) infancies compared"
} > "$here/reproduce_screened_s1.txt" 2>&1 || true
