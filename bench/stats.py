"""Rank statistics the bench scripts share (stdlib only): tie-averaged ranks, Spearman's rho
over them, and an exact two-sided Mann-Whitney test for small groups; and the reader of a
relearning table (coordinator relearn's relearn.csv) they share."""

import csv
import itertools
import statistics


def relearned(path, only=None):
    """{body: {"group", "evolved" (its fitness in its evolution, None for a hand-made or random
    body), "runs" (each seed's best fitness, in the table's order)}}, of the groups in `only`
    or all."""
    bodies = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if only and row["group"] not in only:
                continue
            evolved = float(row["evolved_fitness"]) if row["evolved_fitness"] else None
            body = bodies.setdefault(row["body"], {"group": row["group"], "evolved": evolved, "runs": []})
            body["runs"].append(float(row["best_fitness"]))
    return bodies


def ranks(values):
    order = sorted(range(len(values)), key=lambda i: values[i])
    r = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            r[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return r


def mann_whitney_exact(a, b):
    """U of a, and the two-sided p by enumerating every split of the pooled ranks."""
    pooled = ranks(a + b)
    u = sum(pooled[: len(a)]) - len(a) * (len(a) + 1) / 2
    centre = len(a) * len(b) / 2
    splits = list(itertools.combinations(range(len(pooled)), len(a)))
    extreme = sum(abs(sum(pooled[i] for i in s) - len(a) * (len(a) + 1) / 2 - centre) >= abs(u - centre) - 1e-9 for s in splits)
    return u, extreme / len(splits)


def spearman(x, y):
    rx, ry = ranks(x), ranks(y)
    mx, my = statistics.mean(rx), statistics.mean(ry)
    cov = sum((a - mx) * (b - my) for a, b in zip(rx, ry))
    return cov / (sum((a - mx) ** 2 for a in rx) * sum((b - my) ** 2 for b in ry)) ** 0.5


def mann_whitney_normal(a, b):
    """U of a, and the two-sided p of the normal approximation with the tie correction and a
    continuity correction of 1/2: what coordinator report's relearn.md gives
    (coordinator/report/src/ranks.rs), for groups too large to enumerate."""
    import math

    n1, n2 = len(a), len(b)
    pooled = ranks(a + b)
    u = sum(pooled[:n1]) - n1 * (n1 + 1) / 2
    n = n1 + n2
    counts = {}
    for v in a + b:
        counts[v] = counts.get(v, 0) + 1
    ties = sum(t ** 3 - t for t in counts.values())
    var = n1 * n2 / 12 * ((n + 1) - ties / (n * (n - 1)))
    if var <= 0:
        return u, float("nan")
    z = max(abs(u - n1 * n2 / 2) - 0.5, 0) / math.sqrt(var)
    return u, math.erfc(z / math.sqrt(2))
