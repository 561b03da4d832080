"""Bodies and controllers: the nine robots, robot files, the genotype's operators, the
direct encoding, and bad input refused with a message that says what and where."""

import json

import numpy as np
import pytest

import dirloco

NINE = ["spider9", "spider13", "spider17", "gecko7", "gecko12", "gecko17", "babyA", "babyB", "babyC"]


def test_the_nine_robots_are_there_with_their_hinges_and_couplings():
    assert dirloco.robots() == NINE
    spider = dirloco.robot("spider9")
    assert spider.name == "spider9" and len(spider) == 17 and len(spider.hinges) == 8
    assert spider.modules[0]["type"] == "Core" and spider.modules[0]["parent"] is None
    assert all(m["parent"] is not None for m in spider.modules[1:])
    # The direct encoding: 5 numbers per hinge, 2 per coupled pair.
    assert spider.controller_size == 5 * len(spider.hinges) + 2 * len(spider.couplings)
    assert len(dirloco.Controller.parameter_names(spider)) == spider.controller_size
    d = spider.descriptors
    assert d["modules"] == 17 and d["hinges"] == 8 and d["limbs"] == 4


def test_a_body_goes_through_json_and_a_file_unchanged(tmp_path):
    for name in NINE:
        body = dirloco.robot(name)
        again = dirloco.body_from_json(body.to_json())
        assert again == body
        body.save(tmp_path / f"{name}.json")
        assert dirloco.load_robot(tmp_path / f"{name}.json") == body


def test_the_revolve_yaml_files_load_as_the_built_in_robots():
    from conftest import ROOT

    for name in NINE:
        path = ROOT / "protocol" / "tests" / "data" / "revolve" / f"{name}.yaml"
        assert dirloco.load_robot(path).hinges == dirloco.robot(name).hinges, name


def test_random_mutated_and_crossed_bodies_are_valid_and_reproducible():
    limits = dirloco.BodyLimits(max_modules=20, max_hinges=10)
    for seed in range(30):
        a = dirloco.random_body(seed, limits)
        assert a == dirloco.random_body(seed, limits)
        assert 2 <= len(a) <= 20 and 1 <= len(a.hinges) <= 10
        m = a.mutate(seed)
        assert m == a.mutate(seed) and len(m.hinges) >= 1
        c = dirloco.crossover(a, dirloco.random_body(seed + 1000), seed)
        assert c == dirloco.crossover(a, dirloco.random_body(seed + 1000), seed)
        # Every body made is one the simulator takes.
        dirloco.Controller.from_vector(c, np.zeros(c.controller_size))


def test_the_random_body_is_coordinators_random_body(tmp_path, coordinator):
    from conftest import run

    run(coordinator, "random-body", "--seed", "7", "--out", str(tmp_path / "random_s7.json"))
    assert dirloco.load_robot(tmp_path / "random_s7.json") == dirloco.random_body(7)


def test_a_controller_file_round_trips(tmp_path):
    body = dirloco.robot("gecko7")
    x = np.random.default_rng(1).uniform(-1, 1, body.controller_size)
    c = dirloco.Controller.from_vector(body, x)
    c.save(tmp_path / "c.json")
    assert dirloco.Controller.load(tmp_path / "c.json", body).to_json() == c.to_json()
    assert c.hinges == body.hinges
    # Lists and integer arrays are vectors too; the bounds -1 and 1 are inside.
    assert dirloco.Controller.from_vector(body, [0] * body.controller_size).to_json() == dirloco.Controller.from_vector(body, np.zeros(body.controller_size)).to_json()
    assert dirloco.Controller.from_vector(body, [1] * body.controller_size).to_json() == dirloco.Controller.from_vector(body, np.ones(body.controller_size)).to_json()
    dirloco.Controller.from_vector(body, -np.ones(body.controller_size))


