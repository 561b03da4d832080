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
    results = dirloco.run("gecko7", 20, tmp_path / "py", seed=4, cluster="pytest-run-py", **SMALL)
    folders = [r.folder for r in results]
    assert folders == [tmp_path / "py" / "gecko7_t20_s4"]
    run(coordinator, "run", "gecko7", "--target", "20", "--seed", "4", "--learner", "cmaes", "--generations", "2", "--population", "4", "--duration", "5", "--local-workers", "1", "--cluster", "pytest-run-cli", "--out", str(tmp_path / "cli"))
    cli = tmp_path / "cli" / "gecko7_t20_s4"
    for name in ("evaluations.csv", "config.toml", "best/controller.json"):
        assert (folders[0] / name).read_bytes() == (cli / name).read_bytes(), name
    assert untimed(folders[0] / "generations.csv") == untimed(cli / "generations.csv")
    # The figures and the replay page, as the command line attaches them.
    assert (folders[0] / "best" / "viewer.html").is_file()
    # The result is the folder's: its history is generations.csv, its best the stored best.
    result = results[0]
    with open(cli / "generations.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(result.history["generation"]) == [int(r["generation"]) for r in rows]
    assert list(result.history["best_fitness"]) == [float(r["best_fitness"]) for r in rows]
    assert result.history["evaluations"][-1] == 8 and not result.interrupted
    assert result.best_value == result.best_fitness == max(result.history["best_fitness"])
    assert result.best_controller.to_json() == dirloco.Controller.load(cli / "best/controller.json", dirloco.robot("gecko7")).to_json()
    again = dirloco.simulate(dirloco.robot("gecko7"), result.best_controller, 20, duration=5)
    assert again == result.best_evaluation and again.fitness == result.best_fitness
    # Resumed when finished, it changes nothing and gives the same result.
    resumed = dirloco.run("gecko7", 20, tmp_path / "py", seed=4, resume=True, cluster="pytest-run-py", **SMALL)[0]
    assert untimed(folders[0] / "generations.csv") == untimed(cli / "generations.csv")
    assert resumed.best_fitness == result.best_fitness
    # The report of the folder, as `coordinator report` writes it.
    assert dirloco.report(tmp_path / "py") == tmp_path / "py" / "report"
    assert (tmp_path / "py" / "report" / "index.html").is_file()


def test_a_refused_command_raises_the_command_lines_message(tmp_path):
    with pytest.raises(ValueError, match="target: NaN is not a finite number"):
        dirloco.run("gecko7", float("nan"), tmp_path, **SMALL)
    with pytest.raises(dirloco.CommandError, match="--target \\[400.0\\]: expected degrees in \\[-360, 360\\]"):
        dirloco.run("gecko7", 400, tmp_path, **SMALL)
    with pytest.raises(TypeError, match="run\\(\\) got an unexpected keyword argument 'generatons'"):
        dirloco.run("gecko7", 20, tmp_path, generatons=3)
    with pytest.raises(TypeError, match="evolve\\(\\) got an unexpected keyword argument 'bodys'"):
        dirloco.evolve(tmp_path, bodys=3)
    with pytest.raises(TypeError, match="population=.four.: invalid type"):
        dirloco.run("gecko7", 20, tmp_path, population="four")
    with pytest.raises(ValueError, match="rung `10y20`"):
        dirloco.evolve(tmp_path, rung="10y20")
    # One value where the flag repeats is a list of one: the address is checked, not the type.
    with pytest.raises(dirloco.CommandError, match="--in-process evaluates without Zenoh"):
        dirloco.run("gecko7", 20, tmp_path, listen="tcp/127.0.0.1:0", in_process=True)
    with pytest.raises(dirloco.CommandError, match="--local-workers 0 needs --listen"):
        dirloco.run("gecko7", 20, tmp_path, local_workers=0)
    with pytest.raises(dirloco.CommandError, match="no built-in robot and no file named `no/such/robot.yaml`"):
        dirloco.run("no/such/robot.yaml", 20, tmp_path, **SMALL)
    with pytest.raises(dirloco.CommandError, match="the key starts with experiment. or profile."):
        dirloco.run("gecko7", 20, tmp_path, set={"evolution.bodies": 3}, **SMALL)
    # Nothing was written for a refused command.
    assert list(tmp_path.iterdir()) == []


def test_an_evolution_from_python_is_the_command_lines(tmp_path, coordinator):
    tiny = dict(bodies=4, offspring=2, body_generations=2, infancy_evaluations=4, duration=2, learner="random")
    result = dirloco.evolve(tmp_path / "py", target=20, seed=3, local_workers=2, cluster="pytest-evolve-py", **tiny)
    out = result.folder
    assert out == tmp_path / "py"
    flags = [f"--{k.replace('_', '-')}={v}" for k, v in tiny.items()]
    run(coordinator, "evolve", "--target", "20", "--seed", "3", *flags, "--local-workers", "1", "--cluster", "pytest-evolve-cli", "--out", str(tmp_path / "cli"))
    for name in ("bodies.csv", "generations.csv"):
        assert untimed(out / name) == untimed(tmp_path / "cli" / name), name
    assert (out / "evolve.toml").read_text() == (tmp_path / "cli" / "evolve.toml").read_text()
    # The result is the folder's: generations.csv and bodies.csv as columns, best/body.json.
    with open(out / "generations.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(result.history["best_fitness"]) == [float(r["best_fitness"]) for r in rows]
    with open(out / "bodies.csv", newline="") as f:
        bodies = list(csv.DictReader(f))
    assert result.generations == 2 and list(result.bodies["id"]) == [float(b["id"]) for b in bodies]
    assert result.best_fitness == float(rows[-1]["best_fitness"]) == result.best_value
    assert result.best_body == dirloco.load_robot(out / "best" / "body.json")
    assert result.best_controller is not None and (out / "best" / "viewer.html").is_file()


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
    result = dirloco.suite(tmp_path / "small.toml", tmp_path / "py", local_workers=2, cluster="pytest-suite-py")
    out = result.folder
    assert out == tmp_path / "py" and [r.name for r in result.runs] == ["gecko7_t-20_s5", "gecko7_t20_s5"]
    run(coordinator, "suite", str(tmp_path / "small.toml"), "--local-workers", "1", "--cluster", "pytest-suite-cli", "--out", str(tmp_path / "cli"))
    assert len(same_runs(out, tmp_path / "cli")) == 2


def test_a_relearning_from_python_is_the_command_lines(tmp_path, coordinator):
    tiny = dict(seeds="1-2", infancy_evaluations=4, duration=2, learner="random")
    result = dirloco.relearn(tmp_path / "py", robot=["gecko7", "babyA"], local_workers=2, cluster="pytest-relearn-py", **tiny)
    out = result.folder
    assert (out / "relearn.md").is_file() and len(result.runs) == 4
    assert sorted(set(result.table["body"])) == ["babyA", "gecko7"] and len(result.table["seed"]) == 4
    flags = [f"--{k.replace('_', '-')}={v}" for k, v in tiny.items()]
    run(coordinator, "relearn", "--robot", "gecko7", "--robot", "babyA", *flags, "--local-workers", "1", "--cluster", "pytest-relearn-cli", "--out", str(tmp_path / "cli"))
    assert len(same_runs(out, tmp_path / "cli")) == 4


def test_a_listening_port_of_zero_is_told_in_the_folder(tmp_path):
    # listen="tcp/127.0.0.1:0": any free port, written to OUT/listening as the command line does
    # (a job script reads it); the local workers still evaluate the run.
    options = dict(SMALL, generations=1)
    result = dirloco.run("gecko7", 20, tmp_path, seed=4, listen="tcp/127.0.0.1:0", cluster="pytest-port-zero", **options)[0]
    told = (tmp_path / "listening").read_text().strip()
    host, port = told.rsplit(":", 1)
    assert host == "tcp/127.0.0.1" and int(port) > 0, told
    assert result.history["evaluations"][-1] == 4
    # A Cluster says where it listens too.
    with dirloco.Cluster(listen="tcp/127.0.0.1:0", local_workers=1, cluster="pytest-port-zero-cluster") as cluster:
        (endpoint,) = cluster.listening
        assert endpoint.startswith("tcp/127.0.0.1:") and not endpoint.endswith(":0"), endpoint
    with dirloco.Cluster(local_workers=1, cluster="pytest-no-listen") as cluster:
        assert cluster.listening == []
