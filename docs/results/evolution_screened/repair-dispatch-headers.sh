#!/usr/bin/env bash
# Build 9cf3a354, which runs this acceptance, can leave an infancy's dispatch.csv without its
# header line: a run folder made just before the session's end has its dispatch.csv created
# with the header still in the writer's buffer, the kill leaves the file empty, and on
# --resume that build keeps the empty file and appends the rows to it (50 files of
# screened_s2's first generation after the 16:54 restart of 2026-12-24). The rows are whole;
# only the constant header is missing. This puts it back, before a checkpoint is committed.
# Later builds write the header through on creation and rebuild it on resume.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
header="generation,individual,attempt,worker,outcome,wall_seconds,cpu_seconds"
repaired=0
while IFS= read -r -d '' f; do
    first=$(head -n 1 "$f")
    if [[ -n $first && $first != "$header" ]]; then
        { echo "$header"; cat "$f"; } > "$f.tmp" && mv "$f.tmp" "$f"
        repaired=$((repaired + 1))
    fi
done < <(find "$here" -name dispatch.csv -print0)
echo "repair-dispatch-headers: $repaired dispatch.csv files given back their header"
