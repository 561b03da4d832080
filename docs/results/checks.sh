#!/usr/bin/env bash
# The figures of RESULTS.md that issue 24 §5 found wrong, printed again from the committed
# data, so that each corrected sentence has its command. Needs python3 and a built
# `coordinator` (COORDINATOR=path, default target/release/coordinator). Writes nothing in the
# repository: the compressed evaluations are unpacked into a temporary folder.
#
#   docs/results/checks.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
coordinator=${COORDINATOR:-target/release/coordinator}
[[ -x $coordinator ]] || { echo "checks.sh: no coordinator at $coordinator (cargo build --release, or set COORDINATOR)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

echo "## The baseline's oscillating hinges (docs/results/ablation/baseline, generations 0-99)"
python3 - docs/results/ablation/baseline/*/evaluations.csv.gz <<'PY'
import collections, csv, gzip, sys
for path in sys.argv[1:]:
    rows = list(csv.DictReader(gzip.open(path, "rt")))
    by = collections.defaultdict(lambda: [0, 0])
    for r in rows:
        k = int(r["oscillating_hinges"])
        by[k][0] += 1
        by[k][1] += r["valid"] == "true" and float(r["displacement_m"]) >= 0.1
    print(f"{path}: {len(rows)} evaluations")
    for k in sorted(by):
        n, m = by[k]
        print(f"  {k} oscillating hinges: {n} evaluations ({100 * n / len(rows):.0f}%), {m} move 0.1 m ({100 * m / n:.1f}%)")
PY

echo
echo "## Each learner run's best evaluation (docs/results/learners), and when it was found"
python3 - docs/results/learners/*_t20_s*/evaluations.csv.gz <<'PY'
import csv, gzip, sys
for path in sys.argv[1:]:
    rows = list(csv.DictReader(gzip.open(path, "rt")))
    best = max((float(r["fitness"]), -i) for i, r in enumerate(rows) if r["valid"] == "true")
    print(f"{path.split('/')[-2]:28} best {best[0]:.3f} at evaluation {1 - best[1]} of {len(rows)}")
PY

echo
echo "## The sigma 0.05 suite (docs/results/directed_suite), generations 80-99 and 20-99"
cp -r docs/results/directed_suite "$tmp/"
gunzip -kf "$tmp"/directed_suite/*/evaluations.csv.gz
"$coordinator" compare "$tmp"/directed_suite/*_s1 --from 80 --to 99 --name-depth 1 | sed -n '1,11p'
echo
"$coordinator" compare "$tmp"/directed_suite/*_s1 --from 20 --to 99 --name-depth 1 | sed -n '/made by/,$p' | grep -E 'made by|^\|---|\| (crossover|mutant) \|'

echo
echo "## gecko7 at +20 deg with the mutation recorded (docs/results/tail/fine), generations 20-99"
cp -r docs/results/tail/fine "$tmp/fine"
gunzip -kf "$tmp"/fine/*/evaluations.csv.gz
"$coordinator" compare "$tmp"/fine/gecko7_t20_s1 --from 20 --to 99 --name-depth 1 | sed -n '/made by/,$p'

echo
echo "## Issue 34: how much a survivor's first infancy overstated it, and the re-learning per evolution"
python3 bench/remeasured.py docs/results/evolution_robust/robust_s{1,2,3}
python3 bench/relearn-by-evolution.py docs/results/evolution_robust/relearn/relearn.csv
