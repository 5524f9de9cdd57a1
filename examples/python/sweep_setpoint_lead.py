"""A 3 x 3 sweep of the oak-leaf wall (leaf set-point x lead) run through vgrade.batch, then
the modulated length of each variant plotted against its parameters from results.csv.

    python3 sweep_setpoint_lead.py [OUTDIR]
"""
import csv
import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import vgrade  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path("sweep-out")
out.mkdir(parents=True, exist_ok=True)

sweep = {
    "version": 1,
    "description": "leaf ESP set-point x set-point lead on the oak-leaf wall",
    "base_job": str(HERE.parent / "emboss-wall" / "job.json"),
    "mode": "product",
    "previews": False,
    "axes": [
        {"path": "channels.esp.fields[0].value", "values": [1.2, 1.5, 1.8]},
        {"path": "process.lead_mm", "values": [0.0, 1.0, 2.0]},
    ],
}
sweep_file = out / "sweep.json"
sweep_file.write_text(json.dumps(sweep, indent=2))
manifest = vgrade.batch(sweep_file, out)

with open(out / "results.csv", newline="") as f:
    rows = list(csv.DictReader(f))
assert len(rows) == 9, f"expected 9 variants, got {len(rows)}"
failed = [r for r in rows if r["status"] == "failed"]
assert not failed, failed

setpoint_key = "channels.esp.fields[0].value"
lead_key = "process.lead_mm"
fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
for lead in sorted({float(r[lead_key]) for r in rows}):
    sel = sorted((float(r[setpoint_key]), float(r["esp.modulated_length_mm"]) / 1000.0,
                  float(r["esp.within_tolerance_fraction"]))
                 for r in rows if float(r[lead_key]) == lead)
    ax.plot([s[0] for s in sel], [s[1] for s in sel], "o-", label=f"lead {lead:g} mm")
    bx.plot([s[0] for s in sel], [s[2] * 100 for s in sel], "o-", label=f"lead {lead:g} mm")
ax.set_xlabel("leaf ESP set-point")
ax.set_ylabel("modulated length (m)")
ax.set_title("modulated length (the leaf's footprint)")
bx.set_xlabel("leaf ESP set-point")
bx.set_ylabel("path within tolerance of the field (%)")
bx.set_title("what the lead costs")
ax.legend()
fig.tight_layout()
fig.savefig(out / "modulated_length.png", dpi=90)
ok = sum(1 for v in manifest["variants"] if v["status"] in ("ok", "skipped"))
print(f"{ok} of {len(manifest['variants'])} variants ok; wrote {out / 'modulated_length.png'}")
