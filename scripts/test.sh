#!/usr/bin/env bash
# The whole test suite, as CI runs it: the Rust workspace, then the Python package built and
# installed into a virtual environment (target/python-venv, git-ignored) and tested with pytest,
# then the browser viewer end to end in headless Chromium (web/tests/e2e.mjs).
#   RADIOSITY_SKIP_RUST=1 bash scripts/test.sh    # without the Rust tests
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== the core's module import graph has no loops (scripts/check_imports.py) (at ${SECONDS} s)"
"${PYTHON:-python3}" scripts/check_imports.py

if [ -z "${RADIOSITY_SKIP_RUST:-}" ]; then
  echo "== cargo test --release --workspace (at ${SECONDS} s)"
  cargo test --release --workspace
fi

echo "== Python package (crates/radiosity-py) into target/python-venv (at ${SECONDS} s)"
PYTHON="${PYTHON:-python3}"
if ! command -v "$PYTHON" >/dev/null 2>&1; then
  echo "python3 is missing: the Python tests need Python 3.9 or newer" >&2
  exit 1
fi
VENV=target/python-venv
if [ ! -x "$VENV/bin/python" ]; then
  "$PYTHON" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --disable-pip-version-check "maturin>=1.9,<2" numpy pytest pytest-xdist scipy tqdm mypy
# the wheel is built by maturin from crates/radiosity-py alone: with the workspace's features in
# every shared dependency it reuses the core compiled above instead of compiling it again
"$VENV/bin/python" scripts/check_features.py
# the same one-line install a user runs (maturin from the venv: no second download per run;
# its build hook calls `maturin` by name, so the venv's bin goes first on PATH)
export PATH="$PWD/$VENV/bin:$PATH"
# with the extra [distributed] (dask, distributed, scipy from PyPI), so radiosity.distributed's
# tests run on a real LocalCluster
"$VENV/bin/python" -m pip install -q --disable-pip-version-check --no-build-isolation "./crates/radiosity-py[distributed]"

echo "== pytest tests/python (at ${SECONDS} s)"
# no __pycache__ beside the tests (pytest.ini turns off .pytest_cache): the tests write only
# into their temporary folders; RADIOSITY_NO_SKIPS (tests/python/conftest.py): a skipped test
# fails the run, every optional dependency is installed above; two processes (pytest-xdist):
# much of a test is start-up (LocalClusters, subprocesses), 45 s serially against 25 s
RADIOSITY_NO_SKIPS=1 PYTHONDONTWRITEBYTECODE=1 "$VENV/bin/python" -m pytest -q -n 2 tests/python

echo "== viewer end to end in headless Chromium (web/tests/e2e.mjs) (at ${SECONDS} s)"
if ! command -v node >/dev/null 2>&1; then
  echo "node is missing: the viewer needs Node.js 20 or newer (https://nodejs.org)" >&2
  exit 1
fi
CHROMIUM="${CHROMIUM:-$(command -v chromium || command -v chromium-browser || true)}"
if [ -z "$CHROMIUM" ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "installing Debian's chromium for the browser test"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
    CHROMIUM=/usr/bin/chromium
  else
    echo "chromium is missing: install it (Debian: apt-get install chromium) or set CHROMIUM=/path/to/chrome" >&2
    exit 1
  fi
fi
export CHROMIUM
# the binary embeds the page built from web/ (build.rs runs npm ci and vite); the same command
# and features as the Rust tests above, so this builds nothing when they ran (a plain `cargo
# build -p radiosity-cli` would unify other features and rebuild half the dependencies)
cargo test --release --workspace --no-run
(cd web && { [ -d node_modules ] || npm ci --no-audit --no-fund --loglevel=error; })
# the criterion benches (crates/radiosity-bench, which `cargo test` does not build) must still
# compile: built beside the browser test, which leaves a core mostly idle
BENCH_LOG="$(mktemp)"
cargo test --release --workspace --bench cornell --bench bvh --no-run >"$BENCH_LOG" 2>&1 &
BENCH_PID=$!
trap 'kill "$BENCH_PID" 2>/dev/null || true; rm -f "$BENCH_LOG"' EXIT
node web/tests/e2e.mjs
echo "== the criterion benches compile (at ${SECONDS} s)"
if ! wait "$BENCH_PID"; then
  cat "$BENCH_LOG" >&2
  exit 1
fi
