#!/usr/bin/python3
"""compare_vti.py A.vti B.vti TOLERANCE: every cell's incident radiation (each bin's
too) of B equals A's to TOLERANCE relative (either may be a .pvti, read whole from its pieces) (cells whose G is below 1e-12 of the
largest compared absolutely at that level); exit 1 naming the worst cell otherwise."""
import sys

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLImageDataReader, vtkXMLPImageDataReader


def arrays(path):
    reader = vtkXMLPImageDataReader() if path.endswith(".pvti") else vtkXMLImageDataReader()
    reader.SetFileName(path)
    reader.Update()
    data = reader.GetOutput().GetCellData()
    if data.GetNumberOfArrays() == 0:
        sys.exit(f"{path}: no cell arrays")
    return {data.GetArrayName(i): vtk_to_numpy(data.GetArray(i)).astype(float) for i in range(data.GetNumberOfArrays())}


a, b, tolerance = arrays(sys.argv[1]), arrays(sys.argv[2]), float(sys.argv[3])
names = [n for n in a if n.startswith("incident_radiation")]
worst = (0.0, "", -1)
for name in names:
    x, y = a[name], b.get(name)
    if y is None or y.shape != x.shape:
        sys.exit(f"{sys.argv[2]}: {name} missing or of another shape")
    floor = 1e-12 * np.abs(x).max()
    rel = np.abs(y - x) / np.maximum(np.abs(x), floor)
    cell = int(rel.argmax())
    if rel[cell] > worst[0]:
        worst = (float(rel[cell]), name, cell)
print(f"{len(names)} arrays of incident radiation, worst relative difference {worst[0]:.2e} ({worst[1]}, cell {worst[2]})")
sys.exit(1 if worst[0] > tolerance else 0)
