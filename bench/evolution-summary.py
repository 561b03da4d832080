#!/usr/bin/env python3
"""What body evolutions measured (issue 26): per evolution folder, the population's learned
fitness (best and mean) over its first three and last three generations, the evaluations and
wall time, the simulation's CPU seconds per evaluation (dispatch.csv's cpu_seconds), the
learners' own time (the infancies' learner_seconds: BO's proposals), the share of invalid
evaluations, and from these the time of Luo et al.'s experiment size on 1, 32 and 256 cores.

The time model follows the critical path: a generation's newborns learn at once, each in
sequential batches (BO's batch of 5), so at most newborns x batch evaluations are in flight;
a generation takes ceil(budget / batch) rounds of ceil(in flight / cores) evaluation times,
plus each round's proposal (the newborns propose in parallel, over the same cores).

    bench/evolution-summary.py EVOLUTION_DIR...

Needs Python 3.
"""
import csv
import io
import math
import os
import sys

from runfiles import read



def rows(text):
    return list(csv.DictReader(io.StringIO(text))) if text else []


def infancy_costs(folder):
    cpu, learner, learner_batches, evaluations, invalid = [], 0.0, 0, 0, 0
    infancy = os.path.join(folder, "infancy")
    for name in sorted(os.listdir(infancy)):
        run = os.path.join(infancy, name)
        for r in rows(read(os.path.join(run, "dispatch.csv"))):
            if r["outcome"] == "accepted" and r["cpu_seconds"]:
                cpu.append(float(r["cpu_seconds"]))
        for r in rows(read(os.path.join(run, "generations.csv"))):
            if r.get("learner_seconds"):
                learner += float(r["learner_seconds"])
                learner_batches += 1
        for r in rows(read(os.path.join(run, "evaluations.csv"))):
            evaluations += 1
            invalid += r["valid"] != "true"
    return cpu, learner, learner_batches, evaluations, invalid


def projection(seconds_per_evaluation, seconds_per_proposal, mu, lam, generations, budget, batch, cores):
    total = 0.0
    for g in range(generations):
        newborns = mu if g == 0 else lam
        rounds = math.ceil(budget / batch)
        in_flight = newborns * batch
        per_round = math.ceil(in_flight / cores) * seconds_per_evaluation + math.ceil(newborns / cores) * seconds_per_proposal
        total += rounds * per_round
    return total


PROPOSAL_280 = float(os.environ.get("PROPOSAL_280", "1.6"))


def main(dirs):
    for folder in dirs:
        gens = rows(read(os.path.join(folder, "generations.csv")))
        if not gens:
            print(f"{folder}: no generation has ended")
            continue
        best = [float(g["best_fitness"]) for g in gens]
        mean = [float(g["mean_fitness"]) for g in gens]
        first, last = slice(0, 3), slice(max(0, len(gens) - 3), len(gens))
        avg = lambda xs: sum(xs) / len(xs)
        evaluations, wall = int(gens[-1]["evaluations"]), float(gens[-1]["wall_seconds"])
        print(f"{folder}: {len(gens)} generations, {evaluations} evaluations, {wall / 3600:.2f} h wall")
        print(f"  best of the population: generations {gens[0]['generation']}-{gens[2 if len(gens) > 2 else -1]['generation']} {avg(best[first]):.4f}, last three {avg(best[last]):.4f}")
        print(f"  mean of the population: generations 0-2 {avg(mean[first]):.4f}, last three {avg(mean[last]):.4f}")
        cpu, learner, batches, counted, invalid = infancy_costs(folder)
        if not cpu:
            continue
        per_eval = avg(cpu)
        per_proposal = learner / max(batches, 1)
        print(f"  simulation: {per_eval:.3f} CPU s per evaluation (mean of {len(cpu)}); learners: {learner:.0f} s over {batches} batches ({per_proposal:.3f} s a batch), {100 * learner / wall:.1f}% of the wall time")
        print(f"  invalid evaluations: {invalid} of {counted} ({100 * invalid / max(counted, 1):.2f}%)")
        # At 50 evaluations a body the proposal is the one measured here; BO's grows with its
        # data, and at 280 it is taken as PROPOSAL_280 s a batch (BO's 0.6-1.6 s at hundreds of
        # points, issue 26), the upper figure by default.
        for budget, proposal in ((50, per_proposal), (280, PROPOSAL_280)):
            cells = [projection(per_eval, proposal, 50, 25, 30, budget, 5, c) for c in (1, 32, 256)]
            print(f"  Luo et al.'s size (mu 50, lambda 25, 30 generations, {(50 + 29 * 25) * budget} evaluations) at {budget} a body, {proposal:.2f} s a proposal: "
                  + ", ".join(f"{c} cores {t / 3600:.2f} h" for c, t in zip((1, 32, 256), cells)))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
