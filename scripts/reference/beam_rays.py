#!/usr/bin/python3
"""Reference cell averages of G for a collimated beam through a 2D graded index, by forward
ray tracing independent of Ordinate's (solver/rays): the ray equation in arc length,
    dr/ds = p / eta,   dp/ds = grad eta,
with the analytic gradient, SciPy's DOP853 at rtol 1e-11 with dense output, and each ray's
track length per cell from its path sampled every DS (each piece to the cell of its
midpoint). The beam's flux F through the window is split into N_RAYS rays at the centres
of equal strips (power F dy each); a ray's power falls as exp(-sigma_a s), and a cell's G
is the power it carries times the track length inside, summed over rays, per unit area.
Case: tests/regression/decks/beam_grin_2d.toml (eta = 1.5 (1 - 2 y^2) on [0, 4] x
[-0.5, 0.5], 120 x 40 cells, sigma_a = 0.05, window y in [-0.3, 0.3], F = 1). Written:
G on the two rows of cells next to the axis (j = 19, 20) to
tests/regression/decks/beam_rays_reference.json (tests/regression/beam_test.cpp compares).
Usage: scripts/reference/beam_rays.py [--rays N] [--ds DS] [--out FILE]
"""
import argparse
import json
import os

import numpy as np
from scipy.integrate import solve_ivp

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LX, LY0, LY1, NX, NY = 4.0, -0.5, 0.5, 120, 40
SIGMA, WINDOW, FLUX = 0.05, (-0.3, 0.3), 1.0


def eta(y):
    return 1.5 * (1 - 2 * y * y)


def rhs(_, q):
    x, y, px, py = q
    e = eta(y)
    return [px / e, py / e, 0.0, 1.5 * (-4 * y)]


def leave(_, q):
    x, y = q[0], q[1]
    return min(x, LX - x, y - LY0, LY1 - y)


leave.terminal = True
leave.direction = -1


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rays", type=int, default=3000)
    ap.add_argument("--ds", type=float, default=2e-4)
    ap.add_argument("--out", default=os.path.join(ROOT, "tests", "regression", "decks",
                                                  "beam_rays_reference.json"))
    args = ap.parse_args()
    dx, dy = LX / NX, (LY1 - LY0) / NY
    G = np.zeros((NY, NX))
    width = (WINDOW[1] - WINDOW[0]) / args.rays
    for n in range(args.rays):
        y0 = WINDOW[0] + (n + 0.5) * width
        sol = solve_ivp(rhs, (0.0, 50.0), [1e-12, y0, eta(y0), 0.0], method="DOP853", rtol=1e-11,
                        atol=1e-12, events=leave, dense_output=True)
        S = sol.t[-1]
        m = int(np.ceil(S / args.ds))
        s = np.linspace(0.0, S, m + 1)
        mid = 0.5 * (s[1:] + s[:-1])
        piece = np.diff(s)
        xy = sol.sol(mid)
        i = np.clip(((xy[0] - 0.0) / dx).astype(int), 0, NX - 1)
        j = np.clip(((xy[1] - LY0) / dy).astype(int), 0, NY - 1)
        power = FLUX * width * np.exp(-SIGMA * mid)
        np.add.at(G, (j, i), power * piece)
    G /= dx * dy
    rows = {str(j): G[j].tolist() for j in (NY // 2 - 1, NY // 2)}
    out = {"about": __doc__.strip().splitlines()[0], "generator": "scripts/reference/beam_rays.py",
           "deck": "tests/regression/decks/beam_grin_2d.toml", "rays": args.rays, "ds": args.ds,
           "rows": rows}
    with open(args.out, "w") as f:
        json.dump(out, f)
        f.write("\n")
    print("wrote", args.out)


if __name__ == "__main__":
    main()
