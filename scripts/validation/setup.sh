#!/usr/bin/env bash
# Sets up the Mitsuba 3 validation environment (see docs/validation-mitsuba.md).
#
#   bash scripts/validation/setup.sh
#
# - installs Debian's libllvm19 (Mitsuba's LLVM variants JIT-compile through libLLVM),
# - creates the virtual environment scripts/validation/.venv,
# - installs mitsuba, numpy and pillow into it,
# - writes scripts/validation/.venv/llvm_path with the libLLVM path that was found.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="$here/.venv"

if command -v apt-get >/dev/null 2>&1; then
    SUDO=""
    if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
    $SUDO apt-get update
    $SUDO apt-get install -y libllvm19 || echo "warning: libllvm19 not installed; will look for another libLLVM" >&2
fi

python3 -m venv "$venv"
"$venv/bin/python" -m pip install --upgrade pip
"$venv/bin/python" -m pip install mitsuba numpy pillow

# Find a libLLVM shared library for Dr.Jit (newest first).
llvm=""
for cand in /usr/lib/llvm-19/lib/libLLVM-19.so /usr/lib/x86_64-linux-gnu/libLLVM-19.so* \
            /usr/lib/llvm-19/lib/libLLVM.so* /usr/lib/llvm-*/lib/libLLVM-*.so \
            /usr/lib/x86_64-linux-gnu/libLLVM-*.so*; do
    if [ -e "$cand" ]; then llvm="$cand"; break; fi
done
if [ -n "$llvm" ]; then
    echo "$llvm" > "$venv/llvm_path"
    echo "libLLVM: $llvm (written to $venv/llvm_path; mitsuba_cornell.py sets DRJIT_LIBLLVM_PATH from it)"
else
    echo "warning: no libLLVM found; mitsuba_cornell.py will fall back to the scalar_rgb variant" >&2
fi
echo "done: run $venv/bin/python $here/mitsuba_cornell.py"
