"""Standard picture of an Ordinate run, rendered by ParaView itself (pvbatch/pvpython).

    pvbatch scripts/paraview/render.py RUN_DIR [--out PNG] [--field NAME [--bin N]] [--time T] [--check]

Opens RUN_DIR/NAME.pvd at the time level nearest T (default the last), shows a z-normal
slice of the cell array NAME (default energy_density; NAME_binNNN with --bin N; the
magnitude of a vector or tensor; in 3D through the cell where it is largest; a 2D run is
written one cell thick, and is cut through the middle of that cell) with a fixed colour
range whose bar is titled with the field's units (the .vti's "units" field data, else
"arbitrary units"), irradiance glyphs whose length is proportional to |F| (the slice's
largest |F| is labelled) and, in 3D, the outline, and saves PNG (default
RUN_DIR/NAME.png). With --check it also verifies what ParaView sees: the arrays and their
components, that the chosen field exists, the time steps against the .pvd, the identity
tr(P) = u on every cell, that the picture is not blank, and that the field itself is
drawn (rendered without the glyphs, it must cover at least 5 % of the picture). It exits
non-zero on any failure (and only then: pvbatch turns a plain exit into an X teardown
error).
"""
import argparse
import glob
import os
import re
import sys

from paraview import servermanager
from paraview.simple import (PVDReader, Slice, Glyph, Outline, Show, Hide, GetActiveViewOrCreate,
                             ColorBy, GetColorTransferFunction, GetScalarBar, ResetCamera, SaveScreenshot,
                             UpdatePipeline, Text)
from paraview.vtk.numpy_interface import dataset_adapter as dsa
import numpy as np

parser = argparse.ArgumentParser(description="The standard picture of an Ordinate run (pvbatch).")
parser.add_argument("run_dir")
parser.add_argument("--out", help="the PNG (default RUN_DIR/NAME.png)")
parser.add_argument("--field", default="energy_density", help="a cell array of the .vti (default energy_density)")
parser.add_argument("--bin", type=int, help="frequency bin: draws FIELD_binNNN")
parser.add_argument("--time", type=float, help="draw the time level nearest this time (default the last)")
parser.add_argument("--check", action="store_true", help="also verify what ParaView reads and draws")
opts = parser.parse_args()
check = opts.check
run_dir = opts.run_dir
field = opts.field if opts.bin is None else f"{opts.field}_bin{opts.bin:03d}"
pvd = sorted(glob.glob(os.path.join(run_dir, "*.pvd")))[0]
name = os.path.splitext(os.path.basename(pvd))[0]
out = opts.out or os.path.join(run_dir, name + ".png")
failures = []


def finish(time):
    for f in failures:
        print("FAIL:", f)
    print(f"{'ok' if not failures else 'FAILED'}: {pvd} at t = {time}, field {field}, picture {out}")
    if failures:
        sys.exit(1)


reader = PVDReader(FileName=pvd)
times = list(reader.TimestepValues) if reader.TimestepValues else [0.0]
# The level nearest the time asked for; the last by default.
time = times[-1] if opts.time is None else min(times, key=lambda t: abs(t - opts.time))
UpdatePipeline(time=time, proxy=reader)
fetched = servermanager.Fetch(reader)
data = dsa.WrapDataObject(fetched)
raw = fetched.GetCellData()
dims = data.GetDimensions()
three_d = all(d > 2 for d in dims)

