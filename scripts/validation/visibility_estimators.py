"""Bias and spread of two estimators of a pair's visible fraction from few rays.

The pair: a 1 m square floor patch under Sponza's sky panel (30 x 18.5 m at 11.485 m), seen
through a horizontal opening at 10.8 m (or blocked over its zenith, or to one side). The
kernel cos·cos/r^4 of each point pair weighs the rays. Two estimators, over 20,000 trials:

- ratio: g x g stratified, shuffled point pairs; the kernel-weighted share of those that pass;
- resampled: 8 x 8 = 64 such candidate pairs, of which g x g rays are drawn in proportion to the
  kernel (systematic resampling); the share of those that pass (solve/hierarchical/visibility.rs).

Prints each estimator's mean over the truth (a 32 x 32 look, 200 trials) and its relative
spread. Run: scripts/validation/.venv/bin/python scripts/validation/visibility_estimators.py
"""
import numpy as np

rng = np.random.default_rng(2)
X0, X1, Z0, Z1, YS = -15.468, 14.499, -9.562, 8.943, 11.485
TRIALS = 20000


def pairs(g, n, px, pz):
    k = np.arange(g * g)[None, :].repeat(n, 0)
    perm = np.argsort(rng.random((n, g * g)), 1)
    u = ((k % g) + rng.random((n, g * g))) / g
    v = ((k // g) + rng.random((n, g * g))) / g
    xr = np.stack([px + u - 0.5, np.zeros_like(u), pz + v - 0.5], -1)
    u2 = ((perm % g) + rng.random((n, g * g))) / g
    v2 = ((perm // g) + rng.random((n, g * g))) / g
    xs = np.stack([X0 + u2 * (X1 - X0), np.full_like(u2, YS), Z0 + v2 * (Z1 - Z0)], -1)
    d = xs - xr
    r2 = (d**2).sum(-1)
    return xr, d, d[..., 1] ** 2 / r2**2


def visible(xr, d, kind):
    t = 10.8 / d[..., 1]
    cx, cz = xr[..., 0] + t * d[..., 0], xr[..., 2] + t * d[..., 2]
    if kind == "opening 20 x 6 m":
        return (np.abs(cx) < 10) & (np.abs(cz) < 3)
    if kind == "slot 20 x 2 m":
        return (np.abs(cx) < 10) & (np.abs(cz) < 1)
    if kind == "zenith blocked":
        return ~((np.abs(cx) < 3) & (np.abs(cz) < 3))
    return cx > 4  # one side open


for kind in ["opening 20 x 6 m", "slot 20 x 2 m", "zenith blocked", "one side open"]:
    for px, pz in [(0, 0), (6, 2)]:
        xr, d, w = pairs(32, 200, px, pz)
        truth = (w * visible(xr, d, kind)).mean() / w.mean()
        out = []
        for g in [2, 3]:
            xr, d, w = pairs(g, TRIALS, px, pz)
            ratio = (w * visible(xr, d, kind)).sum(1) / w.sum(1)
            xr2, d2, w2 = pairs(8, TRIALS, px, pz)
            v2 = visible(xr2, d2, kind)
            cdf = np.cumsum(w2, 1)
            cdf /= cdf[:, -1:]
            pos = (np.arange(g * g)[None, :] + rng.random((TRIALS, 1))) / (g * g)
            idx = np.minimum([np.searchsorted(cdf[i], pos[i]) for i in range(TRIALS)], 63)
            resampled = np.take_along_axis(v2, idx, 1).mean(1)
            out.append(
                f"{g}x{g}: ratio {ratio.mean() / truth:.3f} ± {ratio.std() / truth:.2f}, "
                f"resampled {resampled.mean() / truth:.3f} ± {resampled.std() / truth:.2f}"
            )
        print(f"{kind:17s} patch at ({px}, {pz}), visible {truth:.3f} | " + " | ".join(out))
