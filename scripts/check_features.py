#!/usr/bin/env python3
"""The wheel's build reuses the tests' build: same features in every shared dependency.

`cargo test --release --workspace` resolves features over the whole workspace (the CLI, the
server, dev-dependencies); maturin builds crates/radiosity-py alone, which resolves them over its
own dependencies only. Where a shared dependency ends up with other features, it and everything
above it (the core included) is compiled a second time. crates/radiosity-py/Cargo.toml asks for
the workspace's features explicitly; this check says when that list has drifted (a new
dependency, an update of Cargo.lock). Only PyO3 and the bindings themselves may differ (maturin
turns on `extension-module`).

    python3 scripts/check_features.py
"""

import subprocess
import sys

OWN = ("pyo3", "pyo3-build-config", "pyo3-ffi", "pyo3-macros", "pyo3-macros-backend", "numpy", "radiosity-py")


def features(args):
    out = subprocess.run(
        ["cargo", "tree", "--prefix", "none", "--no-dedupe", "-f", "{p} {f}"] + args,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    found = {}
    for line in out.splitlines():
        parts = line.split(" ")
        if len(parts) < 2:
            continue
        rest = " ".join(parts[2:])
        if rest.startswith("("):
            rest = rest[rest.index(")") + 1 :].strip()
        found.setdefault((parts[0], parts[1]), set()).add(rest)
    return found


def main():
    workspace = features(["--workspace", "-e", "normal,build,dev"])
    wheel = features(["-p", "radiosity-py", "--features", "extension-module", "-e", "normal,build"])
    bad = []
    for (name, version), sets in sorted(wheel.items()):
        if name in OWN:
            continue
        theirs = workspace.get((name, version), set())
        if not sets <= theirs:
            bad.append(f"  {name} {version}: the wheel's build {sorted(sets)}, the tests' {sorted(theirs)}")
    if bad:
        print("check_features: the Python package would compile these shared dependencies again with other")
        print("features; add the tests' features to crates/radiosity-py/Cargo.toml:")
        print("\n".join(bad))
        return 1
    print(f"check_features: the wheel's {len(wheel)} dependencies have the tests' features")
    return 0


if __name__ == "__main__":
    sys.exit(main())
