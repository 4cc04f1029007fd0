#!/usr/bin/env python3
"""Times the built-in Cornell box end to end (goal: under 2 s to a 512×512 PNG) and prints medians.

Usage: cargo build --release && python3 scripts/bench/cornell.py [--runs 7] [-- extra radiosity args]
(or scripts/bench/run.sh cornell)
Standard library only. Prints the median wall time of the whole command and of each stage, and
the form-factor throughput, as reported by the program's own summary.
"""
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BIN = Path(__file__).resolve().parents[2] / "target" / "release" / "radiosity"


def main() -> None:
    args = sys.argv[1:]
    runs = 7
    if "--runs" in args:
        k = args.index("--runs")
        runs = int(args[k + 1])
        del args[k : k + 2]
    if "--" in args:
        args = args[args.index("--") + 1 :]
    walls, stages = [], {}
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "cornell.png"
        for _ in range(runs):
            t = time.perf_counter()
            p = subprocess.run([str(BIN), "render", "-o", str(out), *args], capture_output=True, text=True, check=True)
            walls.append(time.perf_counter() - t)
            for line in p.stderr.splitlines():
                m = re.match(r"\s+(elements|form factors|solve|render|total)\s+([0-9.]+)s?\s+(.*)", line)
                if m and m.group(1) != "elements":
                    stages.setdefault(m.group(1), []).append(float(m.group(2)))
                if m and m.group(1) == "form factors":
                    pr = re.search(r"(\d+) pairs, (\d+) rays", m.group(3))
                    stages.setdefault("pairs", []).append(int(pr.group(1)))
                    stages.setdefault("rays", []).append(int(pr.group(2)))
                if m and m.group(1) == "elements":
                    stages["elements"] = [int(m.group(2).rstrip("s"))]
    med = statistics.median
    print(f"runs: {runs}; command: radiosity render -o cornell.png {' '.join(args)}")
    print(f"wall time, whole command: median {med(walls):.3f} s (min {min(walls):.3f}, max {max(walls):.3f})")
    for k in ["form factors", "solve", "render", "total"]:
        if k in stages:
            print(f"  {k:<13} median {med(stages[k]):.3f} s")
    ff = med(stages["form factors"])
    print(f"  elements {stages['elements'][0]}, pairs {stages['pairs'][0]}, rays {stages['rays'][0]}")
    print(f"  throughput: {stages['pairs'][0] / ff / 1e6:.2f} M pairs/s, {stages['rays'][0] / ff / 1e6:.1f} M rays/s (form-factor stage, all threads)")


if __name__ == "__main__":
    main()