if check:
    with open(pvd) as f:
        pvd_times = [float(t) for t in re.findall(r'timestep="([^"]+)"', f.read())]
    if len(pvd_times) != len(times) or any(abs(a - b) > 1e-12 * max(1.0, abs(b)) for a, b in zip(times, pvd_times)):
        failures.append(f"time steps {times} differ from the .pvd's {pvd_times}")
    cd = data.CellData
    expected = {"incident_radiation": 1, "energy_density": 1, "photon_density": 1, "vector_irradiance": 3,
                "pressure_tensor": 9}
    # Material fields: one array, or one per bin where they depend on frequency.
    for material in ("sigma_a", "sigma_s", "sigma_t", "eta", "emission"):
        expected[material if raw.GetArray(material) is not None else material + "_bin000"] = 1
    for array, components in expected.items():
        if raw.GetArray(array) is None:
            failures.append(f"array {array} missing")
            continue
        got = raw.GetArray(array).GetNumberOfComponents()
        if got != components:
            failures.append(f"{array} has {got} components, expected {components}")
    vtk_array = raw.GetArray("pressure_tensor")
    names = [vtk_array.GetComponentName(i) for i in range(9)] if vtk_array else []
    if names != ["XX", "XY", "XZ", "YX", "YY", "YZ", "ZX", "ZY", "ZZ"]:
        failures.append(f"pressure_tensor component names {names}")
    if "pressure_tensor" in cd.keys() and "energy_density" in cd.keys():
        u = np.asarray(cd["energy_density"])
        p = np.asarray(cd["pressure_tensor"]).reshape(len(u), 9)  # dsa shows 9 components as 3 x 3
        trace = p[:, 0] + p[:, 4] + p[:, 8]
        worst = float(np.max(np.abs(trace - u) / np.maximum(np.abs(u), 1e-300)))
        if worst > 1e-12:
            failures.append(f"tr(P) differs from u by {worst:.2e}")
    fd = fetched.GetFieldData()
    if fd.GetArray("TimeValue") is None or abs(fd.GetArray("TimeValue").GetValue(0) - time) > 1e-12 * max(1.0, time):
        failures.append("TimeValue field missing or not the step's time")

# Without the field there is nothing to draw: fail with the names there are, --check or not.
if raw.GetArray(field) is None:
    arrays = sorted(raw.GetArrayName(i) for i in range(raw.GetNumberOfArrays()))
    failures.append(f"field {field} is not a cell array of {pvd}; there are {', '.join(arrays)}")
    finish(time)


def units_of(array):
    """The array's units from the .vti's "units" field data ("name: unit" lines); None if absent."""
    lines = fetched.GetFieldData().GetAbstractArray("units")
    base = re.sub(r"_bin\d+$", "", array)  # a bin's array has its field's units
    for i in range(lines.GetNumberOfValues() if lines is not None else 0):
        key, _, unit = lines.GetValue(i).partition(": ")
        if key == base and unit:
            return unit
    return None


def magnitude(values):
    """A scalar per cell: the values, or their Euclidean norm for a vector or tensor."""
    values = np.asarray(values, dtype=float)
    return values if values.ndim == 1 else np.sqrt(np.sum(values.reshape(len(values), -1) ** 2, axis=1))


values = magnitude(data.CellData[field])
vector = raw.GetArray(field).GetNumberOfComponents() > 1
finite = values[np.isfinite(values)]  # temperature is NaN where a cell does not emit
f_range = [float(np.min(finite)), float(np.max(finite))] if len(finite) else [0.0, 1.0]
view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [1000, 800]
view.OrientationAxesVisibility = 1
# The z-plane through the cell where the field is largest in 3D; through the middle of
# the one cell of thickness that a 2D (or 1D) run is written with.
bounds = data.GetBounds()
nz_cells = max(dims[2] - 1, 1)
if three_d and len(finite):
    largest = int(np.nanargmax(values))
    k = largest // ((dims[0] - 1) * (dims[1] - 1))
else:
    k = 0
z = bounds[4] + (k + 0.5) * (bounds[5] - bounds[4]) / nz_cells
cut = Slice(Input=reader)
cut.SliceType = "Plane"
cut.SliceType.Origin = [(bounds[0] + bounds[1]) / 2, (bounds[2] + bounds[3]) / 2, z]
cut.SliceType.Normal = [0.0, 0.0, 1.0]
shown = cut
if three_d:
    Show(Outline(Input=reader), view)
