"""Example 01 - plan a waypoint CSV: the shortest way from a file of gun positions to joint
references.

    python examples/01_plan_csv.py [OUTDIR]        (default examples/out/01/)

Plans ``examples/panel.csv`` (three passes over a flat panel, docs/waypoint-csv.md) for the
bundled 7-axis suspended arm at 200 mm/s and prints the report's key figures: feasible, the TCP
deviation, the IK branch and the arm-angle range of each stroke.  Writes OUTDIR/plan/
(trajectory.csv, report.json, the PNG plots).
"""

import json

from _common import HERE, out_dir, rel, sprayplan

out = out_dir("01") / "plan"
sprayplan("plan", HERE / "panel.csv", "--robot suspended7 --speed 200 -o", out, "--force")

report = json.loads((out / "report.json").read_text())
print(f"\nfeasible: {report['feasible']}, duration {report['duration_s']:.2f} s")
print(f"largest TCP deviation from the path: {report['max_tcp_deviation_mm']:.2e} mm")
for st in report["strokes"]:
    lo, hi = st["redundancy_range_deg"]
    print(
        f"stroke {st['index']}: {st['length_mm']:.0f} mm at {st['speed_mm_s']:.0f} mm/s, "
        f"IK branch {st['branch']}, arm angle {lo:.1f}..{hi:.1f} deg, "
        f"largest indicator {st['max_indicator']:.2f}"
    )
print(f"\nwrote {rel(out)}/: " + ", ".join(sorted(p.name for p in out.iterdir())))
