#!/usr/bin/python3
"""Refraction against exact curved rays: G at the probes of three emission-absorption
scenes with cold walls (tests/regression/decks/curved_*.toml) against the independent
backward ray integration of scripts/reference/curved_rays.py
(tests/regression/decks/curved_ray_references.json). With the reconstructed (second-order)
angular values every probe must lie within the scene's tolerance; with upwind values,
whose focused light is smeared, the same deck must sit further from the references on
average, and on the scenes that tell the schemes apart miss the tolerance somewhere (so
it is one a first-order answer fails).
Usage: check_curved_rays.py ORDINATE SOURCE_DIR
"""
import json
import os
import subprocess
import sys
import tempfile

exe, src = sys.argv[1], sys.argv[2]
decks = os.path.join(src, "tests", "regression", "decks")
references = json.load(open(os.path.join(decks, "curved_ray_references.json")))["scenes"]

# deck, reference scene, largest relative error allowed at a probe with second-order
# angles, and whether upwind angles must exceed it (the scene tells the schemes apart).
# The thick lens's G hardly depends on angular detail (both schemes within 2 %); the bump
# guides light along z; the 3D lens focuses a sheet's light on its far rim, a caustic
# that 8 x 16 ordinates on 32^3 cells resolve only roughly (measured: 28 % low at the
# focus, within 11 % elsewhere; upwind 36 % and 20 %).
CASES = [
    ("curved_lens_2d", "lens_2d_thick", 0.025, False),
    ("curved_bump_2d", "bump_2d", 0.02, True),
    ("curved_lens_3d", "lens_3d", 0.30, True),
]


def probe_errors(deck, scene, angular, out):
    command = [exe, "run", os.path.join(decks, deck + ".toml"), "--out", out, "--quiet",
               "--set", f"solver.angular_scheme={angular}"]
    subprocess.run(command, check=True)
    summary = json.load(open(os.path.join(out, "summary.json")))
    exact = references[scene]
    errors = []
    for probe, point, g in zip(summary["probes"], exact["points"], exact["G"]):
        assert all(abs(a - b) < 1e-12 for a, b in zip(probe["point"], point)), (probe["point"], point)
        errors.append(probe["incident_radiation"] / g - 1.0)
    return errors, summary["iteration"]["iterations"]


failures = []
with tempfile.TemporaryDirectory() as work:
    for deck, scene, tolerance, discriminates in CASES:
        second, its2 = probe_errors(deck, scene, "second_order", os.path.join(work, deck + "_2"))
        upwind, its1 = probe_errors(deck, scene, "upwind", os.path.join(work, deck + "_1"))
        worst2, worst1 = max(map(abs, second)), max(map(abs, upwind))
        mean2, mean1 = sum(map(abs, second)) / len(second), sum(map(abs, upwind)) / len(upwind)
        print(f"{deck}: second order worst {worst2:.2%} mean {mean2:.2%} ({its2} iterations); "
              f"upwind worst {worst1:.2%} mean {mean1:.2%} ({its1} iterations); tolerance {tolerance:.0%}")
        print("  second order: " + " ".join(f"{e:+.2%}" for e in second))
        print("  upwind:       " + " ".join(f"{e:+.2%}" for e in upwind))
        if worst2 > tolerance:
            failures.append(f"{deck}: second order misses a reference by {worst2:.2%} > {tolerance:.0%}")
        if discriminates and worst1 <= tolerance:
            failures.append(f"{deck}: upwind values pass the tolerance too ({worst1:.2%}): it cannot tell the schemes apart")
        if mean2 >= mean1:
            failures.append(f"{deck}: second order is not closer to the references ({mean2:.2%} vs {mean1:.2%})")
print("\n".join(failures) if failures else "all scenes within tolerance")
sys.exit(1 if failures else 0)
