#!/usr/bin/python3
"""Plots a line-out (NAME_line_<name>.csv, from [[output.line]]): G and the flux component
along the line against the distance s, and, where the line has per-bin columns, each
bin's G on a log scale.

    scripts/plot_line.py LINE.csv [--out PNG] [--title TEXT]
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

args = sys.argv[1:]
out = args[args.index("--out") + 1] if "--out" in args else None
title = args[args.index("--title") + 1] if "--title" in args else None
path = [a for a in args if not a.startswith("--") and a not in (out, title)][0]
rows = list(csv.DictReader(open(path)))
s = [float(r["s"]) for r in rows]
bins = sorted({k for k in rows[0] if k.startswith("incident_radiation_bin")})
fig, axes = plt.subplots(1, 2 if bins else 1, figsize=(11 if bins else 6, 4.2), squeeze=False)
left = axes[0][0]
left.plot(s, [float(r["incident_radiation"]) for r in rows], label="G")
left.plot(s, [float(r["F_x"]) for r in rows], label="F_x")
left.set_xlabel("s (distance along the line)")
left.legend()
left.grid(alpha=0.3)
if bins:
    right = axes[0][1]
    for b in bins:
        right.semilogy(s, [max(float(r[b]), 1e-300) for r in rows], label=b.replace("incident_radiation_", "G "))
    right.set_xlabel("s")
    right.set_ylabel("G per bin")
    right.legend(fontsize=7)
    right.grid(alpha=0.3)
if title:
    fig.suptitle(title)
fig.tight_layout()
fig.savefig(out or path.replace(".csv", ".png"), dpi=100)
