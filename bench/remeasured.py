"""How much a survivor's first infancy overstated it: for every body of an evolution measured
more than once (--remeasure-cap), its first infancy's fitness against the mean of its later
ones (fresh seeds), from the last bodies.csv row of each body. Selection read the first alone
when it let the body survive, so the later ones are the unbiased measure (RESULTS.md, issue 34).

  python3 bench/remeasured.py docs/results/evolution_robust/robust_s1 [...]
"""

import csv
import statistics
import sys

if len(sys.argv) < 2:
    sys.exit(__doc__)
every = []
for folder in sys.argv[1:]:
    last = {}
    with open(f"{folder}/bodies.csv", newline="") as f:
        for row in csv.DictReader(f):
            last[row["id"]] = row
    pairs = []
    for row in last.values():
        infancies = [float(x) for x in row["infancy_fitness"].split(";") if x]
        if len(infancies) >= 2:
            pairs.append((infancies[0], statistics.mean(infancies[1:])))
    every += pairs
    if pairs:
        first, later = zip(*pairs)
        print(f"{folder}: {len(pairs)} bodies measured again; first infancy {statistics.mean(first):.3f}, later ones {statistics.mean(later):.3f}; lower later in {sum(b < a for a, b in pairs)}")
    else:
        print(f"{folder}: no body measured twice")
if len(sys.argv) > 2 and every:
    first, later = zip(*every)
    print(f"all: {len(every)} bodies; first infancy {statistics.mean(first):.3f}, later ones {statistics.mean(later):.3f}; lower later in {sum(b < a for a, b in every)}; median ratio later/first {statistics.median(b / a for a, b in every if a > 0):.2f}")
