#!/usr/bin/env bash
# The whole test suite, as CI runs it: the Rust workspace, then the Python package built and
# installed into a virtual environment (target/python-venv, git-ignored) and tested with pytest.
#   RADIOSITY_SKIP_RUST=1 bash scripts/test.sh    # only the Python part
set -euo pipefail
cd "$(dirname "$0")/.."

if [ -z "${RADIOSITY_SKIP_RUST:-}" ]; then
  echo "== cargo test --release --workspace"
  cargo test --release --workspace
fi

echo "== Python package (crates/radiosity-py) into target/python-venv"
PYTHON="${PYTHON:-python3}"
if ! command -v "$PYTHON" >/dev/null 2>&1; then
  echo "python3 is missing: the Python tests need Python 3.9 or newer" >&2
  exit 1
fi
VENV=target/python-venv
if [ ! -x "$VENV/bin/python" ]; then
  "$PYTHON" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --disable-pip-version-check "maturin>=1.9,<2" numpy pytest scipy tqdm mypy
# the same one-line install a user runs (maturin from the venv: no second download per run;
# its build hook calls `maturin` by name, so the venv's bin goes first on PATH)
export PATH="$PWD/$VENV/bin:$PATH"
"$VENV/bin/python" -m pip install -q --disable-pip-version-check --no-build-isolation ./crates/radiosity-py

echo "== pytest tests/python"
"$VENV/bin/python" -m pytest -q tests/python
