"""One evaluation equals `worker simulate` bit for bit; a batch on the cluster equals the same
evaluations one by one, on local workers and on a `worker serve` process."""

import concurrent.futures
import json
import os
import socket
import subprocess
import threading
import time

import numpy as np
import pytest

import dirloco
from conftest import run

NINE = dirloco.robots()


def worker_simulate(worker, tmp_path, robot, target, *controller):
    out = tmp_path / f"{robot}_{target}"
    run(worker, "simulate", robot, "--target", str(target), *controller, "--out", str(out))
    trajectory = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1, ndmin=2)
    return trajectory, json.loads((out / "result.json").read_text())


def same_as_worker(evaluation, trajectory, result):
    assert np.array_equal(evaluation.trajectory, trajectory)
    assert evaluation.valid == result["valid"]
    assert evaluation.fitness == result["fitness"]
    assert evaluation.delta_deg == result["delta_deg"]
    assert evaluation.dist_projection_m == result["dist_projection"]
    assert evaluation.length_tra_m == result["length_tra"]
    assert evaluation.penalty == result["penalty"]


@pytest.mark.parametrize("name", NINE)
def test_simulate_is_worker_simulate_bit_for_bit(worker, tmp_path, name):
    body = dirloco.robot(name)
    evaluation = dirloco.simulate(body, dirloco.Controller.random(body, 3), target_deg=-20.0)
    same_as_worker(evaluation, *worker_simulate(worker, tmp_path, name, -20.0, "--seed", "3"))
    assert evaluation.trajectory.shape[1] == 5 and evaluation.sim_seconds == 60.0


def test_a_vector_controller_through_its_file_is_the_same(worker, tmp_path):
    body = dirloco.robot("babyA")
    c = dirloco.Controller.from_vector(body, np.random.default_rng(5).uniform(-1, 1, body.controller_size))
    c.save(tmp_path / "c.json")
    same_as_worker(dirloco.simulate(body, c, 40.0), *worker_simulate(worker, tmp_path, "babyA", 40.0, "--controller", str(tmp_path / "c.json")))


def test_simulate_releases_the_gil():
    body = dirloco.robot("spider9")
    c = dirloco.Controller.random(body, 1)
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(1)
            done.wait(0.001)

    t = threading.Thread(target=count)
    t.start()
    dirloco.simulate(body, c, duration=10.0)
    done.set()
    t.join()
    # Held, the other thread would not have run at all during the simulation.
    assert len(ticks) > 20


def batch():
    items = []
    for i, name in enumerate(["spider9", "gecko7", "babyB", "spider9", "gecko12"]):
        body = dirloco.robot(name)
        items.append((body, dirloco.Controller.random(body, 10 + i), [-40.0, 0.0, 20.0, 40.0, -20.0][i]))
    return items


def test_a_batch_on_two_local_workers_equals_one_by_one():
    items = batch()
    alone = [dirloco.simulate(b, c, t, duration=20.0) for b, c, t in items]
    seen = []
    with dirloco.Cluster(local_workers=2, cluster="pytest-local") as cluster:
        together = cluster.evaluate(items, duration=20.0, progress=lambda done, total: seen.append((done, total)))
        assert cluster.evaluate([], duration=20.0) == []
        later = cluster.evaluate_async(items[:2], duration=20.0).result(timeout=120)
    assert [e.same_bits(a) for e, a in zip(together, alone)] == [True] * len(items)
    assert [e.same_bits(a) for e, a in zip(later, alone[:2])] == [True, True]
    assert seen[-1] == (len(items), len(items))
    assert [e.target_deg for e in together] == [t for _, _, t in items]


def test_cancelling_an_async_batch_calls_it_off():
    body = dirloco.robot("spider9")
    items = [(body, dirloco.Controller.random(body, 100 + i), 20.0) for i in range(60)]
    with dirloco.Cluster(local_workers=1, cluster="pytest-cancel") as cluster:
        future = cluster.evaluate_async(items, duration=20.0)
        assert not future.running() and not future.done(), "pending while the batch runs"
        time.sleep(0.5)
        assert future.cancel() is True
        assert future.cancelled()
        with pytest.raises(concurrent.futures.CancelledError):
            future.result(timeout=1)
        # The batch is off: a new one is served at once, not after the 60.
        started = time.monotonic()
        after = cluster.evaluate(items[:1], duration=2.0)
        assert len(after) == 1 and time.monotonic() - started < 30
        done = cluster.status()["completed"]
    assert done < 30, f"{done} evaluations ran: the cancelled batch went on"
    # A batch that is not cancelled still gives its results.
    with dirloco.Cluster(local_workers=1, cluster="pytest-cancel-2") as cluster:
        future = cluster.evaluate_async(items[:2], duration=2.0)
        results = future.result(timeout=120)
        assert len(results) == 2 and future.done() and not future.cancel()


