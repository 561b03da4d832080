"""dirloco's own work from Python writes the folders the command line writes."""

import csv

import pytest

import dirloco
from conftest import run

SMALL = dict(learner="cmaes", generations=2, population=4, duration=5, local_workers=2)


def untimed(path):
    """A CSV's rows without the columns that time the work."""
    with open(path, newline="") as f:
        return [{k: v for k, v in row.items() if k not in ("wall_seconds", "learner_seconds")} for row in csv.DictReader(f)]


def test_a_run_from_python_is_the_command_lines(tmp_path, coordinator):
    folders = dirloco.run("gecko7", 20, tmp_path / "py", seed=4, cluster="pytest-run-py", **SMALL)
    assert folders == [tmp_path / "py" / "gecko7_t20_s4"]
    run(coordinator, "run", "gecko7", "--target", "20", "--seed", "4", "--learner", "cmaes", "--generations", "2", "--population", "4", "--duration", "5", "--local-workers", "1", "--cluster", "pytest-run-cli", "--out", str(tmp_path / "cli"))
    cli = tmp_path / "cli" / "gecko7_t20_s4"
    for name in ("evaluations.csv", "config.toml", "best/controller.json"):
        assert (folders[0] / name).read_bytes() == (cli / name).read_bytes(), name
    assert untimed(folders[0] / "generations.csv") == untimed(cli / "generations.csv")
    # The figures and the replay page, as the command line attaches them.
    assert (folders[0] / "best" / "viewer.html").is_file()
    # Resumed when finished, it changes nothing.
    dirloco.run("gecko7", 20, tmp_path / "py", seed=4, resume=True, cluster="pytest-run-py", **SMALL)
    assert untimed(folders[0] / "generations.csv") == untimed(cli / "generations.csv")


def test_a_refused_command_raises_the_command_lines_message(tmp_path, capsys):
    with pytest.raises(dirloco.CommandError, match="--target"):
        dirloco.run("gecko7", float("nan"), tmp_path, **SMALL)
    with pytest.raises(dirloco.CommandError, match="unexpected argument '--no-such-flag'"):
        dirloco.coordinator("run", "gecko7", "--target", "20", "--out", tmp_path, "--no-such-flag")
    with pytest.raises(dirloco.CommandError, match="no built-in robot and no file named `no/such/robot.yaml`"):
        dirloco.run("no/such/robot.yaml", 20, tmp_path, **SMALL)
    assert dirloco.coordinator("run", "--help") == 0
    assert "--learner" in capsys.readouterr().out


def test_an_evolution_from_python_is_the_command_lines(tmp_path, coordinator):
    tiny = dict(bodies=4, offspring=2, body_generations=2, infancy_evaluations=4, duration=2, learner="random")
    out = dirloco.evolve(tmp_path / "py", target=20, seed=3, local_workers=2, cluster="pytest-evolve-py", **tiny)
    assert out == tmp_path / "py"
    flags = [f"--{k.replace('_', '-')}={v}" for k, v in tiny.items()]
    run(coordinator, "evolve", "--target", "20", "--seed", "3", *flags, "--local-workers", "1", "--cluster", "pytest-evolve-cli", "--out", str(tmp_path / "cli"))
    for name in ("bodies.csv", "generations.csv"):
        assert untimed(out / name) == untimed(tmp_path / "cli" / name), name
    assert (out / "evolve.toml").read_text() == (tmp_path / "cli" / "evolve.toml").read_text()


def same_runs(a, b):
    """Every run's evaluations.csv under folders a and b, by relative path: equal and not none."""
    files = sorted(p.relative_to(a) for p in a.rglob("evaluations.csv"))
    assert files and files == sorted(p.relative_to(b) for p in b.rglob("evaluations.csv"))
    for name in files:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    return files


SUITE = """
[suite]
robots = ["gecko7"]
targets = [-20.0, 20.0]
repeats = 1
first_seed = 5

[experiment.evolution]
population = 4
generations = 2

[profile.timing]
duration_seconds = 3.0
"""


def test_a_suite_from_python_is_the_command_lines(tmp_path, coordinator):
    (tmp_path / "small.toml").write_text(SUITE)
    out = dirloco.suite(tmp_path / "small.toml", tmp_path / "py", local_workers=2, cluster="pytest-suite-py")
    assert out == tmp_path / "py"
    run(coordinator, "suite", str(tmp_path / "small.toml"), "--local-workers", "1", "--cluster", "pytest-suite-cli", "--out", str(tmp_path / "cli"))
    assert len(same_runs(out, tmp_path / "cli")) == 2


def test_a_relearning_from_python_is_the_command_lines(tmp_path, coordinator):
    tiny = dict(seeds="1-2", infancy_evaluations=4, duration=2, learner="random")
    out = dirloco.relearn(tmp_path / "py", robot=["gecko7", "babyA"], local_workers=2, cluster="pytest-relearn-py", **tiny)
    assert (out / "relearn.md").is_file()
    flags = [f"--{k.replace('_', '-')}={v}" for k, v in tiny.items()]
    run(coordinator, "relearn", "--robot", "gecko7", "--robot", "babyA", *flags, "--local-workers", "1", "--cluster", "pytest-relearn-cli", "--out", str(tmp_path / "cli"))
    assert len(same_runs(out, tmp_path / "cli")) == 4
