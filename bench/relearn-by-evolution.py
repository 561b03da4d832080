"""What a relearning table (coordinator relearn's relearn.csv) says per evolution, the unit
that is independent: bodies of one evolution share its lineage, so its top 3 are not three
independent draws. For each evolution: its bodies' re-learned mean against their fitness in
the evolution (how much the evolution overstated them), and per group the mean of its
evolutions with an exact two-sided Mann-Whitney test between groups' evolutions (with 3 against
3 the smallest possible p is 0.1: no such test can reach 0.05; hand-made and random bodies stay
one unit each). Also the Spearman correlation,
over a group's bodies, between the fitness the evolution gave a body and its re-learned mean:
whether selection's number predicts what the body can learn.

  python3 bench/relearn-by-evolution.py docs/results/evolution_robust/relearn/relearn.csv
"""

import itertools
import statistics
import sys

from stats import mann_whitney_exact, relearned, spearman


if len(sys.argv) != 2:
    sys.exit(__doc__)
bodies = relearned(sys.argv[1])
evolutions = {}
for name, body in bodies.items():
    if body["evolved"] is None:
        continue  # hand-made or random: not from an evolution
    evolution = name.rsplit("_b", 1)[0]
    evolutions.setdefault(evolution, {"group": body["group"], "relearned": [], "evolved": []})
    evolutions[evolution]["relearned"].append(statistics.mean(body["runs"]))
    evolutions[evolution]["evolved"].append(body["evolved"])

print("| evolution | bodies | fitness in the evolution (mean) | re-learned (mean) | re-learned / evolution |")
print("|---|---|---|---|---|")
groups = {}
for evolution, e in sorted(evolutions.items()):
    relearned, evolved = statistics.mean(e["relearned"]), statistics.mean(e["evolved"])
    groups.setdefault(e["group"], []).append(relearned)
    print(f"| {evolution} | {len(e['relearned'])} | {evolved:.3f} | {relearned:.3f} | {relearned / evolved:.2f} |")
print()
print("| group | evolutions | mean of the evolutions' means | Spearman (evolution's fitness, re-learned), bodies |")
print("|---|---|---|---|")
for group, means in groups.items():
    xs = [b["evolved"] for b in bodies.values() if b["group"] == group]
    ys = [statistics.mean(b["runs"]) for b in bodies.values() if b["group"] == group]
    print(f"| {group} | {len(means)} | {statistics.mean(means):.3f} | {spearman(xs, ys):+.2f} ({len(xs)}) |")
print()
# Hand-made and random bodies are each independent: their unit stays the body.
others = {}
for body in bodies.values():
    if body["evolved"] is None:
        others.setdefault(body["group"], []).append(statistics.mean(body["runs"]))
units = list(groups.items()) + [(g, v) for g, v in others.items()]
for (g, a), (h, b) in itertools.combinations(units, 2):
    if g in others and h in others:
        continue  # relearn.md has these, body against body
    u, p = mann_whitney_exact(a, b)
    unit = lambda name: "bodies" if name in others else "evolutions"
    print(f"{g} against {h}: U = {u:g}, exact two-sided p = {p:.3f} ({len(a)} {unit(g)} against {len(b)} {unit(h)})")