def test_a_bad_batch_names_the_item():
    body = dirloco.robot("spider9")
    with dirloco.Cluster(local_workers=1, cluster="pytest-bad") as cluster:
        with pytest.raises(TypeError, match=r"batch\[1\]"):
            cluster.evaluate([(body, dirloco.Controller.random(body, 1), 0.0), ("spider9", None, 0.0)])
        with pytest.raises(dirloco.ControllerError, match=r"batch\[0\].*does not fit robot gecko7"):
            cluster.evaluate([(dirloco.robot("gecko7"), dirloco.Controller.random(body, 1), 0.0)])
    with pytest.raises(dirloco.EvaluationError, match="closed"):
        cluster.evaluate([(body, dirloco.Controller.random(body, 1), 0.0)])


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_cluster_against_a_worker_serve_process(worker):
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    items = batch()[:3]
    alone = [dirloco.simulate(b, c, t, duration=20.0) for b, c, t in items]
    # Every remote result checked here: a wrong one would be replaced, so compare counts too.
    with dirloco.Cluster(listen=endpoint, cluster="pytest-remote", verify_share=1.0) as cluster:
        serve = subprocess.Popen([worker, "serve", "--connect", endpoint, "--cluster", "pytest-remote", "--slots", "2"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        try:
            assert cluster.wait_for_workers(2, timeout=60) >= 2
            together = cluster.evaluate(items, duration=20.0)
            status = cluster.status()
        finally:
            serve.terminate()
            serve.wait(timeout=30)
    assert [e.same_bits(a) for e, a in zip(together, alone)] == [True] * len(items)
    assert status["mismatches"] == 0 and status["verified"] >= len(items) and status["completed"] >= len(items)


def test_a_cluster_and_a_worker_serve_meet_when_neither_names_the_cluster(worker):
    # Both sides' default key space is the same: a Cluster with only `listen` serves a plain
    # `worker serve --connect`, as the README's first remote example does.
    with dirloco.Cluster(listen="tcp/127.0.0.1:0", verify_share=0.0) as cluster:
        (endpoint,) = cluster.listening
        serve = subprocess.Popen([worker, "serve", "--connect", endpoint, "--slots", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        try:
            assert cluster.wait_for_workers(1, timeout=60) >= 1
            body, controller, target = batch()[0]
            (result,) = cluster.evaluate([(body, controller, target)], duration=5.0)
            status = cluster.status()
        finally:
            serve.terminate()
            serve.wait(timeout=30)
    assert result.same_bits(dirloco.simulate(body, controller, target, duration=5.0))
    assert status["completed"] >= 1


CTRL_C = """
import signal, sys, time, dirloco
# A shell's background job (nohup ... &, as CI may run) starts with SIGINT ignored, and Python
# keeps an ignored SIGINT ignored: the handler a terminal's Python has, set here.
signal.signal(signal.SIGINT, signal.default_int_handler)
body = dirloco.robot("spider17")
batch = [(body, dirloco.Controller.random(body, i), 0.0) for i in range(40)]
with dirloco.Cluster(local_workers=1, cluster="pytest-ctrl-c") as cluster:
    print("started", flush=True)
    try:
        cluster.evaluate(batch)
    except KeyboardInterrupt:
        print("interrupted", cluster.status()["completed"], flush=True)
        # The cluster stays usable after the batch was called off.
        print("after", len(cluster.evaluate(batch[:1], duration=2.0)), flush=True)
"""


def test_ctrl_c_stops_a_batch_cleanly_and_the_cluster_goes_on():
    child = subprocess.Popen([os.sys.executable, "-c", CTRL_C], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "started"
    import signal
    import time

    time.sleep(1.5)
    sent = time.monotonic()
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=120)
    assert child.returncode == 0, err
    lines = out.split("\n")
    # Forty 60 s evaluations on one slot take far longer: the queued ones were dropped.
    assert lines[0].startswith("interrupted") and int(lines[0].split()[1]) < 10, out
    assert lines[1] == "after 1", out
    assert time.monotonic() - sent < 60
