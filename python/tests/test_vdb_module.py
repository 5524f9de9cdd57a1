"""The Python module loads vgrade's OpenVDB module (libvgrade_vdb) only when a job needs a
grid, and finds it beside libvgrade_fields when it does (Python loads the extension and its
libraries with RTLD_LOCAL, not as the vgrade executable does); the 3MF module (libvgrade_3mf)
likewise only for a job whose parts are in a 3MF file, and the CGAL module (libvgrade_cgal)
only for a job that repairs a part. Each case runs in a fresh interpreter,
since a loaded library stays loaded."""
import json
import subprocess
import sys
import textwrap

from conftest import EXAMPLES

PROBE = textwrap.dedent("""
    import sys
    import vgrade

    def mapped():
        with open("/proc/self/maps") as f:
            text = f.read()
        return ("libvgrade_vdb" in text, "libopenvdb" in text, "libvgrade_3mf" in text,
                "libvgrade_cgal" in text)

    result = vgrade.run(sys.argv[1])
    print(len(result.report.get("fields", {}).get("grids", [])), *mapped())
""")


def probe(job):
    p = subprocess.run([sys.executable, "-c", PROBE, str(job)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    grids, module, openvdb, m3mf, cgal = p.stdout.split()
    return int(grids), module == "True", openvdb == "True", m3mf == "True", cgal == "True"


def test_a_job_without_grids_maps_no_openvdb():
    # The leaf's region without a blend is evaluated from exact sections.
    assert probe(EXAMPLES / "emboss-wall" / "job.json") == (0, False, False, False, False)


def test_a_job_with_a_grid_loads_the_module():
    assert probe(EXAMPLES / "graded-power" / "job.json") == (1, True, True, False, False)


def test_a_job_with_3mf_parts_loads_the_3mf_module():
    # OpenVDB is mapped exactly when the job builds a grid.
    grids, vdb, openvdb, m3mf, cgal = probe(EXAMPLES / "3mf-project" / "job.json")
    assert m3mf
    assert not cgal
    assert (vdb, openvdb) == (grids > 0, grids > 0)


def test_a_job_that_repairs_a_part_loads_the_cgal_module(tmp_path):
    job = json.loads((EXAMPLES / "emboss-wall" / "job.json").read_text())
    job["parts"] = [p for p in job["parts"] if p["name"] == "wall"]
    job["parts"][0]["mesh"] = str(EXAMPLES / "emboss-wall" / job["parts"][0]["mesh"])
    job["parts"][0]["repair"] = True
    job["channels"] = {}
    job["output"] = {"dialect": "marlin"}
    path = tmp_path / "job.json"
    path.write_text(json.dumps(job))
    assert probe(path) == (0, False, False, False, True)
