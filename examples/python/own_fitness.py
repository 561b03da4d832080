"""dirloco's Bayesian optimisation (or any of its learners) on a fitness of your own, by ask
and tell: here the distance walked towards the target, less the work spent lifting the core
(a proxy for the servos' energy that the core's trajectory shows: m·g·Σ of its rises).

    pip install ./python
    python examples/python/own_fitness.py                        # spider9, BO, 60 evaluations
    python examples/python/own_fitness.py --learner cmaes --robot gecko7 --evaluations 100
"""

import argparse
import math
from typing import Optional

import numpy as np

import dirloco

parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("--robot", default="spider9")
parser.add_argument("--learner", default="bo", choices=["bo", "cmaes", "random", "hyperneat", "nsga2"])
parser.add_argument("--target", type=float, default=20.0)
parser.add_argument("--evaluations", type=int, default=60)
parser.add_argument("--duration", type=float, default=20.0, help="seconds of walking per evaluation")
parser.add_argument("--lift-cost", type=float, default=5.0, help="metres of progress one joule of lifting costs (the core's mass is taken as 1 kg)")
parser.add_argument("--seed", type=int, default=1)
args = parser.parse_args()

body = dirloco.robot(args.robot) if args.robot in dirloco.robots() else dirloco.load_robot(args.robot)
population = 5 if args.learner == "bo" else 10
learner = dirloco.Learner(
    args.learner, body, args.target, seed=args.seed,
    evolution={"population": population, "generations": max(1, args.evaluations // population)},
)


def own_fitness(e: dirloco.Evaluation) -> float:
    """Distance along the target (m) less the cost of lifting the core: higher is better."""
    if not e.valid or e.dist_projection_m is None:
        return -1e9
    z = e.trajectory[:, 3]
    lifted = float(np.clip(np.diff(z), 0.0, None).sum())  # metres the core rose, in all
    return e.dist_projection_m - args.lift_cost * 9.81 * lifted


best_score, best = -math.inf, None  # type: float, Optional[dirloco.Evaluation]
while asked := learner.ask():
    # Evaluate the batch any way you like (a cluster, another simulator, a real robot); the
    # tells may come back in any order.
    for c in asked:
        e = dirloco.simulate(body, c.controller, args.target, duration=args.duration)
        score = own_fitness(e)
        learner.tell(c.id, score)
        if score > best_score:
            best_score, best = score, e
    print(f"{learner.evaluations:4d}/{learner.budget} evaluations, best so far {best_score:.3f}")

if best is not None:
    print(f"best: own fitness {best_score:.3f}, distance towards the target {best.dist_projection_m} m, δ {best.delta_deg}°")
