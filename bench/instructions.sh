#!/usr/bin/env bash
# How much work two worker builds do for the same evaluation, counted in instructions
# (valgrind's callgrind), not seconds: the count is the same whatever else the machine is
# doing, so a change of a few percent shows on a noisy VM where timings swing by 30%.
# Each robot runs `worker simulate` on random controller 1, target +20°, 1 s of settling
# plus DURATION s (default 10; callgrind runs some 50x slower than the program).
#
#   bench/instructions.sh OLD_WORKER NEW_WORKER [DURATION] [ROBOT...]
#   e.g. bench/instructions.sh /tmp/worker-before target/release/worker 10 spider9 spider17
#
# Prints one row per robot (millions of instructions, and OLD/NEW) and the geometric mean.
set -euo pipefail
old=$1
new=$2
duration=${3:-10}
shift $(( $# < 3 ? $# : 3 ))
robots=("$@")
[ ${#robots[@]} -gt 0 ] || robots=(spider9 spider13 spider17 gecko7 gecko12 gecko17 babyA babyB babyC)
command -v valgrind >/dev/null || { echo "instructions: valgrind is missing (apt install valgrind)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

count() { # BIN ROBOT SIDE -> total instructions of the run
    valgrind --tool=callgrind --callgrind-out-file="$work/$3-$2.cg" \
        "$1" simulate "$2" --target 20 --seed 1 --duration "$duration" --out "$work/$3-$2" \
        >/dev/null 2>"$work/$3-$2.log" || { echo "instructions: $1 failed on $2 (see below)" >&2; cat "$work/$3-$2.log" >&2; exit 1; }
    awk '/^(summary|totals):/ { print $2; exit }' "$work/$3-$2.cg"
}

echo "robot, millions of instructions for 1 s + ${duration} s: old, new, old/new"
logsum=0
for robot in "${robots[@]}"; do
    # The two builds at once, one per core: counts do not depend on the load.
    count "$old" "$robot" old >"$work/old.n" &
    first=$!
    count "$new" "$robot" new >"$work/new.n" &
    second=$!
    wait "$first" && wait "$second"
    read -r a <"$work/old.n"
    read -r b <"$work/new.n"
    awk -v r="$robot" -v a="$a" -v b="$b" 'BEGIN { printf "%-9s %9.1f %9.1f %7.3f\n", r, a / 1e6, b / 1e6, a / b }'
    logsum=$(awk -v s="$logsum" -v a="$a" -v b="$b" 'BEGIN { print s + log(a / b) }')
done
awk -v s="$logsum" -v n="${#robots[@]}" 'BEGIN { printf "geometric mean old/new: %.3f\n", exp(s / n) }'
