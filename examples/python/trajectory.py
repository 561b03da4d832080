"""Load a body, evaluate one controller, and plot the core's path (notebook-style).

    pip install ./python matplotlib
    python examples/python/trajectory.py                       # spider9, a random controller
    python examples/python/trajectory.py ROBOT.yaml --controller best/controller.json
"""

import argparse
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import dirloco

parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("robot", nargs="?", default="spider9", help="a built-in robot or a robot file")
parser.add_argument("--controller", help="a controller file (a run's best/controller.json); default a random one")
parser.add_argument("--seed", type=int, default=1, help="the random controller's seed")
parser.add_argument("--target", type=float, default=20.0)
parser.add_argument("--out", default="trajectory.png")
args = parser.parse_args()

# %% The body: a built-in robot or a file, its hinges and how they are coupled.
body = dirloco.robot(args.robot) if args.robot in dirloco.robots() else dirloco.load_robot(args.robot)
print(body, body.descriptors)

# %% One evaluation: 60 s of walking, the fitness of Eq. 1-5 and the trajectory.
controller = dirloco.Controller.load(args.controller, body) if args.controller else dirloco.Controller.random(body, args.seed)
result = dirloco.simulate(body, controller, target_deg=args.target)
print(result)

# %% The path from above, with the target direction from the start (the heading at T0).
t, x, y = result.trajectory[:, 0], result.trajectory[:, 1], result.trajectory[:, 2]
heading = result.trajectory[0, 4] + math.radians(args.target)
reach = max(0.3, float(max(abs(x - x[0]).max(), abs(y - y[0]).max())) * 1.2)
fig, ax = plt.subplots(figsize=(5, 5))
ax.plot([x[0], x[0] + reach * math.cos(heading)], [y[0], y[0] + reach * math.sin(heading)], "--", color="grey", label=f"target {args.target:+g}°")
points = ax.scatter(x, y, c=t, s=4, cmap="viridis")
ax.plot(x[0], y[0], "ko", label="T0")
ax.set_aspect("equal")
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
title = f"fitness {result.fitness:.3f}, δ {result.delta_deg:.1f}°" if result.valid else f"invalid: {result.reason}"
ax.set_title(f"{body.name}: {title}")
fig.colorbar(points, label="t (s)")
ax.legend(loc="best")
fig.savefig(args.out, dpi=120, bbox_inches="tight")
print(f"-> {args.out}")