def test_bad_input_is_refused_with_what_and_where(tmp_path):
    body = dirloco.robot("spider9")
    with pytest.raises(dirloco.BodyError, match=r"no built-in robot `spider10`.*spider9"):
        dirloco.robot("spider10")
    with pytest.raises(dirloco.BodyError, match="no such file"):
        dirloco.load_robot(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("body:\n  id: Core\n  type: Core\n  children:\n    0:\n      id: Leg\n      type: Wing\n")
    with pytest.raises(dirloco.BodyError, match=r"bad.yaml.*Leg.*unknown module type `Wing`"):
        dirloco.load_robot(bad)
    malformed = tmp_path / "malformed.yaml"
    malformed.write_text("body: [unclosed\n")
    with pytest.raises(dirloco.BodyError, match="malformed.yaml.*not valid YAML"):
        dirloco.load_robot(malformed)
    with pytest.raises(dirloco.BodyError, match="not a valid body"):
        dirloco.body_from_json("{}", "mine.json")
    with pytest.raises(dirloco.ControllerError, match=r"has 3 numbers, but robot spider9's controller has \d+"):
        dirloco.Controller.from_vector(body, [0.1, 0.2, 0.3])
    x = np.zeros(body.controller_size)
    x[4] = np.nan
    with pytest.raises(dirloco.ControllerError, match=r"x\[4\] \(.*bias_o\) is NaN"):
        dirloco.Controller.from_vector(body, x)
    x = np.zeros(body.controller_size)
    x[2] = 1e9
    with pytest.raises(dirloco.ControllerError, match=r"x\[2\] \(.*\) is 1000000000: every number must be in \[-1, 1\]"):
        dirloco.Controller.from_vector(body, x)
    x[2] = -1.0000001
    with pytest.raises(dirloco.ControllerError, match=r"x\[2\]"):
        dirloco.Controller.from_vector(body, x)
    x[2] = -1.0
    dirloco.Controller.from_vector(body, x)
    with pytest.raises(dirloco.ControllerError, match="does not fit robot gecko7"):
        dirloco.simulate(dirloco.robot("gecko7"), dirloco.Controller.from_vector(body, np.zeros(body.controller_size)))
    broken = tmp_path / "broken.json"
    broken.write_text(json.dumps({"oscillators": "no"}))
    with pytest.raises(dirloco.ControllerError, match="broken.json: not a valid controller file"):
        dirloco.Controller.load(broken, body)
    with pytest.raises(dirloco.BodyError, match="body limits"):
        dirloco.random_body(1, dirloco.BodyLimits(max_modules=1))
    # Limits past what the simulator is meant for are refused at once, with the bound.
    with pytest.raises(ValueError, match="at most 100 modules and 48 hinges"):
        dirloco.BodyLimits(10**6, 10**6)
    with pytest.raises(ValueError, match="max_modules 1000"):
        dirloco.BodyLimits(1000, 16)
    with pytest.raises(dirloco.EvaluationError, match=r"target_deg NaN: expected degrees in \[-360, 360\]"):
        dirloco.simulate(body, dirloco.Controller.random(body, 1), target_deg=float("nan"))
    with pytest.raises(dirloco.EvaluationError, match="sim profile"):
        dirloco.simulate(body, dirloco.Controller.random(body, 1), duration=-1.0)


def test_help_shows_the_docstrings():
    assert "direct encoding" in dirloco.Controller.from_vector.__doc__
    assert "bit for bit" in dirloco.simulate.__doc__
    assert "Cluster(local_workers=2)" in dirloco.Cluster.__doc__


def test_a_vector_with_strides_is_a_vector():
    body = dirloco.robot("spider9")
    m = np.random.default_rng(2).uniform(-1, 1, (body.controller_size, 3))
    assert dirloco.Controller.from_vector(body, m[:, 1]).to_json() == dirloco.Controller.from_vector(body, m[:, 1].copy()).to_json()
    # A matrix is no vector: numpy's conversion says so.
    with pytest.raises(TypeError, match="dimensionality mismatch"):
        dirloco.Controller.from_vector(body, m)


def test_bodies_controllers_and_evaluations_pickle_and_compare():
    """multiprocessing, joblib and Ray carry objects by pickle; an Evaluation compares with ==."""
    import multiprocessing
    import pickle

    body = dirloco.robot("spider9")
    again = pickle.loads(pickle.dumps(body))
    assert again == body and again.to_json() == body.to_json() and again.name == "spider9"
    controller = dirloco.Controller.random(body, 3)
    copy = pickle.loads(pickle.dumps(controller))
    assert copy.to_json() == controller.to_json() and copy.hinges == controller.hinges
    first = dirloco.simulate(body, controller, target_deg=20, duration=2.0)
    second = dirloco.simulate(again, copy, target_deg=20, duration=2.0)
    assert first == second and not (first != second)
    assert first != dirloco.simulate(body, controller, target_deg=-20, duration=2.0), "another target"
    assert first != "an evaluation"
    with pytest.raises(TypeError):
        hash(first)
    # Through a process pool, as a user would parallelise on one machine.
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        names = pool.map(_name_and_size, [body, dirloco.robot("gecko7")])
    assert names == [("spider9", body.controller_size), ("gecko7", dirloco.robot("gecko7").controller_size)]


def _name_and_size(body):
    return body.name, body.controller_size
