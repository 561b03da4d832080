#!/usr/bin/env bash
# Stages a relearning folder (coordinator relearn) for a commit: relearn.toml, bodies/, the
# table and figure, and of each run config.toml, generations.csv and evaluations.csv.gz
# (compressed here). Checkpoints stay out: a run without one is learned again from its start
# on --resume, with the same result (after `gunzip -k runs/*/evaluations.csv.gz`).
#
#   bench/relearn-files.sh docs/results/evolution_robust/relearn [...]
set -euo pipefail
for dir in "$@"; do
    [ -f "$dir/relearn.toml" ] || { echo "$dir: not a relearning folder" >&2; exit 1; }
    for f in "$dir"/runs/*/evaluations.csv; do
        [ -f "$f" ] && gzip -kf "$f"
    done
    git add "$dir/relearn.toml" "$dir/bodies"
    for f in relearn.md relearn.csv relearn.png relearn.svg; do
        [ -f "$dir/$f" ] && git add "$dir/$f"
    done
    git add "$dir"/runs/*/config.toml "$dir"/runs/*/generations.csv "$dir"/runs/*/evaluations.csv.gz 2>/dev/null || true
    echo "$dir: staged"
done
