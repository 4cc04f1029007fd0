#!/usr/bin/env python3
"""Plots the CSV of examples/formfactor_convergence.rs.

Usage:
    scripts/bench/.venv/bin/python scripts/validation/plot_formfactor_convergence.py \
        [scripts/validation/out/formfactor-convergence.csv] [docs/images/formfactor-convergence.png] [--markdown]

With --markdown, prints the tables of docs/validation-formfactors.md instead of plotting.

Top row, one panel per case: relative error against the closed form (RMS over seeds) against
the wall time of one evaluation, one line per method, each point one value of the method's
accuracy parameter. Bottom row: the hemicube at every resolution from 16 to 256 against its own
limit (aliasing), and the analytic method's visibility rays where elements straddle the
partition.
"""

import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

CASES = [
    ("parallel", "parallel 1×1 plates at distance 1 (C-11)"),
    ("perpendicular", "perpendicular 1×1 plates, shared edge (C-14)"),
    ("partitioned-room", "partitioned room: floor → ceiling (obstructed)"),
]
# (method, variant) → (label, colour, marker, default parameter value)
STYLE = {
    ("analytic", ""): ("analytic (element size 1 … 1/8)", "tab:blue", "o", None),
    ("exact", ""): ("exact (element size 1 … 1/4)", "tab:cyan", "D", None),
    ("differential", ""): ("differential (element size 1/2 … 1/16)", "tab:red", "v", None),
    ("hemicube", "rotated"): ("hemicube, rotated (res 16 … 512, h = 1/8)", "tab:green", "s", 128),
    ("hemicube", "fixed"): ("hemicube, fixed (res 16 … 512, h = 1/8)", "olive", "s", 128),
    ("hemisphere", ""): ("hemisphere (rays 64 … 16384, h = 1/8)", "tab:purple", "^", 1024),
    ("monte-carlo", ""): ("monte-carlo (samples 4 … 1024, h = 1/4)", "tab:orange", "P", 64),
}
FLOOR = 1e-9  # errors below this (exact to f32 storage) are drawn at this value


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def group(rows, keys):
    out = defaultdict(list)
    for r in rows:
        out[tuple(r[k] for k in keys)].append(r)
    return out


def rms(values):
    v = np.asarray(values, dtype=float)
    return float(np.sqrt(np.mean(v * v)))


def pts_parameter(rows, method):
    return next(r["parameter"] for r in rows if r["method"] == method)


def fmt_err(errors):
    """Signed mean relative error, with the standard deviation over seeds when there are several."""
    e = np.asarray(errors, dtype=float)
    if len(e) == 1 or e.std() == 0.0:
        return f"{e[0]:+.1e}"
    return f"{e.mean():+.1e} ± {e.std(ddof=1):.0e}"


def fmt_time(seconds):
    t = float(np.median(seconds))
    return f"{t * 1e3:.2g}" if t < 0.01 else f"{t * 1e3:.0f}"


def markdown(rows):
    """Prints the tables of docs/validation-formfactors.md."""
    cases = [c for c, _ in CASES]
    print("| method | parameter | " + " | ".join(f"{c}: error | ms" for c in cases) + " |")
    print("|---|---|" + "---:|---:|" * len(cases))
    conv = [r for r in rows if r["study"] == "convergence"]
    for (method, variant) in STYLE:
        sub = [r for r in conv if r["method"] == method and r["variant"] == variant]
        if not sub:
            continue
        param = sub[0]["parameter"]
        values = sorted({float(r["value"]) for r in sub}, reverse=param == "element_size")
        name = method + (f" ({variant})" if variant else "")
        for value in values:
            cells = []
            for case in cases:
                rs = [r for r in sub if r["case"] == case and float(r["value"]) == value]
                cells.append(fmt_err([float(r["rel_error"]) for r in rs]))
                cells.append(fmt_time([float(r["seconds"]) for r in rs]))
            shown = f"{value:g}" if param != "element_size" else f"1/{round(1 / value)}" if value < 1 else "1"
            print(f"| {name} | {param.replace('_', ' ')} {shown} | " + " | ".join(cells) + " |")
    print()
    print("| study | variant | visibility rays | error (mean ± sd of 8 seeds) | RMS | worst |")
    print("|---|---|---:|---:|---:|---:|")
    vis = [r for r in rows if r["study"] == "visibility"]
    for variant in sorted({r["variant"] for r in vis}):
        for value in sorted({float(r["value"]) for r in vis}):
            e = [float(r["rel_error"]) for r in vis if r["variant"] == variant and float(r["value"]) == value]
            print(
                f"| visibility | {variant} | {value:g} | {fmt_err(e)} | {rms(e):.1e} | "
                f"{max(e, key=abs):+.1e} |"
            )


