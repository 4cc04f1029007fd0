"""Every script in examples/python runs (quick settings) and writes what it says."""

import subprocess
import sys

import pytest

EXPECTED = {
    "cornell.py": ["cornell.png", "cornell.pfm"],
    "modeling.py": ["modeling.png", "modeling.toml"],
    "viewfactors.py": ["pyramid-F.npz"],
}


def test_every_example_is_listed(root):
    assert sorted(p.name for p in (root / "examples" / "python").glob("*.py")) == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_example_runs(root, tmp_path, name):
    script = root / "examples" / "python" / name
    run = subprocess.run([sys.executable, script, tmp_path, "--quick"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    for f in EXPECTED[name]:
        assert (tmp_path / f).stat().st_size > 0, f


def test_readme_example_runs(root, monkeypatch):
    text = (root / "README.md").read_text()
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    assert len(code.strip().splitlines()) == 5
    monkeypatch.chdir(root)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    assert namespace["image"].shape == (256, 256, 3)
