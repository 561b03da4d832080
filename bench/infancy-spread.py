"""How much one infancy varies between seeds on the same body: for each body of a folder of
run folders named <body>_t<target>_s<seed>, its best learned fitness per seed, and the ratio of
its best seed to its worst (RESULTS.md, issue 26).

  python3 bench/infancy-spread.py docs/results/evolution/relearned_final/learned
"""
import collections
import csv
import glob
import os
import sys

if len(sys.argv) != 2:
    sys.exit(__doc__)
best = collections.defaultdict(list)
for g in sorted(glob.glob(os.path.join(sys.argv[1], "*", "generations.csv"))):
    body = os.path.basename(os.path.dirname(g)).rsplit("_s", 1)[0]
    best[body].append(max(float(r["best_fitness"]) for r in csv.DictReader(open(g))))
ratio = {b: max(v) / min(v) for b, v in best.items() if min(v) > 0}
for b, x in sorted(ratio.items(), key=lambda t: t[1]):
    print(f"{b}: {x:.2f} ({len(best[b])} seeds)")
print(f"best seed / worst seed: {min(ratio.values()):.1f}-{max(ratio.values()):.1f} over {len(ratio)} bodies")
