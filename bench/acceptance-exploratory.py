"""What issue 43's acceptance shows beyond its pre-registered tests (bench/acceptance-tests.py):
exploratory, decided after the data were seen, so its p values are descriptions, not tests.

  python3 bench/acceptance-exploratory.py docs/results/evolution_screened/relearn/relearn.csv \
      docs/results/evolution_robust/plain_s{1,2,3} docs/results/evolution_screened/{plain,screened}_s{4,5} \
      docs/results/evolution_screened/screened_s{1,2,3}

The evolution folders give each top body's lineage (bodies.csv); a folder is named as in the
relearn table's body names (plain_s1_b00138 comes from a folder plain_s1).
1. The two schemes paired by seed: an evolution's seed also grows its generation 0, so the
   first random bodies of plain_sN and screened_sN are the same bodies. Per seed, the mean of
   each evolution's top 3, and an exact two-sided Wilcoxon signed-rank test over the 5 pairs.
2. Without seed 5, whose lineages stand apart in both schemes.
3. How alike a body's seeds are: each body's coefficient of variation over its ten seeds,
   per group, and per evolution (exact Mann-Whitney, 5 against 5).
4. Selection's view against the re-learning: Spearman's rho over evolved bodies between the
   fitness their evolution saw and their re-learned mean, and the ratio of the two means.
5. The random bodies of generation 0 (or immigrants) each evolution's top 3 descend from, and
   which of them the two schemes of a seed share (the same body.json, byte for byte).
"""

import csv
import glob
import itertools
import os
import statistics
import sys

from stats import mann_whitney_exact, mann_whitney_normal, relearned, spearman


def lineage(folder):
    parents = {}
    with open(os.path.join(folder, "bodies.csv"), newline="") as f:
        for row in csv.DictReader(f):
            parents[int(row["id"])] = [int(p) for p in (row["parent1"], row["parent2"]) if p]
    return parents


def roots(parents, body):
    out, todo, seen = set(), [body], set()
    while todo:
        b = todo.pop()
        if b in seen:
            continue
        seen.add(b)
        if parents[b]:
            todo.extend(parents[b])
        else:
            out.add(b)
    return out


def body_file(folder, body):
    """The body's body.json from any of its infancies (a rung's or the full one's)."""
    found = sorted(glob.glob(os.path.join(folder, "infancy", f"b{body:05d}_*", "body.json")))
    return open(found[0], "rb").read() if found else None


def wilcoxon_exact(differences):
    """Two-sided p of the signed-rank statistic by enumerating every sign (no zeros here)."""
    magnitude = sorted(range(len(differences)), key=lambda i: abs(differences[i]))
    rank = {i: r + 1 for r, i in enumerate(magnitude)}
    plus = sum(rank[i] for i, d in enumerate(differences) if d > 0)
    total = len(differences) * (len(differences) + 1) / 2
    centre = total / 2
    signs = itertools.product((0, 1), repeat=len(differences))
    extreme = [abs(sum(rank[i] for i, s in enumerate(sign) if s) - centre) >= abs(plus - centre) - 1e-9 for sign in signs]
    return plus, sum(extreme) / len(extreme)


