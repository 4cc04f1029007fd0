#!/usr/bin/env bash
# The hierarchical solver's rate: leaf elements (at the element size) per CPU-second of a
# one-thread render, on a generated office of 4 rooms, at element sizes 0.4 and 0.28 m and
# tolerances 0.05 (the default) and 0.2. The long-solve warning of crates/radiosity/src/
# pipeline.rs turns its estimate of the leaves into an expected time with this rate
# (docs/performance.md, "The long-solve warning's rate"). Takes under a CPU-minute.
#
# usage: scripts/bench/hierarchical_rate.sh [OUT]   (BIN=path/to/radiosity to skip the build)
set -euo pipefail
OUT=${1:-target/bench/hierarchical-rate}
mkdir -p "$OUT"
if [ -z "${BIN:-}" ]; then
  cargo build --release -p radiosity-cli
  BIN=target/release/radiosity
fi
"$BIN" generate office --rooms 4 -o "$OUT/office.toml" >/dev/null
printf '%-9s %-5s %9s %11s %9s %14s\n' tolerance size leaves links "CPU s" "leaves/CPU-s"
for tolerance in 0.05 0.2; do
  for size in 0.4 0.28; do
    scene=$OUT/office-$tolerance.toml
    cp "$OUT/office.toml" "$scene"
    printf '\n[hierarchical]\ntolerance = %s\n' "$tolerance" >>"$scene"
    log=$OUT/run-$tolerance-$size.log
    # one thread, a tiny image: the CPU time is the solve's
    /usr/bin/time -f "cpu %U %S" "$BIN" render "$scene" --element-size "$size" --solver hierarchical \
      --threads 1 --resolution 8x6 -o "$OUT/office.exr" >"$log" 2>&1
    leaves=$(awk '$1 == "elements" {print $2}' "$log")
    links=$(awk '$1 == "links" {print $3}' "$log")
    cpu=$(awk '$1 == "cpu" {print $2 + $3}' "$log")
    printf '%-9s %-5s %9s %11s %9.1f %14.0f\n' "$tolerance" "$size" "$leaves" "$links" "$cpu" \
      "$(echo "$leaves / $cpu" | bc -l)"
  done
done
