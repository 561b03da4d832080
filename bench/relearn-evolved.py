#!/usr/bin/env python3
"""The best bodies of body evolutions, set up to be learned again with fresh seeds.

A body is selected on one infancy, so a lucky infancy can carry a mediocre body. Re-learning
the final population's best bodies with seeds no evolution used tells the body from the luck.

    bench/relearn-evolved.py OUT --top 3 --seeds 101-104 EVOLUTION...
    coordinator suite OUT/suite-input.toml --out OUT --local-workers 2

For each evolution folder, the `--top` bodies of its last generation's survivors (by learned
fitness, `bodies.csv`) are written as robot files OUT/bodies/<evolution>_b<id>.json (the
infancy's body.json, renamed so that bodies of different evolutions never share a name), and
OUT/suite-input.toml is the suite: those bodies, the target and infancy of the first
evolution's evolve.toml (BO, its population and generations), the given seeds.
"""
import argparse
import csv
import json
import pathlib
import sys
import tomllib


def final_best(evolution: pathlib.Path, top: int) -> list[tuple[int, float]]:
    with open(evolution / "bodies.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{evolution}/bodies.csv has no bodies")
    last = max(int(r["generation"]) for r in rows)
    survivors = [r for r in rows if int(r["generation"]) == last and r["survived"] == "true" and r["fitness"]]
    survivors.sort(key=lambda r: -float(r["fitness"]))
    return [(int(r["id"]), float(r["fitness"])) for r in survivors[:top]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument("evolutions", type=pathlib.Path, nargs="+")
    parser.add_argument("--top", type=int, default=3, help="bodies per evolution (default 3)")
    parser.add_argument("--seeds", default="101-104", help="FIRST-LAST, fresh seeds (default 101-104)")
    args = parser.parse_args()
    first, last = (int(s) for s in args.seeds.split("-"))
    evolve = tomllib.loads((args.evolutions[0] / "evolve.toml").read_text())
    targets = evolve["targets"]
    infancy = evolve["infancy_evaluations"]
    experiment = evolve["experiment"]
    learner = experiment["learner"]
    # The infancy's own split of its budget, as coordinator evolve made it.
    config = tomllib.loads(next((args.evolutions[0] / "infancy").glob("*/config.toml")).read_text())
    population = config["experiment"]["evolution"]["population"]
    generations = config["experiment"]["evolution"]["generations"]
    assert population * generations == infancy, (population, generations, infancy)
    bodies = args.out / "bodies"
    bodies.mkdir(parents=True, exist_ok=True)
    robots = []
    print("| body | evolution | learned fitness in its infancy |")
    print("|---|---|---|")
    for evolution in args.evolutions:
        for body_id, fitness in final_best(evolution, args.top):
            name = f"{evolution.name}_b{body_id:05}"
            source = evolution / "infancy" / f"b{body_id:05}_t{targets[0]:g}" / "body.json"
            robot = json.loads(source.read_text())
            robot["name"] = name
            path = bodies / f"{name}.json"
            path.write_text(json.dumps(robot, indent=2) + "\n")
            # A suite names robot files relative to its own folder.
            robots.append(f"bodies/{name}.json")
            print(f"| {name} | {evolution} | {fitness:.3f} |")
    suite = [
        "# The final best bodies of body evolutions, learned again with fresh seeds (bench/relearn-evolved.py).",
        f"# {' '.join(str(e) for e in args.evolutions)}; top {args.top}, seeds {first}-{last}.",
        "",
        "[suite]",
        "robots = [" + ", ".join(json.dumps(r) for r in robots) + "]",
        "targets = [" + ", ".join(f"{t:.1f}" for t in targets) + "]",
        f"repeats = {last - first + 1}",
        f"first_seed = {first}",
        "",
        "[experiment]",
        f'learner = "{learner}"',
        "",
        "[experiment.evolution]",
        f"population = {population}",
        f"generations = {generations}",
        "",
        "[profile.timing]",
        f"duration_seconds = {evolve['profile']['timing']['duration_seconds']:.1f}",
        "",
    ]
    (args.out / "suite-input.toml").write_text("\n".join(suite))
    print(f"{len(robots)} bodies x {last - first + 1} seeds -> {args.out / 'suite-input.toml'}")


if __name__ == "__main__":
    main()
