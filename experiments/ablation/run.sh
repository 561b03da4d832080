#!/usr/bin/env bash
# The ablation of issue 9: each variant on spider9 at 0 deg and gecko7 at -20 deg, seeds 1 and 2,
# 100 generations of 20 (the paper's Table 1 otherwise), into docs/results/ablation/<variant>/.
#
#   experiments/ablation/run.sh baseline mutation ...   # variants = the *.toml files here
#
# Runs two at a time, each on one local worker slot (a 2-core machine); --resume, so running
# it again continues where it stopped. COORDINATOR names the binary (default: coordinator).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
coordinator="${COORDINATOR:-coordinator}"
generations="${GENERATIONS:-100}"
jobs=()
# Seed 1 of every variant first, so a partial ablation still compares all of them.
for seed in 1 2; do
    for variant in "$@"; do
        config="$here/$variant.toml"
        [[ -f "$config" ]] || { echo "run.sh: no variant $variant ($config)" >&2; exit 2; }
        # The ablation ran under sim profile version 1 (v1-profile.toml); a variant may bring
        # its own (clip-profile.toml, also version 1).
        profile=(--profile "$here/v1-profile.toml")
        [[ -f "$here/$variant-profile.toml" ]] && profile=(--profile "$here/$variant-profile.toml")
        for run in "spider9 0" "gecko7 -20"; do
            read -r robot target <<< "$run"
            # The run folder is $out/${robot}_t${target}_s$seed.
            out="$root/docs/results/ablation/$variant"
            jobs+=("$coordinator run $robot --target $target --seed $seed --generations $generations --config $config ${profile[*]} --local-workers 1 --out $out --resume")
        done
    done
done
logs="${LOGS:-${TMPDIR:-/tmp}}"
printf '%s\n' "${jobs[@]}" | xargs -P 2 -I{} sh -c 'log="'"$logs"'/ablation-$(echo "{}" | md5sum | cut -c1-8).log"; {} > "$log" 2>&1 && echo "done: {}" || echo "FAILED ($log): {}"'
