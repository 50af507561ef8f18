#!/usr/bin/env python3
"""Markdown tables of the naip-nd cross-year matrix (scripts/naip_matrix.sh's CSV).

    python3 scripts/naip_table.py out/bench/naip_matrix.csv > table.md

One table per method (feature + filter, and the naive approach): rows are map years, columns
query years, each cell "rate% / median m" (false fixes flagged with !N). Then a summary:
mean localization rate and total false fixes per method.
"""
import csv
import sys
from collections import defaultdict


def year(name):
    return name.split("_")[-1][:4]


def main(path):
    rows = list(csv.DictReader(open(path)))
    if not rows:
        sys.exit(f"{path}: no rows")
    cells = defaultdict(dict)
    years = sorted({year(r["map"]) for r in rows} | {year(r["queries"]) for r in rows})
    for r in rows:
        cells[(r["features"], r["filter"])][(year(r["map"]), year(r["queries"]))] = r
    order = sorted(cells, key=lambda k: (k[0], k[1] == "naive", k[1]))
    print("| method | mean rate | frames localized | false fixes | mean ms/frame |")
    print("|---|---|---|---|---|")
    for key in order:
        c = cells[key].values()
        loc = sum(int(r["localized"]) for r in c)
        n = sum(int(r["frames"]) for r in c)
        false = sum(int(r["false_fixes"]) for r in c)
        ms = sum(float(r["ms_per_frame"]) for r in c) / len(c)
        print(f"| {key[0]} + {key[1]} | {100.0 * loc / n:.1f}% | {loc}/{n} | {false} | {ms:.0f} |")
    for key in order:
        print(f"\n**{key[0]} + {key[1]}** (rows: map year, columns: query year; rate / median error; !N false fixes)\n")
        print("| map \\ queries | " + " | ".join(years) + " |")
        print("|---" * (len(years) + 1) + "|")
        for m in years:
            out = []
            for q in years:
                r = cells[key].get((m, q))
                if r is None:
                    out.append("-")
                    continue
                med = float(r["median_m"]) if r["median_m"] not in ("", "nan") else float("nan")
                s = f"{100 * float(r['rate']):.0f}%"
                if med == med:
                    s += f" / {med:.1f} m"
                if int(r["false_fixes"]):
                    s += f" !{r['false_fixes']}"
                out.append(s)
            print(f"| {m} | " + " | ".join(out) + " |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/bench/naip_matrix.csv")
