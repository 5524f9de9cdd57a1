#!/usr/bin/env python3
"""FieldSet.sample from Python against the same sampling in C++ and against pure numpy.

Samples one channel of a job at N points (default 10 million, spread over the build part's box
grown by 1 mm by a SplitMix64 sequence that benchmarks/sample_points.cpp reproduces) on one
core three ways, in one run:
  - vgrade.FieldSet.sample from Python (threads=1);
  - the same call in C++ (benchmarks/sample_points, pipeline::JobFields::sample, serial);
  - pure numpy trilinear interpolation of the channel exported as a dense array (FieldSet.sample
    at the voxel centres of the job's voxel size over the same box).
Prints samples per second per core and the ratios; checks that Python and C++ computed the
same values (XOR of their bits) and how far the numpy interpolation is from the field.

    /usr/bin/python3 benchmarks/bench_python_sampling.py --build-dir build/release
"""
import argparse
import json
import pathlib
import subprocess
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]


def splitmix64(seed, idx):
    z = np.uint64(seed) + (idx + np.uint64(1)) * np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def points(n, lo, hi, seed):
    """The (n, 3) points sample_points.cpp generates, bit for bit."""
    idx = np.arange(3 * n, dtype=np.uint64)
    u = (splitmix64(seed, idx) >> np.uint64(11)).astype(np.float64) * 2.0**-53
    u = u.reshape(n, 3)
    return lo + (hi - lo) * u


def trilinear(grid, origin, voxel, pts, chunk=1 << 20):
    """Pure numpy trilinear interpolation of grid[i, j, k] (values at origin + voxel·(i, j, k))."""
    out = np.empty(len(pts))
    top = np.array(grid.shape) - 2
    for s in range(0, len(pts), chunk):
        p = (pts[s:s + chunk] - origin) / voxel
        i0 = np.clip(np.floor(p).astype(np.int64), 0, top)
        t = np.clip(p - i0, 0.0, 1.0)
        x, y, z = i0[:, 0], i0[:, 1], i0[:, 2]
        tx, ty, tz = t[:, 0], t[:, 1], t[:, 2]
        c00 = grid[x, y, z] * (1 - tx) + grid[x + 1, y, z] * tx
        c10 = grid[x, y + 1, z] * (1 - tx) + grid[x + 1, y + 1, z] * tx
        c01 = grid[x, y, z + 1] * (1 - tx) + grid[x + 1, y, z + 1] * tx
        c11 = grid[x, y + 1, z + 1] * (1 - tx) + grid[x + 1, y + 1, z + 1] * tx
        out[s:s + chunk] = ((c00 * (1 - ty) + c10 * ty) * (1 - tz) +
                            (c01 * (1 - ty) + c11 * ty) * tz)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build-dir", default=str(ROOT / "build" / "release"))
    ap.add_argument("--job", default=str(ROOT / "examples" / "graded-power" / "job.json"))
    ap.add_argument("--channel", default="power_w")
    ap.add_argument("-n", type=int, default=10_000_000)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    build = pathlib.Path(args.build_dir)
    sys.path.insert(0, str(build / "python"))
    import vgrade

    fields = vgrade.FieldSet(args.job)
    mesh = vgrade.read_mesh(next(p["mesh"] for p in vgrade.load_job(args.job).parts
                                 if p["role"] == "build"))
    # The build part as placed (the same box JobFields uses; these jobs place it unmoved).
    lo = mesh["vertices"].min(axis=0) - 1.0
    hi = mesh["vertices"].max(axis=0) + 1.0
    pts = points(args.n, lo, hi, args.seed)

    t0 = time.perf_counter()
    py_values = fields.sample(args.channel, pts, threads=1)
    py_s = time.perf_counter() - t0
    py_xor = "%016x" % np.bitwise_xor.reduce(py_values.view(np.uint64))

    cpp = json.loads(subprocess.run(
        [str(build / "benchmarks" / "sample_points"), args.job, args.channel, str(args.n), "1",
         str(args.seed)], check=True, capture_output=True, text=True).stdout)

    voxel = json.loads(pathlib.Path(args.job).read_text()).get("fields", {}).get("voxel_mm", 0.5)
    axes = [np.arange(lo[k], hi[k] + voxel, voxel) for k in range(3)]
    lattice = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    t0 = time.perf_counter()
    grid = fields.sample(args.channel, lattice.reshape(-1, 3), threads=1).reshape(lattice.shape[:3])
    export_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    np_values = trilinear(grid, lo, voxel, pts)
    np_s = time.perf_counter() - t0
    err = np.abs(np_values - py_values)

    rate = lambda s: args.n / s  # noqa: E731
    print(f"job {args.job}, channel {args.channel}, {args.n} points, one core")
    print(f"  C++   JobFields::sample     {rate(cpp['seconds']):12.0f} samples/s  "
          f"({cpp['seconds']:.3f} s)")
    print(f"  Python FieldSet.sample      {rate(py_s):12.0f} samples/s  ({py_s:.3f} s)")
    print(f"  numpy trilinear of a grid   {rate(np_s):12.0f} samples/s  ({np_s:.3f} s; grid "
          f"{'x'.join(map(str, grid.shape))} at {voxel} mm exported in {export_s:.2f} s)")
    print(f"  Python / C++ time           {py_s / cpp['seconds']:.3f}  (target <= 1.2)")
    print(f"  numpy / Python time         {np_s / py_s:.3f}")
    print(f"  same values as C++          {py_xor == cpp['xor']}  (xor {py_xor})")
    print(f"  numpy vs field              max |diff| {err.max():.3f}, "
          f"{np.mean(err > 1.0) * 100:.2f} % of points off by > 1 {args.channel} unit")
    return 0 if py_xor == cpp["xor"] else 1


if __name__ == "__main__":
    sys.exit(main())
