#!/usr/bin/env python3
"""Total power sum(A * B) of baked solutions (`radiosity bake SCENE -o x.csv` or
`radiosity render ... --export x.csv`), per band, emitters excluded, and ratios to the first.

    python3 power.py REFERENCE.csv OTHER.csv [...] [--exclude globe,light,sky] [--by-object]

The first file is the reference (e.g. the dense Gauss-Seidel solution); every other file is
given as the ratio of its power to the reference's. Objects whose name contains one of the
--exclude words (the emitters, whose B is their E) are left out of the totals; --by-object
also prints each object's ratio. This compares the solvers' radiosities directly, without
the renderer.
"""
import argparse
import csv
from collections import defaultdict


def load(path, exclude):
    per = defaultdict(lambda: [0.0, 0.0, 0.0])
    area = defaultdict(float)
    nan = 0
    with open(path) as f:
        r = csv.DictReader(f)
        bands = [k for k in r.fieldnames if k.startswith("B_")]
        for row in r:
            a = float(row["area"])
            name = row["object_name"]
            area[name] += a
            for i, b in enumerate(bands):
                v = float(row[b])
                if v != v:
                    nan += 1
                per[name][i] += a * v
    tot = [sum(v[i] for n, v in per.items() if not any(x in n for x in exclude)) for i in range(3)]
    return per, area, tot, nan


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="+")
    ap.add_argument("--exclude", default="globe,light,sky")
    ap.add_argument("--by-object", action="store_true")
    args = ap.parse_args()
    exclude = [x for x in args.exclude.split(",") if x]
    ref = load(args.files[0], exclude)
    for path in args.files:
        per, area, tot, nan = load(path, exclude)
        ratio = [t / r if r else float("nan") for t, r in zip(tot, ref[2])]
        s = sum(tot) / sum(ref[2])
        print(f"{path}: sum A*B (emitters excluded) = {', '.join('%.6g' % t for t in tot)}; "
              f"ratio to {args.files[0].split('/')[-1]}: {s:.4f} ({(s - 1) * 100:+.2f} %) "
              f"[{', '.join('%.4f' % x for x in ratio)}]; area {sum(area.values()):.6g}; NaN values {nan}")
        if args.by_object and path != args.files[0]:
            for name in sorted(per):
                r = sum(ref[0][name])
                if r:
                    print(f"    {name:28s} {sum(per[name]) / r:.4f}")


if __name__ == "__main__":
    main()
