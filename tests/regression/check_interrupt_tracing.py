#!/usr/bin/python3
"""SIGINT while the first-collision source is being traced stops the run at once: the
tracing loops look at the stop flag, and the solve that follows reports the
interruption (exit 2, "interrupted"). Kobayashi 1ii at 30^3 with a first-collision
tolerance of 1e-4 traces for about two minutes; the signal comes after 2 s and the run
must be gone within 10 s of it (before the fix it kept tracing: 45 s and more).
Usage: check_interrupt_tracing.py ORDINATE SOURCE_DIR
"""
import os
import signal
import subprocess
import sys
import tempfile
import time

exe, src = sys.argv[1], sys.argv[2]
deck = os.path.join(src, "examples", "benchmarks", "kobayashi1_ii.toml")
with tempfile.TemporaryDirectory() as out:
    run = subprocess.Popen([exe, "run", deck, "--out", out, "--quiet", "--set", "solver.first_collision_tolerance=1e-4",
                            "--set", "grid.cells=[30,30,30]", "--set", "angles.n_mu=4", "--set", "angles.n_phi=8"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    time.sleep(2.0)
    sent = time.monotonic()
    run.send_signal(signal.SIGINT)
    try:
        output, _ = run.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        run.kill()
        print("FAIL: still running 60 s after SIGINT")
        sys.exit(1)
    waited = time.monotonic() - sent
    print(f"stopped {waited:.1f} s after SIGINT, exit {run.returncode}")
    failures = []
    if waited > 10.0:
        failures.append(f"took {waited:.1f} s to stop")
    if run.returncode != 2:
        failures.append(f"exit {run.returncode}, expected 2")
    if "interrupted" not in output:
        failures.append("no 'interrupted' in the output: " + output[-400:])
    for f in failures:
        print("FAIL:", f)
    sys.exit(1 if failures else 0)
