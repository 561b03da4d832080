"""dirloco from Python: modular robots that learn to walk in a commanded direction.

The simulator, the bodies, the CPG controllers and the Zenoh evaluation cluster of dirloco
(Lan et al., PPSN 2018, "Directed Locomotion for Modular Robots with Evolvable
Morphologies"), so that any optimiser written in Python (pycma, Nevergrad, Optuna, your
own) learns on dirloco's workers, and dirloco's own runs, suites and evolutions start from a
notebook.

Bodies
    robot("spider9"), robots(), load_robot(path), body_from_json(text),
    random_body(seed, limits), crossover(a, b, seed), Body.mutate(seed), BodyLimits
Controllers
    Controller.from_vector(body, x) with len(x) == body.controller_size,
    Controller.random(body, seed), Controller.load(path, body), controller.save(path)
One evaluation
    simulate(body, controller, target_deg=20.0, duration=60.0) -> Evaluation
Many evaluations
    Cluster(local_workers=N) or Cluster(listen="tcp/0.0.0.0:7447", cluster="lab");
    cluster.evaluate([(body, controller, target_deg), ...]) and evaluate_async(...)
dirloco's learners on an evaluation of your own
    learner = Learner("bo", body, 20.0, seed=1, evolution={"population": 5}); for c in
    learner.ask(): learner.tell(c.id, simulate(body, c.controller) or a number of yours)
dirloco's own work (the folders the command line writes, and result objects)
    result = run("gecko7", 20, "runs", learner="bo")[0]; result.best_fitness,
    result.history["best_fitness"]; suite(...), evolve(...), relearn(...), report(...)

Results are bit-identical to the command line's for the same input, whatever the number of
workers. Errors are exceptions (BodyError, ControllerError, EvaluationError, CommandError)
with the command line's message.
"""

from ._dirloco import (
    BUILD_FINGERPRINT,
    Body,
    BodyError,
    BodyLimits,
    Candidate,
    Cluster,
    CommandError,
    Controller,
    ControllerError,
    Evaluation,
    EvaluationError,
    Learner,
    __version__,
    body_from_json,
    crossover,
    load_robot,
    random_body,
    robot,
    robots,
    simulate,
)
from ._commands import EvolutionResult, RelearnResult, RunResult, SuiteResult, evolve, relearn, report, run, suite

__all__ = [
    "BUILD_FINGERPRINT",
    "Body",
    "BodyError",
    "BodyLimits",
    "Candidate",
    "Cluster",
    "CommandError",
    "Controller",
    "ControllerError",
    "Evaluation",
    "EvaluationError",
    "EvolutionResult",
    "Learner",
    "RelearnResult",
    "RunResult",
    "SuiteResult",
    "__version__",
    "body_from_json",
    "crossover",
    "evolve",
    "load_robot",
    "random_body",
    "relearn",
    "report",
    "robot",
    "robots",
    "run",
    "simulate",
    "suite",
]
