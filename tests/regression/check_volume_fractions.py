#!/usr/bin/python3
"""Regions keep their true volumes on any grid (grid.volume_fractions, the default).

1. A disc source of radius 0.15 on 20^2 cells, centred on a grid node and off it, emits
   its exact power 4 pi S pi r^2 to 1 % (measured: 9e-4 and 3e-4). By cell centres alone
   the centred one is 13 % high (-43 % on 10^2), which the test also checks, so that it
   is the fractions that make it hold.
2. A sphere of radius 0.3 on 16^3 cells: power to 1 %.
3. A 1D box whose ends fall inside cells: exact to 1e-12 (boxes are clipped exactly).
4. `ordinate study --refine space` on the disc: the average G around it changes less at
   every refinement (by cell centres it does not: the shape jumps between grids).
Usage: check_volume_fractions.py ORDINATE
"""
import json
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from checks import expect, finish  # noqa: E402

exe = sys.argv[1]

DISC = """[problem]
name = "disc"
[grid]
cells = [20, 20]
lower = [0.0, 0.0]
upper = [1.0, 1.0]
[angles]
n_mu = 4
n_phi = 16
[[region]]
sigma_a = 1.0
[[region]]
shape = "sphere"
center = [{cx}, {cy}]
radius = 0.15
source = 1.0
[solver]
scheme = "diamond"
[output]
vtk = false
[[output.average]]
name = "around the disc"
lower = [0.3, 0.3]
upper = [0.7, 0.7]
"""


def emission(work, label, deck, *sets):
    path = os.path.join(work, label + ".toml")
    with open(path, "w") as f:
        f.write(deck)
    out = os.path.join(work, label)
    args = [a for s in sets for a in ("--set", s)]
    subprocess.run([exe, "run", path, "--out", out, "--quiet", "--threads", "2", *args], check=True)
    return json.load(open(os.path.join(out, "summary.json")))["balance"]["emission"]


with tempfile.TemporaryDirectory() as work:
    exact = 4 * math.pi * math.pi * 0.15 ** 2
    for cx, cy in ((0.5, 0.5), (0.43, 0.51)):
        deck = DISC.format(cx=cx, cy=cy)
        power = emission(work, f"disc_{cx}", deck)
        print(f"  disc at ({cx}, {cy}) on 20^2: power / exact - 1 = {power / exact - 1:.2e}")
        expect(f"the disc at ({cx}, {cy}) emits its exact power to 1 %", abs(power / exact - 1) < 1e-2)
    centres = emission(work, "disc_centres", DISC.format(cx=0.5, cy=0.5), "grid.volume_fractions=false")
    print(f"  by cell centres: power / exact - 1 = {centres / exact - 1:.2e}")
    expect("by cell centres alone the centred disc is far off (what the fractions mend)",
           abs(centres / exact - 1) > 0.1)

    sphere = DISC.format(cx=0.5, cy=0.5).replace("cells = [20, 20]", "cells = [16, 16, 16]") \
        .replace("[0.0, 0.0]", "[0.0, 0.0, 0.0]").replace("[1.0, 1.0]", "[1.0, 1.0, 1.0]") \
        .replace("center = [0.5, 0.5]", "center = [0.5, 0.52, 0.47]").replace("radius = 0.15", "radius = 0.3") \
        .replace("lower = [0.3, 0.3]", "lower = [0.25, 0.25, 0.25]").replace("upper = [0.7, 0.7]", "upper = [0.75, 0.75, 0.75]") \
        .replace("n_phi = 16", "n_phi = 8")
    power = emission(work, "sphere", sphere)
    exact3 = 4 * math.pi * 4 / 3 * math.pi * 0.3 ** 3
    print(f"  sphere on 16^3: power / exact - 1 = {power / exact3 - 1:.2e}")
    expect("the sphere emits its exact power to 1 %", abs(power / exact3 - 1) < 1e-2)

    box = """[problem]
name = "box"
[grid]
cells = [10]
lower = [0.0]
upper = [1.0]
[angles]
n_mu = 4
n_phi = 4
polar_axis = "x"
[[region]]
sigma_a = 1.0
[[region]]
shape = "box"
lower = [0.1234]
upper = [0.6789]
source = 1.0
[output]
vtk = false
"""
    power = emission(work, "box", box)
    expect("a box between grid lines emits exactly 4 pi S length", abs(power / (4 * math.pi * 0.5555) - 1) < 1e-12,
           f"{power / (4 * math.pi * 0.5555) - 1:.2e}")

    deck = os.path.join(work, "study.toml")
    with open(deck, "w") as f:
        f.write(DISC.format(cx=0.5, cy=0.5))
    study = os.path.join(work, "study")
    subprocess.run([exe, "study", deck, "--refine", "space", "--levels", "4", "--repeats", "1",
                    "--threads", "2", "--out", study, "--quiet"], check=True, capture_output=True)
    runs = json.load(open(os.path.join(study, "study.json")))["runs"]
    values = [row["functionals"][0] for row in runs]
    steps = [abs(b - a) for a, b in zip(values, values[1:])]
    print("  study: average G", ", ".join(f"{v:.6f}" for v in values))
    expect("the study's average G settles: each refinement changes it less",
           all(b < a for a, b in zip(steps, steps[1:])), steps)
finish()