display = Show(shown, view)
display.Representation = "Surface"
ColorBy(display, ("CELLS", field, "Magnitude") if vector else ("CELLS", field))
lut = GetColorTransferFunction(field)
if vector:
    lut.VectorMode = "Magnitude"
# Fixed range: the data's range at this time; logarithmic when it spans decades.
log_scale = f_range[0] > 0.0 and f_range[1] > 1e3 * f_range[0]
lut.RescaleTransferFunction(max(f_range[0], f_range[1] * 1e-6) if log_scale else f_range[0], f_range[1])
lut.UseLogScale = 1 if log_scale else 0
lut.AutomaticRescaleRangeMode = "Never"
bin_match = re.match(r"(.*)_bin0*(\d+)$", field)
label = (f"{bin_match.group(1)}, bin {bin_match.group(2)}" if bin_match else field).replace("_", " ")
# No "|" or "[": ParaView's default font draws neither as typed.
label = label + " magnitude" if vector else label
unit = units_of(field)
bar = GetScalarBar(lut, view)
bar.Title = label + (" (log)" if log_scale else "") + f" ({unit or 'arbitrary units'})"
bar.ComponentTitle = ""
display.SetScalarBarVisibility(view, True)
# Arrows proportional to |F|, the slice's largest 8 % of the domain's width: the flux's
# size reads off the picture, not only its direction.
UpdatePipeline(time=time, proxy=cut)
flux = magnitude(dsa.WrapDataObject(servermanager.Fetch(cut)).CellData["vector_irradiance"])
flux_max = float(np.max(flux)) if np.size(flux) else 0.0
width = max(bounds[1] - bounds[0], bounds[3] - bounds[2])
glyphs = Glyph(Input=shown, GlyphType="Arrow")
glyphs.OrientationArray = ["CELLS", "vector_irradiance"]
glyphs.ScaleArray = ["CELLS", "vector_irradiance"]
glyphs.VectorScaleMode = "Scale by Magnitude"
glyphs.MaximumNumberOfSamplePoints = 400
glyphs.ScaleFactor = 0.08 * width / flux_max if flux_max > 0.0 else 0.0
glyph_display = Show(glyphs, view)
flux_unit = units_of("vector_irradiance")
legend = Text(Text=f"arrows: F, length proportional to its magnitude; largest on the slice {flux_max:.3g} "
                   + (flux_unit or "(arbitrary units)"))
legend_display = Show(legend, view)
legend_display.WindowLocation = "Upper Left Corner"
legend_display.FontSize = 14
ResetCamera(view)
if three_d:
    view.CameraPosition = [p * 1.0 for p in view.CameraPosition]
view.ViewTime = time
SaveScreenshot(out, view, ImageResolution=[1000, 800])


def pixels_of(png_file):
    from paraview.vtk.vtkIOImage import vtkPNGReader
    png = vtkPNGReader()
    png.SetFileName(png_file)
    png.Update()
    return np.asarray(dsa.WrapDataObject(png.GetOutput()).PointData[0], dtype=float)


if check:
    if float(np.std(pixels_of(out))) < 1.0:
        failures.append("the rendered image is blank")
    # The field itself: the picture without glyphs or legend, against the view's
    # background colour. Arrows alone would pass the test above; this one they cannot.
    Hide(glyphs, view)
    Hide(legend, view)
    field_png = out + ".field.png"
    SaveScreenshot(field_png, view, ImageResolution=[1000, 800], TransparentBackground=0)
    with_field = pixels_of(field_png)[:, :3]
    background = np.asarray(view.Background, dtype=float) * 255.0
    changed = float(np.mean(np.any(np.abs(with_field - background) > 8.0, axis=-1)))
    if changed < 0.05:
        failures.append(f"the field {field} covers {100 * changed:.1f} % of the picture (expected >= 5 %)")
    os.remove(field_png)

finish(time)
