"""The fidelity of a cheap rung (issue 43): how well what a body learns in a short, cheap
infancy predicts what it learns in the full one, beside the ceiling, how well one full infancy
predicts another of the same body with another seed.

  python3 bench/fidelity.py FULL/relearn.csv RUNG/relearn.csv [RUNG/relearn.csv ...]

FULL is a relearning with the full infancy and several seeds (issue 34's: 50 evaluations of
60 s, seeds 101-105); each RUNG a relearning of the same bodies (the same names) with a
candidate rung and other seeds. Over the bodies both have, per rung:
- rho, one rung infancy against one full infancy: Spearman's rho over the bodies, the mean
  over every pair of a rung seed and a full seed; the ceiling is the same mean over every pair
  of two different full seeds;
- rho against the mean of the full infancies (the ceiling: one full infancy against the mean
  of the others);
- top third: of the bodies one full infancy puts in its top third, the share the rung also
  puts in its top third (chance: 1/3), the mean over the same pairs.
Intervals are 95% percentile bootstraps over bodies (2,000 resamples, seed 1). The rows are for
every body, for the bodies not random (evolved and hand-made: a screen inside an evolution
ranks bodies of good parents), and for the 41 of the issue (evolved and random).
"""

import csv
import os
import random
import statistics
import sys

from stats import spearman


def read(path):
    """{body: {seed: best fitness}}, {body: group}."""
    runs, groups = {}, {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            runs.setdefault(row["body"], {})[int(row["seed"])] = float(row["best_fitness"])
            groups[row["body"]] = row["group"]
    return runs, groups


def top_third(values):
    k = round(len(values) / 3)
    order = sorted(range(len(values)), key=lambda i: -values[i])
    return set(order[:k])


def share(predictor, truth):
    t = top_third(truth)
    return len(top_third(predictor) & t) / len(t)


def measures(bodies, rung, full):
    """The rung's (rho, rho against the full mean, top-third share) over `bodies`, or the
    ceiling's if `rung` is None."""
    fseeds = sorted(next(iter(full.values())))
    col = lambda runs, s: [runs[b][s] for b in bodies]
    mean_of = lambda seeds: [statistics.mean(full[b][s] for s in seeds) for b in bodies]
    rho, rho_mean, top = [], [], []
    if rung is None:
        for f in fseeds:
            others = [g for g in fseeds if g != f]
            for g in others:
                rho.append(spearman(col(full, f), col(full, g)))
                top.append(share(col(full, f), col(full, g)))
            rho_mean.append(spearman(col(full, f), mean_of(others)))
    else:
        for s in sorted(next(iter(rung.values()))):
            for f in fseeds:
                rho.append(spearman(col(rung, s), col(full, f)))
                top.append(share(col(rung, s), col(full, f)))
            rho_mean.append(spearman(col(rung, s), mean_of(fseeds)))
    return statistics.mean(rho), statistics.mean(rho_mean), statistics.mean(top)


def interval(bodies, rung, full, rng, n=2000):
    draws = []
    for _ in range(n):
        sample = [rng.choice(bodies) for _ in bodies]
        # A resample of tied bodies only cannot rank; redraw it.
        while len({full[b][next(iter(full[b]))] for b in sample}) < 3:
            sample = [rng.choice(bodies) for _ in bodies]
        draws.append(measures(sample, rung, full))
    cut = lambda k: sorted(d[k] for d in draws)
    return [(cut(k)[int(0.025 * n)], cut(k)[int(0.975 * n) - 1]) for k in range(3)]


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    full, groups = read(sys.argv[1])
    rungs = [(os.path.basename(os.path.dirname(os.path.abspath(p))), read(p)[0]) for p in sys.argv[2:]]
    common = sorted(set(full).intersection(*[set(r) for _, r in rungs]))
    subsets = [
        ("all", common),
        ("not random", [b for b in common if groups[b] != "random"]),
        ("evolved and random", [b for b in common if groups[b] != "handmade"]),
    ]
    print("| bodies | rung | rho, one infancy against one (95% interval) | rho against the full mean | top third shared |")
    print("|---|---|---|---|---|")
    for label, bodies in subsets:
        for name, rung in [("full (ceiling)", None)] + rungs:
            rng = random.Random(1)
            point = measures(bodies, rung, full)
            lo_hi = interval(bodies, rung, full, rng)
            cells = [f"{p:+.2f} ({lo:+.2f} – {hi:+.2f})" if k < 2 else f"{p:.2f} ({lo:.2f} – {hi:.2f})" for k, (p, (lo, hi)) in enumerate(zip(point, lo_hi))]
            print(f"| {label} ({len(bodies)}) | {name} | {' | '.join(cells)} |")


main()
