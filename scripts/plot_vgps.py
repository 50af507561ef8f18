#!/usr/bin/python3
"""docs/img/global_search_vs_tiles.png: global search time against map size (docs/results.md,
figures from `taskset -c 0 build/bin/vgps_bench --benchmark_filter=GlobalSearch`).

    /usr/bin/python3 scripts/plot_vgps.py [tiles,ms ...]     # e.g. 25,26.0 100,17.8 ...
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

points = [tuple(float(v) for v in a.split(",")) for a in sys.argv[1:]] or [
    (25, 26.0), (100, 17.8), (400, 38.5), (1600, 32.7)]
tiles, ms = zip(*points)
fig, ax = plt.subplots(figsize=(5, 3.2), dpi=100)
ax.plot(tiles, ms, "o-", label="tile_matcher global search")
ax.plot(tiles, [ms[0] * t / tiles[0] for t in tiles], "--", color="grey", label="linear in tiles (from the first point)")
ax.set_xscale("log")
ax.set_yscale("log")
ax.set_xlabel("map tiles (256 px, 50% overlap)")
ax.set_ylabel("ms per frame (one core)")
ax.set_title("Global search time against map size")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig("docs/img/global_search_vs_tiles.png")
print("wrote docs/img/global_search_vs_tiles.png")
