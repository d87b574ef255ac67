#!/usr/bin/python3
"""The Luneburg lens's focal column against rays: G along the column of cells x in [1, 1.05]
(the one tests/regression/refraction_test.cpp measures the spot on) from
examples/benchmarks/luneburg_lens.toml as it stands (60 x 60 cells, 8 x 32 ordinates, step,
second-order angles, the default), against the cell averages of the same discrete beam's
rays traced through the lens by scripts/reference/luneburg_profile.py
(tests/regression/decks/luneburg_profile_reference.json, case 60_8x32).

The deck's beam is symmetric about the axis, so its peak and centroid only say that the spot
is centred; they do not depend on the focal length. Its upper half (window y in [0, 0.4]: the
same rays, one run more) is what pins the focal length: its rays cross the axis at the focus,
so its centroid does too, and a first moment is what discrete ordinates get right even where
they smear a focus. Checked:
  full beam, focal column: peak y (the rays' two family foci at +-0.075, S_N's single peak at
    +-0.025: within 1.5 cells up to the sign), centroid (within 0.005), RMS width (above the
    rays' and at most 2.5 times it: the angular discretisation widens a focus, measured 2.4x)
  half beam: centroid on the focal column (within 0.01; it moves 0.22 per unit of focal
    length) and the axis crossing of the line through its centroids on the columns centred in
    [0.75, 1.25], the focal length itself (within 0.04), with its slope (within 15 %); the
    same half beam with upwind angles must miss that crossing (measured 0.827: first-order
    angular redistribution focuses short), so the tolerance is one a wrong focus fails.
Measured (60 x 60, 8 x 32): centroid -0.0132 vs -0.0154, crossing 0.969 vs 0.986, slope
-0.236 vs -0.220, RMS width 0.225 vs 0.094. Fail: a lens eta^2 = 1 + s (1 - rho^2) with
s = 0.9, 1.1, 0.8 or 1.25 (rays: crossings 1.094 for 0.8, 0.881 for 1.25; S_N 1.030, 0.920,
1.107, 0.861), and the S_N column taken at x = 0.825, 0.975, 1.175 or 1.425 instead of 1.025
(--set, --column below). The three runs take 2.5 s on 2 idle cores, 11 s while a build
shares them.
Usage: check_luneburg_profile.py ORDINATE SOURCE_DIR [--column X] [--set KEY=VALUE ...]
  --column X: take the S_N focal column at the cell centred nearest x = X (to show a wrong
  focal column fails); --set: further deck overrides for every run (e.g. another lens).
"""
import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time

ap = argparse.ArgumentParser()
ap.add_argument("exe")
ap.add_argument("src")
ap.add_argument("--column", type=float, default=None)
ap.add_argument("--set", action="append", default=[], dest="overrides")
args = ap.parse_args()

deck = os.path.join(args.src, "examples", "benchmarks", "luneburg_lens.toml")
reference = json.load(open(os.path.join(args.src, "tests", "regression", "decks", "luneburg_profile_reference.json")))
ref = reference["cases"]["60_8x32"]
cells = ref["cells"][1]
dy = 3.0 / cells
centres = [-1.5 + (i + 0.5) * dy for i in range(cells)]
focal = int(round((ref["focal_column_x"][0] + 1.5) / dy))  # index of the focal column
measured = focal if args.column is None else min(range(cells), key=lambda i: abs(centres[i] - args.column))
fit = [int(round((x + 1.5) / dy - 0.5)) for x in ref["half_beam"]["centroid_columns_x"]]
columns = sorted(set(fit + [focal, measured]))

HALF = ref["half_beam"]["window"]
BEAM_HALF = ("boundary.xmin={beam={direction=[1.0, 0.0, 0.0], flux=1.0, "
             f"lower=[-1.5, {HALF[0]!r}], upper=[-1.5, {HALF[1]!r}]}}}}")


def run(extra, out):
    lines = ", ".join(f'{{name="c{i}", from=[{centres[i]!r}, {centres[0]!r}], to=[{centres[i]!r}, {centres[-1]!r}], '
                      f'points={cells}}}' for i in columns)
    sets = [f"grid.cells=[{cells}, {cells}]", f"angles.n_mu={ref['n_mu']}", f"angles.n_phi={ref['n_phi']}",
            "solver.angular_scheme=second_order", "output.probes=[]", f"output.line=[{lines}]"] + extra + args.overrides
    command = [args.exe, "run", deck, "--out", out, "--quiet"]
    for s in sets:
        command += ["--set", s]
    subprocess.run(command, check=True)
    summary = json.load(open(os.path.join(out, "summary.json")))
    assert summary["iteration"]["converged"], summary["iteration"]
    # the beam's ordinates are the reference's (w_z = +-mu_1, phi = +-pi / n_phi)
    beam = summary["beams"][0]
    found = {(abs(float(m)), round(min(float(p), 2 * math.pi - float(p)), 4))
             for m, p in re.findall(r"mu (-?[0-9.]+), phi ([0-9.]+)", beam)}
    assert found == {(round(ref["beam_w_z"], 4), round(ref["beam_phi"], 4))}, (beam, ref["beam_w_z"], ref["beam_phi"])
    profiles = {}
    for i in columns:
        rows = list(csv.DictReader(open(os.path.join(out, f"luneburg_lens_line_c{i}.csv"))))
        assert len(rows) == cells and abs(float(rows[0]["x"]) - centres[i]) < 1e-12
        assert all(abs(float(r["y"]) - centres[j]) < 1e-9 for j, r in enumerate(rows))
        profiles[i] = [float(r["incident_radiation"]) for r in rows]
    return profiles


