#!/usr/bin/env bash
# Renders each scene given, time-boxed, and reports whether its image has NaN pixels.
#
#   LIMIT=360 bash run_nan.sh OUT_DIR SCENE.toml [SCENE2.toml ...] [-- EXTRA RADIOSITY ARGS]
#
# Each scene is rendered with `radiosity render SCENE -o OUT/<name>.png --linear OUT/<name>.exr`
# (plus the extra arguments, e.g. --element-size 0.5), under `timeout $LIMIT`; the log
# OUT/log.txt gets the command, the last lines of its output, its exit code, wall time and
# load average, and imgstat.py's NaN count.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
out="$1"; shift
mkdir -p "$out"; out="$(cd "$out" && pwd)"
R="${R:-/work/main/target/release/radiosity}"
PY="${PY:-/work/real/venv/bin/python}"
LIMIT="${LIMIT:-360}"
scenes=(); extra=()
while [ $# -gt 0 ]; do
    if [ "$1" = "--" ]; then shift; extra=("$@"); break; fi
    scenes+=("$1"); shift
done
for s in "${scenes[@]}"; do
    name="$(basename "$s" .toml)${TAG:+-$TAG}"
    echo "\$ timeout $LIMIT $R render $s -o $out/$name.png --linear $out/$name.exr ${extra[*]}" | tee -a "$out/log.txt"
    t0=$(date +%s.%N)
    timeout "$LIMIT" "$R" render "$s" -o "$out/$name.png" --linear "$out/$name.exr" "${extra[@]}" > "$out/$name.out" 2>&1
    rc=$?
    t1=$(date +%s.%N)
    tr '\r' '\n' < "$out/$name.out" | grep -v '^\s*$' | tail -n 9 | tee -a "$out/log.txt"
    printf '[%s] rc=%d wall=%.1f s load %s\n' "$name" "$rc" "$(echo "$t1 - $t0" | bc)" \
        "$(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$out/log.txt"
    if [ -f "$out/$name.exr" ] && [ $rc -eq 0 ]; then
        "$PY" "$here/imgstat.py" "$out/$name.exr" | tee -a "$out/log.txt"
    fi
    echo | tee -a "$out/log.txt"
done
