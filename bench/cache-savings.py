#!/usr/bin/env python3
"""What the result cache saved in a suite's runs: per robot, the evaluations the learner
counted, the simulations run, and the CPU seconds of simulation saved.

Reads each run folder's generations.csv (`evaluations`, `simulations`: the last row's) and
dispatch.csv (or dispatch.csv.gz: `cpu_seconds` of the accepted and `cached` rows). A cached
evaluation would have cost what a simulation of that run costs on average, so the CPU saved
is the run's cached evaluations times its mean CPU seconds per simulation.

    bench/cache-savings.py SUITE_DIR...    e.g. bench/cache-savings.py docs/results/paper_grid/hyperneat

Needs Python 3.
"""
import collections
import csv
import io
import os
import sys

from runfiles import read



def main(dirs):
    if not dirs:
        sys.exit(__doc__)
    robots = collections.defaultdict(lambda: [0, 0, 0.0, 0.0, 0])
    for d in dirs:
        if not os.path.isdir(d):
            sys.exit(f"cache-savings: {d} is not a folder")
        for name in sorted(os.listdir(d)):
            run = os.path.join(d, name)
            generations = read(os.path.join(run, "generations.csv"))
            dispatch = read(os.path.join(run, "dispatch.csv"))
            if generations is None or dispatch is None:
                continue
            rows = list(csv.DictReader(io.StringIO(generations)))
            if not rows:
                continue
            if "simulations" not in rows[0]:
                print(f"{run}: no simulations column (made before the cache); left out", file=sys.stderr)
                continue
            evaluations, simulations = int(rows[-1]["evaluations"]), int(rows[-1]["simulations"])
            cpu = [float(r["cpu_seconds"]) for r in csv.DictReader(io.StringIO(dispatch)) if r["outcome"] == "accepted"]
            per_simulation = sum(cpu) / len(cpu) if cpu else 0.0
            r = robots[name.split("_t")[0]]
            r[0] += evaluations
            r[1] += simulations
            r[2] += sum(cpu)
            r[3] += (evaluations - simulations) * per_simulation
            r[4] += 1
    if not robots:
        sys.exit("cache-savings: no run folder with generations.csv and dispatch.csv")
    print("| robot | runs | evaluations | simulations | served by the cache (%) | CPU s simulated | CPU s saved | saved (%) |")
    print("|---|---|---|---|---|---|---|---|")
    total = [0, 0, 0.0, 0.0, 0]
    for robot, r in sorted(robots.items()):
        total = [a + b for a, b in zip(total, r)]
        print(row(robot, r))
    print(row("all", total))


def row(name, r):
    evaluations, simulations, cpu, saved, runs = r
    cached = 100 * (evaluations - simulations) / evaluations
    return f"| {name} | {runs} | {evaluations} | {simulations} | {cached:.1f} | {cpu:.0f} | {saved:.0f} | {100 * saved / (cpu + saved):.1f} |"


if __name__ == "__main__":
    main(sys.argv[1:])
