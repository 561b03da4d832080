#!/usr/bin/env python3
#SBATCH --job-name=dirloco-cma
#SBATCH --nodes=2
#SBATCH --exclusive
#SBATCH --time=2:00:00
#SBATCH --signal=B:TERM@120
#SBATCH --output=dirloco-cma-%j.out
"""pycma learns spider9's gait towards +20° on a SLURM allocation.

The loop runs in the job's batch step, on the first node: a dirloco.Cluster listens on any
free port, and deploy/slurm/workers.sbatch, run inside this job, starts one `worker serve`
per node with srun (this node included), each with its node's CPUs. The script is its own
job script:

    sbatch --nodes=4 examples/python/slurm_cma.py --evaluations 2000

Its #SBATCH lines (which sbatch reads only above the first line of code) are those of
deploy/slurm/dirloco.sbatch without the requeue: this loop keeps no checkpoint, so a job
stopped by its time limit's signal saves the best controller so far and ends. The Python
that runs it is the first python3 on PATH: activate the environment dirloco is installed
in before sbatch (which passes the environment on).
"""

import argparse
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path
from typing import List, Optional

import cma
import numpy as np

import dirloco


def node_address() -> str:
    """Where the other nodes reach this one: its NodeAddr, as SLURM knows it (a node's name
    need not resolve to its address)."""
    node = os.environ["SLURMD_NODENAME"]
    shown = subprocess.run(["scontrol", "show", "node", node], check=True, capture_output=True, text=True).stdout
    found = re.search(r"NodeAddr=(\S+)", shown)
    if not found:
        raise SystemExit(f"slurm_cma.py: scontrol shows no NodeAddr for {node}")
    return found.group(1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robot", default="spider9")
    parser.add_argument("--target", type=float, default=20.0, help="degrees from the heading at T0, + to the left")
    parser.add_argument("--evaluations", type=int, default=400, help="the budget (the paper's is 6000)")
    parser.add_argument("--population", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--worker", default=shutil.which("worker") or "worker", help="the worker program (default: worker on PATH)")
    parser.add_argument(
        "--workers-script",
        default=str(Path(os.environ.get("SLURM_SUBMIT_DIR", ".")) / "deploy/slurm/workers.sbatch"),
        help="deploy/slurm/workers.sbatch (default: under the folder sbatch was run in)",
    )
    parser.add_argument("--out", default="cma_best_controller.json", help="where the best controller goes")
    args = parser.parse_args()
    if "SLURM_JOB_ID" not in os.environ:
        raise SystemExit("slurm_cma.py: not inside a SLURM job: submit it with sbatch (see its docstring)")
    if not os.access(args.workers_script, os.X_OK):
        raise SystemExit(f"slurm_cma.py: no workers script at {args.workers_script}: give --workers-script")

    # The time limit's SIGTERM (--signal=B:TERM) ends the loop after its batch.
    stopping: List[bool] = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append(True))

    body = dirloco.robot(args.robot)
    options = {"bounds": [-1, 1], "popsize": args.population, "seed": args.seed, "verbose": -9}
    es = cma.CMAEvolutionStrategy(np.zeros(body.controller_size), 0.3, options)
    best_fitness, best_controller = -np.inf, None  # type: float, Optional[dirloco.Controller]
    done = 0
    # The cluster's own name: its keys mix with no other job's.
    name = f"cma-{os.environ['SLURM_JOB_ID']}"
    with dirloco.Cluster(listen="tcp/0.0.0.0:0", local_workers=0, cluster=name) as cluster:
        port = cluster.listening[0].rsplit(":", 1)[1]
        endpoint = f"tcp/{node_address()}:{port}"
        print(f"slurm_cma.py: workers connect to {endpoint}", flush=True)
        # The job's own allocation: workers.sbatch run here (not submitted) starts its srun
        # step on every node of this job.
        workers = subprocess.Popen([args.workers_script, "--worker", args.worker, "--cluster", name, endpoint])
        try:
            cluster.wait_for_workers(slots=int(os.environ.get("SLURM_JOB_NUM_NODES", "1")), timeout=120)
            started = time.perf_counter()
            while done < args.evaluations and not stopping:
                xs = es.ask()
                controllers = [dirloco.Controller.from_vector(body, x) for x in xs]
                results = cluster.evaluate([(body, c, args.target) for c in controllers], duration=args.duration)
                # An invalid evaluation (the physics failed) scores worst, as in dirloco's learners.
                fitness = [r.fitness if r.valid and r.fitness is not None else -np.inf for r in results]
                es.tell(xs, [-f if np.isfinite(f) else 1e9 for f in fitness])
                done += len(xs)
                i = int(np.argmax(fitness))
                if fitness[i] > best_fitness:
                    best_fitness, best_controller = fitness[i], controllers[i]
                rate = done / (time.perf_counter() - started)
                print(f"{done:5d} evaluations  best {best_fitness:.4f}  {cluster.status()['slots']} slots  {rate:.2f} evaluations/s", flush=True)
        finally:
            # SIGTERM to srun, which passes it to the workers; each finishes what it runs.
            workers.terminate()
            workers.wait(timeout=60)
    if best_controller is None:
        raise SystemExit("slurm_cma.py: no evaluation was valid: nothing to save")
    best_controller.save(args.out)
    stopped = " (stopped by SIGTERM)" if stopping else ""
    print(f"best fitness {best_fitness:.4f} after {done} evaluations{stopped} -> {args.out}")


if __name__ == "__main__":
    main()
