#!/usr/bin/python3
"""A transient run stopped by SIGINT and continued with --restart from its last
checkpoint reproduces the uninterrupted run bitwise: the final .vti, the probe series
and the spectra are the same bytes. The deck exercises every piece of state a restart
must carry: BDF2 (two time levels), a time-dependent index (frequency shift between
bins), scattering solved by GMRES, a time-dependent source, probes, and reflective
faces on both sides of y, whose inflow is lagged between passes (also bitwise without
scattering, tried by hand: the boundary store need not be checkpointed).
A restart with other --set options or without a checkpoint is refused (exit 1), and so
is a checkpoint with one flipped bit (its checksum) or with a step outside the run whose
checksum was recomputed (its validation).
Usage: check_restart.py ORDINATE
"""
import filecmp
import json
import os
import shutil
import struct
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from checks import expect, finish  # noqa: E402

exe = sys.argv[1]


DECK = """[problem]
name = "restart"
mode = "transient"
[grid]
cells = [12, 10]
lower = [0.0, 0.0]
upper = [1.2, 1.0]
[angles]
n_mu = 4
n_phi = 8
[frequency]
edges = [1.0, 2.0, 3.0]
[[region]]
sigma_a = "0.5 + 0.1*nu"
sigma_s = 0.8
source = "1 + x*t"
eta = "1 + 0.2*y + 0.1*t"
[time]
end = 8.0
step = 0.01
scheme = "bdf2"
output_every = 50
[boundary]
ymin = "reflective"
ymax = "reflective"
[output]
probes = [[0.5, 0.5]]
checkpoint_every = 5
"""

with tempfile.TemporaryDirectory() as work:
    deck = os.path.join(work, "restart.toml")
    with open(deck, "w") as f:
        f.write(DECK)
    whole, parts = os.path.join(work, "whole"), os.path.join(work, "parts")
    subprocess.run([exe, "run", deck, "--out", whole, "--quiet", "--threads", "2"], check=True)
    run = subprocess.Popen([exe, "run", deck, "--out", parts, "--quiet", "--threads", "2"])
    checkpoint = os.path.join(parts, "restart.checkpoint")
    for _ in range(200):  # wait for the first checkpoint, then stop the run mid-way
        if os.path.exists(checkpoint):
            break
        time.sleep(0.02)
    time.sleep(0.3)
    run.send_signal(signal.SIGINT)
    rc = run.wait()
    expect("the interrupted run exits 2", rc == 2, f"exit {rc}")
    expect("it left a checkpoint", os.path.exists(checkpoint))
    again = subprocess.run([exe, "run", deck, "--restart", parts, "--threads", "2"], capture_output=True, text=True)
    expect("the restart converges", again.returncode == 0, again.stderr.strip()[-300:])
    print("  " + next((line for line in again.stdout.splitlines() if line.startswith("restart:")), "no restart line"))
    # The restarted process's timing is its own: its sweeps within its solve, per step over
    # the steps it took (not the whole run's).
    t = json.load(open(os.path.join(parts, "summary.json")))["timing"]
    steps_taken = 800 - json.load(open(os.path.join(parts, "summary.json")))["time"]["restarted_from_step"]
    expect("the restart's sweeps and DSA lie within its own solve",
           t["sweep_seconds"] + t["dsa_seconds"] <= t["solve_seconds"] * (1 + 1e-9) and
           abs(t["solve_seconds_per_step"] * steps_taken - t["solve_seconds"]) <= 1e-9 * t["solve_seconds"], str(t))
    for name in ("restart_0016.vti", "restart.pvd", "restart_probe_series.csv", "restart_probe_spectra.csv"):
        same = os.path.exists(os.path.join(parts, name)) and filecmp.cmp(os.path.join(whole, name),
                                                                          os.path.join(parts, name), shallow=False)
        expect(f"{name} is the uninterrupted run's, bitwise", same)
    other = subprocess.run([exe, "run", deck, "--restart", whole, "--threads", "2", "--set", "region.1.sigma_s=0.7"],
                           capture_output=True, text=True)
    expect("a restart of another run is refused", other.returncode == 1 and "is of another run" in other.stderr,
           other.stderr.strip()[-200:])
    empty = os.path.join(work, "empty")
    os.mkdir(empty)
    none = subprocess.run([exe, "run", deck, "--restart", empty], capture_output=True, text=True)
    expect("a restart without a checkpoint is refused", none.returncode == 1 and "no checkpoint" in none.stderr,
           none.stderr.strip())

    def fnv1a(data):
        h = 14695981039346656037
        for b in data:
            h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
        return h

    def restart_tampered(label, change):
        tampered = os.path.join(work, label)
        shutil.copytree(parts, tampered)
        path = os.path.join(tampered, "restart.checkpoint")
        data = bytearray(open(path, "rb").read())
        change(data)
        open(path, "wb").write(bytes(data))
        return subprocess.run([exe, "run", deck, "--restart", tampered, "--threads", "2"],
                              capture_output=True, text=True)

    def flip_bit(data):
        data[len(data) // 2] ^= 0x10

    def step_beyond_the_run(data):  # magic, fingerprint (length + text), then the step
        at = 8 + 8 + struct.unpack_from("<Q", data, 8)[0]
        struct.pack_into("<i", data, at, 900)
        body = bytes(data[:-8])
        data[-8:] = struct.pack("<Q", fnv1a(body))

    flipped = restart_tampered("flipped", flip_bit)
    expect("a checkpoint with a flipped bit is refused", flipped.returncode == 1 and "checksum" in flipped.stderr,
           flipped.stderr.strip()[-200:])
    crafted = restart_tampered("crafted", step_beyond_the_run)
    expect("a crafted step beyond the run is refused",
           crafted.returncode == 1 and "is outside 1..800" in crafted.stderr, crafted.stderr.strip()[-200:])

    # A time level the checkpoint lists, deleted before the restart: refused, not a .pvd
    # that points at nothing.
    missing = os.path.join(work, "missing")
    shutil.copytree(parts, missing)
    first_level = os.path.join(missing, "restart_0000.vti")
    expect("the interrupted run wrote its first level", os.path.exists(first_level))
    os.remove(first_level)
    gone = subprocess.run([exe, "run", deck, "--restart", missing, "--threads", "2"],
                          capture_output=True, text=True)
    expect("a restart whose listed level is gone is refused",
           gone.returncode == 1 and "restart_0000.vti, which is no longer there" in gone.stderr,
           gone.stderr.strip()[-200:])
    expect("and writes nothing", not os.path.exists(first_level))
finish()
