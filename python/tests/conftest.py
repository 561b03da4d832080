"""Shared fixtures: the `worker` binary the bit-identity tests compare against."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def binary(name: str) -> str:
    """A binary of this clone (`worker`, `coordinator`): $DIRLOCO_WORKER or
    $DIRLOCO_COORDINATOR, else target/{ci,release,debug}/NAME under $CARGO_TARGET_DIR or the
    clone. A missing binary fails the test (build it with the README's test command or `cargo
    build --release`), never skips it."""
    named = os.environ.get(f"DIRLOCO_{name.upper()}")
    if named:
        return named
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for profile in ("ci", "release", "debug"):
        candidate = target / profile / name
        if candidate.is_file():
            return str(candidate)
    found = shutil.which(name)
    if found:
        return found
    pytest.fail(f"no {name} binary under {target}/{{ci,release,debug}}/ and none named by DIRLOCO_{name.upper()}: build the workspace first")


@pytest.fixture(scope="session")
def worker() -> str:
    return binary("worker")


@pytest.fixture(scope="session")
def coordinator() -> str:
    return binary("coordinator")


def run(*args: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(list(args), check=True, capture_output=True, text=True, **kwargs)