def cv(runs):
    return statistics.stdev(runs) / statistics.mean(runs)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    bodies = relearned(sys.argv[1])
    folders = {os.path.basename(os.path.normpath(f)): f for f in sys.argv[2:]}
    mean = {name: statistics.mean(b["runs"]) for name, b in bodies.items()}
    group = {name: b["group"] for name, b in bodies.items()}
    evolution = {name: name.rsplit("_b", 1)[0] for name, b in bodies.items() if b["group"] in ("plain", "screened")}
    handmade = [mean[n] for n in mean if group[n] == "handmade"]
    seeds = sorted({int(e.rsplit("_s", 1)[1]) for e in evolution.values()})

    def of(scheme, seed):
        return [n for n, e in evolution.items() if e == f"{scheme}_s{seed}"]

    print("1. Paired by seed (mean of an evolution's top 3 re-learned):")
    differences = []
    for seed in seeds:
        p, s = (statistics.mean(mean[n] for n in of(scheme, seed)) for scheme in ("plain", "screened"))
        differences.append(s - p)
        print(f"   seed {seed}: plain {p:.3f}, screened {s:.3f}, screened - plain {s - p:+.3f}")
    w, pw = wilcoxon_exact(differences)
    print(f"   screened ahead in {sum(d > 0 for d in differences)} of {len(differences)}; signed-rank W+ = {w:g}, exact two-sided p = {pw:.3g}")

    print("\n2. Without seed 5 (per-body means, normal approximation):")
    for scheme in ("plain", "screened"):
        values = [mean[n] for n in evolution if group[n] == scheme and not evolution[n].endswith("_s5")]
        u, p = mann_whitney_normal(values, handmade)
        print(f"   {scheme}: {len(values)} bodies, mean {statistics.mean(values):.3f}, median {statistics.median(values):.3f}; against handmade {statistics.mean(handmade):.3f}: U = {u:g} of {len(values) * len(handmade)}, p = {p:.3g}")

    print("\n3. A body's coefficient of variation over its seeds (sd / mean of its runs):")
    for g in ("plain", "screened", "handmade"):
        values = [cv(bodies[n]["runs"]) for n in bodies if group[n] == g]
        below = [cv(bodies[n]["runs"]) for n in evolution if group[n] == g and not evolution[n].endswith("_s5")]
        extra = f"; without seed 5 {statistics.mean(below):.3f}" if below else ""
        print(f"   {g}: mean {statistics.mean(values):.3f} over {len(values)} bodies{extra}")
    per_evolution = {}
    for scheme in ("plain", "screened"):
        per_evolution[scheme] = [statistics.mean(cv(bodies[n]["runs"]) for n in of(scheme, seed)) for seed in seeds]
        print(f"   {scheme}, per evolution: " + ", ".join(f"{v:.3f}" for v in per_evolution[scheme]))
    u, p = mann_whitney_exact(per_evolution["screened"], per_evolution["plain"])
    print(f"   screened against plain, per evolution, exact: U = {u:g} of 25, two-sided p = {p:.3g}")

    print("\n4. The fitness the evolution saw against the re-learned mean (evolved bodies):")
    for label, names in (
        ("all", list(evolution)),
        ("without seed 5", [n for n in evolution if not evolution[n].endswith("_s5")]),
    ):
        for g in ("plain", "screened"):
            ns = [n for n in names if group[n] == g]
            rho = spearman([bodies[n]["evolved"] for n in ns], [mean[n] for n in ns])
            ratio = statistics.mean(mean[n] for n in ns) / statistics.mean(bodies[n]["evolved"] for n in ns)
            print(f"   {label}, {g}: rho = {rho:+.2f} over {len(ns)} bodies; re-learned / evolved = {ratio:.2f}")

    if folders:
        print("\n5. The random bodies each evolution's top 3 descend from (ids in its bodies.csv):")
        for seed in seeds:
            found = {}
            for scheme in ("plain", "screened"):
                name = f"{scheme}_s{seed}"
                if name not in folders:
                    continue
                parents = lineage(folders[name])
                found[scheme] = set().union(*(roots(parents, int(n.rsplit("_b", 1)[1])) for n in of(scheme, seed)))
                print(f"   {name}: " + ", ".join(map(str, sorted(found[scheme]))))
            if len(found) == 2:
                # The same id is the same body only if its body.json is the same bytes.
                shared = [
                    b
                    for b in sorted(found["plain"] & found["screened"])
                    if body_file(folders[f"plain_s{seed}"], b) is not None
                    and body_file(folders[f"plain_s{seed}"], b) == body_file(folders[f"screened_s{seed}"], b)
                ]
                print(f"   seed {seed}, the same body in both: " + (", ".join(map(str, shared)) if shared else "none"))


main()
