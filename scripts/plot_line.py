#!/usr/bin/python3
"""Plots a line-out (NAME_line_<name>.csv, from [[output.line]]): G and the flux component
along the line, F · t (t the line's unit direction, from its first and last points),
against the distance s, and, where the line has per-bin columns, each bin's G on a log
scale.

    scripts/plot_line.py LINE.csv [--out PNG] [--title TEXT]
"""
import csv
import math
import sys


def along_line_flux(rows):
    """The line's unit direction t and F · t at each row (rows as csv.DictReader gives them)."""
    first, last = rows[0], rows[-1]
    d = [float(last[c]) - float(first[c]) for c in ("x", "y", "z")]
    length = math.sqrt(sum(c * c for c in d))
    if length == 0.0:
        raise ValueError("the line has zero length: from = to, so it has no direction")
    t = [c / length for c in d]
    return t, [sum(float(r[f]) * tc for f, tc in zip(("F_x", "F_y", "F_z"), t)) for r in rows]


def main(args):
    out = args[args.index("--out") + 1] if "--out" in args else None
    title = args[args.index("--title") + 1] if "--title" in args else None
    path = [a for a in args if not a.startswith("--") and a not in (out, title)][0]
    with open(path) as f:
        rows = list(csv.DictReader(f))

    # Imported here, so that along_line_flux can be imported without matplotlib.
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = [float(r["s"]) for r in rows]
    t, flux = along_line_flux(rows)
    bins = sorted({k for k in rows[0] if k.startswith("incident_radiation_bin")})
    fig, axes = plt.subplots(1, 2 if bins else 1, figsize=(11 if bins else 6, 4.2), squeeze=False)
    left = axes[0][0]
    left.plot(s, [float(r["incident_radiation"]) for r in rows], label="G")
    left.plot(s, flux, label="F · t")
    left.set_xlabel("s (distance along the line)")
    left.set_title("t = (" + ", ".join(f"{c:.3g}" for c in t) + ")", fontsize=9)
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


if __name__ == "__main__":
    main(sys.argv[1:])
