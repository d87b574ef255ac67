#!/usr/bin/python3
"""Runs a gallery deck (examples/gallery): it must converge, close its photon balance,
write every file it lists, and report no warnings. The gallery shows what a scene looks
like; its checks are the solver's own, since these scenes have no published reference.
Usage: check_gallery.py ORDINATE DECK
"""
import json
import os
import subprocess
import sys
import tempfile

exe, deck = sys.argv[1], sys.argv[2]
with tempfile.TemporaryDirectory() as out:
    run = subprocess.run([exe, "run", deck, "--out", out, "--quiet"], capture_output=True, text=True)
    print(run.stderr.strip())
    summary = json.load(open(os.path.join(out, "summary.json")))
    failures = []
    if run.returncode != 0 or not summary["iteration"]["converged"]:
        failures.append(f"exit {run.returncode}: {summary['iteration']['diagnosis']}")
    imbalance = abs(summary["balance"]["relative_imbalance"])
    if imbalance > 1e-6:
        failures.append(f"relative imbalance {imbalance:.2e}")
    missing = [f for f in summary["files"] if not os.path.exists(os.path.join(out, f))]
    if missing:
        failures.append(f"listed but missing: {missing}")
    # Wall maps: each face's totals are its share of the balance, incident = outflow and
    # leaving = inflow.
    for face, w in summary.get("walls", {}).items():
        for key, side in (("incident", "outflow"), ("leaving", "inflow")):
            expected = summary["balance"][side][face]
            if abs(w[key] - expected) > 1e-9 * max(1.0, abs(expected)):
                failures.append(f"walls.{face}.{key} {w[key]:.6e} != balance {side} {expected:.6e}")
    if summary["warnings"]:
        failures.append(f"warnings: {summary['warnings']}")
    print(f"{os.path.basename(deck)}: {summary['iteration']['method']}, imbalance {imbalance:.2e}, "
          f"files {len(summary['files'])}")
    for f in failures:
        print("FAIL:", f)
    sys.exit(1 if failures else 0)
