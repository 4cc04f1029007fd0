#!/usr/bin/env bash
# The light-loss measurements of issue 20 on the rrv room (see README.md here).
#
#   bash run_room.sh SCENE_DIR OUT_DIR STEP...
#
# SCENE_DIR holds scene.toml (from rrv_room.py); OUT_DIR gets the images (EXR), the baked
# elements (CSV) and a log of every command with its wall time. Steps, run in the order given:
#   hier       radiosity render, hierarchical, default element size
#   hier3      the same at --element-size 3
#   hierfine   hierarchical with [hierarchical] tolerance = 0.02, visibility_rays = 16
#   gs3        dense Gauss-Seidel at --element-size 3
#   gs         dense Gauss-Seidel at the default element size
#   mitsuba:N  export-mitsuba + a Mitsuba 3 reference of N spp (+ the lamp mask)
# Each render also writes the per-element solution (--export x.csv) for power.py.
# Environment: R (radiosity binary, default /work/main/target/release/radiosity),
# PY (Python with mitsuba, default /work/real/venv/bin/python), LIMIT (timeout per step, s).
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
scene_dir="$(cd "$1" && pwd)"; out="$2"; shift 2
mkdir -p "$out"; out="$(cd "$out" && pwd)"
R="${R:-/work/main/target/release/radiosity}"
PY="${PY:-/work/real/venv/bin/python}"
LIMIT="${LIMIT:-900}"
log="$out/log.txt"

run() {  # name, command...
    local name="$1"; shift
    echo "\$ $*" | tee -a "$log"
    local t0; t0=$(date +%s.%N)
    timeout "$LIMIT" "$@" > "$out/$name.out" 2>&1
    local rc=$?
    local t1; t1=$(date +%s.%N)
    tail -n 12 "$out/$name.out" | tee -a "$log"
    printf '[%s] rc=%d wall=%.1f s\n\n' "$name" "$rc" "$(echo "$t1 - $t0" | bc)" | tee -a "$log"
}

cd "$scene_dir"
for step in "$@"; do
    case "$step" in
        hier) run hier "$R" render scene.toml --solver hierarchical -o "$out/hier.png" \
                  --linear "$out/hier.exr" --export "$out/hier.csv" ;;
        hier3) run hier3 "$R" render scene.toml --solver hierarchical --element-size 3 \
                  -o "$out/hier3.png" --linear "$out/hier3.exr" --export "$out/hier3.csv" ;;
        hierfine)
            { cat scene.toml; printf '\n[hierarchical]\ntolerance = 0.02\nvisibility_rays = 16\n'; } > scene-fine.toml
            run hierfine "$R" render scene-fine.toml --solver hierarchical -o "$out/hierfine.png" \
                  --linear "$out/hierfine.exr" --export "$out/hierfine.csv" ;;
        gs3) run gs3 "$R" render scene.toml --solver gauss-seidel --element-size 3 \
                  -o "$out/gs3.png" --linear "$out/gs3.exr" --export "$out/gs3.csv" ;;
        gs) run gs "$R" render scene.toml --solver gauss-seidel -o "$out/gs.png" \
                  --linear "$out/gs.exr" --export "$out/gs.csv" ;;
        mitsuba:*)
            spp="${step#mitsuba:}"
            run export "$R" export-mitsuba scene.toml -o "$out/mitsuba"
            run "mitsuba$spp" "$PY" "$here/mitsuba_ref.py" "$out/mitsuba/scene.xml" --spp "$spp" \
                  -o "$out/ref$spp.exr" --lamps "$out/lamps.exr" ;;
        *) echo "unknown step $step" >&2; exit 2 ;;
    esac
done
