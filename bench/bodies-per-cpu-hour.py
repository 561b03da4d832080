"""Bodies per CPU-hour of evolutions (issue 43): for each evolution folder, the bodies born
(every newborn, generation 0's random bodies included), the bodies fully learned (those that
learned the full infancy; with rungs the others stopped at a cheap rung), the seconds simulated
and the CPU seconds the simulations took (the workers' `cpu_seconds` of every accepted
evaluation in the infancies' dispatch.csv, or dispatch.csv.gz), and from them bodies born and
fully learned per CPU-hour; of a running evolution, the generations that have ended. Compare evolutions that ran side by side on one machine.

  python3 bench/bodies-per-cpu-hour.py EVOLUTION [EVOLUTION ...]
"""

import csv
import gzip
import os
import sys
import tomllib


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
    # Only the infancies of the generations ended (bodies.csv has their bodies): a running
    # evolution's newborns are not counted yet.
    ended = {int(b["id"]) for b in rows(os.path.join(folder, "bodies.csv"))}
    cpu, missing, sims = 0.0, 0, 0
    infancy = os.path.join(folder, "infancy")
    for run in sorted(os.listdir(infancy)):
        if int(run[1:].split("_")[0]) not in ended:
            continue
        dispatch = rows(os.path.join(infancy, run, "dispatch.csv"))
        if dispatch is None:
            missing += 1
            continue
        accepted = [d for d in dispatch if d["outcome"] == "accepted"]
        cpu += sum(float(d["cpu_seconds"]) for d in accepted)
        sims += len(accepted)
    if simulated is None and not missing:
        # Without rungs every evaluation lasts the profile's settling and duration.
        with open(os.path.join(folder, "evolve.toml"), "rb") as f:
            timing = tomllib.load(f)["profile"]["timing"]
        simulated = sims * (timing["settle_seconds"] + timing["duration_seconds"])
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
