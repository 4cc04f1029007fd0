#!/usr/bin/env bash
# The one entry point of the benchmarks and validation reports (docs/performance.md, "How to run
# the benchmarks").
#
#   scripts/bench/run.sh                 # lists them
#   scripts/bench/run.sh NAME [ARGS...]  # builds what NAME needs, sets up its peer's virtual
#                                        # environment if missing, and runs it; ARGS replace its
#                                        # default arguments
#
# Peer environments (git-ignored, made on first use; the registry is needed only then):
#   scripts/bench/.venv           numpy, embreex, pyviewfactor 1.1.0, matplotlib
#   scripts/bench/.venv-modeling  numpy, scikit-image, manifold3d
#   scripts/validation/.venv      Mitsuba 3 (scripts/validation/setup.sh)
#   target/python-venv            the radiosity Python package (as scripts/test.sh builds it)
# Outputs that are not printed go to target/bench/.
set -euo pipefail
cd "$(dirname "$0")/../.."

BIN=target/release/radiosity
OUT=target/bench

# name | what it measures | what it runs (with its default arguments)
BENCHMARKS=(
  "cornell|Cornell box end to end, whole command and each stage (median of 7)|scripts/bench/cornell.py --runs 7"
  "criterion-cornell|Cornell box scene to image and each stage, library only (criterion)|cargo bench -p radiosity-bench --bench cornell"
  "criterion-bvh|BVH build and any-hit / closest-hit throughput (criterion)|cargo bench -p radiosity-bench --bench bvh"
  "converge|every solver on the Cornell box: residual against time and sweeps|radiosity converge -o docs/images/convergence-cornell.png"
  "relaxation|over-relaxed Gauss-Seidel and shooting on the Cornell box|radiosity converge -o $OUT/sor.png --relaxation 1.1,1.2,1.3,1.5"
  "hierarchical|hierarchical radiosity on a generated office: 1m (default), 100k, 49 or cornell|radiosity render office.toml --solver hierarchical, under /usr/bin/time"
  "hierarchical-rate|the hierarchical solver's leaves per CPU-second (one thread), behind the long-solve warning's expected time|scripts/bench/hierarchical_rate.sh"
  "fit|a least-squares B-spline fit of 2 million points to 5,000 control points|radiosity fit points.csv --control-points 5000, under /usr/bin/time"
  "clusters|hierarchical radiosity with and without clusters on a ball or a field of cubes in a room|scripts/bench/clusters.py: roots, pairs, links and seconds per setting"
  "bvh-rays|our BVH's any-hit rate on the exported ray sets, without Embree|example bvh_rays $OUT/bvh_rays --scene all"
  "gallery|adaptive tessellation of examples/gallery.toml (11 runs)|example gallery_tessellation"
  "exact-timing|time per pair of the exact double-contour form factor|example exact_formfactor_timing"
  "hemicube-timing|hemicube and hemisphere receivers per second among 2,000 quads|example hemicube_timing"
  "bvh-embree|BVH against Embree 4 (embreex), same rays, same threads (3 rounds)|scripts/bench/bvh_vs_embree.py --rounds 3"
  "viewfactors|view-factor matrix of an icosphere against pyviewfactor 1.1.0|scripts/bench/viewfactors_vs_pyviewfactor.py 3 --reps 5"
  "viewfactors-city|view factors of a generated city in 1 process and on Dask with 1 and 2 workers|scripts/bench/viewfactors_city.py 2000 --reps 3"
  "viewfactors-city-sample|the 10k, 20k and 40k cities at default accuracy: a sample of shards on 1 and 2 Dask workers, projected and extrapolated to 100k|scripts/bench/viewfactors_city_sample.py 10000 20000 40000 --sample 8 --reps 2"
  "view3d|obstructed view factors of a furnished room against View3D 4.0 built from source (alternating, medians)|scripts/bench/view3d_side_by_side.py --facets 5000 --repeats 3"
  "modeling|marching cubes against scikit-image, CSG against manifold3d|scripts/bench/modeling_vs_peers.py 5"
  "office-lighting|the illuminance report of examples/office-lighting.toml on 2 threads (median of 5), Em/Emin/U0 against 0.25 m elements|scripts/bench/office_lighting.py --runs 5 --threads 2"
  "python|the Python package against the CLI on the Cornell box|scripts/bench/python_overhead.py 5"
  "viewer|live viewer: edit to converged frame|scripts/bench/viewer_latency.py examples/cornell-box.toml 8"
  "mitsuba|Cornell box against the Mitsuba 3 path tracer at equal error|scripts/validation/mitsuba_cornell.py --ref-spp 4096 --spp 16,64,256,1024 --ours 56,28,14 --gather-spp 0 --no-rr-spp 0 --repeats 2"
  "cornell-defaults|the Cornell box at the project's defaults, every render mode side by side with Mitsuba 3|scripts/bench/cornell_defaults.py --ref-spp 16384 --spp 1024,4096 --modes interpolate,direct --repeats 2"
  "validation-report|known-answer tables of docs/validation.md|example validation_report"
  "formfactor-convergence|every form-factor method against closed forms, CSV and figure|example formfactor_convergence $OUT/formfactor-convergence.csv 4, then the plot"
  "obstructed-tolerances|range of each obstructed-room check over seeds 0-7, per method|example obstructed_tolerances"
)

