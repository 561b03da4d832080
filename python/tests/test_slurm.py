"""examples/python/slurm_cma.py as a lab submits it, on a real SLURM of two nodes
(tests/slurm-cluster.sh: slurmctld, and a slurmd per network namespace).

It needs root, network namespaces and Debian's slurmctld, slurmd, slurm-client and munge, so
it runs where DIRLOCO_SLURM_TESTS=1 says they are (.ci/run sets it after installing them);
elsewhere pytest reports it skipped. Where it is asked for, a cluster that cannot start fails it.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import ROOT

pytestmark = pytest.mark.skipif(os.environ.get("DIRLOCO_SLURM_TESTS") != "1", reason="needs root and SLURM: set DIRLOCO_SLURM_TESTS=1 (.ci/run does)")


def scontrol_field(env, job: str, name: str) -> str:
    shown = subprocess.run(["scontrol", "show", "job", "-o", job], env=env, capture_output=True, text=True).stdout
    for field in shown.split():
        if field.startswith(name + "="):
            return field.split("=", 1)[1]
    return ""


def test_pycma_in_the_batch_step_with_workers_on_both_nodes(tmp_path, worker):
    cluster = tmp_path / "slurm"
    up = subprocess.run([str(ROOT / "tests/slurm-cluster.sh"), "up", str(cluster), "2"], capture_output=True, text=True)
    try:
        assert up.returncode == 0, up.stdout + up.stderr
        # The job runs this interpreter: its folder first on PATH, as an activated venv's.
        env = dict(os.environ, SLURM_CONF=str(cluster / "slurm.conf"), PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}")
        best = tmp_path / "best.json"
        submitted = subprocess.run(
            ["sbatch", "--parsable", f"--output={tmp_path}/job.out", str(ROOT / "examples/python/slurm_cma.py"),
             "--evaluations", "30", "--population", "10", "--duration", "5", "--worker", worker, "--out", str(best)],
            env=env, cwd=ROOT, capture_output=True, text=True, check=True,
        )
        job = submitted.stdout.strip().split(";")[0]
        deadline = time.monotonic() + 300
        while scontrol_field(env, job, "JobState") not in ("COMPLETED", "FAILED", "CANCELLED", "TIMEOUT"):
            assert time.monotonic() < deadline, (tmp_path / "job.out").read_text()
            time.sleep(0.2)
        output = (tmp_path / "job.out").read_text()
        assert scontrol_field(env, job, "JobState") == "COMPLETED", output
        assert "best fitness" in output and "after 30 evaluations" in output, output
        # Both nodes' workers served it: two slots of one CPU each.
        assert "  2 slots" in output, output
        assert "serving worker=n1" in output and "serving worker=n2" in output, output
        controller = json.loads(best.read_text())
        assert controller, "the best controller is empty"
    finally:
        subprocess.run([str(ROOT / "tests/slurm-cluster.sh"), "down", str(cluster)], capture_output=True)
