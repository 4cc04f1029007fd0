#!/usr/bin/env bash
# The hierarchical tolerance against the image error on a real scene (issue 20, item 3): the rrv
# room (rrv_room.py) rendered at each tolerance, each image measured against a Mitsuba 3
# reference of the scene `export-mitsuba` wrote (mitsuba_ref.py) by metrics.py. Prints the CPU
# seconds (user + system, from /usr/bin/time: they stay meaningful on a busy machine, where wall
# times do not), the links and the peak memory of each run, then the metrics table.
#   bash scripts/bench/real_scenes/tolerance.sh SCENE_DIR REF.exr LAMPS.exr OUT_DIR [TOLERANCES...]
# e.g. bash scripts/bench/real_scenes/tolerance.sh /work/real/scenes/rrv-room3 \
#        /work/real/runs/room/ref512.exr /work/real/runs/room/lamps.exr /tmp/tol 0.2 0.1 0.05 0.025
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
scene_dir=$1 ref=$2 lamps=$3 out=$4
shift 4
tolerances=("${@:-0.2 0.1 0.05 0.025}")
R="${R:-$here/../../../target/release/radiosity}"
PY="${PY:-python3}"
mkdir -p "$out"
images=()
for t in ${tolerances[@]}; do
  # the variant lives beside the original so that its meshes/ paths resolve
  scene="$scene_dir/.scene-tol$t.toml"
  { cat "$scene_dir/scene.toml"; printf '\n[hierarchical]\ntolerance = %s\n' "$t"; } > "$scene"
  /usr/bin/time -f "tolerance $t: %U s user, %S s system, %M KiB peak" \
    "$R" render "$scene" --solver hierarchical -o "$out/t$t.png" --linear "$out/t$t.exr" \
    > "$out/t$t.out" 2>&1 || { tail -5 "$out/t$t.out"; exit 1; }
  rm -f "$scene"
  grep -E "^  links|^tolerance" "$out/t$t.out"
  images+=("$out/t$t.exr")
done
"$PY" "$here/metrics.py" "$ref" "${images[@]}" --lamps "$lamps"
