#!/usr/bin/python3
"""Boundary values in t follow the transient's time levels.

1. An isotropic inflow "exp(-t)" brings in exactly pi exp(-t) at the last step (the exact
   half-range flux, summary.json's balance), and a beam's flux "1 + t" exactly 1 + t.
2. A ramp "min(t, 0.5)" held after t = 0.5 in a thick absorbing slab (storage decays
   ~6x per step) ends where the steady slab with inflow 0.5 is, to 1e-6; an inflow that
   ignored t (0 at t = 0) would end at 0.
3. A value that turns negative at some time is refused before the run, naming t; `t` in
   a steady deck is refused naming the line.
Usage: check_time_boundaries.py ORDINATE
"""
import json
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from checks import expect, finish  # noqa: E402

exe = sys.argv[1]

DECK = """[problem]
name = "pulse"
mode = "{mode}"
[grid]
cells = [20]
lower = [0.0]
upper = [0.01]
[angles]
n_mu = 8
n_phi = 4
polar_axis = "x"
[[region]]
sigma_a = 100.0
[boundary]
xmin = {face}
[time]
end = 1.0
step = 0.05
output_every = 100
[output]
probes = [[0.005]]
vtk = false
"""


def deck_text(face, mode="transient"):
    text = DECK.format(face=face, mode=mode)
    return text if mode == "transient" else text.split("[time]")[0] + "[output]\nprobes = [[0.005]]\nvtk = false\n"


def run(work, label, face, mode="transient"):
    path = os.path.join(work, label + ".toml")
    with open(path, "w") as f:
        f.write(deck_text(face, mode))
    out = os.path.join(work, label)
    done = subprocess.run([exe, "run", path, "--out", out, "--quiet"], capture_output=True, text=True)
    summary = json.load(open(os.path.join(out, "summary.json"))) if done.returncode == 0 else None
    return done, summary


with tempfile.TemporaryDirectory() as work:
    done, s = run(work, "pulse", '{ isotropic = "exp(-t)" }')
    expect("the pulsed inflow runs", done.returncode == 0, done.stderr[-300:])
    inflow = s["balance"]["inflow"]["xmin"]
    expect("it brings in pi exp(-1) at t = 1", abs(inflow / (math.pi * math.exp(-1)) - 1) < 1e-12,
           f"{inflow} against {math.pi * math.exp(-1)}")

    done, s = run(work, "beam", '{ beam = { direction = [1.0, 0.0, 0.0], flux = "1 + t" } }')
    expect("the growing beam runs", done.returncode == 0, done.stderr[-300:])
    expect("it brings in 1 + t = 2 at t = 1", abs(s["balance"]["inflow"]["xmin"] - 2.0) < 1e-12,
           str(s["balance"]["inflow"]["xmin"]))

    done, ramp = run(work, "ramp", '{ isotropic = "min(t, 0.5)" }')
    expect("the ramp runs", done.returncode == 0, done.stderr[-300:])
    done, steady = run(work, "steady", "{ isotropic = 0.5 }", mode="steady")
    g_ramp = ramp["probes"][0]["incident_radiation"]
    g_steady = steady["probes"][0]["incident_radiation"]
    expect("the held ramp ends at the steady slab's G", abs(g_ramp / g_steady - 1) < 1e-6,
           f"{g_ramp} against {g_steady}")

    path = os.path.join(work, "negative.toml")
    with open(path, "w") as f:
        f.write(deck_text('{ isotropic = "1 - 2*t" }'))
    done = subprocess.run([exe, "check", path], capture_output=True, text=True)
    expect("a value negative at some time is refused before the run",
           done.returncode == 1 and "t = " in done.stderr and "checked at 65 times" in done.stderr,
           done.stderr.strip())

    path = os.path.join(work, "steady_t.toml")
    with open(path, "w") as f:
        f.write(deck_text('{ isotropic = "exp(-t)" }', mode="steady"))
    done = subprocess.run([exe, "check", path], capture_output=True, text=True)
    expect("t in a steady deck is refused on its line",
           done.returncode == 1 and "steady_t.toml:15: key 'boundary.xmin.isotropic'" in done.stderr,
           done.stderr.strip())
finish()
