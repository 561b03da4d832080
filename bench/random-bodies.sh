#!/usr/bin/env bash
# The share of invalid evaluations on random bodies: N random bodies (`coordinator
# random-body`, seeds 1..N), each simulated once under a random controller (`worker simulate`,
# the same seed) towards +20°, with the default sim profile. Prints each invalid one's reason
# and the share.
#
#   bench/random-bodies.sh [N] [DURATION]     e.g. bench/random-bodies.sh 200 60
set -euo pipefail
n=${1:-200}
duration=${2:-60}
bin=${BIN:-target/release}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
invalid=0
for seed in $(seq 1 "$n"); do
    "$bin/coordinator" random-body --seed "$seed" --out "$work/body.json" >/dev/null
    "$bin/worker" simulate "$work/body.json" --target 20 --seed "$seed" --duration "$duration" --out "$work/sim" >/dev/null
    if grep -q '"valid": false' "$work/sim/result.json"; then
        invalid=$((invalid + 1))
        echo "seed $seed: invalid: $(grep '"reason"' "$work/sim/result.json")"
    fi
done
echo "$invalid of $n random bodies' evaluations invalid ($(awk -v a="$invalid" -v b="$n" 'BEGIN { printf "%.1f", 100 * a / b }')%), ${duration} s each"
