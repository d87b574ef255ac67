#!/usr/bin/python3
"""Work-precision plots of an `ordinate study` directory.

Reads DIR/study.csv and writes DIR/work_precision.png (error against wall time, one
curve per refined axis and scheme) and DIR/convergence.png (error against resolution,
with each curve's observed order in its label); every legend says whether the errors are
against the deck's references or a Richardson extrapolation, and the time axis how many
repeats each level's time is the minimum of. Usage: plot_study.py DIR
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

directory = sys.argv[1]
with open(f"{directory}/study.csv") as f:
    rows = list(csv.DictReader(f))
curves = {}
for r in rows:
    curves.setdefault((r["axis"], r["scheme"]), []).append(r)

def finite(values):
    return [v for v in values if math.isfinite(v) and v > 0]

def against(rs):
    """What the curve's errors are measured against, as a legend says it."""
    method = rs[0].get("error_against", "")
    return "vs reference" if method == "reference" else "vs Richardson extrapolation" if method == "richardson" else method


def repeats(rows):
    counts = sorted({int(r["repeats"]) for r in rows if r.get("repeats")})
    return f"min of {counts[-1]} runs" if counts else "one run"


fig, ax = plt.subplots(figsize=(6.4, 4.8))
for (axis, scheme), rs in curves.items():
    pts = [(float(r["wall_seconds"]), float(r["error"])) for r in rs if math.isfinite(float(r["error"])) and float(r["error"]) > 0]
    if pts:
        ax.loglog(*zip(*pts), "o-", label=f"{axis} ({scheme}), {against(rs)}")
ax.set_xlabel(f"wall time [s] ({repeats(rows)} per level)")
ax.set_ylabel("max relative error")
ax.set_title("Work-precision: error against wall time")
ax.grid(True, which="both", alpha=0.3)
ax.legend()
fig.tight_layout()
fig.savefig(f"{directory}/work_precision.png", dpi=120)

fig, ax = plt.subplots(figsize=(6.4, 4.8))
for (axis, scheme), rs in curves.items():
    pts = [(float(r["spacing"]), float(r["error"])) for r in rs if math.isfinite(float(r["error"])) and float(r["error"]) > 0]
    # The curve's order: least squares over its printed errors, as study prints it
    # (empty where the levels give none), marked where it has not settled.
    order = rs[0].get("curve_order", "")
    settled = rs[0].get("curve_pre_asymptotic", "false") == "false"
    label = f"{axis} ({scheme}), {against(rs)}" + (
        f", order {float(order):.2f}" + ("" if settled else " (pre-asymptotic)") if order else "")
    if pts:
        ax.loglog(*zip(*pts), "o-", label=label)
ax.set_xlabel("resolution: h (space), 1/ordinates (angle), 1/bins (frequency)")
ax.set_ylabel("max relative error")
ax.set_title("Error against resolution")
ax.invert_xaxis()
ax.grid(True, which="both", alpha=0.3)
ax.legend()
fig.tight_layout()
fig.savefig(f"{directory}/convergence.png", dpi=120)
