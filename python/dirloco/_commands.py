"""dirloco's own work from Python: the `coordinator` command line in this process.

Each function builds the arguments of one `coordinator` command and runs it here, so that it
writes exactly the folders, CSVs, checkpoints, figures and replay pages the command line
writes, with the same progress bars on stderr. Keyword options are the command's flags with
`_` for `-`: `generations=30` is `--generations 30`, `no_cache=True` is `--no-cache`, a list
is comma-separated (`target=[-20, 20]`), and `set={"experiment.bo.initial": 10}` is one
`--set KEY=VALUE` per item. `coordinator("run", "--help")` prints every flag.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Iterable, List, Mapping, Union

from ._dirloco import coordinator as _coordinator
from ._dirloco import load_robot, robots

PathLike = Union[str, "os.PathLike[str]"]


def _number(value: Any) -> str:
    # The command line prints 20.0 as 20: folder names follow it.
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def _flags(options: Mapping[str, Any]) -> List[str]:
    args: List[str] = []
    for name, value in options.items():
        flag = "--" + name.replace("_", "-")
        if value is None or value is False:
            continue
        if value is True:
            args.append(flag)
        elif name == "set":
            items = value.items() if isinstance(value, Mapping) else (str(v).split("=", 1) for v in value)
            for key, setting in items:
                args += ["--set", f"{key}={_number(setting) if isinstance(setting, float) else setting}"]
        elif isinstance(value, (list, tuple)):
            args += [flag, ",".join(_number(v) for v in value)]
        else:
            args += [flag, _number(value) if not isinstance(value, os.PathLike) else os.fspath(value)]
    return args


def coordinator(*args: Any) -> int:
    """Runs `coordinator ARGS...` in this process, as the binary would, and returns 0.

    A refused argument or a failed command raises CommandError with the binary's message;
    Ctrl-C stops after the batch in flight and raises KeyboardInterrupt.
    """
    return _coordinator([os.fspath(a) if isinstance(a, os.PathLike) else _number(a) for a in args])


def run(robot: str, target: Union[float, Iterable[float]], out: PathLike, *, seed: int = 1, resume: bool = False, **options: Any) -> List[Path]:
    """Learns `robot`'s gait towards `target` (degrees; several at once, sharing the workers)
    as `coordinator run` does, into OUT/<robot>_t<target>_s<seed>/, and returns those folders.

    Common options: learner ("hyperneat", "random", "cmaes", "nsga2", "bo"), generations,
    population, duration, fitness ("directed" or "projection"), config (a TOML file), profile,
    set (a dict of experiment./profile. keys), local_workers, listen, cluster, in_process,
    dashboard ("127.0.0.1:0"). `resume=True` continues an interrupted run exactly.
    """
    targets = [float(target)] if isinstance(target, (int, float)) else [float(t) for t in target]
    coordinator("run", robot, "--target", ",".join(_number(t) for t in targets), "--out", out, "--seed", seed, *_flags({"resume": resume, **options}))
    name = robot if robot in robots() else load_robot(robot).name
    return [Path(out) / _key_safe(f"{name}_t{_number(t)}_s{seed}") for t in targets]


def suite(file: PathLike, out: PathLike, *, resume: bool = False, **options: Any) -> Path:
    """Runs the suite FILE.toml (experiments/paper.toml is the paper's grid) as `coordinator
    suite` does, each run in OUT/<robot>_t<target>_s<seed>/, and returns OUT.

    Common options: robots, targets, repeats (override the file's grid), generations,
    population, duration, local_workers, listen, cluster, no_cache, dashboard.
    """
    coordinator("suite", file, "--out", out, *_flags({"resume": resume, **options}))
    return Path(out)


def evolve(out: PathLike, *, target: Union[float, Iterable[float]] = 20.0, seed: int = 1, resume: bool = False, **options: Any) -> Path:
    """Evolves bodies, each newborn learning in its infancy, as `coordinator evolve` does,
    into OUT (evolve.toml, bodies.csv, generations.csv, infancy/, best/), and returns OUT.

    Common options: bodies, offspring, body_generations, max_evaluations,
    infancy_evaluations, learner, inheritance ("darwinian" or "lamarckian"), infancies,
    remeasure_cap, remeasure_best, selection ("plus" or "age_fitness"), distinct,
    local_workers, listen.
    """
    targets = [target] if isinstance(target, (int, float)) else list(target)
    coordinator("evolve", "--target", ",".join(_number(float(t)) for t in targets), "--seed", seed, "--out", out, *_flags({"resume": resume, **options}))
    return Path(out)


def relearn(out: PathLike, *, resume: bool = False, **options: Any) -> Path:
    """Learns bodies again from scratch with fresh seeds, as `coordinator relearn` does, and
    returns OUT (relearn.md holds the table).

    Common options: evolution ("NAME=FOLDER", or a list of them), top, robot (files),
    handmade=True, random (a count), seeds ("101-105"), target, infancy_evaluations.
    """
    args: List[str] = []
    for name in ("evolution", "robot"):
        values = options.pop(name, None)
        for value in [values] if isinstance(values, (str, os.PathLike)) else (values or []):
            args += ["--" + name, os.fspath(value)]
    coordinator("relearn", "--out", out, *args, *_flags({"resume": resume, **options}))
    return Path(out)


def report(folder: PathLike, **options: Any) -> Path:
    """Writes FOLDER/report/ as `coordinator report` does (the paper's figures and table for
    runs and suites; fitness, descriptors, bodies and lineage for an evolution), and returns
    that folder."""
    coordinator("report", folder, *_flags(options))
    return Path(folder) / "report"


def _key_safe(name: str) -> str:
    safe = "".join(c if c.isascii() and (c.isalnum() or c in "-_.") else "_" for c in name)
    return safe or "_"
