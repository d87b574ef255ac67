#!/usr/bin/python3
"""An output directory's rules under concurrent runs and limits (issue 32, items 2, 6, 7):
- a second run into a directory a run is writing into exits 1 naming the reason, and the
  first run's files are its own (two runs used to interleave their time levels, both
  exit 0);
- past a file-size limit (ulimit -f) a write fails with exit 3 naming the file, leaving
  no temporary (it used to die of SIGXFSZ after the whole solve, exit 153, no message);
- temporaries a killed run left under this deck's names are removed by the next run, and
  a user's file that only looks like one is kept;
- summary.json and NAME.pvd are replaced only where this program wrote them for this deck
  (a user's own, or another deck's summary, is refused and left as it is; issue 32, item 5),
  and a study replaces only an earlier study's files, never following a planted link.
Usage: check_output_dir.py ORDINATE SOURCE_DIR
"""
import json
import os
import subprocess
import sys
import tempfile
import time

exe, src = sys.argv[1], sys.argv[2]
kobayashi = os.path.join(src, "examples", "benchmarks", "kobayashi1_ii.toml")
reed = os.path.join(src, "examples", "benchmarks", "reed.toml")
failures = []


def expect(what, ok, detail=""):
    print(("ok   " if ok else "FAIL ") + what + (f": {detail}" if detail and not ok else ""))
    if not ok:
        failures.append(what)


with tempfile.TemporaryDirectory() as work:
    out = os.path.join(work, "shared")
    first = subprocess.Popen([exe, "run", kobayashi, "--out", out, "--quiet", "--set", "grid.cells=[30,30,30]",
                              "--set", "angles.n_mu=8", "--set", "angles.n_phi=16"],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    # Wait until the first run holds the directory (it exists), then start the second.
    for _ in range(200):
        if os.path.isdir(out):
            break
        time.sleep(0.05)
    time.sleep(0.5)
    second = subprocess.run([exe, "run", reed, "--out", out, "--quiet"], capture_output=True, text=True)
    expect("a second run into a directory in use exits 1", second.returncode == 1,
           f"exit {second.returncode}: {second.stderr}")
    expect("and says another run is writing there", "another Ordinate run is writing into" in second.stderr,
           second.stderr)
    first_output, _ = first.communicate(timeout=300)
    expect("the first run completes", first.returncode == 0, first_output[-300:])
    summary = json.load(open(os.path.join(out, "summary.json")))
    expect("its summary is its own", "kobayashi1_ii.pvd" in summary["files"] and
           not any(f.startswith("reed") for f in summary["files"]), str(summary.get("files")))

    limited = os.path.join(work, "limited")
    run = subprocess.run(["bash", "-c", f'ulimit -f 8; exec "{exe}" run "{reed}" --out "{limited}" --quiet'],
                         capture_output=True, text=True)
    expect("past a file-size limit the run exits 3", run.returncode == 3, f"exit {run.returncode}")
    expect("naming the file it could not write", "cannot write" in run.stderr and "File too large" in run.stderr,
           run.stderr)
    left = os.listdir(limited) if os.path.isdir(limited) else []
    expect("and leaving no temporary", not any(".vti." in f or ".json." in f for f in left), str(left))

    stale = os.path.join(work, "stale")
    os.makedirs(stale)
    for f in ("reed_0000.vti.Ab12Cd", "summary.json.x9Y8z7", "reed.pvd.QQ11rr", "notes.txt.abcdef",
              "reed_0000.vti.toolong7"):
        open(os.path.join(stale, f), "w").write("left")
    run = subprocess.run([exe, "run", reed, "--out", stale, "--quiet"], capture_output=True, text=True)
    left = sorted(os.listdir(stale))
    expect("a run after a killed one succeeds", run.returncode == 0, run.stderr)
    expect("the killed run's temporaries are gone",
           not any(f in left for f in ("reed_0000.vti.Ab12Cd", "summary.json.x9Y8z7", "reed.pvd.QQ11rr")), str(left))
    expect("files that only look like them are kept",
           "notes.txt.abcdef" in left and "reed_0000.vti.toolong7" in left, str(left))
    # Files of Ordinate's names that are not this deck's own are refused, untouched.
    for name, text in (("summary.json", '{"mine": true}\n'), ("reed.pvd", "<mine/>\n")):
        own = os.path.join(work, "own_" + name.replace(".", "_"))
        os.makedirs(own)
        open(os.path.join(own, name), "w").write(text)
        run = subprocess.run([exe, "run", reed, "--out", own, "--quiet"], capture_output=True, text=True)
        expect(f"a user's {name} is refused", run.returncode == 1 and "a run would overwrite it" in run.stderr,
               f"exit {run.returncode}: {run.stderr}")
        expect(f"and left as it was ({name})", open(os.path.join(own, name)).read() == text)
    shared = os.path.join(work, "two_decks")
    subprocess.run([exe, "run", reed, "--out", shared, "--quiet"], check=True)
    slab = os.path.join(src, "examples", "benchmarks", "slab_iso.toml")
    run = subprocess.run([exe, "run", slab, "--out", shared, "--quiet"], capture_output=True, text=True)
    expect("a second deck's run into the first's directory is refused",
           run.returncode == 1 and "belongs to a run of the deck named 'reed'" in run.stderr, run.stderr)
    expect("and the first deck's summary stays", json.load(open(os.path.join(shared, "summary.json")))["name"] == "reed")
    study = os.path.join(work, "study")
    os.makedirs(study)
    target = os.path.join(work, "precious.txt")
    open(target, "w").write("precious\n")
    os.symlink(target, os.path.join(study, "study.csv"))
    run = subprocess.run([exe, "study", reed, "--refine", "space", "--levels", "2", "--out", study, "--quiet"],
                         capture_output=True, text=True)
    expect("a study into files no study wrote is refused", run.returncode == 1, f"exit {run.returncode}: {run.stderr}")
    expect("and the link's target is untouched", open(target).read() == "precious\n")
sys.exit(1 if failures else 0)
