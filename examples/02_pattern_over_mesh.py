"""Example 02 - generate the spray path from a part: a raster over a workpiece mesh.

    python examples/02_pattern_over_mesh.py [OUTDIR]     (default examples/out/02/)

``examples/hood_raster.toml`` places a curved hood panel (examples/hood.stl, mm) in the cell and asks
for a ``raster_mesh`` pattern: parallel rays along the spray direction, ``spacing`` apart, each
hit offset by ``standoff`` along the surface normal; passes split where the surface turns away.
Writes OUTDIR/plan/ (with the 3-D path plot) and prints each generated pass.
"""

import json

from _common import HERE, out_dir, rel, sprayplan

out = out_dir("02") / "plan"
sprayplan("plan", HERE / "hood_raster.toml", "-o", out, "--force")

report = json.loads((out / "report.json").read_text())
print(f"\n{len(report['strokes'])} passes generated over the mesh, feasible: {report['feasible']}")
for st in report["strokes"]:
    print(
        f"  pass {st['index']}: {st['length_mm']:.0f} mm, min speed ratio {st['min_speed_ratio']:.2f}"
    )
print(f"see {rel(out)}/path3d.png for the passes over the part")
