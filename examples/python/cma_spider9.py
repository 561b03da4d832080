"""pycma learns spider9's gait towards +20° through dirloco's cluster.

CMA-ES (the `cma` package from PyPI) asks for a population of vectors in the direct
encoding's unit box, dirloco's workers walk them for 60 s, and CMA-ES is told minus their
fitness. The same loop runs on a lab's machines: start the cluster with
`listen="tcp/0.0.0.0:7447"` and `worker serve --connect tcp/THIS-HOST:7447` on each.

    pip install ./python cma
    python examples/python/cma_spider9.py --evaluations 200 --workers 2
"""

import argparse
import time
from typing import List, Optional

import cma
import numpy as np

import dirloco


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robot", default="spider9")
    parser.add_argument("--target", type=float, default=20.0, help="degrees from the heading at T0, + to the left")
    parser.add_argument("--evaluations", type=int, default=200, help="the budget (the paper's is 6000)")
    parser.add_argument("--population", type=int, default=20)
    parser.add_argument("--workers", type=int, default=None, help="local worker slots (default: one per core)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--duration", type=float, default=60.0)
    args = parser.parse_args()

    body = dirloco.robot(args.robot)
    options = {"bounds": [-1, 1], "popsize": args.population, "seed": args.seed, "verbose": -9}
    es = cma.CMAEvolutionStrategy(np.zeros(body.controller_size), 0.3, options)
    best_fitness, best_controller = -np.inf, None  # type: float, Optional[dirloco.Controller]
    started = time.perf_counter()
    done = 0
    with dirloco.Cluster(local_workers=args.workers) as cluster:
        while done < args.evaluations:
            xs = es.ask()
            controllers = [dirloco.Controller.from_vector(body, x) for x in xs]
            results = cluster.evaluate([(body, c, args.target) for c in controllers], duration=args.duration)
            # An invalid evaluation (the physics failed) scores worst, as in dirloco's learners.
            fitness: List[float] = [r.fitness if r.valid and r.fitness is not None else -np.inf for r in results]
            es.tell(xs, [-f if np.isfinite(f) else 1e9 for f in fitness])
            done += len(xs)
            i = int(np.argmax(fitness))
            if fitness[i] > best_fitness:
                best_fitness, best_controller = fitness[i], controllers[i]
            r = results[i]
            print(f"{done:5d} evaluations  best {best_fitness:.4f}  this batch {fitness[i]:.4f} (δ {r.delta_deg:.1f}°, {r.dist_projection_m:.3f} m)  {done / (time.perf_counter() - started):.2f} evaluations/s")
    if best_controller is None:
        raise SystemExit("no evaluation was valid: nothing to save")
    best_controller.save("cma_best_controller.json")
    print(f"best fitness {best_fitness:.4f} -> cma_best_controller.json (worker simulate {args.robot} --target {args.target:g} --controller cma_best_controller.json --out DIR replays it)")


if __name__ == "__main__":
    main()
