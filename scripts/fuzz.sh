#!/usr/bin/env bash
# Runs the libFuzzer targets of fuzz/ (cargo fuzz, AddressSanitizer on nightly Rust) for SECONDS
# each, one after another, and prints what each did: inputs run, seconds, crashes. New inputs go
# to fuzz/work/<target>/ (git-ignored), the kept corpus in fuzz/corpus/<target>/ is only read; a
# crash stops that target and leaves its input in fuzz/artifacts/<target>/: copy it into
# fuzz/regressions/<target>/ once fixed, so the test suite replays it.
#   bash scripts/fuzz.sh                 # every target in fuzz/fuzz_targets/, 60 s each
#   bash scripts/fuzz.sh 600 expr scene  # two targets, 10 minutes each
#   FUZZ_TOOLCHAIN=stable bash scripts/fuzz.sh 30   # no nightly: stable with RUSTC_BOOTSTRAP=1
#                                                   # and no sanitizer (coverage only)
# The test suite runs a seeded mutation smoke run of every target instead (no instrumented
# build: tests/integration/fuzz_corpus.rs); docs/validation.md has the figures of both.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH="${1:-60}"
shift || true
TARGETS=("$@")
if [ ${#TARGETS[@]} -eq 0 ]; then
  for f in fuzz/fuzz_targets/*.rs; do TARGETS+=("$(basename "$f" .rs)"); done
fi
TOOLCHAIN="${FUZZ_TOOLCHAIN:-nightly}"
SANITIZER=()
if [ "$TOOLCHAIN" = nightly ]; then
  if ! rustup run nightly rustc --version >/dev/null 2>&1; then
    echo "installing the nightly toolchain (cargo fuzz needs it for the sanitizers)"
    rustup toolchain install nightly --profile minimal
  fi
else
  # libFuzzer's coverage flags are unstable options: allowed on stable by RUSTC_BOOTSTRAP
  export RUSTC_BOOTSTRAP=1
  SANITIZER=(-s none)
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "installing cargo-fuzz"
  cargo install cargo-fuzz --locked
fi
# the viewer crate is a dependency of the target web_edit: its page is not needed
export RADIOSITY_SKIP_WEB_BUILD=1
cargo "+$TOOLCHAIN" fuzz build "${SANITIZER[@]}"
status=0
for t in "${TARGETS[@]}"; do
  mkdir -p "fuzz/work/$t" "fuzz/artifacts/$t"
  log="fuzz/work/$t.log"
  # -rss_limit_mb: a target that asks for more memory is a defect (inputs are bounded by the
  # budget checks); -timeout: a single input that runs longer is one too
  if cargo "+$TOOLCHAIN" fuzz run "${SANITIZER[@]}" "$t" "fuzz/work/$t" "fuzz/corpus/$t" -- \
      -max_total_time="$SECONDS_EACH" -rss_limit_mb=4096 -timeout=20 -max_len=65536 \
      -print_final_stats=1 >"$log" 2>&1; then
    result="no crash"
  else
    result="CRASH (see $log and fuzz/artifacts/$t/)"
    status=1
  fi
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  took=$(grep -o 'Done [0-9]* runs in [0-9]* second' "$log" | grep -o 'in [0-9]*' | grep -o '[0-9]*' || echo "$SECONDS_EACH")
  echo "$t: $runs inputs in ${took} s, $result"
done
exit $status
