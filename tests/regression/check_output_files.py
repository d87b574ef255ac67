#!/usr/bin/python3
"""The CSV files a run writes, checked against answers known independently of them.

1. Line-out: a 1D slab 100 mean free paths thick with a linear source q = 1 + x holds
   G = 4 pi q / sigma_a exactly away from its ends (a linear source is reproduced by the
   transport solution of an infinite medium); the line from x = 20 to 80 must show it.
2. Probe series: an infinite medium (reflective faces) with sigma_a = 1, source 1, c = 1,
   starting empty, follows backward Euler's recurrence L_n = (L_{n-1} / dt + Q) /
   (1 / dt + sigma) at every step; the series must list every step's time and G = 4 pi L_n.
3. Probe spectra: two bins with sigma_a = 1 + nu hold G_g = 4 pi Q dnu_g / sigma_a(nu_g)
   (steady infinite medium), and the bins add up to the total G at the probe.
Usage: check_output_files.py ORDINATE
"""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from checks import expect, finish  # noqa: E402

exe = sys.argv[1]


def run(deck, out):
    path = os.path.join(out, "deck.toml")
    with open(path, "w") as f:
        f.write(deck)
    subprocess.run([exe, "run", path, "--out", out, "--quiet"], check=True)
    return json.load(open(os.path.join(out, "summary.json")))


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


with tempfile.TemporaryDirectory() as out:
    summary = run("""[problem]
name = "slab"
[grid]
cells = [400]
lower = [0.0]
upper = [100.0]
[angles]
n_mu = 8
n_phi = 4
[[region]]
sigma_a = 1.0
source = "1 + x"
[output]
vtk = false
[[output.line]]
name = "interior"
from = [20.0]
to = [80.0]
points = 7
""", out)
    line = rows(os.path.join(out, "slab_line_interior.csv"))
    expect("line-out has 7 points", len(line) == 7, str(len(line)))
    worst = max(abs(float(r["incident_radiation"]) - 4 * math.pi * (1 + float(r["x"]))) / (4 * math.pi * (1 + float(r["x"])))
                for r in line)
    expect("line-out G = 4 pi (1 + x) in the interior", worst < 1e-6, f"worst relative error {worst:.2e}")
    expect("line-out s runs from 0 to 60", float(line[0]["s"]) == 0.0 and abs(float(line[-1]["s"]) - 60.0) < 1e-12)
    expect("summary lists the line-out", "slab_line_interior.csv" in summary["files"], str(summary["files"]))

    # A second run of the deck replaces what the first wrote; a CSV no run listed is refused.
    again = subprocess.run([exe, "run", os.path.join(out, "deck.toml"), "--out", out, "--quiet"])
    expect("a rerun replaces its own CSV files", again.returncode == 0, f"exit {again.returncode}")
with tempfile.TemporaryDirectory() as out:
    with open(os.path.join(out, "deck.toml"), "w") as f:
        f.write("[problem]\nname = \"slab\"\n[grid]\ncells = [4]\nlower = [0.0]\nupper = [1.0]\n"
                "[[region]]\nsigma_a = 1.0\n[output]\nprobes = [[0.5]]\n")
    with open(os.path.join(out, "slab_probe_spectra.csv"), "w") as f:
        f.write("mine\n")
    refused = subprocess.run([exe, "run", os.path.join(out, "deck.toml"), "--out", out, "--quiet"],
                             capture_output=True, text=True)
    expect("a CSV no run listed is refused", refused.returncode == 1 and "no earlier run" in refused.stderr,
           refused.stderr.strip())
    expect("and left as it was", open(os.path.join(out, "slab_probe_spectra.csv")).read() == "mine\n")

with tempfile.TemporaryDirectory() as out:
    dt, steps = 0.25, 8
    summary = run(f"""[problem]
name = "box"
mode = "transient"
[grid]
cells = [4]
lower = [0.0]
upper = [1.0]
[angles]
n_mu = 4
n_phi = 4
[[region]]
sigma_a = 1.0
source = 1.0
[boundary]
xmin = "reflective"
xmax = "reflective"
[time]
end = {dt * steps}
step = {dt}
output_every = 100
[output]
probes = [[0.5]]
""", out)
    series = rows(os.path.join(out, "box_probe_series.csv"))
    expect("series has the initial state and every step", len(series) == steps + 1, str(len(series)))
    radiance, worst = 0.0, 0.0
    for n, r in enumerate(series):
        if n:
            radiance = (radiance / dt + 1.0) / (1.0 / dt + 1.0)
        expect_t = n * dt
        worst = max(worst, abs(float(r["t"]) - expect_t) + abs(float(r["probe1_incident_radiation"]) - 4 * math.pi * radiance))
    expect("series follows backward Euler step by step", worst < 1e-9, f"worst difference {worst:.2e}")

with tempfile.TemporaryDirectory() as out:
    summary = run("""[problem]
name = "bins"
[grid]
cells = [4]
lower = [0.0]
upper = [1.0]
[angles]
n_mu = 4
n_phi = 4
[frequency]
edges = [1.0, 2.0, 4.0]
[[region]]
sigma_a = "1 + nu"
source = 1.0
[boundary]
xmin = "reflective"
xmax = "reflective"
[output]
vtk = false
probes = [[0.3]]
""", out)
    spectra = rows(os.path.join(out, "bins_probe_spectra.csv"))
    expect("spectrum has one row per bin", len(spectra) == 2, str(len(spectra)))
    total = 0.0
    for r in spectra:
        width = float(r["nu_high"]) - float(r["nu_low"])
        exact = 4 * math.pi * width / (1 + float(r["nu_center"]))
        value = float(r["incident_radiation"])
        total += value
        expect(f"bin {r['bin']} G = 4 pi dnu / sigma_a", abs(value - exact) < 1e-9 * exact, f"{value:.12g} vs {exact:.12g}")
        expect(f"bin {r['bin']} G per frequency", abs(float(r["incident_radiation_per_frequency"]) - value / width) < 1e-12 * value)
    probe = summary["probes"][0]["incident_radiation"]
    expect("bins add up to the probe's G", abs(total - probe) < 1e-12 * probe, f"{total:.15g} vs {probe:.15g}")

finish()
