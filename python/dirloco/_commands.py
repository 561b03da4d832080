"""dirloco's own work from Python: runs, suites, evolutions, relearnings and reports.

Each function builds the same typed spec as its `coordinator` command (the Rust crate
`runs::spec`), from keyword arguments named as the command's flags with `_` for `-`
(`generations=30` is `--generations 30`, `no_cache=True` is `--no-cache`, a list is a
repeated or comma-separated flag, `set={"experiment.bo.initial": 10}` is one `--set
KEY=VALUE` per item). A keyword no flag has raises TypeError naming it; a value the command
refuses raises CommandError with the command line's message. Each writes exactly the folders,
CSVs, checkpoints, figures and replay pages the command line writes, prints a line of
progress at each tenth of a run on stderr, and returns a result object: the folders, the
best, and the history as NumPy arrays (`pandas.DataFrame(result.history)` makes a table).
Ctrl-C stops after the batch in flight and raises KeyboardInterrupt; `resume=True`
continues exactly.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional, Union

import numpy as np

from . import _dirloco
from ._dirloco import Body, Controller, Evaluation

PathLike = Union[str, "os.PathLike[str]"]
Columns = Dict[str, np.ndarray]


def _columns(columns: Dict[str, list]) -> Columns:
    return {name: np.asarray(values) for name, values in columns.items()}


@dataclass(frozen=True)
class RunResult:
    """One run: its folder (OUT/<robot>_t<target>_s<seed>/), its best and its history.

    `history` holds generations.csv's columns (generation, best_fitness, mean_fitness,
    best_delta_deg, evaluations, simulations, ...), one entry per generation. The best is
    None for a run stopped before its first generation ended.
    """

    name: str
    folder: Path
    body: Body
    target_deg: float
    history: Columns
    best_fitness: Optional[float] = None
    best_controller: Optional[Controller] = None
    best_evaluation: Optional[Evaluation] = None
    best_generation: Optional[int] = None
    interrupted: bool = False
    learner_stopped: Optional[str] = None

    @property
    def best_value(self) -> Optional[float]:
        """The best fitness, as Optuna's `study.best_value` names it."""
        return self.best_fitness

    @classmethod
    def _of(cls, d: Dict[str, Any]) -> "RunResult":
        return cls(
            name=d["name"],
            folder=Path(d["folder"]),
            body=d["body"],
            target_deg=d["target_deg"],
            history=_columns(d["history"]),
            best_fitness=d.get("best_fitness"),
            best_controller=d.get("best_controller"),
            best_evaluation=d.get("best_evaluation"),
            best_generation=d.get("best_generation"),
            interrupted=d["interrupted"],
            learner_stopped=d["learner_stopped"],
        )


@dataclass(frozen=True)
class SuiteResult:
    """A suite: its folder and every run of its grid, in the grid's order."""

    folder: Path
    runs: List[RunResult]


@dataclass(frozen=True)
class EvolutionResult:
    """An evolution: its folder, its best body (best/body.json) with the learned fitness
    and its infancy's best controller, and generations.csv and bodies.csv as columns."""

    folder: Path
    generations: int
    evaluations: int
    history: Columns
    bodies: Columns
    best_body: Optional[Body] = None
    best_body_id: Optional[int] = None
    best_fitness: Optional[float] = None
    best_controller: Optional[Controller] = None
    interrupted: bool = False

    @property
    def best_value(self) -> Optional[float]:
        return self.best_fitness


@dataclass(frozen=True)
class RelearnResult:
    """A relearning: its folder (relearn.md), relearn.csv as columns, and every run."""

    folder: Path
    table: Columns
    runs: List[RunResult] = field(default_factory=list)


def _targets(target: Union[float, Iterable[float]]) -> List[float]:
    return [float(target)] if isinstance(target, (int, float)) else [float(t) for t in target]


