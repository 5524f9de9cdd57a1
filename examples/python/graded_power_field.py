"""A graded laser-power field on the shipped oak-leaf wall, sampled on a grid and plotted.

Power is 1000 W nominal, ramps down to 850 W over the last 3 mm under the wall's surface, and
is 1600 W inside the oak leaf embossed on the front face (1 mm soft edge). The field is
sampled through vgrade.FieldSet on two planes: the front face seen from -y just under the
surface, and a horizontal cut through the leaf.

    python3 graded_power_field.py [OUT.png]
"""
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import vgrade  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
WALL = HERE.parent / "emboss-wall"

job = vgrade.Job.from_dict({
    "version": 1,
    "name": "graded-power-wall",
    "parts": [
        {"name": "wall", "role": "build", "mesh": "wall_175x12x150.stl"},
        {"name": "leaf", "role": "child", "mesh": "oak_leaf.stl",
         "transform": {"scale": [3.0, 3.0, 6.0]},
         "place": {"onto": "wall", "ray": {"origin": [87.5, -100, 75], "direction": [0, 1, 0]},
                   "embed_depth_mm": 4.5}},
    ],
    "process": {"layer_height_mm": 1.6, "bead_width_mm": 6.0, "perimeters": 1,
                "infill_density": 0.0},
    "output": {"dialect": "laser-power"},
    "fields": {"voxel_mm": 0.5},
    "channels": {"power_w": {"unit": "W", "nominal": 1000, "max": 2000, "fields": [
        {"name": "leaf", "type": "region", "mesh": "leaf", "value": 1600, "blend_mm": 1.0},
        {"name": "skin", "type": "ramp", "d_from_mm": -3.0, "d_to_mm": 0.0,
         "value_from": 1000, "value_to": 850, "clamp": False},
    ]}},
}, base_dir=WALL, source="graded_power_field.py")

fields = vgrade.FieldSet(job)
wall = vgrade.read_mesh(WALL / "wall_175x12x150.stl")
lo, hi = wall["vertices"].min(axis=0), wall["vertices"].max(axis=0)


def grid(u, v, fixed_axis, fixed_value, axes):
    """Points of a regular grid over u × v with one coordinate fixed: (len(v), len(u), 3)."""
    uu, vv = np.meshgrid(u, v)
    pts = np.empty(uu.shape + (3,))
    pts[..., axes[0]], pts[..., axes[1]] = uu, vv
    pts[..., fixed_axis] = fixed_value
    return pts


step = 0.25
front = grid(np.arange(lo[0], hi[0], step), np.arange(lo[2], hi[2], step), 1, lo[1] + 1.0, (0, 2))
cut = grid(np.arange(lo[0], hi[0], step), np.arange(lo[1] - 2, hi[1] + 2, step), 2, 75.0, (0, 1))
power_front = fields.sample("power_w", front.reshape(-1, 3)).reshape(front.shape[:2])
power_cut = fields.sample("power_w", cut.reshape(-1, 3)).reshape(cut.shape[:2])
inside_cut = fields.sdf("wall", cut.reshape(-1, 3)).reshape(cut.shape[:2]) <= 0
power_cut = np.where(inside_cut, power_cut, np.nan)

fig, (a, b) = plt.subplots(2, 1, figsize=(8, 8.6), height_ratios=[150, 40])
im = a.imshow(power_front, origin="lower", cmap="inferno", vmin=800, vmax=1650,
              extent=[lo[0], hi[0], lo[2], hi[2]])
a.set_title(f"laser power 1 mm under the front face (y = {lo[1] + 1.0:g} mm)")
a.set_xlabel("x (mm)")
a.set_ylabel("z (mm)")
b.imshow(power_cut, origin="lower", cmap="inferno", vmin=800, vmax=1650,
         extent=[lo[0], hi[0], lo[1] - 2, hi[1] + 2], aspect="auto")
b.set_title("horizontal cut at z = 75 mm (wall only)")
b.set_xlabel("x (mm)")
b.set_ylabel("y (mm)")
fig.colorbar(im, ax=[a, b], label="power_w (W)", shrink=0.8)
out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path("graded_power_field.png")
fig.savefig(out, dpi=90)
print(f"wrote {out}: {power_front.size + power_cut.size} samples, power "
      f"{np.nanmin(power_cut):.0f}..{np.nanmax(power_front):.0f} W, leaf covers "
      f"{np.mean(power_front > 1300) * 100:.1f} % of the face")
