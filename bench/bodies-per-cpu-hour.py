"""Bodies per CPU-hour of evolutions (issue 43): for each evolution folder, the bodies born
(every newborn, generation 0's random bodies included), the bodies fully learned (those that
learned the full infancy; with rungs the others stopped at a cheap rung), the seconds simulated
and the CPU seconds the simulations took (the workers' `cpu_seconds` of every accepted
evaluation in the infancies' dispatch.csv, or dispatch.csv.gz), and from them bodies born and
fully learned per CPU-hour. Compare evolutions that ran side by side on one machine.

  python3 bench/bodies-per-cpu-hour.py EVOLUTION [EVOLUTION ...]
"""

import csv
import gzip
import os
import sys


def rows(path):
    if os.path.exists(path):
        with open(path, newline="") as f:
            return list(csv.DictReader(f))
    if os.path.exists(path + ".gz"):
        with gzip.open(path + ".gz", "rt", newline="") as f:
            return list(csv.DictReader(f))
    return None


def evolution(folder):
    generations = rows(os.path.join(folder, "generations.csv"))
    born = sum(int(g["newborns"]) for g in generations)
    if "rung_bodies" in generations[0]:
        learned = sum(int(g["rung_bodies"].split(";")[-1]) for g in generations)
        simulated = float(generations[-1]["simulated_seconds"])
    else:
        learned, simulated = born, None
    cpu, missing, sims = 0.0, 0, 0
    infancy = os.path.join(folder, "infancy")
    for run in sorted(os.listdir(infancy)):
        dispatch = rows(os.path.join(infancy, run, "dispatch.csv"))
        if dispatch is None:
            missing += 1
            continue
        accepted = [d for d in dispatch if d["outcome"] == "accepted"]
        cpu += sum(float(d["cpu_seconds"]) for d in accepted)
        sims += len(accepted)
    return {"generations": len(generations), "born": born, "learned": learned, "simulated": simulated, "cpu": cpu, "missing": missing, "sims": sims}


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print("| evolution | generations | bodies born | fully learned | simulated (h) | CPU (h) | born per CPU-hour | fully learned per CPU-hour |")
    print("|---|---|---|---|---|---|---|---|")
    for folder in sys.argv[1:]:
        e = evolution(folder)
        hours = e["cpu"] / 3600
        simulated = "–" if e["simulated"] is None else f"{e['simulated'] / 3600:.1f}"
        note = f" ({e['missing']} infancies without dispatch.csv)" if e["missing"] else ""
        print(f"| {os.path.basename(os.path.normpath(folder))}{note} | {e['generations']} | {e['born']} | {e['learned']} | {simulated} | {hours:.3f} | {e['born'] / hours:.0f} | {e['learned'] / hours:.0f} |")


main()
