#!/usr/bin/python3
"""A field image decodes only the array the deck names (issue 32: a compressed file's
other arrays inflated to gigabytes for a 120-cell deck) and counts toward the memory
estimate. The image: 128^3 points, the named array and twelve unused ones of zeros,
zlib-compressed to well under a megabyte; decoded, each is 16 MiB. `check` must stay
far below what decoding them all would take (maximum resident set of the child), and
report the named image's 16 MiB in its memory estimate.
Usage: check_image_arrays.py ORDINATE
"""
import os
import subprocess
import sys
import tempfile


exe = sys.argv[1]
n = 128
# Written by a child process, so that this one stays small: a fork of a large parent
# counts the parent's pages in the child's resident set until its exec.
WRITE = """
import sys
import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkIOXML import vtkXMLImageDataWriter
n = int(sys.argv[2])
image = vtkImageData()
image.SetDimensions(n, n, n)
image.SetSpacing(1.0 / (n - 1), 1.0 / (n - 1), 1.0 / (n - 1))
arrays = []
for name, value in [("sigma", 0.5)] + [(f"unused{k}", 0.0) for k in range(int(sys.argv[3]))]:
    arrays.append(numpy_to_vtk(np.full(n ** 3, value), deep=1))
    arrays[-1].SetName(name)
    image.GetPointData().AddArray(arrays[-1])
writer = vtkXMLImageDataWriter()
writer.SetFileName(sys.argv[1])
writer.SetInputData(image)
writer.SetCompressorTypeToZLib()
writer.SetDataModeToBinary()
writer.Write()
"""


def peak_of_check(work, unused):
    """check on a deck whose sigma_a image has `unused` arrays besides the named one: its
    exit status, output and peak resident set in MiB (the child's own, by os.wait4, not the
    largest of all children, the writer's)."""
    image = os.path.join(work, f"field{unused}.vti")
    subprocess.run([sys.executable, "-c", WRITE, image, str(n), str(unused)], check=True)
    deck = os.path.join(work, f"deck{unused}.toml")
    open(deck, "w").write("[grid]\ncells = [5, 4, 6]\nlower = [0, 0, 0]\nupper = [1, 1, 1]\n"
                          f"[[region]]\nsigma_a = {{ vti = \"field{unused}.vti\", array = \"sigma\" }}\n")
    child = subprocess.Popen([exe, "check", deck, "--threads", "1"], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    out, err = child.stdout.read(), child.stderr.read()
    _, status, usage = os.wait4(child.pid, 0)
    return os.waitstatus_to_exitcode(status), out + err, usage.ru_maxrss / 1024, os.path.getsize(image)


with tempfile.TemporaryDirectory() as work:
    failures = []
    code1, out1, single, _ = peak_of_check(work, 0)
    code, out, peak, size = peak_of_check(work, 12)
    unused_mib = 12 * n ** 3 * 8 / 2 ** 20
    print(f"image {size / 2 ** 20:.2f} MiB on disk, its 12 unused arrays {unused_mib:.0f} MiB decoded; "
          f"check's peak resident set {peak:.0f} MiB, {single:.0f} MiB with the named array alone")
    if code or code1:
        failures.append(f"check failed: {out}{out1}")
    if not peak < single + 0.25 * unused_mib:
        failures.append(f"peak {peak:.0f} MiB against {single:.0f} MiB: the unused arrays were decoded")
    line = next((l for l in out.splitlines() if "MiB" in l and "unknowns" in l), "")
    mib = float(line.split("~")[1].split()[0]) if "~" in line else 0.0
    if not mib >= 16.0:  # the named image's values, held for the run
        failures.append(f"the memory estimate leaves out the image: {line}")
    for f in failures:
        print("FAIL:", f)
    sys.exit(1 if failures else 0)
