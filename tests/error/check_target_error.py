#!/usr/bin/python3
"""--target-error: the chosen run's true error meets the target, the stages are recorded,
and check --target-error prints a plan without writing anything; a deck with nothing to
bound, or an output.target naming no output, is refused with the key.
Usage: check_target_error.py ORDINATE SOURCE_DIR
"""
import json
import math
import os
import subprocess
import sys
import tempfile

exe, src = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
bench = os.path.join(src, "examples", "benchmarks")
slab = {c["name"]: c for c in json.load(open(os.path.join(bench, "slab_rt.reference.json")))["cases"]}


def run(deck, target, sets, out):
    command = [exe, "run", deck, "--target-error", str(target), "--quiet", "--threads", "2", "--out", out]
    for s in sets:
        command += ["--set", s]
    subprocess.run(command, check=True)
    return json.load(open(os.path.join(out, "summary.json")))


def worst_referenced(summary):
    errors = [abs(p["incident_radiation"] - p["reference"]) / abs(p["reference"]) for p in summary["probes"] if "reference" in p]
    errors += [abs(a["incident_radiation"] - a["reference"]) / abs(a["reference"]) for a in summary["averages"] if "reference" in a]
    return max(errors)


with tempfile.TemporaryDirectory() as tmp:
    for target in (1e-3, 1e-4):
        s = run(f"{bench}/reed.toml", target, [], os.path.join(tmp, f"reed{target}"))
        error = worst_referenced(s)
        print(f"reed {target:g}: {s['target_error']['stages'][-1]['resolution']}: true error {error:.2e}")
        assert error <= target, (target, error)
        assert s["target_error"]["met"] and s["target_error"]["stages"][0]["stage"] == "pilot", s["target_error"]
    s = run(f"{src}/tests/mms/mms_2d.toml", 1e-3, ["grid.cells=[20, 20]", "solver.scheme=diamond"], os.path.join(tmp, "mms"))
    error = worst_referenced(s)
    print(f"mms_2d 1e-3: {s['target_error']['stages'][-1]['resolution']}: true error {error:.2e}")
    assert error <= 1e-3, error
    s = run(f"{bench}/slab_iso.toml", 1e-3, ["grid.cells=[250]"], os.path.join(tmp, "slab"))
    outflow = s["balance"]["outflow"]
    error = max(abs(outflow["xmin"] - slab["slab_iso"]["R"] * math.pi) / (slab["slab_iso"]["R"] * math.pi),
                abs(outflow["xmax"] - slab["slab_iso"]["T"] * math.pi) / (slab["slab_iso"]["T"] * math.pi))
    print(f"slab_iso 1e-3 on R and T: true error {error:.2e}")
    assert error <= 1e-3, error

    # check: the plan, and nothing written.
    here = os.path.join(tmp, "check")
    os.makedirs(here)
    done = subprocess.run([exe, "check", f"{bench}/reed.toml", "--target-error", "1e-3", "--threads", "2"], cwd=here,
                          capture_output=True, text=True)
    assert done.returncode == 0 and "plan: cells" in done.stdout and "MiB" in done.stdout, done.stdout + done.stderr
    assert os.listdir(here) == [], os.listdir(here)

    # A target past the deck keys' limits is refused up front, naming the key and its range
    # (Reed's slab would need n_mu 610 > 512), and check never says "valid" beside an error.
    done = subprocess.run([exe, "check", f"{bench}/reed.toml", "--target-error", "1e-9", "--threads", "2"], cwd=here,
                          capture_output=True, text=True)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "deck keys' limits" in done.stderr and "angles.n_mu" in done.stderr and "[2, 512]" in done.stderr, done.stderr
    assert "--set" not in done.stderr, done.stderr  # not the bare override failing later

    # The plan's memory is the estimate of the run it launches (the pilot's drivers, not a
    # bound): within 10 %.
    furnace = os.path.join(src, "examples", "gallery", "furnace.toml")
    done = subprocess.run([exe, "run", furnace, "--target-error", "0.05", "--threads", "2", "--out",
                           os.path.join(tmp, "furnace")], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    planned = [float(line.rsplit("~", 1)[1].split()[0]) for line in done.stdout.splitlines() if line.startswith("plan:")]
    estimate = json.load(open(os.path.join(tmp, "furnace", "summary.json")))["problem_size"]["memory_bytes_estimate"]
    print("furnace plan", planned, "MiB; run's estimate", estimate / 2**20, "MiB")
    assert planned and abs(planned[-1] - estimate / 2**20) <= 0.1 * estimate / 2**20, (planned, estimate)

    # Refusals: nothing to bound; a target naming no output.
    deck = os.path.join(tmp, "bare.toml")
    open(deck, "w").write("[problem]\nname = \"bare\"\n[grid]\ncells = [20]\nlower = [0.0]\nupper = [1.0]\n[[region]]\nsigma_a = 1.0\nsource = 1.0\n")
    done = subprocess.run([exe, "run", deck, "--target-error", "1e-3", "--out", os.path.join(tmp, "bare")],
                          capture_output=True, text=True)
    assert done.returncode == 1 and "output.target" in done.stderr, done.stderr
    assert not os.path.exists(os.path.join(tmp, "bare", "summary.json"))
    open(deck, "a").write("[output]\ntarget = [\"probe 3\"]\n")
    done = subprocess.run([exe, "run", deck, "--target-error", "1e-3", "--out", os.path.join(tmp, "bare")],
                          capture_output=True, text=True)
    assert done.returncode == 1 and "bare.toml:11" in done.stderr and "output.target" in done.stderr, done.stderr
print("ok")