def convergence_panel(ax, rows, case, title):
    conv = [r for r in rows if r["study"] == "convergence" and r["case"] == case]
    for (method, variant), style in STYLE.items():
        label, colour, marker, default = style
        pts = group([r for r in conv if r["method"] == method and r["variant"] == variant], ["value"])
        if not pts:
            continue
        xs, ys, vals = [], [], []
        for (value,), rs in pts.items():
            xs.append(np.median([float(r["seconds"]) for r in rs]))
            ys.append(max(rms([float(r["rel_error"]) for r in rs]), FLOOR))
            vals.append(float(value))
        # coarse to fine: element sizes shrink, the other parameters grow
        vals = np.asarray(vals)
        order = np.argsort(-vals if pts_parameter(conv, method) == "element_size" else vals)
        xs, ys, vals = np.asarray(xs)[order], np.asarray(ys)[order], vals[order]
        ax.loglog(xs, ys, marker=marker, color=colour, label=label, lw=1.4, ms=5)
        if default is not None and default in vals:
            k = int(np.where(vals == default)[0][0])
            ax.loglog(xs[k], ys[k], marker="o", ms=12, mfc="none", mec=colour, mew=1.5)
    # the limit of the receiver-point methods at h = 1/8
    lim = [r for r in conv if r["method"] == "hemisphere" and r["centre_limit"]]
    if lim:
        e = abs(float(lim[0]["centre_limit"]) / float(lim[0]["exact"]) - 1.0)
        ax.axhline(e, color="0.5", ls="--", lw=1)
        ax.text(
            ax.get_xlim()[0] * 1.3 if ax.get_xlim()[0] > 0 else 1e-4,
            e * 1.25,
            "centre-point limit, h = 1/8",
            color="0.35",
            fontsize=8,
        )
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("wall time per evaluation [s] (2 threads)")
    ax.set_ylabel("relative error (RMS over seeds)")
    ax.set_ylim(FLOOR / 2, 3)
    ax.grid(True, which="major", alpha=0.3)


def aliasing_panel(ax, rows, case, title):
    al = [r for r in rows if r["study"] == "aliasing" and r["case"] == case]
    for variant, colour in [("fixed", "olive"), ("rotated", "tab:green")]:
        pts = group([r for r in al if r["variant"] == variant], ["value"])
        res, err = [], []
        for (value,), rs in sorted(pts.items(), key=lambda kv: float(kv[0][0])):
            e = [float(r["F"]) / float(r["centre_limit"]) - 1.0 for r in rs]
            res.append(float(value))
            err.append(max(rms(e), 1e-8))
            if variant == "rotated":
                ax.semilogy(
                    [float(value)] * len(e), np.maximum(np.abs(e), 1e-8), ".", color=colour, alpha=0.35, ms=4
                )
        name = "fixed" if variant == "fixed" else "rotated (RMS of 4 seeds; dots: each seed)"
        ax.semilogy(res, err, "-", marker="s" if variant == "fixed" else None, ms=3, color=colour, label=name)
    r = np.linspace(16, 256, 50)
    ax.semilogy(r, 0.1 / r, ":", color="0.5", label="∝ 1/resolution")
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("hemicube resolution (pixels along the top face)")
    ax.set_ylabel("|F / centre-point limit − 1|")
    ax.set_ylim(5e-9, 5e-2)
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")


def visibility_panel(ax, rows):
    vis = [r for r in rows if r["study"] == "visibility"]
    for variant, colour, name in [
        ("h=1", "tab:blue", "one element per face (floor straddles the partition)"),
        ("h=1/3", "tab:cyan", "element size 1/3 (middle column straddles)"),
    ]:
        pts = group([r for r in vis if r["variant"] == variant], ["value"])
        n, err = [], []
        for (value,), rs in sorted(pts.items(), key=lambda kv: float(kv[0][0])):
            e = [float(r["rel_error"]) for r in rs]
            n.append(float(value))
            err.append(rms(e))
            ax.loglog([float(value)] * len(e), np.maximum(np.abs(e), 1e-5), ".", color=colour, alpha=0.35, ms=4)
        ax.loglog(n, err, "-o", color=colour, ms=4, label=name)
    n = np.array([4, 4096])
    ax.loglog(n, 1.2 / np.sqrt(n), ":", color="0.5", label="∝ 1/√rays")
    ax.set_title("partitioned room, analytic: visibility rays per element pair", fontsize=10)
    ax.set_xlabel("visibility_rays (default 16)")
    ax.set_ylabel("relative error (RMS of 8 seeds; dots: each seed)")
    ax.set_ylim(1e-5, 3)
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    src = args[0] if args else "scripts/validation/out/formfactor-convergence.csv"
    dst = args[1] if len(args) > 1 else "docs/images/formfactor-convergence.png"
    rows = read(src)
    if "--markdown" in sys.argv:
        markdown(rows)
        return
    fig, axes = plt.subplots(2, 3, figsize=(17, 10.5))
    for ax, (case, title) in zip(axes[0], CASES):
        convergence_panel(ax, rows, case, title)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=4, fontsize=9, frameon=False)
    aliasing_panel(axes[1][0], rows, "parallel", "hemicube aliasing: parallel plates, h = 1/8")
    aliasing_panel(axes[1][1], rows, "perpendicular", "hemicube aliasing: perpendicular plates, h = 1/8")
    visibility_panel(axes[1][2], rows)
    fig.text(
        0.5,
        0.905,
        "large hollow circles: the method's default parameter (hemicube 128, hemisphere 1024 rays, monte-carlo 64)",
        ha="center",
        fontsize=8,
        color="0.3",
    )
    fig.tight_layout(rect=(0, 0, 1, 0.9))
    fig.savefig(dst, dpi=110)
    print(f"wrote {dst}")


if __name__ == "__main__":
    main()
