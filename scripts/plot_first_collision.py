#!/usr/bin/python3
"""Kobayashi problem 1 (cases i and ii) with and without the first-collision source:
the detector lines 1A, 1B, 1C against the reference, and the relative error.

    scripts/plot_first_collision.py [--exe build/ordinate] [--out docs/images/kobayashi_first_collision.png]
                                    [--set key=value ...]

Runs each deck twice on the same grid and ordinates (solver.first_collision = "off" and
"on"); prints the worst relative error of each run and its wall time.
"""
import argparse
import json
import os
import subprocess
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LINES = {"1A": slice(0, 10), "1B": slice(10, 20), "1C": slice(20, 30)}


def run(exe, deck, mode, extra):
    with tempfile.TemporaryDirectory() as out:
        args = [exe, "run", deck, "--out", out, "--quiet", "--set", "output.vtk=false",
                "--set", "solver.first_collision=" + mode]
        for e in extra:
            args += ["--set", e]
        t0 = time.time()
        subprocess.run(args, check=False, stdout=subprocess.DEVNULL)
        wall = time.time() - t0
        return json.load(open(os.path.join(out, "summary.json"))), wall


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--exe", default=os.path.join(ROOT, "build", "ordinate"))
    p.add_argument("--out", default=os.path.join(ROOT, "docs", "images", "kobayashi_first_collision.png"))
    p.add_argument("--set", action="append", default=[], help="deck override for both runs")
    a = p.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5))
    s = list(range(5, 100, 10))
    for row, case in enumerate(("i", "ii")):
        deck = os.path.join(ROOT, "examples", "benchmarks", f"kobayashi1_{case}.toml")
        runs = {mode: run(a.exe, deck, mode, a.set) for mode in ("off", "on")}
        for mode, (summary, wall) in runs.items():
            worst = max(abs(q["incident_radiation"] / q["reference"] - 1) for q in summary["probes"])
            print(f"case {case}, first_collision {mode}: worst relative error {worst:.2e}, {wall:.1f} s")
        for ax, (line, sl) in zip(axes[row], LINES.items()):
            reference = [q["reference"] for q in runs["off"][0]["probes"][sl]]
            ax.semilogy(s, reference, "k-o", label="reference")
            for mode, style in (("off", "b--^"), ("on", "r-s")):
                values = [max(q["incident_radiation"], 1e-12) for q in runs[mode][0]["probes"][sl]]
                worst = max(abs(v / r - 1) for v, r in zip(values, reference))
                ax.semilogy(s, values, style, label=f"first collision {mode} (worst {100 * worst:.1f} %)")
            ax.set_title(f"Kobayashi 1{case}, line {line}")
            ax.set_xlabel("position along the line [cm]")
            ax.set_ylabel("scalar flux")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out, dpi=90)
    print("wrote", a.out)


if __name__ == "__main__":
    main()
