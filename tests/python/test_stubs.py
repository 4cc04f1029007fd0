"""The type stubs (python/radiosity/_radiosity.pyi) match the compiled module.

mypy runs in the test's temporary folder with its cache there (it writes `.mypy_cache` into
the current directory otherwise: the repository)."""

import importlib.util
import os
import subprocess
import sys

import pytest


def mypy(args, tmp_path):
    env = {**os.environ, "MYPY_CACHE_DIR": str(tmp_path / "mypy-cache")}
    return subprocess.run(
        [sys.executable, "-m", *args], capture_output=True, text=True, cwd=tmp_path, env=env
    )


def test_stubtest(tmp_path):
    pytest.importorskip("mypy")
    args = ["mypy.stubtest", "radiosity", "--concise"]
    if importlib.util.find_spec("dask") is None:
        # radiosity.distributed needs Dask, an optional extra: without it, it cannot be imported
        allow = tmp_path / "allowlist.txt"
        allow.write_text("radiosity.distributed\n")
        args += ["--allowlist", str(allow), "--ignore-unused-allowlist"]
    run = mypy(args, tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr


def test_examples_type_check(root, tmp_path):
    pytest.importorskip("mypy")
    examples = sorted(str(p) for p in (root / "examples" / "python").glob("*.py"))
    run = mypy(["mypy", "--ignore-missing-imports", *examples], tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr
