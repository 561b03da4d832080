"""The pre-registered tests of issue 43's acceptance (docs/results/evolution_screened/README.md),
from its re-learning and the random bodies of issue 34's:

  python3 bench/acceptance-tests.py docs/results/evolution_screened/relearn/relearn.csv \
      docs/results/evolution_robust/relearn/relearn.csv

The first file gives the groups screened, plain and handmade; the second only its group random.
Each test is a two-sided Mann-Whitney U test:
1. screened against handmade, over per-body means (a body's seeds measure one body);
2. screened against plain, over per-evolution means (an evolution's top 3 share a lineage),
   exact;
3. screened and plain each against random, over per-body means.
Tests over bodies use the normal approximation with tie and continuity corrections, as
relearn.md does; the per-evolution test enumerates every split.
"""

import statistics
import sys

from stats import mann_whitney_exact, mann_whitney_normal, relearned


def interval(values):
    m = statistics.mean(values)
    if len(values) < 2:
        return m, float("nan")
    # Student's t 0.975 for the common sizes here; the normal's beyond.
    t = {2: 12.706, 3: 4.303, 4: 3.182, 5: 2.776, 9: 2.306, 15: 2.145, 20: 2.093}.get(len(values), 1.96)
    return m, t * statistics.stdev(values) / len(values) ** 0.5


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    b = relearned(sys.argv[1])
    b.update(relearned(sys.argv[2], only={"random"}))
    groups = {}
    for name, body in b.items():
        groups.setdefault(body["group"], []).append((name, statistics.mean(body["runs"]), len(body["runs"])))
    print("| group | bodies | seeds a body | mean of the bodies (95% interval) | median |")
    print("|---|---|---|---|---|")
    for g, rows in groups.items():
        means = [m for _, m, _ in rows]
        m, h = interval(means)
        seeds = sorted({n for _, _, n in rows})
        print(f"| {g} | {len(rows)} | {'/'.join(map(str, seeds))} | {m:.3f} ({m - h:.3f} – {m + h:.3f}) | {statistics.median(means):.3f} |")
    per_body = {g: [m for _, m, _ in rows] for g, rows in groups.items()}
    evolutions = {}
    for name, m, _ in groups.get("screened", []) + groups.get("plain", []):
        evolutions.setdefault((b[name]["group"], name.rsplit("_b", 1)[0]), []).append(m)
    per_evolution = {}
    for (g, _), means in sorted(evolutions.items()):
        per_evolution.setdefault(g, []).append(statistics.mean(means))
    print()
    for g in ("screened", "plain"):
        print(f"{g}, per evolution: " + ", ".join(f"{m:.3f}" for m in per_evolution.get(g, [])))
    print()
    tests = [
        ("1. screened against handmade (bodies)", per_body.get("screened"), per_body.get("handmade"), mann_whitney_normal),
        ("2. screened against plain (evolutions, exact)", per_evolution.get("screened"), per_evolution.get("plain"), mann_whitney_exact),
        ("3. screened against random (bodies)", per_body.get("screened"), per_body.get("random"), mann_whitney_normal),
        ("3. plain against random (bodies)", per_body.get("plain"), per_body.get("random"), mann_whitney_normal),
    ]
    for label, a, c, test in tests:
        if not a or not c:
            print(f"{label}: a group is missing")
            continue
        u, p = test(a, c)
        side = "ahead" if statistics.mean(a) > statistics.mean(c) else "behind"
        print(f"{label}: U = {u:g} of {len(a) * len(c)}, two-sided p = {p:.3g} (the first {side}: {statistics.mean(a):.3f} against {statistics.mean(c):.3f})")


main()
