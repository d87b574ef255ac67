#!/usr/bin/python3
"""A Henyey-Greenstein deck without solver.scattering_order runs the order its accuracy
asks for: the effects report names the order and why, and on the full scene (larger
than the pilot the choice was made on) that order's G stays within a quarter of
output.reference_tolerance of the highest order the quadrature resolves, while the next
lower order would not. Usage: check_scattering_order.py ORDINATE DECK
"""
import csv
import os
import re
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from checks import expect, finish  # noqa: E402

exe, deck = sys.argv[1], sys.argv[2]


check = subprocess.run([exe, "check", deck], capture_output=True, text=True, check=True).stdout
found = re.search(r"P(\d+) expansion \(P\d+ chosen by accuracy: on a (\d+)-cell pilot it changes G by ([0-9.e+-]+)", check)
expect("the effects report names the chosen order and why", found is not None, check.strip().splitlines()[-1])
if not found:
    sys.exit(1)
chosen = int(found.group(1))
tolerance = 1e-2  # the deck's output.reference_tolerance
highest = 7       # n_mu = 8: degrees l < 8
lower = {8: 4, 4: 2, 2: 1}.get(chosen)


def line_g(order, out):
    subprocess.run([exe, "run", deck, "--set", f"solver.scattering_order={order}", "--out", out, "--quiet"], check=True)
    with open(os.path.join(out, "hg_default_order_line_diagonal.csv")) as f:
        return [float(r["incident_radiation"]) for r in csv.DictReader(f)]


with tempfile.TemporaryDirectory() as work:
    best = line_g(highest, os.path.join(work, "best"))
    scale = max(best)

    def change(order):
        return max(abs(a - b) for a, b in zip(line_g(order, os.path.join(work, f"p{order}")), best)) / scale

    c = change(chosen)
    expect(f"P{chosen} is within a quarter of the tolerance of P{highest} on the full scene", c <= 0.25 * tolerance,
           f"change {c:.2e}")
    if lower:
        cl = change(lower)
        expect(f"P{lower} (the next lower order) is not", cl > 0.25 * tolerance, f"change {cl:.2e}")
finish()
