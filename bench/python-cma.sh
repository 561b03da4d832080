#!/usr/bin/env bash
# pycma through dirloco.Cluster.evaluate against `coordinator run --learner cmaes`, the same
# robot, target, budget, population and local workers, in evaluations per second (wall), run
# in turn ROUNDS times: BENCHMARKS.md, "The Python package".
# Usage: bench/python-cma.sh COORDINATOR PYTHON [EVALUATIONS] [ROUNDS]   (PYTHON has dirloco and cma)
set -euo pipefail
coordinator=$1 python=$2 evaluations=${3:-200} rounds=${4:-2}
here=$(cd "$(dirname "$0")/.." && pwd)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
generations=$(( evaluations / 20 ))
for round in $(seq "$rounds"); do
    start=$(date +%s.%N)
    (cd "$out" && "$python" "$here/examples/python/cma_spider9.py" --evaluations "$evaluations" --population 20 --workers 2 > "$out/cma$round.log")
    py=$(echo "$(date +%s.%N) - $start" | bc)
    start=$(date +%s.%N)
    "$coordinator" run spider9 --target 20 --learner cmaes --generations "$generations" --population 20 --local-workers 2 --cluster "bench-cma$round" --out "$out/run$round" > /dev/null 2>&1
    rs=$(echo "$(date +%s.%N) - $start" | bc)
    printf "round %d: pycma over Cluster.evaluate %d evaluations in %.1f s (%.2f/s); coordinator run --learner cmaes %d in %.1f s (%.2f/s); ratio %.3f\n" \
        "$round" "$evaluations" "$py" "$(echo "$evaluations / $py" | bc -l)" "$evaluations" "$rs" "$(echo "$evaluations / $rs" | bc -l)" "$(echo "$rs / $py" | bc -l)"
    tail -n 1 "$out/cma$round.log"
done
