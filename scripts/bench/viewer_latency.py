#!/usr/bin/env python3
"""How fast the live viewer answers an edit: `radiosity serve` on a scene, then material edits,
each timed from the POST to the converged frame (polling /api/frame every 10 ms), against the
cold solve of the same scene that the server ran first. Standard library only.

    cargo build --release -p radiosity-cli
    python3 scripts/bench/viewer_latency.py [SCENE] [EDITS]
"""
import json
import statistics
import subprocess
import sys
import time
import urllib.request

scene = sys.argv[1] if len(sys.argv) > 1 else "examples/cornell-box.toml"
edits = int(sys.argv[2]) if len(sys.argv) > 2 else 8
proc = subprocess.Popen(
    ["target/release/radiosity", "serve", scene, "--port", "0", "--no-watch"],
    stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
)
try:
    t0 = time.perf_counter()
    url = None
    for line in proc.stdout:
        if "http://" in line:
            url = line[line.index("http://"):].split()[0]
            break
    assert url, "the server printed no URL"

    def get(path):
        with urllib.request.urlopen(url + path.lstrip("/")) as r:
            return json.loads(r.read())

    def post(path, body):
        req = urllib.request.Request(url + path.lstrip("/"), data=json.dumps(body).encode(),
                                     headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(req) as r:
            return json.loads(r.read())

    def converged(after=None):
        while True:
            f = get("/api/frame")
            if f.get("converged") and (after is None or f["iteration"] != after["iteration"]
                                       or f["radiance"][:30] != after["radiance"][:30]):
                return f
            time.sleep(0.01)

    cold = converged()
    startup = time.perf_counter() - t0
    scene_info = get("/api/scene")
    mesh = get("/api/mesh")
    red = next(m for m in scene_info["materials"] if m["name"] == "red") if any(
        m["name"] == "red" for m in scene_info["materials"]) else scene_info["materials"][0]
    base = red["reflectance"]
    rows = []
    last = cold
    for k in range(edits):
        value = [base[0] * (0.5 if k % 2 == 0 else 1.0)] + base[1:]
        t = time.perf_counter()
        post("/api/material", {"name": red["name"], "reflectance": value})
        last = converged(last)
        rows.append((time.perf_counter() - t, last["iteration"], last["elapsed"]))
    print(f"scene {scene}: {scene_info['elements']} elements, {len(mesh['positions']) // 3} vertices")
    print(f"start to first converged frame (load, form factors, cold shooting): {startup:.2f} s")
    print(f"cold shooting: {cold['iteration']} shots, {cold['elapsed'] * 1e3:.1f} ms")
    lat = [r[0] for r in rows]
    shots = [r[1] for r in rows]
    solve = [r[2] for r in rows]
    print(f"edit of '{red['name']}' reflectance, {edits} times: POST to converged frame median "
          f"{statistics.median(lat) * 1e3:.0f} ms (min {min(lat) * 1e3:.0f}, max {max(lat) * 1e3:.0f}); "
          f"warm-started shooting median {statistics.median(shots):.0f} shots, "
          f"{statistics.median(solve) * 1e3:.1f} ms; shots warm / cold = {statistics.median(shots) / cold['iteration']:.2f}")
finally:
    proc.terminate()
    proc.wait()
