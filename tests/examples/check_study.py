#!/usr/bin/python3
"""`ordinate study` on Reed's slab: files written, errors against the deck's exact
references, and the observed angular order of diamond about 2 (Gauss-Legendre S_N on a
smooth-enough angular flux). Usage: check_study.py ORDINATE EXAMPLES_DIR
"""
import csv
import json
import os
import subprocess
import sys
import tempfile

exe, examples = sys.argv[1], sys.argv[2]
with tempfile.TemporaryDirectory() as out:
    subprocess.run([exe, "study", f"{examples}/reed.toml", "--refine", "space,angle", "--schemes", "step,diamond",
                    "--levels", "3", "--coarsen", "1", "--out", out, "--quiet"], check=True, stdout=subprocess.DEVNULL)
    for name in ("study.csv", "study.json", "work_precision.png", "convergence.png"):
        assert os.path.getsize(f"{out}/{name}") > 0, name
    rows = list(csv.DictReader(open(f"{out}/study.csv")))
    summary = json.load(open(f"{out}/study.json"))

assert len(rows) == 2 * 2 * 3, len(rows)
assert all(r["error_against"] == "reference" for r in rows)
assert all(r["converged"] == "true" for r in rows)
angle = [r for r in rows if r["axis"] == "angle" and r["scheme"] == "diamond"]
orders = [float(r["observed_order"]) for r in angle[1:]]
print("diamond angular orders", orders)
assert all(1.7 < p < 2.7 for p in orders), orders
errors = [float(r["error"]) for r in angle]
assert errors[0] > errors[1] > errors[2], errors
space_step = [float(r["error"]) for r in rows if r["axis"] == "space" and r["scheme"] == "step"]
assert space_step[0] > space_step[1], space_step  # step converges in space before S16's error floor
assert summary["runs"][0]["unknowns"] > 0
assert all(r["repeats"] == "3" for r in rows), [r["repeats"] for r in rows]  # each time the minimum of 3 runs
assert "minimum of up to 3 runs" in summary["timing"], summary["timing"]

# Without references the errors are against a Richardson extrapolation of the three
# finest levels; the order is fitted to those printed errors, and the differences of the
# three coarsest levels (with four levels not the same points) check it independently.
mms = os.path.join(os.path.dirname(examples), "..", "tests", "mms", "mms_1d.toml")
with tempfile.TemporaryDirectory() as out:
    subprocess.run([exe, "study", mms, "--refine", "space", "--schemes", "step,diamond", "--levels", "4",
                    "--set", "output={ probes = [[0.3]] }", "--repeats", "2", "--out", out, "--quiet"],
                   check=True, stdout=subprocess.DEVNULL)
    rows = list(csv.DictReader(open(f"{out}/study.csv")))
    summary = json.load(open(f"{out}/study.json"))
assert all(r["error_against"] == "richardson" for r in rows)
assert all(r["repeats"] == "2" for r in rows)
for curve, low, high in (("space/step", 0.85, 1.15), ("space/diamond", 1.8, 2.2)):
    order = summary["observed_order"][curve]
    print(curve, order)
    assert low < order["order"] < high, order
    assert low < order["difference_order"] < high, order
    assert "least squares over 4 levels' printed errors" in order["from"], order
    assert "independent of it" in order["from"], order
    assert order["pre_asymptotic"] is False, order
for r in rows:  # each level's order from its printed errors; the first has none (empty, not nan)
    assert (r["observed_order"] == "") == (r["level"] == "0"), r
print("ok")

# A wall's emissivity listed per bin cannot follow other bin counts: refused, naming it.
with tempfile.TemporaryDirectory() as out:
    deck = os.path.join(out, "grey.toml")
    open(deck, "w").write("[grid]\ncells = [10]\nlower = [0]\nupper = [1]\n[frequency]\nedges = [1, 2, 3]\n"
                          "[[region]]\nsigma_a = 1.0\n[boundary]\nxmin = { temperature = 1, emissivity = [0.3, 0.6] }\n"
                          "[output]\nprobes = [[0.5]]\n")
    done = subprocess.run([exe, "study", deck, "--refine", "frequency", "--levels", "2", "--out",
                           os.path.join(out, "s"), "--quiet"], capture_output=True, text=True)
    assert done.returncode == 1 and "emissivity is a list per bin" in done.stderr, done.stderr

# Frequency levels replace the deck's [frequency] table with edges, so a deck that gives
# min/max/bins refines (and coarsens) too.
shift = os.path.join(os.path.dirname(examples), "..", "tests", "mms", "mms_frequency_shift.toml")
with tempfile.TemporaryDirectory() as out:
    subprocess.run([exe, "study", shift, "--refine", "frequency", "--levels", "2", "--coarsen", "1", "--repeats", "1",
                    "--out", out, "--quiet"], check=True, stdout=subprocess.DEVNULL)
    bins = [r["resolution"] for r in csv.DictReader(open(f"{out}/study.csv"))]
assert bins == ["bins 10", "bins 20"], bins
print("ok")
