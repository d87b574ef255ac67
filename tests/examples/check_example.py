#!/usr/bin/python3
"""Runs an example deck and compares the values it carries references for.

Every probe with `probe_references` and every `[[output.average]]` with a `reference`
must lie within the deck's `output.reference_tolerance` (relative); the run must
converge and its balance close to 1e-8 (with a first-collision source: the collided
solve's, and the uncollided part's to its quadrature tolerance). Usage: check_example.py ORDINATE DECK [--set ...]
"""
import json
import subprocess
import sys
import tempfile

exe, deck, extra = sys.argv[1], sys.argv[2], sys.argv[3:]
with tempfile.TemporaryDirectory() as out:
    subprocess.run([exe, "run", deck, "--out", out, "--quiet", *extra], check=True)
    summary = json.load(open(f"{out}/summary.json"))
tolerance = summary["reference_tolerance"]
checked, failures = 0, 0
for item in summary["probes"] + summary["averages"]:
    if "reference" not in item:
        continue
    value, reference = item["incident_radiation"], item["reference"]
    rel = abs(value - reference) / abs(reference)
    ok = rel <= tolerance
    checked += 1
    failures += not ok
    where = item.get("name", item.get("point"))
    print(f"{'ok  ' if ok else 'FAIL'} {str(where):28s} {value:.10g} vs {reference:.10g} rel {rel:.2e} tol {tolerance:.0e}")
assert summary["iteration"]["converged"], summary["iteration"]["diagnosis"]
first = summary.get("first_collision")
if first:
    # The collided solve conserves exactly; the traced uncollided part closes to the
    # quadrature tolerance of its cell- and face-centre values (what the total shows).
    print(f"first collision: collided imbalance {first['collided_imbalance']:.1e}, "
          f"uncollided {first['uncollided_imbalance']:.1e} (tolerance {first['cell_tolerance']:.0e})")
    assert abs(first["collided_imbalance"]) < 1e-8, first
    assert abs(first["uncollided_imbalance"]) < first["cell_tolerance"], first
else:
    assert abs(summary["balance"]["relative_imbalance"]) < 1e-8, summary["balance"]
assert checked > 0, "the deck carries no reference values"
sys.exit(1 if failures else 0)