list() {
  echo "usage: scripts/bench/run.sh NAME [ARGS...]"
  echo
  local entry name what runs
  for entry in "${BENCHMARKS[@]}"; do
    IFS='|' read -r name what runs <<<"$entry"
    printf '  %-23s %s\n  %-23s   runs: %s\n' "$name" "$what" "" "$runs"
  done
}

# venv DIR IMPORTS PACKAGES...: DIR made if missing, PACKAGES installed unless IMPORTS succeeds
venv() {
  local dir=$1 imports=$2
  shift 2
  [ -x "$dir/bin/python" ] || python3 -m venv "$dir"
  if ! "$dir/bin/python" -c "$imports" 2>/dev/null; then
    "$dir/bin/python" -m pip install -q --disable-pip-version-check "$@"
  fi
}

cli() { cargo build --release -p radiosity-cli; }
example() {
  local name=$1
  shift
  cargo run --release -p radiosity --example "$name" -- "$@"
}
timed() { /usr/bin/time -f "%e s wall, %U s user, %M KB peak" "$@"; }

# the 1M, 100k and 49-room rows of docs/performance.md, and the built-in Cornell box
hierarchical() {
  local row=${1:-1m} rooms size tolerance
  cli
  mkdir -p "$OUT"
  case $row in
    1m) rooms=196 size=0.4 tolerance=0.2 ;;
    100k) rooms=9 size=0.25 tolerance= ;;
    49) rooms=49 size=0.4 tolerance=0.2 ;;
    cornell)
      timed "$BIN" render --solver hierarchical -o "$OUT/cornell-hierarchical.exr"
      return ;;
    *) echo "hierarchical: the rows are 1m, 100k, 49 and cornell" >&2; exit 2 ;;
  esac
  local scene=$OUT/office$rooms.toml
  "$BIN" generate office --rooms "$rooms" -o "$scene"
  if [ -n "$tolerance" ]; then printf '\n[hierarchical]\ntolerance = %s\n' "$tolerance" >>"$scene"; fi
  timed "$BIN" render "$scene" --element-size "$size" --solver hierarchical -o "$OUT/office$rooms.exr"
}

python_package() {
  local dir=target/python-venv
  if [ ! -x "$dir/bin/python" ] || ! "$dir/bin/python" -c "import radiosity" 2>/dev/null; then
    [ -x "$dir/bin/python" ] || python3 -m venv "$dir"
    "$dir/bin/python" -m pip install -q --disable-pip-version-check "maturin>=1.9,<2" numpy
    PATH="$PWD/$dir/bin:$PATH" "$dir/bin/python" -m pip install -q --disable-pip-version-check \
      --no-build-isolation ./crates/radiosity-py
  fi
}

# the package with its extra [distributed] (dask, distributed, scipy), as a user installs it
distributed_package() {
  python_package
  target/python-venv/bin/python -c "import dask.distributed, scipy" 2>/dev/null ||
    PATH="$PWD/target/python-venv/bin:$PATH" target/python-venv/bin/python -m pip install -q \
      --disable-pip-version-check --no-build-isolation "./crates/radiosity-py[distributed]"
}

BENCH_VENV=scripts/bench/.venv
PEERS="numpy embreex pyviewfactor==1.1.0 matplotlib"
PEERS_IMPORT="import numpy, embreex, pyviewfactor, matplotlib"

name=${1:-}
[ $# -gt 0 ] && shift
case $name in
  "" | -h | --help | list) list ;;
  cornell)
    [ $# -gt 0 ] || set -- --runs 7
    cli && python3 scripts/bench/cornell.py "$@" ;;
  criterion-cornell) cargo bench -p radiosity-bench --bench cornell "$@" ;;
  criterion-bvh) cargo bench -p radiosity-bench --bench bvh "$@" ;;
  converge)
    [ $# -gt 0 ] || set -- -o docs/images/convergence-cornell.png
    cli && "$BIN" converge "$@" ;;
  relaxation)
    [ $# -gt 0 ] || set -- -o "$OUT/sor.png" --relaxation 1.1,1.2,1.3,1.5
    cli && mkdir -p "$OUT" && "$BIN" converge "$@" ;;
  hierarchical) hierarchical "$@" ;;
  hierarchical-rate) cli && BIN=$BIN scripts/bench/hierarchical_rate.sh "$OUT/hierarchical-rate" ;;
  fit)
    cli && mkdir -p "$OUT"
    python3 -c 'import math
