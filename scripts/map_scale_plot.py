#!/usr/bin/python3
"""The map scale study's picture (docs/img/map_scale.png) from scripts/map_scale.sh's results.txt.

    /usr/bin/python3 scripts/map_scale_plot.py out/map_scale/results.txt docs/img/map_scale.png

Per world (its area in km²): the database's size, the peak memory of a 30-frame global
search, and the median and p90 time of one global search on one core, with the lines they
extrapolate along to 1,000 and 10,000 km² (size and index memory grow with the area; the
cache, the vocabulary and the time per frame do not).
"""
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def parse(path):
    worlds, cur = [], None
    for line in open(path, encoding="utf-8"):
        m = re.match(r"== (\d+) km²", line)
        if m:
            cur = {"km2": float(m.group(1))}
            worlds.append(cur)
            continue
        if cur is None:
            continue
        if m := re.match(r"database: (\d+) MB", line):
            cur["db_mb"] = float(m.group(1))
        elif m := re.search(r"global search per frame: median ([\d.]+) ms, p90 ([\d.]+) ms", line):
            cur["median_ms"], cur["p90_ms"] = float(m.group(1)), float(m.group(2))
        elif m := re.search(r"peak resident ([\d.]+) MB", line):
            cur["peak_mb"] = float(m.group(1))
        elif m := re.search(r"tile words \((\d+) B/tile", line):
            cur["index_b_per_tile"] = float(m.group(1))
    return [w for w in worlds if {"db_mb", "median_ms", "peak_mb"} <= w.keys()]


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    worlds = parse(sys.argv[1])
    if not worlds:
        sys.exit(f"{sys.argv[1]}: no world with database, peak memory and time per frame")
    km2 = [w["km2"] for w in worlds]
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    a.loglog(km2, [w["db_mb"] for w in worlds], "o-", label="database on disk")
    a.loglog(km2, [w["peak_mb"] for w in worlds], "s-", label="peak memory, 30 global frames")
    per_km2 = worlds[-1]["db_mb"] / worlds[-1]["km2"]
    ext = [worlds[-1]["km2"], 1000, 10000]
    a.loglog(ext, [per_km2 * x for x in ext], "o:", color="C0", alpha=0.5, label=f"extrapolated ({per_km2:.1f} MB/km²)")
    base = worlds[-1]["peak_mb"]
    tiles_per_km2 = 61  # 512 px tiles at 0.5 m, 50% overlap
    a.loglog(ext, [base + (x - ext[0]) * tiles_per_km2 * 1.0e-3 for x in ext], "s:", color="C1", alpha=0.5,
             label="extrapolated (+1 KB of index a tile)")
    a.set_xlabel("map area, km²")
    a.set_ylabel("MB")
    a.set_title("size and memory")
    a.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=8)
    b.semilogx(km2, [w["median_ms"] for w in worlds], "o-", label="median")
    b.semilogx(km2, [w["p90_ms"] for w in worlds], "s-", label="p90")
    b.axhline(100, color="grey", ls="--", lw=1, label="100 ms")
    b.set_xlabel("map area, km²")
    b.set_ylabel("ms per frame (one core, features excluded)")
    b.set_title("global search, no prior")
    b.set_ylim(0, max(150, max(w["p90_ms"] for w in worlds) * 1.15))
    b.grid(True, which="both", alpha=0.3)
    b.legend(fontsize=8)
    fig.suptitle("skyfix tile databases, generated worlds at 0.5 m/px (scripts/map_scale.sh)")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)
    print(f"map_scale_plot: wrote {sys.argv[2]} ({len(worlds)} worlds)")


if __name__ == "__main__":
    main()
