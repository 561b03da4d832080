#!/usr/bin/env bash
# Stages an evolution folder for a commit: its own files, every infancy's config.toml,
# body.json, generations.csv and evaluations.csv.gz (compressed here), and the full folders
# (checkpoint.bin, dispatch.csv.gz, best/) of the bodies it still needs: the population (a
# Lamarckian child inherits from its parent's checkpoint; the final population's are the best
# bodies) and the newborns of a generation in progress (so --resume continues their infancies).
#
#   bench/evolution-files.sh docs/results/evolution/darwinian_s1 [...]
set -euo pipefail
for dir in "$@"; do
    [ -f "$dir/evolve.toml" ] || { echo "$dir: not an evolution folder" >&2; exit 1; }
    for f in "$dir"/infancy/*/evaluations.csv "$dir"/infancy/*/dispatch.csv; do
        [ -f "$f" ] && gzip -kf "$f"
    done
    git add "$dir"/evolve.toml "$dir"/generations.csv "$dir"/bodies.csv
    [ -f "$dir/evolution.bin" ] && git add "$dir/evolution.bin"
    [ -d "$dir/best" ] && git add "$dir/best"
    [ -d "$dir/report" ] && git add "$dir/report"
    git add "$dir"/infancy/*/config.toml "$dir"/infancy/*/body.json "$dir"/infancy/*/evaluations.csv.gz
    git add "$dir"/infancy/*/generations.csv 2>/dev/null || true
    # The bodies still needed: the last population (bodies.csv's survivors of its last
    # generation) and the newborns learning now (not in bodies.csv yet).
    last=$(tail -n 1 "$dir/bodies.csv" | cut -d, -f1)
    survivors=$(awk -F, -v g="$last" 'NR > 1 && $1 == g && $19 == "true" { printf "b%05d\n", $2 }' "$dir/bodies.csv")
    learned=$(awk -F, 'NR > 1 { printf "b%05d\n", $2 }' "$dir/bodies.csv" | sort -u)
    for run in "$dir"/infancy/*/; do
        name=$(basename "$run")
        body=${name%%_t*}
        if grep -qx "$body" <<<"$survivors" || ! grep -qx "$body" <<<"$learned"; then
            for f in checkpoint.bin dispatch.csv.gz best; do
                [ -e "$run/$f" ] && git add -f "$run/$f"
            done
        fi
    done
    echo "$dir: staged"
done
