"""Standard picture of an Ordinate run, rendered by ParaView itself (pvbatch/pvpython).

    pvbatch scripts/paraview/render.py RUN_DIR [--out PNG] [--check]

Opens RUN_DIR/NAME.pvd at its last time, shows a z-normal slice of energy_density (in 3D
through the brightest cell; a 2D run is written one cell thick, and is cut through the
middle of that cell) with a fixed, labelled colour range, irradiance glyphs and, in 3D,
the outline, and saves PNG (default RUN_DIR/NAME.png). With --check it also verifies what
ParaView sees: the arrays and their components, the time steps against the .pvd, the
identity tr(P) = u on every cell, that the picture is not blank, and that the field itself
is drawn (rendered without the glyphs, it must cover at least 5 % of the picture). It
exits non-zero on any failure (and only then: pvbatch turns a plain exit into an X
teardown error).
"""
import glob
import math
import os
import re
import sys

from paraview import servermanager
from paraview.simple import (XMLImageDataReader, PVDReader, Slice, Glyph, Outline, Show, Hide, GetActiveViewOrCreate,
                             ColorBy, GetColorTransferFunction, GetScalarBar, ResetCamera, SaveScreenshot,
                             UpdatePipeline)
from paraview.vtk.numpy_interface import dataset_adapter as dsa
import numpy as np

args = sys.argv[1:]
check = "--check" in args
out = args[args.index("--out") + 1] if "--out" in args else None
run_dir = [a for a in args if not a.startswith("--") and a != out][0]
pvd = sorted(glob.glob(os.path.join(run_dir, "*.pvd")))[0]
name = os.path.splitext(os.path.basename(pvd))[0]
out = out or os.path.join(run_dir, name + ".png")
failures = []

reader = PVDReader(FileName=pvd)
times = list(reader.TimestepValues) if reader.TimestepValues else [0.0]
last = times[-1]
UpdatePipeline(time=last, proxy=reader)
data = dsa.WrapDataObject(servermanager.Fetch(reader))
dims = data.GetDimensions()
three_d = all(d > 2 for d in dims)

if check:
    with open(pvd) as f:
        pvd_times = [float(t) for t in re.findall(r'timestep="([^"]+)"', f.read())]
    if len(pvd_times) != len(times) or any(abs(a - b) > 1e-12 * max(1.0, abs(b)) for a, b in zip(times, pvd_times)):
        failures.append(f"time steps {times} differ from the .pvd's {pvd_times}")
    cd = data.CellData
    raw = servermanager.Fetch(reader).GetCellData()
    expected = {"incident_radiation": 1, "energy_density": 1, "photon_density": 1, "vector_irradiance": 3,
                "pressure_tensor": 9}
    # Material fields: one array, or one per bin where they depend on frequency.
    for field in ("sigma_a", "sigma_s", "sigma_t", "eta", "emission"):
        expected[field if raw.GetArray(field) is not None else field + "_bin000"] = 1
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
    fd = servermanager.Fetch(reader).GetFieldData()
    if fd.GetArray("TimeValue") is None or abs(fd.GetArray("TimeValue").GetValue(0) - last) > 1e-12 * max(1.0, last):
        failures.append("TimeValue field missing or not the step's time")

view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [1000, 800]
view.OrientationAxesVisibility = 1
u_range = [float(np.min(data.CellData["energy_density"])), float(np.max(data.CellData["energy_density"]))]
# The z-plane through the brightest cell in 3D; through the middle of the one cell of
# thickness that a 2D (or 1D) run is written with.
bounds = data.GetBounds()
nz_cells = max(dims[2] - 1, 1)
if three_d:
    brightest = int(np.argmax(np.asarray(data.CellData["energy_density"])))
    k = brightest // ((dims[0] - 1) * (dims[1] - 1))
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
ColorBy(display, ("CELLS", "energy_density"))
lut = GetColorTransferFunction("energy_density")
# Fixed range: the data's range at this time; logarithmic when it spans decades.
log_scale = u_range[0] > 0.0 and u_range[1] > 1e3 * u_range[0]
lut.RescaleTransferFunction(max(u_range[0], u_range[1] * 1e-6) if log_scale else u_range[0], u_range[1])
lut.UseLogScale = 1 if log_scale else 0
lut.AutomaticRescaleRangeMode = "Never"
bar = GetScalarBar(lut, view)
bar.Title = "energy density" + (" (log)" if log_scale else "")
bar.ComponentTitle = ""
display.SetScalarBarVisibility(view, True)
glyphs = Glyph(Input=shown, GlyphType="Arrow")
glyphs.OrientationArray = ["CELLS", "vector_irradiance"]
glyphs.ScaleArray = ["CELLS", "No scale array"]
glyphs.MaximumNumberOfSamplePoints = 400
glyphs.ScaleFactor = 0.05 * max(data.GetBounds()[1] - data.GetBounds()[0], data.GetBounds()[3] - data.GetBounds()[2])
glyph_display = Show(glyphs, view)
ResetCamera(view)
if three_d:
    view.CameraPosition = [p * 1.0 for p in view.CameraPosition]
view.ViewTime = last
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
    # The field itself: the picture without glyphs, against the view's background colour.
    # Arrows alone would pass the test above; this one they cannot.
    Hide(glyphs, view)
    field_png = out + ".field.png"
    SaveScreenshot(field_png, view, ImageResolution=[1000, 800], TransparentBackground=0)
    with_field = pixels_of(field_png)[:, :3]
    background = np.asarray(view.Background, dtype=float) * 255.0
    changed = float(np.mean(np.any(np.abs(with_field - background) > 8.0, axis=-1)))
    if changed < 0.05:
        failures.append(f"the energy-density field covers {100 * changed:.1f} % of the picture (expected >= 5 %)")
    os.remove(field_png)

for f in failures:
    print("FAIL:", f)
print(f"{'ok' if not failures else 'FAILED'}: {pvd} at t = {last}, picture {out}")
if failures:
    sys.exit(1)
