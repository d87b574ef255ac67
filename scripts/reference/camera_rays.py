#!/usr/bin/python3
"""Reference path lengths for camera pixels through graded indices, by an integration of
the ray equation independent of Ordinate's (solver/rays): the optical parameter tau
(ds = eta dtau) with
    dr/dtau = p,   dp/dtau = grad(eta^2 / 2),   ds/dtau = eta,
SciPy's DOP853 at rtol 1e-12, events where the ray leaves the domain's box (and, for the
Luneburg sphere, where it crosses the sphere, since grad(eta^2 / 2) has a kink there).
In an emission-only medium with uniform sigma_a = kappa and temperature, L / eta^2 along
a ray grows by kappa B per unit length less its absorption, so a pixel's radiance is
    L = eta_view^2 B (1 - exp(-kappa S)),
S the curved path length inside the domain and eta_view the index where the ray enters
it: the pixel needs only S and eta_view, which this script writes per pixel to
tests/regression/decks/camera_rays_reference.json (tests/regression/camera_test.cpp
compares). The cases' decks are tests/regression/decks/camera_grin_2d.toml and
camera_luneburg_3d.toml; the pixel convention is the one docs/decks.md states for
[[output.camera]]: columns along right = look x up, rows along up, square pixels, and for
a perspective camera a screen at unit distance of half-width tan(fov / 2).
Usage: scripts/reference/camera_rays.py [--out FILE]
"""
import argparse
import json
import math
import os

import numpy as np
from scipy.integrate import solve_ivp

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def grin_2d():
    # eta^2 = 2.25 - 1.44 y^2 on [0, 2] x [-1, 1], uniform in z.
    return {
        "deck": "tests/regression/decks/camera_grin_2d.toml",
        "lower": [0.0, -1.0], "upper": [2.0, 1.0],
        "eta2": lambda r: 2.25 - 1.44 * r[1] ** 2,
        "half_grad_eta2": lambda r: np.array([0.0, -1.44 * r[1], 0.0]),
        "spheres": [],
        "cameras": [
            {"name": "edge_on", "perspective": True, "position": [-1.0, 0.3, 0.0],
             "look": [1.0, 0.0, 0.0], "up": [0.0, 0.0, 1.0], "fov": 60.0, "pixels": [48, 1]},
            {"name": "tilted", "perspective": True, "position": [-0.8, -0.2, 0.4],
             "look": [1.0, 0.15, -0.2], "up": [0.0, 0.0, 1.0], "fov": 50.0, "pixels": [12, 8]},
        ],
    }


def luneburg_3d():
    # eta^2 = 2 - r^2 in the unit sphere, 1 outside, on [-1.2, 1.2]^3.
    inside = lambda r: float(np.dot(r, r)) < 1.0
    return {
        "deck": "tests/regression/decks/camera_luneburg_3d.toml",
        "lower": [-1.2] * 3, "upper": [1.2] * 3,
        "eta2": lambda r: 2.0 - float(np.dot(r, r)) if inside(r) else 1.0,
        "half_grad_eta2": lambda r: -np.asarray(r) if inside(r) else np.zeros(3),
        "spheres": [1.0],
        "cameras": [
            {"name": "side", "perspective": False, "position": [-2.0, 0.05, -0.03],
             "look": [1.0, 0.0, 0.0], "up": [0.0, 0.0, 1.0], "width": 2.2, "pixels": [16, 16]},
        ],
    }


def pixel_ray(cam, column, row):
    look = np.array(cam["look"], float)
    look /= np.linalg.norm(look)
    up = np.array(cam["up"], float)
    up -= np.dot(up, look) * look
    up /= np.linalg.norm(up)
    right = np.cross(look, up)
    nx, ny = cam["pixels"]
    u, v = (column + 0.5) / nx - 0.5, (row + 0.5) / ny - 0.5
    aspect = ny / nx
    position = np.array(cam["position"], float)
    if not cam["perspective"]:
        return position + u * cam["width"] * right + v * cam["width"] * aspect * up, look
    half = math.tan(math.radians(cam["fov"]) / 2)
    d = look + 2 * u * half * right + 2 * v * half * aspect * up
    return position, d / np.linalg.norm(d)


def box_entry(case, origin, d):
    """Where the straight line enters the box of the grid's axes, or None."""
    t_in, t_out = 0.0, math.inf
    for a in range(len(case["lower"])):
        lo, hi = case["lower"][a], case["upper"][a]
        if d[a] == 0.0:
            if not lo <= origin[a] <= hi:
                return None
            continue
        t0, t1 = sorted(((lo - origin[a]) / d[a], (hi - origin[a]) / d[a]))
        t_in, t_out = max(t_in, t0), min(t_out, t1)
    return None if t_in > t_out else origin + t_in * d


def path_length(case, start, d):
    """S: the arc length from `start` along the ray until it leaves the box."""
    dims = len(case["lower"])
    eta0 = math.sqrt(case["eta2"](start))

    def rhs(_, y):
        r, p = y[:3], y[3:6]
        return np.concatenate([p, case["half_grad_eta2"](r), [math.sqrt(case["eta2"](r))]])

    events = []
    for a in range(dims):
        for bound in (case["lower"][a], case["upper"][a]):
            ev = lambda _, y, a=a, b=bound: y[a] - b
            ev.terminal = True
            events.append(ev)
    for radius in case["spheres"]:
        ev = lambda _, y, R=radius: float(np.dot(y[:3], y[:3])) - R * R
        ev.terminal = True
        events.append(ev)
    y = np.concatenate([start, eta0 * d, [0.0]])
    travelled = 0.0
    for _ in range(20):
        # The first event fires at the start itself (it lies on a face): nudge past it.
        sol = solve_ivp(rhs, (0.0, 100.0), y, method="DOP853", rtol=1e-12, atol=1e-13,
                        events=events, first_step=1e-6)
        y = sol.y[:, -1]
        r = y[:3]
        leaving = any(
            (r[a] <= case["lower"][a] + 1e-12 and y[3 + a] < 0) or
            (r[a] >= case["upper"][a] - 1e-12 and y[3 + a] > 0) for a in range(dims))
        if leaving:
            return y[6] - travelled
        # A sphere crossed: carry on across it (renormalizing |p| = eta on the new side is
        # not needed, eta is continuous there); step a little past the event.
        y = y + 1e-9 * rhs(0.0, y)
    raise RuntimeError("ray did not leave the domain")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(ROOT, "tests", "regression", "decks",
                                                  "camera_rays_reference.json"))
    args = ap.parse_args()
    out = {"about": __doc__.strip().splitlines()[0], "generator": "scripts/reference/camera_rays.py",
           "cases": {}}
    for case in (grin_2d(), luneburg_3d()):
        for cam in case["cameras"]:
            pixels = []
            for row in range(cam["pixels"][1]):
                for column in range(cam["pixels"][0]):
                    origin, d = pixel_ray(cam, column, row)
                    start = box_entry(case, origin, d)
                    if start is None:
                        pixels.append(None)
                        continue
                    pixels.append({"S": path_length(case, start, d),
                                   "eta_view": math.sqrt(case["eta2"](start))})
            out["cases"][os.path.basename(case["deck"]) + ":" + cam["name"]] = {
                "deck": case["deck"], "camera": cam["name"], "pixels": pixels}
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print("wrote", args.out)


if __name__ == "__main__":
    main()
