"""vgrade.run from Python and `vgrade run` from the shell write the same bytes."""
import json

import numpy as np
import pytest

import vgrade
from conftest import example_jobs


@pytest.mark.parametrize("job_file", example_jobs(), ids=lambda p: p.parent.name)
def test_run_matches_the_cli_byte_for_byte(job_file, tmp_path, cli):
    cli_dir, py_dir = tmp_path / "cli", tmp_path / "py"
    cli("run", job_file, "-o", cli_dir, "--no-previews", "-q")
    result = vgrade.run(job_file, out_dir=py_dir, previews=False)
    cli_files = sorted(p.relative_to(cli_dir) for p in cli_dir.rglob("*") if p.is_file())
    py_files = sorted(p.relative_to(py_dir) for p in py_dir.rglob("*") if p.is_file())
    assert cli_files == py_files
    gcode = [f for f in cli_files if f.suffix == ".gcode"]
    assert len(gcode) == 1
    for f in cli_files:
        assert (cli_dir / f).read_bytes() == (py_dir / f).read_bytes(), f
    # In memory (no out_dir): the same G-code and report, nothing written.
    mem = vgrade.run(job_file)
    assert mem.files == []
    assert mem.gcode == (cli_dir / gcode[0]).read_bytes()
    assert mem.report == json.loads((cli_dir / "report.json").read_text())
    assert result.gcode == mem.gcode


@pytest.mark.parametrize("job_file", example_jobs(), ids=lambda p: p.parent.name)
def test_segment_arrays_agree_with_the_report(job_file):
    r = vgrade.run(job_file)
    s = r.segments
    n = len(s["start"])
    assert s["start"].shape == (n, 3) and s["end"].shape == (n, 3)
    for key in ("layer", "kind", "width", "speed"):
        assert s[key].shape == (n,)
    names = s["kind_names"]
    deposit = s["kind"] != names.index("travel")
    length = np.linalg.norm(s["end"] - s["start"], axis=1)
    # The report's deposition length (mm, rounded to 6 decimals) is the sum of the
    # deposition segments.
    assert length[deposit].sum() == pytest.approx(r.report["deposition_length_mm"], abs=1e-3)
    # Graded segments: every channel column has one value per segment.
    assert set(s["channels"]) >= set(vgrade.load_job(job_file).channels) - {""}
    for values in s["channels"].values():
        assert values.shape == (n,) and np.all(np.isfinite(values))
    assert np.all(np.diff(s["layer"]) >= 0)  # print order: layer by layer
