#!/usr/bin/python3
"""PNG plots of a `skyfix bench` run: OUT/plots/{rate,error,time,inlier_ratio,rotation}.png.

    /usr/bin/python3 scripts/plot_bench.py OUT        # OUT holds results.csv (and rotation.csv)

`skyfix bench` runs this itself after writing its tables. It needs Debian's python3-matplotlib
(scripts/install-deps.sh installs it); nothing else. One panel per data set; bars per method
(features + matcher + filter), in the CSV's order.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def num(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def label(r):
    return f"{r['features']} + naive" if r["matcher"] == "naive" else f"{r['features']} + {r['matcher']} + {r['filter']}"


def by_dataset(rows):
    out = {}
    for r in rows:
        out.setdefault(r["dataset"], []).append(r)
    return out


def bars(rows, out, name, title, ylabel, value, ylim=None):
    groups = by_dataset(rows)
    # One colour per feature stage (any node type, a plugin's included), in first-seen order.
    stages = []
    for r in rows:
        if r["features"] not in stages:
            stages.append(r["features"])
    fig, axes = plt.subplots(1, len(groups), figsize=(4.2 * len(groups) + 0.6, 3.6), dpi=90, squeeze=False)
    for ax, (ds, rs) in zip(axes[0], groups.items()):
        ys = [value(r) for r in rs]
        colours = ["#888888" if r["matcher"] == "naive" else "C%d" % (stages.index(r["features"]) % 10) for r in rs]
        ax.bar(range(len(rs)), [0 if math.isnan(y) else y for y in ys], color=colours)
        for i, y in enumerate(ys):
            if math.isnan(y):
                ax.text(i, 0, "n/a", ha="center", va="bottom", fontsize=7)
        ax.set_xticks(range(len(rs)))
        ax.set_xticklabels([label(r) for r in rs], rotation=60, ha="right", fontsize=7)
        ax.set_title(ds, fontsize=9)
        ax.set_ylabel(ylabel, fontsize=8)
        if ylim:
            ax.set_ylim(*ylim)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = os.path.join(out, "plots", name + ".png")
    fig.savefig(path)
    plt.close(fig)
    return path


def rotation_plot(rows, out):
    groups = by_dataset(rows)
    fig, axes = plt.subplots(1, len(groups), figsize=(4.2 * len(groups) + 0.6, 3.4), dpi=90, squeeze=False)
    for ax, (ds, rs) in zip(axes[0], groups.items()):
        kinds = []
        for r in rs:
            if r["features"] not in kinds:
                kinds.append(r["features"])
        for k in kinds:
            pts = sorted((num(r["angle_deg"]), 100 * num(r["matching_rate"])) for r in rs if r["features"] == k)
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=k)
        ax.set_xticks(sorted({num(r["angle_deg"]) for r in rs}))
        ax.set_xlabel("rotation, degrees", fontsize=8)
        ax.set_ylabel("matching rate, % (correct / tentative)", fontsize=8)
        ax.set_ylim(0, 100)
        ax.set_title(ds, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Matching rate against rotation", fontsize=10)
    fig.tight_layout()
    path = os.path.join(out, "plots", "rotation.png")
    fig.savefig(path)
    plt.close(fig)
    return path


def main(out):
    results = os.path.join(out, "results.csv")
    if not os.path.exists(results):
        sys.exit(f"plot_bench: {results} not found (run skyfix bench first)")
    os.makedirs(os.path.join(out, "plots"), exist_ok=True)
    rows = list(csv.DictReader(open(results)))
    written = []
    if rows:
        written.append(bars(rows, out, "rate", "Localization rate (within the radius, no prior)", "localized, %",
                            lambda r: 100 * num(r["rate"]), (0, 100)))
        written.append(bars(rows, out, "error", "Median error of the localized frames", "median error, m",
                            lambda r: num(r["median_m"])))
        written.append(bars(rows, out, "time", "Localization time per frame (features excluded)", "ms per frame",
                            lambda r: num(r["ms_per_frame"])))
        written.append(bars(rows, out, "inlier_ratio", "Inlier ratio (inliers / tentative matches)", "inlier ratio",
                            lambda r: num(r["inlier_ratio"]), (0, 1)))
    rot = os.path.join(out, "rotation.csv")
    if os.path.exists(rot):
        rrows = list(csv.DictReader(open(rot)))
        if rrows:
            written.append(rotation_plot(rrows, out))
    print("plot_bench: wrote " + ", ".join(written))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
