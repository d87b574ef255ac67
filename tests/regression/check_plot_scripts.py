#!/usr/bin/python3
"""scripts/plot_line.py on generated line-outs (issue 31, item 7): on a diagonal line
whose F has a known part along it and another across it, F · t is the part along it
(the plot used to show F_x whatever the line's direction); a line run backwards gets the
opposite sign; a zero-length line is refused; and the PNG, with its per-bin panel, is
written.
Usage: check_plot_scripts.py SOURCE_DIR
"""
import csv
import math
import os
import subprocess
import sys
import tempfile

src = sys.argv[1]
sys.path.insert(0, os.path.join(src, "scripts"))
from plot_line import along_line_flux  # noqa: E402

failures = []


def expect(what, ok, detail=""):
    print(("ok   " if ok else "FAIL ") + what + (f": {detail}" if detail and not ok else ""))
    if not ok:
        failures.append(what)


def line_rows(start, end, along, across, points=21):
    """Rows of a line-out from start to end whose F is along(s) t + across(s) n, n ⟂ t."""
    d = [b - a for a, b in zip(start, end)]
    length = math.sqrt(sum(c * c for c in d))
    t = [c / length for c in d]
    # A unit vector across the line: t × (an axis t is not along), normalised.
    axis = [1.0, 0.0, 0.0] if abs(t[0]) < 0.9 else [0.0, 1.0, 0.0]
    n = [t[1] * axis[2] - t[2] * axis[1], t[2] * axis[0] - t[0] * axis[2], t[0] * axis[1] - t[1] * axis[0]]
    norm = math.sqrt(sum(c * c for c in n))
    n = [c / norm for c in n]
    rows = []
    for k in range(points):
        s = length * k / (points - 1)
        p = [a + s * tc for a, tc in zip(start, t)]
        f = [along(s) * tc + across(s) * nc for tc, nc in zip(t, n)]
        rows.append({"s": repr(s), "x": repr(p[0]), "y": repr(p[1]), "z": repr(p[2]),
                     "incident_radiation": repr(2.0 + s), "F_x": repr(f[0]), "F_y": repr(f[1]), "F_z": repr(f[2]),
                     "incident_radiation_bin000": repr(1.0 + s), "incident_radiation_bin001": repr(1.0 + 1e-3 * s)})
    return rows


def worst_error(rows, along):
    _, flux = along_line_flux(rows)
    return max(abs(f - along(float(r["s"]))) for f, r in zip(flux, rows))


def along(s):
    return 1.0 + 0.5 * s * s


def across(s):
    return 3.0 - s


diagonal = line_rows([0.0, 0.0, 0.0], [1.0, 2.0, 2.0], along, across)
t, _ = along_line_flux(diagonal)
expect("t of the line (0,0,0)-(1,2,2) is (1,2,2)/3", max(abs(a - b / 3) for a, b in zip(t, (1, 2, 2))) < 1e-15, t)
err = worst_error(diagonal, along)
expect("F · t on the diagonal is the part of F along it", err < 1e-12, f"worst error {err:.3e}")
backwards = line_rows([1.0, 2.0, 2.0], [0.0, 0.0, 0.0], along, across)
err = worst_error(backwards, along)
expect("F · t on the line run backwards is the part along it too", err < 1e-12, f"worst error {err:.3e}")
# The same F read along the reversed line: F · t changes sign.
reversed_rows = [dict(r, s=repr(3.0 - float(r["s"]))) for r in reversed(diagonal)]
_, flux = along_line_flux(reversed_rows)
err = max(abs(f + along(3.0 - float(r["s"]))) for f, r in zip(flux, reversed_rows))
expect("the same F read along the reversed line has F · t of the opposite sign", err < 1e-12, f"worst error {err:.3e}")
try:
    along_line_flux([dict(diagonal[0]), dict(diagonal[0])])
    expect("a zero-length line is refused", False, "no error")
except ValueError as e:
    expect("a zero-length line is refused", "zero length" in str(e), str(e))

with tempfile.TemporaryDirectory() as work:
    path = os.path.join(work, "diag_line_d.csv")
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(diagonal[0]))
        w.writeheader()
        w.writerows(diagonal)
    png = os.path.join(work, "picture.png")
    run = subprocess.run([sys.executable, os.path.join(src, "scripts", "plot_line.py"), path, "--out", png, "--title",
                          "diagonal"], capture_output=True, text=True)
    expect("plot_line.py exits 0", run.returncode == 0, run.stderr[-500:])
    head = open(png, "rb").read(8) if os.path.exists(png) else b""
    expect("plot_line.py writes the PNG", head == b"\x89PNG\r\n\x1a\n", f"{png}: {head!r}")
    run = subprocess.run([sys.executable, os.path.join(src, "scripts", "plot_line.py"), path], capture_output=True,
                         text=True)
    beside = path.replace(".csv", ".png")
    expect("without --out it writes LINE.png beside the csv",
           run.returncode == 0 and os.path.exists(beside) and os.path.getsize(beside) > 1000, run.stderr[-500:])

print("FAILED" if failures else "ok", f"({len(failures)} failures)" if failures else "")
sys.exit(1 if failures else 0)
