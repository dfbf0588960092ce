"""The sources keep the project's layout: the Python passes ruff (pyproject.toml
[tool.ruff]) and the C++ is as clang-format lays it out (.clang-format, LAMMPS'
conventions). `make lint` and `make format` fix what these find."""
import glob
import os
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
BIN = os.path.dirname(sys.executable)


def test_python_passes_ruff():
    result = subprocess.run([os.path.join(BIN, "ruff"), "check", "python", "bench", "unittest/python"],
                            cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:]


def test_cpp_is_clang_formatted():
    files = sorted(glob.glob(os.path.join(ROOT, "src", "SPH-DI", "*.[ch]*")) +
                   glob.glob(os.path.join(ROOT, "unittest", "cpp", "*.cpp")))
    assert len(files) > 20
    result = subprocess.run([os.path.join(BIN, "clang-format"), "--dry-run", "-Werror", *files],
                            cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-3000:]