with open("'"$OUT"'/points2m.csv", "w") as f:
    for i in range(2000000):
        t = i / 2e6
        f.write("%.9f,%.9f\n" % (t, math.sin(6 * t) + 0.001 * math.sin(1000 * t)))'
    timed "$BIN" fit "$OUT/points2m.csv" --control-points 5000 ;;
  clusters) cli && python3 scripts/bench/clusters.py --bin "$BIN" "$@" ;;
  bvh-rays)
    [ $# -gt 0 ] || set -- "$OUT/bvh_rays" --scene all
    mkdir -p "$OUT" && example bvh_rays "$@" ;;
  gallery) example gallery_tessellation "$@" ;;
  exact-timing) example exact_formfactor_timing ;;
  hemicube-timing) example hemicube_timing ;;
  bvh-embree)
    venv "$BENCH_VENV" "$PEERS_IMPORT" $PEERS
    [ $# -gt 0 ] || set -- --rounds 3
    "$BENCH_VENV/bin/python" scripts/bench/bvh_vs_embree.py "$@" ;;
  viewfactors)
    venv "$BENCH_VENV" "$PEERS_IMPORT" $PEERS
    cli
    [ $# -gt 0 ] || set -- 3 --reps 5
    "$BENCH_VENV/bin/python" scripts/bench/viewfactors_vs_pyviewfactor.py "$@" ;;
  viewfactors-city)
    cli && distributed_package
    [ $# -gt 0 ] || set -- 2000 --reps 3
    target/python-venv/bin/python scripts/bench/viewfactors_city.py "$@" ;;
  viewfactors-city-sample)
    cli && distributed_package
    [ $# -gt 0 ] || set -- 10000 20000 40000 --sample 8 --reps 2
    target/python-venv/bin/python scripts/bench/viewfactors_city_sample.py "$@" ;;
  view3d)
    cli
    [ $# -gt 0 ] || set -- --facets 5000 --repeats 3
    python3 scripts/bench/view3d_side_by_side.py "$@" ;;
  modeling)
    venv scripts/bench/.venv-modeling "import numpy, skimage, manifold3d" numpy scikit-image manifold3d
    cargo build --release -p radiosity --example bench_modeling
    [ $# -gt 0 ] || set -- 5
    scripts/bench/.venv-modeling/bin/python scripts/bench/modeling_vs_peers.py "$@" ;;
  office-lighting)
    [ $# -gt 0 ] || set -- --runs 5 --threads 2
    cli && python3 scripts/bench/office_lighting.py "$@" ;;
  python)
    cli && python_package
    [ $# -gt 0 ] || set -- 5
    target/python-venv/bin/python scripts/bench/python_overhead.py "$@" ;;
  viewer)
    [ $# -gt 0 ] || set -- examples/cornell-box.toml 8
    cli && python3 scripts/bench/viewer_latency.py "$@" ;;
  mitsuba)
    cli
    [ -x scripts/validation/.venv/bin/python ] || bash scripts/validation/setup.sh
    [ $# -gt 0 ] || set -- --ref-spp 4096 --spp 16,64,256,1024 --ours 56,28,14 --gather-spp 0 \
      --no-rr-spp 0 --repeats 2
    scripts/validation/.venv/bin/python scripts/validation/mitsuba_cornell.py "$@" ;;
  cornell-defaults)
    cli
    [ -x scripts/validation/.venv/bin/python ] || bash scripts/validation/setup.sh
    DRJIT_LIBLLVM_PATH="${DRJIT_LIBLLVM_PATH:-$(cat scripts/validation/.venv/llvm_path 2>/dev/null || true)}" \
      scripts/validation/.venv/bin/python scripts/bench/cornell_defaults.py "$@" ;;
  validation-report) example validation_report ;;
  formfactor-convergence)
    mkdir -p "$OUT"
    example formfactor_convergence "$OUT/formfactor-convergence.csv" "${1:-4}"
    venv "$BENCH_VENV" "$PEERS_IMPORT" $PEERS
    "$BENCH_VENV/bin/python" scripts/validation/plot_formfactor_convergence.py \
      "$OUT/formfactor-convergence.csv" docs/images/formfactor-convergence.png
    "$BENCH_VENV/bin/python" scripts/validation/plot_formfactor_convergence.py \
      "$OUT/formfactor-convergence.csv" --markdown ;;
  obstructed-tolerances) example obstructed_tolerances ;;
  *) echo "no benchmark named '$name'" >&2; list >&2; exit 2 ;;
esac
