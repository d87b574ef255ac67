#!/usr/bin/python3
"""Error bars against true errors. Every deck the project carries with an exact or
independent reference runs with --estimate-error; for each output with a reference the
effectivity (estimated / true error) must lie in [0.5, 2] or the bar be flagged for at
least 90 % of them, and lie in [0.5, 2] for at least 90 % of the unflagged ones (a bar
adds its axes' magnitudes, so parts that cancel make it pessimistic: flagged).
Outputs a run gets right to round-off (true error below 1e-9 relative) are rated by
their bar instead: it must stay below 1e-6 relative. Failures are printed with the
companions' flags. Usage: check_effectivity.py ORDINATE SOURCE_DIR
"""
import json
import math
import os
import subprocess
import sys
import tempfile

from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLImageDataReader

exe, src = sys.argv[1], sys.argv[2]
bench = os.path.join(src, "examples", "benchmarks")
mms = os.path.join(src, "tests", "mms")
slab_rt = {c["name"]: c for c in json.load(open(os.path.join(bench, "slab_rt.reference.json")))["cases"]}


def rt_references(name):
    """R and T of the slab reference as outflows: the decks' unit isotropic radiance on
    x = 0 brings in pi per unit area (exactly; the quadrature's own inflow differs from
    it by its angular error, which the outflow's bar includes)."""
    case = slab_rt[name]
    return lambda summary: {"outflow xmin": case["R"] * math.pi, "outflow xmax": case["T"] * math.pi}


def mms_box_references(dimension, mean_g):
    """The manufactured boxes: psi = 1 (isotropic) on every face, so pi leaves each unit face;
    sigma_a = 2 absorbs 2 x the domain's G."""
    faces = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"][: 2 * dimension]
    return lambda summary: {"absorption": 2.0 * mean_g, **{"outflow " + f: math.pi for f in faces}}


def mms_1d_references(summary):
    # psi = (1 + 0.3 mu)(1 + 0.5 sin 2 pi x), periodic: 2 pi int mu (1 +- 0.3 mu) over a half range.
    return {"absorption": 2.0 * 4.0 * math.pi, "outflow xmin": 0.8 * math.pi, "outflow xmax": 1.2 * math.pi}


# (deck, --set overrides, extra references from the summary). The manufactured decks
# run at resolutions whose coarsest companions (a quarter of the cells) still resolve
# the sine: their own defaults are sized for the order tests.
cases = [
    (f"{bench}/reed.toml", [], None),
    (f"{bench}/slab_iso.toml", [], rt_references("slab_iso")),
    (f"{bench}/slab_hg.toml", [], rt_references("slab_hg")),
    (f"{bench}/slab_thick_iso.toml", [], rt_references("slab_thick_iso")),
    # The deck key rather than the flag (the run is the same).
    (f"{bench}/hot_wall_slab.toml", ["solver.error_estimate=companions"], None),
    (f"{bench}/graded_index_box.toml", [], None),
    # Refraction's first-order (upwind) angular redistribution dominates at 400 cells:
    # refined in angle so that the coarsest companion (8 polar cells) is still asymptotic.
    (f"{mms}/mms_refraction_1d.toml", ["angles.n_mu=32", "solver.angular_scheme=upwind"],
     lambda summary: {"absorption": 8.0}),
    # The reconstructed (second-order) values on an angular part that varies over the
    # whole sphere. (On mms_refraction_1d's, linear in mu, they converge at order ~3, so
    # an order-2 bar is 2.5-9 times the error there: safe, not sharp.)
    (f"{mms}/mms_refraction_sphere.toml", ["angles.n_mu=16", "angles.n_phi=32"], None),
]
for scheme in ("step", "diamond"):
    cases += [
        (f"{mms}/mms_1d.toml", ["grid.cells=[80]", f"solver.scheme={scheme}"], mms_1d_references),
        (f"{mms}/mms_2d.toml", ["grid.cells=[40, 40]", f"solver.scheme={scheme}"], mms_box_references(2, 14.137166941154069)),
        (f"{mms}/mms_3d.toml", ["grid.cells=[16, 16, 16]", "angles.n_mu=4", "angles.n_phi=8", f"solver.scheme={scheme}"],
         mms_box_references(3, 13.351768777756622)),
    ]

