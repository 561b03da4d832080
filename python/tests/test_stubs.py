"""The stubs say what the native module is, and the package and examples type-check with them."""

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def mypy(tmp_path, *args):
    # From a scratch folder, so that `dirloco` is the installed package (with its native
    # module), not the source folder beside the tests.
    out = subprocess.run([sys.executable, "-m", *args], cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


def test_the_stubs_match_the_native_module(tmp_path):
    # Every name, signature and class of dirloco._dirloco against _dirloco.pyi.
    assert "Success" in mypy(tmp_path, "mypy.stubtest", "dirloco")


def test_the_package_and_the_examples_type_check(tmp_path):
    # cma and matplotlib ship no types: their calls are not checked, dirloco's are.
    files = [str(REPO / "python" / "dirloco"), str(REPO / "examples" / "python")]
    assert "Success" in mypy(tmp_path, "mypy", "--ignore-missing-imports", "--cache-dir", str(tmp_path / "cache"), *files)