def stats(G):
    total = sum(G)
    top = max(range(len(G)), key=lambda j: G[j])
    c = sum(g * y for g, y in zip(G, centres)) / total
    rms = math.sqrt(sum(g * (y - c) ** 2 for g, y in zip(G, centres)) / total)
    return {"peak_y": centres[top], "peak_G": G[top], "centroid": c, "rms_width": rms}


def line_fit(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
    return slope, my - slope * mx


t0 = time.time()
with tempfile.TemporaryDirectory() as work:
    full = run([], os.path.join(work, "full"))
    half = run([BEAM_HALF], os.path.join(work, "half"))
    upwind = run([BEAM_HALF, "solver.angular_scheme=upwind"], os.path.join(work, "upwind"))
seconds = time.time() - t0

failures = []


def check(what, value, reference_value, ok, tolerance):
    print(f"  {'ok ' if ok else 'BAD'} {what}: S_N {value:+.4f}, rays {reference_value:+.4f} ({tolerance})")
    if not ok:
        failures.append(what)


sn_full, rf_full = stats(full[measured]), ref["full_beam"]["stats"]
sn_half, rf_half = stats(half[measured]), ref["half_beam"]["stats"]
xs = [centres[i] for i in fit]
slope, icpt = line_fit(xs, [stats(half[i])["centroid"] for i in fit])
crossing = -icpt / slope
slope_up, icpt_up = line_fit(xs, [stats(upwind[i])["centroid"] for i in fit])
crossing_up = -icpt_up / slope_up
rf_cross, rf_slope = ref["half_beam"]["axis_crossing_x"], ref["half_beam"]["centroid_slope"]

print(f"Luneburg focal column, {cells} x {cells} cells, {ref['n_mu']} x {ref['n_phi']} ordinates, second-order angles: "
      f"S_N column x = {centres[measured]:.4f} (the rays' {centres[focal]:.4f}); three runs {seconds:.1f} s")
print("full beam (window [-0.4, 0.4]):")
d = min(abs(sn_full["peak_y"] - rf_full["peak_y"]), abs(sn_full["peak_y"] + rf_full["peak_y"]))
check("peak y (up to the sign)", sn_full["peak_y"], rf_full["peak_y"], d <= 1.5 * dy + 1e-12, f"within 1.5 cells: {d:.4f}")
d = abs(sn_full["centroid"] - rf_full["centroid"])
check("centroid", sn_full["centroid"], rf_full["centroid"], d <= 0.005, f"within 0.005: {d:.4f}")
ratio = sn_full["rms_width"] / rf_full["rms_width"]
check("RMS width", sn_full["rms_width"], rf_full["rms_width"], 1.0 <= ratio <= 2.5, f"1 to 2.5 times the rays': {ratio:.3f}")
print(f"      peak G: S_N {sn_full['peak_G']:.3f}, rays {rf_full['peak_G']:.3f} (not checked: each of the rays' two "
      "family spots is about a cell wide; S_N smears them into one)")
print(f"half beam (window [{HALF[0]}, {HALF[1]}]):")
d = abs(sn_half["centroid"] - rf_half["centroid"])
check("centroid on the focal column", sn_half["centroid"], rf_half["centroid"], d <= 0.01, f"within 0.01: {d:.4f}")
d = abs(crossing - rf_cross)
check(f"axis crossing of its centroid line ({xs[0]:.3f} <= x <= {xs[-1]:.3f}): the focal length", crossing, rf_cross,
      d <= 0.04, f"within 0.04: {d:.4f}")
r = slope / rf_slope - 1
check("slope of that line", slope, rf_slope, abs(r) <= 0.15, f"within 15 %: {r:+.1%}")
d = abs(crossing_up - rf_cross)
check("upwind angles' axis crossing must miss (first order: a focus too short)", crossing_up, rf_cross, d > 0.04,
      f"off by more than 0.04: {d:.4f}")
print("FAILED: " + "; ".join(failures) if failures else "focal column within tolerance")
sys.exit(1 if failures else 0)
