"""Reads the EXR `vgrade fields slice` writes and compares every channel with
FieldSet.sample (and FieldSet.sdf) at the pixel centres.

    python3 exr_vs_sample.py [VGRADE_BINARY] [OUTDIR]
"""
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np

import vgrade

HERE = pathlib.Path(__file__).resolve().parent
JOB = HERE.parent / "graded-power" / "job.json"
binary = sys.argv[1] if len(sys.argv) > 1 else (os.environ.get("VGRADE_BINARY")
                                                or shutil.which("vgrade"))
out = pathlib.Path(sys.argv[2]) if len(sys.argv) > 2 else pathlib.Path(".")
exr = out / "graded-power-z10.exr"
subprocess.run([binary, "fields", "slice", str(JOB), "--plane", "z=10", "--resolution", "0.2",
                "-o", str(exr)], check=True)

image = vgrade.read_exr(exr)
frame = image["frame"]
o, u, v = (np.array(frame[k]) for k in ("origin", "u_axis", "v_axis"))
p = frame["pixel_mm"]
# Pixel (i, j), row j from the top, is centred at origin + (i+0.5)·p·u − (j+0.5)·p·v.
j, i = np.mgrid[0:frame["height"], 0:frame["width"]]
i = i.reshape(-1, 1).astype(np.float64)
j = j.reshape(-1, 1).astype(np.float64)
centres = o + u * ((i + 0.5) * p) - v * ((j + 0.5) * p)

fields = vgrade.FieldSet(JOB)
worst = 0.0
for name, pixels in image["channels"].items():
    if name.startswith("sdf."):
        values = fields.sdf(name[4:], centres)
    else:
        values = fields.sample(name, centres)
    diff = np.abs(values.astype(np.float32).reshape(pixels.shape) - pixels)
    worst = max(worst, float(diff.max()))
    print(f"{name}: {pixels.size} pixels, range {pixels.min():.3f}..{pixels.max():.3f}, "
          f"largest difference {diff.max():g}")
if worst != 0.0:
    sys.exit(f"the EXR and FieldSet.sample differ by up to {worst:g}")
print(f"{exr}: every pixel equals FieldSet.sample at its centre")
