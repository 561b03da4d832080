#!/usr/bin/env bash
# Do two coordinator builds learn alike? For each learner, both binaries make the same small
# fixed-seed run on one local worker, and its config.toml,
# evaluations.csv and generations.csv are compared, generations.csv without its measured
# times; then a small evolution of each inheritance (its evolve.toml, bodies.csv,
# generations.csv without its time, and every infancy's evaluations.csv). For a change to the
# coordinator that must not change results (issue 25's refactor, issue 35's crates).
#
#   bench/same-runs.sh OLD_COORDINATOR NEW_COORDINATOR [ROBOT] [GENERATIONS]
#   e.g. bench/same-runs.sh /tmp/coordinator-before target/release/coordinator gecko7 3
#
# Prints one line per learner and exits 1 if any differs.
set -euo pipefail
old=$1
new=$2
robot=${3:-gecko7}
generations=${4:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# generations.csv with its measured times (wall_seconds, learner_seconds) cut out, wherever
# they stand; a build without learner_seconds compares equal to one with it.
without_wall() {
    awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "wall_seconds" || $i == "learner_seconds") w[i] = 1 }
             { out = ""; for (i = 1; i <= NF; i++) if (!(i in w)) out = out (out == "" ? "" : ",") $i; print out }' "$1"
}
differ=0
for learner in hyperneat random cmaes nsga2 bo; do
    for side in old new; do
        bin=$old; [ $side = new ] && bin=$new
        "$bin" run "$robot" --target 20 --seed 7 --learner "$learner" --generations "$generations" --population 10 \
            --duration 10 --local-workers 1 --out "$work/$side-$learner" >/dev/null 2>"$work/$side-$learner.log" \
            || { echo "$learner: the $side build's run failed:" >&2; cat "$work/$side-$learner.log" >&2; exit 2; }
    done
    a=$(ls -d "$work/old-$learner"/*/) b=$(ls -d "$work/new-$learner"/*/)
    if cmp -s "$a/config.toml" "$b/config.toml" && cmp -s "$a/evaluations.csv" "$b/evaluations.csv" \
        && cmp -s <(without_wall "$a/generations.csv") <(without_wall "$b/generations.csv"); then
        echo "$learner: identical ($(( $(wc -l < "$a/evaluations.csv") - 1 )) evaluations)"
    else
        echo "$learner: DIFFERENT"
        differ=1
    fi
done
for inheritance in darwinian lamarckian; do
    for side in old new; do
        bin=$old; [ $side = new ] && bin=$new
        "$bin" evolve --target 20 --bodies 4 --offspring 2 --body-generations 3 --infancy-evaluations 10 --learner bo \
            --inheritance "$inheritance" --seed 3 --duration 5 --local-workers 1 --out "$work/$side-$inheritance" >/dev/null 2>"$work/$side-$inheritance.log" \
            || { echo "$inheritance evolution: the $side build's run failed:" >&2; cat "$work/$side-$inheritance.log" >&2; exit 2; }
    done
    a=$work/old-$inheritance b=$work/new-$inheritance
    same=1
    cmp -s "$a/evolve.toml" "$b/evolve.toml" && cmp -s "$a/bodies.csv" "$b/bodies.csv" || same=0
    cmp -s <(without_wall "$a/generations.csv") <(without_wall "$b/generations.csv") || same=0
    for run in "$a"/infancy/*/; do
        cmp -s "$run/evaluations.csv" "$b/infancy/$(basename "$run")/evaluations.csv" || same=0
    done
    if [ $same = 1 ]; then
        echo "$inheritance evolution: identical ($(ls "$a/infancy" | wc -l) infancies)"
    else
        echo "$inheritance evolution: DIFFERENT"
        differ=1
    fi
done
exit $differ
