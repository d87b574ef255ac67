#!/usr/bin/python3
"""summary.json's timing covers the whole run: the solve splits into sweeps, DSA and the
rest exactly, the grind time is the sweeps' seconds per unknown and sweep, and a
transient's sweep seconds are summed over its steps (once they were the last step's: a
40-step run then reported less sweep time than one step's solve). The run's last line
says where the time went. No wall time is asserted, only how the figures relate.
Usage: check_timing.py ORDINATE SOURCE_DIR
"""
import json
import os
import subprocess
import sys
import tempfile

exe, source = sys.argv[1], sys.argv[2]
failures = []


def run(deck):
    out = tempfile.mkdtemp()
    r = subprocess.run([exe, "run", os.path.join(source, deck), "--out", out, "--threads", "2"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        failures.append(f"{deck}: exit {r.returncode}: {r.stderr}")
    return json.load(open(os.path.join(out, "summary.json"))), r.stdout.strip().splitlines()[-1]


for deck in ("examples/gallery/furnace.toml", "examples/gallery/transient_glow.toml"):
    s, last = run(deck)
    t = s["timing"]
    parts = t["sweep_seconds"] + t["dsa_seconds"] + t["other_solve_seconds"]
    if abs(parts - t["solve_seconds"]) > 1e-9 * max(1.0, t["solve_seconds"]):
        failures.append(f"{deck}: sweeps + DSA + other = {parts} != solve {t['solve_seconds']}")
    sweeps = t["sweeps"]  # of the whole run (a transient's iteration.sweeps is its last step's)
    unknowns = s["problem_size"]["unknowns"]
    grind = t["sweep_seconds"] / (unknowns * sweeps) * 1e9
    if abs(grind - t["grind_time_ns"]) > 1e-9 * grind:
        failures.append(f"{deck}: grind {t['grind_time_ns']} != sweep seconds per unknown-sweep {grind}")
    for word in ("set-up", "sweeps", "DSA", "other", "output"):
        if word not in last:
            failures.append(f"{deck}: the last line lacks '{word}': {last}")
    if "time" in s:
        if not t["sweep_seconds"] > t["solve_seconds_per_step"]:
            failures.append(f"{deck}: 40 steps' sweeps {t['sweep_seconds']} s under one step's solve "
                            f"{t['solve_seconds_per_step']} s: not summed over the steps")
    print(f"{deck}: {last}")

for f in failures:
    print("FAIL:", f)
sys.exit(1 if failures else 0)
