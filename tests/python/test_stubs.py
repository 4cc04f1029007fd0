"""The type stubs (python/radiosity/_radiosity.pyi) match the compiled module."""

import subprocess
import sys

import pytest


def test_stubtest():
    pytest.importorskip("mypy")
    run = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "radiosity", "--concise"],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stdout + run.stderr


def test_examples_type_check(root):
    pytest.importorskip("mypy")
    examples = sorted(str(p) for p in (root / "examples" / "python").glob("*.py"))
    run = subprocess.run(
        [sys.executable, "-m", "mypy", "--ignore-missing-imports", *examples],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stdout + run.stderr
