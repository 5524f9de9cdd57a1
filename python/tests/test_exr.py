"""FieldSet.sample and FieldSet.sdf at the pixel centres equal the pixels `vgrade fields slice`
writes, and read_exr gives back the frame of the header."""
import numpy as np
import pytest

import vgrade
from conftest import EXAMPLES


def pixel_centres(frame):
    """(H·W, 3) pixel centres in the job frame, in the order the C++ slice computes them."""
    o, u, v = (np.array(frame[k]) for k in ("origin", "u_axis", "v_axis"))
    p = frame["pixel_mm"]
    j, i = np.mgrid[0:frame["height"], 0:frame["width"]]
    i = i.reshape(-1, 1).astype(np.float64)
    j = j.reshape(-1, 1).astype(np.float64)
    return o + u * ((i + 0.5) * p) - v * ((j + 0.5) * p)


CASES = [("graded-power", "z=10", 0.25), ("graded-power", "x=5.5", 0.3),
         ("emboss-wall", "y=0", 0.5), ("settings-infill", "z=2", 0.4)]


@pytest.mark.parametrize("example,plane,res", CASES)
def test_sample_equals_exr_pixels(example, plane, res, tmp_path, cli):
    job = EXAMPLES / example / "job.json"
    exr = tmp_path / "slice.exr"
    cli("fields", "slice", job, "--plane", plane, "--resolution", res, "-o", exr)
    image = vgrade.read_exr(exr)
    frame = image["frame"]
    assert frame["plane"] == plane and frame["pixel_mm"] == res
    assert (frame["width"], frame["height"]) == (image["width"], image["height"])
    fields = vgrade.FieldSet(job)
    pts = pixel_centres(frame)
    names = set(image["channels"])
    assert names == set(fields.channels) | {"sdf." + p for p in fields.parts}
    checked = 0
    for name, pixels in image["channels"].items():
        assert pixels.shape == (frame["height"], frame["width"])
        if name.startswith("sdf."):
            got = fields.sdf(name[4:], pts)
        else:
            got = fields.sample(name, pts)
        # The EXR stores float32: the same double rounded once.
        assert np.array_equal(got.astype(np.float32).reshape(pixels.shape), pixels), name
        checked += pixels.size
    assert checked > 1000
    # FieldSet.slice gives the same arrays and frame without a file.
    s = fields.slice(plane, resolution=res)
    for name, pixels in image["channels"].items():
        assert np.array_equal(s["channels"][name], pixels), name
    for key in ("origin", "u_axis", "v_axis", "pixel_mm", "width", "height", "layer"):
        assert s["frame"][key] == frame[key], key


def test_sample_differs_where_the_field_does(tmp_path, cli):
    """The comparison above can fail: one layer off changes a layer-dependent expression."""
    job = vgrade.Job.from_dict({
        "version": 1, "name": "layered",
        "parts": [{"name": "cube", "role": "build",
                   "mesh": str(EXAMPLES / "graded-power" / "box_20mm_cube.obj")}],
        "process": {"layer_height_mm": 0.5},
        "output": {"dialect": "laser-power"},
        "channels": {"power_w": {"nominal": 1000, "max": 5000, "fields": [
            {"type": "expression", "expression": "1000 + 10 * layer"}]}},
    })
    fields = vgrade.FieldSet(job)
    pts = np.array([[10.0, 10.0, 3.1], [10.0, 10.0, 7.6]])
    own = fields.sample("power_w", pts)
    assert own[1] > own[0]
    forced = fields.sample("power_w", pts, layer=0)
    assert np.all(forced == 1000.0) and not np.array_equal(own, forced)
