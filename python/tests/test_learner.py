"""dirloco's learners by ask and tell: told the command line's evaluations, a Learner asks
what `coordinator run` asked, bit for bit, whatever order it is told in; its state saves and
restores exactly; bad tells are refused."""

import csv

import pytest

import dirloco
from conftest import run

BODY = dirloco.robot("gecko7")
SMALL = {"evolution": {"population": 4, "generations": 2}}


def evaluations(path):
    with open(path, newline="") as f:
        return [(row["generation"], row["individual"], row["fitness"]) for row in csv.DictReader(f)]


def learn(learner, told=None, reverse=True):
    """Runs `learner` to its end on dirloco's simulation (5 s); its (batch, place, fitness)."""
    seen = []
    batch = 0
    while True:
        asked = learner.ask()
        if not asked:
            return seen
        results = [(c, dirloco.simulate(BODY, c.controller, 20.0, duration=5.0)) for c in asked]
        for c, e in (reversed(results) if reverse else results):
            learner.tell(c.id, e)
        seen += [(str(batch), str(i), repr(e.fitness) if e.fitness is not None else "") for i, (c, e) in enumerate(results)]
        batch += 1
        if told is not None and batch == told:
            return seen


@pytest.mark.parametrize("name", ["cmaes", "random", "hyperneat", "bo", "nsga2"])
def test_told_the_same_evaluations_a_learner_asks_what_the_command_line_asked(tmp_path, coordinator, name):
    population = 5 if name == "bo" else 4
    run(coordinator, "run", "gecko7", "--target", "20", "--seed", "7", "--learner", name, "--generations", "2", "--population", str(population), "--duration", "5", "--in-process", "--local-workers", "1", "--out", str(tmp_path))
    cli = evaluations(tmp_path / "gecko7_t20_s7" / "evaluations.csv")
    learner = dirloco.Learner(name, BODY, 20.0, seed=7, evolution={"population": population, "generations": 2})
    mine = learn(learner)
    assert [(g, i, float(f) if f else None) for g, i, f in cli] == [(g, i, float(f) if f else None) for g, i, f in mine]
    assert learner.evaluations == learner.budget == 2 * population


def test_population_and_generations_are_keywords_as_the_command_lines_flags():
    a = dirloco.Learner("cmaes", BODY, 20.0, seed=2, population=4, generations=2)
    b = dirloco.Learner("cmaes", BODY, 20.0, seed=2, **SMALL)
    assert a.budget == b.budget == 8
    assert learn(a) == learn(b)


def test_a_saved_learner_continues_exactly():
    whole = learn(dirloco.Learner("cmaes", BODY, 20.0, seed=3, **SMALL))
    first = dirloco.Learner("cmaes", BODY, 20.0, seed=3, **SMALL)
    half = learn(first, told=1)
    restored = dirloco.Learner.from_bytes(first.to_bytes(), BODY)
    assert (restored.name, restored.target_deg, restored.evaluations) == ("cmaes", 20.0, 4)
    rest = learn(restored)
    assert half + [(str(int(g) + 1), i, f) for g, i, f in rest] == whole


def test_a_fitness_of_ones_own_and_two_objectives_are_told():
    learner = dirloco.Learner("random", BODY, 20.0, seed=1, **SMALL)
    for k, c in enumerate(learner.ask()):
        learner.tell(c.id, float(k))
    assert learner.evaluations == 4
    nsga2 = dirloco.Learner("nsga2", BODY, 20.0, seed=1, **SMALL)
    for k, c in enumerate(nsga2.ask()):
        nsga2.tell(c.id, (-float(k), 10.0 * k))
    assert nsga2.evaluations == 4


def test_bad_tells_and_settings_are_refused():
    learner = dirloco.Learner("cmaes", BODY, 20.0, seed=1, **SMALL)
    asked = learner.ask()
    with pytest.raises(KeyError, match="no candidate 99"):
        learner.tell(99, 1.0)
    learner.tell(asked[0].id, 0.5)
    with pytest.raises(ValueError, match="told already"):
        learner.tell(asked[0].id, 0.5)
    with pytest.raises(ValueError, match="NaN"):
        learner.tell(asked[1].id, float("nan"))
    with pytest.raises(ValueError, match="not told yet"):
        learner.ask()
    with pytest.raises(TypeError, match="unexpected keyword argument 'populaton'"):
        dirloco.Learner("cmaes", BODY, 20.0, populaton=4)
    with pytest.raises(ValueError, match="no learner named"):
        dirloco.Learner("sgd", BODY, 20.0)
    with pytest.raises(ValueError, match="evolution.population"):
        dirloco.Learner("cmaes", BODY, 20.0, evolution={"population": 1})
    with pytest.raises(ValueError, match="not a saved learner"):
        dirloco.Learner.from_bytes(b"garbage", BODY)
