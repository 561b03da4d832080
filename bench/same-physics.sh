#!/usr/bin/env bash
# Do two worker builds simulate bit for bit alike? For each robot and seed, both binaries run
# `worker simulate` on the same random controller, and their trajectory.csv and result.json
# are compared byte for byte (result.json without its wall time). For a change to the physics
# code that must not change results.
#
#   bench/same-physics.sh OLD_WORKER NEW_WORKER [SEEDS] [ROBOT...]   e.g. bench/same-physics.sh /tmp/worker-before target/release/worker 5
#
# Prints one line per evaluation and exits 1 if any differs.
set -euo pipefail
old=$1
new=$2
seeds=${3:-3}
shift $(( $# < 3 ? $# : 3 ))
robots=("$@")
[ ${#robots[@]} -gt 0 ] || robots=(spider9 spider13 spider17 gecko7 gecko12 gecko17 babyA babyB babyC)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
differ=0
for robot in "${robots[@]}"; do
    for seed in $(seq 1 "$seeds"); do
        target=$(( (seed % 5) * 20 - 40 ))
        for side in old new; do
            bin=$old; [ $side = new ] && bin=$new
            "$bin" simulate "$robot" --target "$target" --seed "$seed" --out "$work/$side" >/dev/null
        done
        if cmp -s "$work/old/trajectory.csv" "$work/new/trajectory.csv" \
            && cmp -s <(grep -v wall_seconds "$work/old/result.json") <(grep -v wall_seconds "$work/new/result.json"); then
            echo "$robot seed $seed target $target: identical"
        else
            echo "$robot seed $seed target $target: DIFFERENT"
            differ=1
        fi
    done
done
exit $differ
