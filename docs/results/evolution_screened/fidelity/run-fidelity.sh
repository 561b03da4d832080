#!/usr/bin/env bash
# Issue 43, the fidelity of a cheap rung, measured before any rung is used: the 50 bodies of
# issue 34's re-learning (its 21 evolved top bodies, the nine hand-made robots, its 20 random
# bodies: the same --evolution/--handmade/--random arguments, so the same bodies and names)
# learn each candidate rung with two fresh seeds (201-202). Their full infancies are issue 34's
# committed relearn runs (50 evaluations of 60 s, seeds 101-105): bench/fidelity.py compares.
# Usage: bash run-fidelity.sh COORDINATOR
set -euo pipefail
coordinator=$1
here=$(cd "$(dirname "$0")" && pwd)
robust=$here/../../evolution_robust
evolutions=()
for name in plain_s1 robust_s1 plain_s2 robust_s2 plain_s3 robust_s3 other_s1; do
    evolutions+=(--evolution "${name%_s*}=$robust/$name")
done
resume() { [[ -f $1 ]] && echo --resume || true; }
for rung in 10x20 20x20 10x60; do
    "$coordinator" relearn --top 3 --seeds 201-202 --target 20 --infancy-evaluations "${rung%x*}" --duration "${rung#*x}" \
        --local-workers 2 "${evolutions[@]}" --handmade --random 20 --out "$here/r$rung" $(resume "$here/r$rung/relearn.toml") \
        >> "$here/r$rung.log" 2>&1
done