def run(robot: Union[str, PathLike], target: Union[float, Iterable[float]], out: PathLike, **options: Any) -> List[RunResult]:
    """Learns `robot`'s gait towards `target` (degrees; several at once, sharing the
    workers) as `coordinator run` does, into OUT/<robot>_t<target>_s<seed>/, and returns one
    RunResult per target.

    Options: seed (1), learner ("hyperneat", "random", "cmaes", "nsga2", "bo"), generations,
    population, duration, fitness ("directed" or "projection"), config (a TOML file),
    profile, set (a dict of experiment./profile. keys), no_cache, resume; where it evaluates:
    local_workers, listen, cluster, zenoh_config, eval_timeout, in_process, verify_share,
    allow_mixed_builds.
    """
    found = _dirloco.run(robot=os.fspath(robot), target=_targets(target), out=out, **options)
    return [RunResult._of(d) for d in found]


def suite(file: PathLike, out: PathLike, **options: Any) -> SuiteResult:
    """Runs the suite FILE.toml (experiments/paper.toml is the paper's grid) as `coordinator
    suite` does, each run in OUT/<robot>_t<target>_s<seed>/.

    Options: robots, targets, repeats (override the file's grid), generations, population,
    duration, no_cache, resume, and where it evaluates (see `run`).
    """
    found = _dirloco.suite(file=file, out=out, **options)
    return SuiteResult(folder=Path(out), runs=[RunResult._of(d) for d in found])


def evolve(out: PathLike, *, target: Union[float, Iterable[float]] = 20.0, **options: Any) -> EvolutionResult:
    """Evolves bodies, each newborn learning in its infancy, as `coordinator evolve` does,
    into OUT (evolve.toml, bodies.csv, generations.csv, infancy/, best/).

    Options: seed (1), bodies, offspring, body_generations, max_evaluations,
    max_simulated_hours, infancy_evaluations, rung (a list such as ["10x20"]), promote
    ("1/5"), learner, inheritance ("darwinian" or "lamarckian"), infancies, aggregate,
    remeasure_cap, remeasure_best, selection ("plus" or "age_fitness"), distinct, duration,
    set (experiment./profile./evolution. keys), resume, and where it evaluates (see `run`).
    """
    d = _dirloco.evolve(out=out, target=_targets(target), **options)
    return EvolutionResult(
        folder=Path(d["folder"]),
        generations=d["generations"],
        evaluations=d["evaluations"],
        history=_columns(d["history"]),
        bodies=_columns(d["bodies"]),
        best_body=d.get("best_body"),
        best_body_id=d.get("best_body_id"),
        best_fitness=d.get("best_fitness"),
        best_controller=d.get("best_controller"),
        interrupted=d["interrupted"],
    )


def relearn(out: PathLike, **options: Any) -> RelearnResult:
    """Learns bodies again from scratch with fresh seeds, as `coordinator relearn` does;
    relearn.md in OUT holds the table.

    Options: evolution ("GROUP=FOLDER" or a folder, or a list of them), top, robot (robots
    or files, or a list), handmade=True, random (a count), random_seed, seeds ("101-105"),
    target, infancy_evaluations, duration, learner, set, resume, and where it evaluates
    (see `run`).
    """
    for name in ("evolution", "robot"):
        value = options.get(name)
        if isinstance(value, (str, os.PathLike)):
            options[name] = [value]
        elif value is not None:
            options[name] = [os.fspath(v) for v in value]
    d = _dirloco.relearn(out=out, **options)
    return RelearnResult(folder=Path(d["folder"]), table=_columns(d["table"]), runs=[RunResult._of(r) for r in d["runs"]])


def report(folder: PathLike, *, reference: str = "hyperneat") -> Path:
    """Writes the report of FOLDER as `coordinator report` does (the paper's figures and
    table for runs and suites in FOLDER/report/; fitness, descriptors, bodies and lineage
    for an evolution; the table of a relearning), and returns the folder it went into."""
    return Path(_dirloco.report(folder, reference=reference))
