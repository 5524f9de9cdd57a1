"""Every worked example in examples/python runs and makes what it promises."""
import csv
import json
import subprocess
import sys

import vgrade
from conftest import EXAMPLES

PY = EXAMPLES / "python"
PNG = b"\x89PNG\r\n\x1a\n"


def run_example(name, *args, cwd):
    p = subprocess.run([sys.executable, str(PY / name), *map(str, args)], cwd=cwd,
                       capture_output=True, text=True)
    assert p.returncode == 0, f"{name} exited {p.returncode}:\n{p.stdout}\n{p.stderr}"
    return p.stdout


def test_graded_power_field(tmp_path):
    out = tmp_path / "field.png"
    text = run_example("graded_power_field.py", out, cwd=tmp_path)
    assert out.read_bytes().startswith(PNG)
    assert "leaf covers" in text


def test_sweep_setpoint_lead(tmp_path, cli):
    out = tmp_path / "sweep"
    run_example("sweep_setpoint_lead.py", out, cwd=tmp_path)
    assert (out / "modulated_length.png").read_bytes().startswith(PNG)
    rows = list(csv.DictReader(open(out / "results.csv", newline="")))
    assert len(rows) == 9 and all(r["status"] == "ok" for r in rows)
    # A higher leaf set-point leaves the modulated length alone; the table has what the
    # reports say.
    for r in rows:
        report = json.loads((out / r["id"] / "report.json").read_text())
        assert float(r["deposition_length_mm"]) == report["deposition_length_mm"]
    # The CLI's batch of the same sweep writes the same variant files, byte for byte.
    cli_out = tmp_path / "cli"
    cli("batch", out / "sweep.json", "-o", cli_out, "-q")
    for r in rows:
        for f in (out / r["id"]).rglob("*"):
            if f.is_file():
                assert f.read_bytes() == (cli_out / f.relative_to(out)).read_bytes(), f
    # Run again: every variant is skipped (resumable), the manifest says so.
    manifest = vgrade.batch(out / "sweep.json", out)
    assert [v["status"] for v in manifest["variants"]] == ["skipped"] * 9


def test_exr_vs_sample(tmp_path, vgrade_binary):
    text = run_example("exr_vs_sample.py", vgrade_binary, tmp_path, cwd=tmp_path)
    assert "every pixel equals FieldSet.sample" in text


def test_readme_python_section_runs(tmp_path):
    """The README's Python example runs as shown (from the repository root)."""
    text = (EXAMPLES.parent / "README.md").read_text()
    start = text.index("## Python")
    code = text[text.index("```python\n", start) + 10:]
    code = code[:code.index("```")]
    script = tmp_path / "readme.py"
    script.write_text(code.replace('"graded_power_field.png"', repr(str(tmp_path / "r.png"))))
    p = subprocess.run([sys.executable, str(script)], cwd=EXAMPLES.parent, capture_output=True,
                       text=True)
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "r.png").read_bytes().startswith(PNG)
