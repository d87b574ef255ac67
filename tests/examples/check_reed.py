#!/usr/bin/python3
"""Runs examples/benchmarks/reed.toml and compares with reed.reference.json beside it.

Region averages are compared with the Gauss-Legendre S16 column (the deck's quadrature
is GL S16 in the slab cosine), spatially converged: tolerance 2e-5 relative, set by the
deck's 800-cell diamond mesh. Probe points are compared with the exact transport point
fluxes: tolerance 1e-3 relative, the S16 angular error at those points.
Usage: check_reed.py ORDINATE EXAMPLES_DIR
"""
import json
import subprocess
import sys
import tempfile

exe, examples = sys.argv[1], sys.argv[2]
ref = json.load(open(f"{examples}/reed.reference.json"))
with tempfile.TemporaryDirectory() as out:
    subprocess.run([exe, "run", f"{examples}/reed.toml", "--out", out, "--quiet"], check=True)
    summary = json.load(open(f"{out}/summary.json"))

failures = 0
def compare(label, value, reference, tolerance):
    global failures
    rel = abs(value - reference) / abs(reference)
    ok = rel <= tolerance
    failures += not ok
    print(f"{'ok  ' if ok else 'FAIL'} {label:28s} ordinate {value:.7f} reference {reference:.7f} rel {rel:.2e} tol {tolerance:.0e}")

assert summary["iteration"]["converged"], summary["iteration"]["diagnosis"]
for avg, reference in zip(summary["averages"], ref["region_average_scalar_flux_Gauss_Legendre_SN"]["S16"]):
    compare(avg["name"], avg["incident_radiation"], reference, 2e-5)
points = dict(zip(ref["point_scalar_flux_exact_transport"]["x_cm"], ref["point_scalar_flux_exact_transport"]["phi"]))
for probe in summary["probes"]:
    x = probe["point"][0]
    compare(f"point x = {x}", probe["incident_radiation"], points[x], 1e-3)
imbalance = abs(summary["balance"]["relative_imbalance"])
print(f"relative imbalance {imbalance:.2e}")
failures += imbalance > 1e-9
sys.exit(1 if failures else 0)