def field_effectivity(vti, exact_g):
    """The .vti's incident_radiation_error against |G - exact| at the cell centres, as the
    ratio of their root-mean-square values over the grid."""
    reader = vtkXMLImageDataReader()
    reader.SetFileName(vti)
    reader.Update()
    image = reader.GetOutput()
    g = vtk_to_numpy(image.GetCellData().GetArray("incident_radiation"))
    bar = vtk_to_numpy(image.GetCellData().GetArray("incident_radiation_error"))
    nx, ny, nz = (d - 1 for d in image.GetDimensions())
    (x0, _, y0, _, z0, _), (hx, hy, hz) = image.GetBounds(), image.GetSpacing()
    true2 = bar2 = 0.0
    for k in range(nz):
        for j in range(ny):
            for i in range(nx):
                c = i + nx * (j + ny * k)
                true2 += (g[c] - exact_g(x0 + (i + 0.5) * hx, y0 + (j + 0.5) * hy, z0 + (k + 0.5) * hz)) ** 2
                bar2 += bar[c] ** 2
    return math.sqrt(bar2 / true2)


def bump_g(dimension):
    return lambda x, y, z: 4 * math.pi * (1 + 0.5 * math.prod(math.sin(math.pi * v) ** 2 for v in (x, y, z)[:dimension]))


rated, failures, fields = [], [], []
with tempfile.TemporaryDirectory() as tmp:
    for number, (deck, overrides, extra) in enumerate(cases):
        out = os.path.join(tmp, str(number))
        by_key = "solver.error_estimate=companions" in overrides
        command = [exe, "run", deck, "--quiet", "--threads", "2", "--out", out] + ([] if by_key else ["--estimate-error"])
        for o in overrides:
            command += ["--set", o]
        subprocess.run(command, check=True)
        summary = json.load(open(os.path.join(out, "summary.json")))
        estimate = summary["error_estimate"]
        assert estimate["companions"], deck
        references = extra(summary) if extra else {}
        label = os.path.basename(deck) + (" " + " ".join(overrides) if overrides else "")
        for o in estimate["outputs"]:
            reference = o.get("reference", references.get(o["name"]))
            if reference is None:
                continue
            true_error = abs(o["value"] - reference)
            if true_error <= 1e-9 * abs(reference):
                ok, rating = o["error"] <= 1e-6 * abs(reference), "exact to round-off, bar %.1e relative" % (
                    o["error"] / abs(reference))
            else:
                effectivity = o["error"] / true_error
                ok, rating = 0.5 <= effectivity <= 2.0, "effectivity %.2f" % effectivity
            flags = "; ".join([f"{a['axis']}: {a['note']}" for a in o["by_axis"] if a["flagged"]] +
                              ([f"sum: {o['cancellation']}"] if "cancellation" in o else []))
            line = f"{label}: {o['name']}: {rating} (estimated {o['error']:.2e}, true {true_error:.2e})" + (
                f" FLAGGED {flags}" if flags else "")
            rated.append((line, ok, bool(flags)))
            if not ok:
                failures.append(line)
        if "mms_2d" in deck or "mms_3d" in deck:  # the error field in the .vti, cell by cell
            dimension = 2 if "mms_2d" in deck else 3
            ratio = field_effectivity(os.path.join(out, f"mms_{dimension}d_0000.vti"), bump_g(dimension))
            fields.append(f"{label}: incident_radiation_error rms / true rms = {ratio:.2f}")
            assert 0.5 <= ratio <= 2.0, fields[-1]

print("\n".join([r[0] for r in rated] + fields))
# The standard: each bar within effectivity [0.5, 2] or flagged (its user told not to
# trust it as a bar) on >= 90 % of outputs; and the bars left unflagged sharp on >= 90 %.
sharp_or_flagged = sum(ok or flagged for _, ok, flagged in rated) / len(rated)
unflagged = [ok for _, ok, flagged in rated if not flagged]
sharp_unflagged = sum(unflagged) / len(unflagged)
print(f"\n{sum(ok for _, ok, _ in rated)} of {len(rated)} outputs within effectivity [0.5, 2]; "
      f"within or flagged {100 * sharp_or_flagged:.0f} %; unflagged within {100 * sharp_unflagged:.0f} % "
      f"of {len(unflagged)}")
print("outside [0.5, 2]:\n  " + "\n  ".join(failures) if failures else "none outside [0.5, 2]")
assert len(rated) >= 50, len(rated)
assert len(unflagged) >= 40, len(unflagged)
assert sharp_or_flagged >= 0.9, sharp_or_flagged
assert sharp_unflagged >= 0.9, sharp_unflagged
