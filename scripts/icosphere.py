#!/usr/bin/env python3
"""Writes an icosphere OBJ (radius 1) with faces facing inward: the interior of a sphere.

Usage: python3 scripts/icosphere.py LEVEL OUT.obj   (level 3: 1,280 faces; 4: 5,120; 8: 1.3M)
Standard library only.
"""
import math
import sys


def icosphere(level):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    v = [tuple(c / math.sqrt(sum(x * x for x in p)) for c in p) for p in v]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6),
         (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7),
         (9, 8, 1)]
    for _ in range(level):
        cache, nf = {}, []

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                p = [(x + y) / 2 for x, y in zip(v[a], v[b])]
                n = math.sqrt(sum(x * x for x in p))
                v.append(tuple(x / n for x in p))
                cache[key] = len(v) - 1
            return cache[key]

        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    return v, f


def main():
    level, out = int(sys.argv[1]), sys.argv[2]
    v, f = icosphere(level)
    with open(out, "w") as fh:
        fh.write(f"# icosphere level {level}, {len(f)} faces facing inward\no sphere\n")
        for p in v:
            fh.write("v %.17g %.17g %.17g\n" % p)
        for a, b, c in f:  # reversed: counter-clockwise seen from inside
            fh.write(f"f {a + 1} {c + 1} {b + 1}\n")


if __name__ == "__main__":
    main()
