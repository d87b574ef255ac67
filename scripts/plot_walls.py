#!/usr/bin/python3
"""Plots a run's wall maps (NAME_wall_<face>.csv, from output.wall_maps = true): per face,
the net flux into the wall (its heat load), the flux incident on it and the flux it emits,
against the position along the face. Units are those of the run (W m^-2 in SI).

    scripts/plot_walls.py RUN_DIR [--out PNG] [--title TEXT]
"""
import csv
import glob
import os
import sys


def along_face(rows):
    """The coordinate that varies along a face's cells (x, y or z), and its values."""
    for axis in ("x", "y", "z"):
        values = [float(r[axis]) for r in rows]
        if max(values) > min(values):
            return axis, values
    return "x", [float(rows[0]["x"])] * len(rows)


def main(args):
    out = args[args.index("--out") + 1] if "--out" in args else None
    title = args[args.index("--title") + 1] if "--title" in args else None
    run_dir = [a for a in args if not a.startswith("--") and a not in (out, title)][0]
    order = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"]
    files = sorted(glob.glob(os.path.join(run_dir, "*_wall_*.csv")),
                   key=lambda p: order.index(p.rsplit("_wall_", 1)[1][:-4]))
    if not files:
        sys.exit(f"{run_dir}: no NAME_wall_<face>.csv (run with output.wall_maps = true)")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(files), figsize=(3.6 * len(files), 3.6), squeeze=False)
    for ax, path in zip(axes[0], files):
        with open(path) as f:
            rows = list(csv.DictReader(f))
        axis, s = along_face(rows)
        for column, label in (("net_into_wall", "net into wall"), ("incident", "incident"),
                              ("emitted", "emitted")):
            ax.plot(s, [float(r[column]) for r in rows], label=label, marker="." if len(rows) < 40 else None)
        face = os.path.basename(path).rsplit("_wall_", 1)[1][:-4]
        ax.set_title(face)
        ax.set_xlabel(axis)
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("flux per unit area")
    axes[0][0].legend(fontsize=7)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out or os.path.join(run_dir, "walls.png"), dpi=100)


if __name__ == "__main__":
    main(sys.argv[1:])
