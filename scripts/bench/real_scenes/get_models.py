#!/usr/bin/env python3
"""Copies the two glTF models of the real scenes out of fetched GitHub snapshots.

    python3 get_models.py --mirror /work/.mirror --out /work/real/models

The snapshots are bare git directories, made by the session tool `fetch`
(github:vilbeyli/VQModels, github:mavens-lab/webxr_latency). Files of 4 MiB and
more are absent from such snapshots, so:

* FlightHelmet (Khronos glTF-Sample-Models, CC0) comes from vilbeyli/VQModels
  FlightHelmet/glTF/: FlightHelmet.gltf + FlightHelmet.bin (3.2 MB) and the
  textures that are under 4 MiB. The three LeatherPartsMat textures are absent;
  --helmet-materials plain (the default of make_scenes.py) does not need them.
* Sponza (Khronos glTF-Sample-Models 2.0/Sponza, the Crytek/McGuire model) comes
  from mavens-lab/webxr_latency: Sponza.gltf and its 69 textures are there, but
  Sponza.bin (9.5 MB) is not. That repository also holds Sponza0..102.gltf/.bin,
  one file pair per primitive, with the same buffer views; this script writes
  them back at the offsets Sponza.gltf gives and checks the result against the
  git blob id of the missing Sponza.bin (971accb0...), so the rebuilt file is
  byte-identical to the original. Its white.png, absent there, comes from
  vilbeyli/VQModels Sponza/glTF/.
"""
import argparse
import hashlib
import json
import subprocess
import sys
from pathlib import Path

SPONZA_BIN_BLOB = "971accb0bd811a26767045becf021b95ced51dbf"


def git(repo: Path, *args: str) -> bytes:
    return subprocess.run(["git", "--git-dir", str(repo), *args], check=True,
                          capture_output=True).stdout


def ls_tree(repo: Path, under: str) -> dict:
    """path -> (blob, size or None when the snapshot lacks it)."""
    out = {}
    spec = ["--", under] if under else []
    for line in git(repo, "ls-tree", "-r", "-l", "HEAD", *spec).decode().splitlines():
        meta, path = line.split("\t", 1)
        _mode, _kind, blob, size = meta.split()
        out[path] = (blob, None if not size.isdigit() else int(size))
    return out


def blob_id(data: bytes) -> str:
    return hashlib.sha1(b"blob %d\0" % len(data) + data).hexdigest()


def copy_present(repo: Path, files: dict, dest: Path, strip: str) -> list:
    missing = []
    dest.mkdir(parents=True, exist_ok=True)
    for path, (blob, size) in sorted(files.items()):
        target = dest / path[len(strip):]
        try:
            data = git(repo, "cat-file", "blob", blob)
        except subprocess.CalledProcessError:
            missing.append(path)
            continue
        if blob_id(data) != blob:
            missing.append(path)
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
    return missing


def get_helmet(mirror: Path, out: Path) -> None:
    repo = mirror / "vilbeyli+VQModels" / "repo"
    files = ls_tree(repo, "FlightHelmet/glTF/")
    missing = copy_present(repo, files, out / "FlightHelmet", "FlightHelmet/glTF/")
    readme = git(repo, "show", "HEAD:FlightHelmet/README.md")
    (out / "FlightHelmet" / "README.md").write_bytes(readme)
    print(f"FlightHelmet: {len(files) - len(missing)} of {len(files)} files in {out / 'FlightHelmet'}"
          f"; absent from the snapshot: {', '.join(Path(m).name for m in missing) or 'none'}")


def get_sponza(mirror: Path, out: Path) -> None:
    repo = mirror / "mavens-lab+webxr_latency" / "repo"
    dest = out / "Sponza"
    dest.mkdir(parents=True, exist_ok=True)
    whole = json.loads(git(repo, "show", "HEAD:Sponza.gltf"))
    (dest / "Sponza.gltf").write_bytes(git(repo, "show", "HEAD:Sponza.gltf"))
    buf = bytearray(whole["buffers"][0]["byteLength"])
    views = whole["bufferViews"]
    prims = whole["meshes"][0]["primitives"]
    # Each split file k holds one primitive of the original, its indices and attributes
    # in buffer views of the same lengths. Match a primitive to its split by the index
    # and vertex counts and the position bounds.
    splits = {}
    k = 0
    while True:
        try:
            g = json.loads(git(repo, "show", f"HEAD:Sponza{k}.gltf"))
        except subprocess.CalledProcessError:
            break
        acc = g["accessors"]
        key = (acc[0]["count"], acc[1]["count"], tuple(acc[1]["min"]), tuple(acc[1]["max"]))
        splits.setdefault(key, []).append(k)
        k += 1
    used = set()
    for p in prims:
        a = whole["accessors"]
        key = (a[p["indices"]]["count"], a[p["attributes"]["POSITION"]]["count"],
               tuple(a[p["attributes"]["POSITION"]]["min"]), tuple(a[p["attributes"]["POSITION"]]["max"]))
        cands = [c for c in splits.get(key, []) if c not in used]
        if not cands:
            sys.exit(f"Sponza: no split file for primitive {key}")
        c = cands[0]
        used.add(c)
        g = json.loads(git(repo, "show", f"HEAD:Sponza{c}.gltf"))
        data = git(repo, "show", f"HEAD:Sponza{c}.bin")
        sp = g["meshes"][0]["primitives"][0]
        pairs = [(sp["indices"], p["indices"])] + [
            (sp["attributes"][name], p["attributes"][name]) for name in p["attributes"]]
        assert set(sp["attributes"]) == set(p["attributes"]), (c, sp["attributes"], p["attributes"])
        for s_acc, o_acc in pairs:
            sv = g["bufferViews"][g["accessors"][s_acc]["bufferView"]]
            ov = views[a[o_acc]["bufferView"]]
            assert ov["byteLength"] == sv["byteLength"], (c, ov, sv)
            o = ov.get("byteOffset", 0)
            s = sv.get("byteOffset", 0)
            buf[o:o + ov["byteLength"]] = data[s:s + sv["byteLength"]]
    got = blob_id(bytes(buf))
    if got != SPONZA_BIN_BLOB:
        sys.exit(f"Sponza.bin rebuilt from {len(used)} splits has blob id {got}, not {SPONZA_BIN_BLOB}")
    (dest / "Sponza.bin").write_bytes(buf)
    images = [im["uri"] for im in whole.get("images", [])]
    files = {path: v for path, v in ls_tree(repo, "").items() if path in images}
    missing = copy_present(repo, files, dest, "")
    missing += [im for im in images if im not in files]
    # white.png is not in that repository; vilbeyli/VQModels has it beside its Sponza.gltf.
    vq = mirror / "vilbeyli+VQModels" / "repo"
    if missing and vq.exists():
        alt = {p: v for p, v in ls_tree(vq, "Sponza/glTF/").items() if p[len("Sponza/glTF/"):] in missing}
        still = copy_present(vq, alt, dest, "Sponza/glTF/")
        missing = [m for m in missing if "Sponza/glTF/" + m not in alt or "Sponza/glTF/" + m in still]
    print(f"Sponza: Sponza.bin rebuilt from {len(used)} split files, blob id {got} (matches); "
          f"{len(images) - len(missing)} of {len(images)} textures; absent: {', '.join(missing) or 'none'}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mirror", type=Path, default=Path("/work/.mirror"))
    ap.add_argument("--out", type=Path, default=Path("/work/real/models"))
    args = ap.parse_args()
    get_helmet(args.mirror, args.out)
    get_sponza(args.mirror, args.out)


if __name__ == "__main__":
    main()
