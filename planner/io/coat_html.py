"""A self-contained HTML page of the coat: the part coloured by film thickness and the TCP path.

No network: the data are inline JSON and the drawing is inline JavaScript on a ``<canvas>``
(orthographic projection, drag to rotate, wheel to zoom, painter's order, Lambert shading).
When the first frame is drawn the page sets ``document.title`` to ``coat drawn: N triangles``
and fills ``<div id="status">`` (a headless browser test reads both).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from planner.coat import Surface
from planner.io.trajio import atomic_write_text

__all__ = ["coat_html", "write_coat_html"]

#: Largest TCP path points embedded. assumption: 20 000 points draw a path smoothly enough.
_PATH_POINTS = 20_000

_JS = r"""
const D = JSON.parse(document.getElementById('coat-data').textContent);
const cv = document.getElementById('view'), ctx = cv.getContext('2d');
const V = D.vertices, F = D.faces, T = D.thickness_um, P = D.path_mm;
let yaw = D.yaw, pitch = D.pitch, zoom = 1.0;
const c = [0, 0, 0];
for (let i = 0; i < V.length; i += 3) { c[0] += V[i]; c[1] += V[i + 1]; c[2] += V[i + 2]; }
const nv = V.length / 3; c[0] /= nv; c[1] /= nv; c[2] /= nv;
let ext = 1e-9;
for (let i = 0; i < V.length; i += 3) {
  ext = Math.max(ext, Math.hypot(V[i] - c[0], V[i + 1] - c[1], V[i + 2] - c[2]));
}
const stops = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
function colour(t) {
  const x = Math.min(1, Math.max(0, (t - D.lo) / (D.hi - D.lo))) * (stops.length - 1);
  const i = Math.min(stops.length - 2, Math.floor(x)), f = x - i;
  return stops[i].map((a, k) => a + f * (stops[i + 1][k] - a));
}
function basis() {
  const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
  const r = [cy, sy, 0], u = [-sy * sp, cy * sp, cp], d = [sy * cp, -cy * cp, sp];
  return [r, u, d];
}
function draw() {
  const [r, u, d] = basis(), W = cv.width, H = cv.height, s = 0.45 * Math.min(W, H) * zoom / ext;
  const px = new Float64Array(nv), py = new Float64Array(nv), pz = new Float64Array(nv);
  for (let i = 0; i < nv; i++) {
    const x = V[3 * i] - c[0], y = V[3 * i + 1] - c[1], z = V[3 * i + 2] - c[2];
    px[i] = W / 2 + s * (r[0] * x + r[1] * y + r[2] * z);
    py[i] = H / 2 - s * (u[0] * x + u[1] * y + u[2] * z);
    pz[i] = d[0] * x + d[1] * y + d[2] * z;
  }
  const nf = F.length / 3, order = [], shade = new Float64Array(nf);
  for (let f = 0; f < nf; f++) {
    const a = F[3 * f], b = F[3 * f + 1], e = F[3 * f + 2];
    const ux = V[3 * b] - V[3 * a], uy = V[3 * b + 1] - V[3 * a + 1], uz = V[3 * b + 2] - V[3 * a + 2];
    const wx = V[3 * e] - V[3 * a], wy = V[3 * e + 1] - V[3 * a + 1], wz = V[3 * e + 2] - V[3 * a + 2];
    const nx = uy * wz - uz * wy, ny = uz * wx - ux * wz, nz = ux * wy - uy * wx;
    const dn = (nx * d[0] + ny * d[1] + nz * d[2]) / (Math.hypot(nx, ny, nz) || 1);
    if (dn >= 0) continue;  // facing away from the viewer
    shade[f] = 0.35 + 0.65 * (-dn);
    order.push(f);
  }
  order.sort((f, g) => (pz[F[3 * g]] + pz[F[3 * g + 1]] + pz[F[3 * g + 2]]) -
                       (pz[F[3 * f]] + pz[F[3 * f + 1]] + pz[F[3 * f + 2]]));
  ctx.fillStyle = '#ffffff'; ctx.fillRect(0, 0, W, H);
  for (const f of order) {
    const a = F[3 * f], b = F[3 * f + 1], e = F[3 * f + 2];
    const col = colour((T[a] + T[b] + T[e]) / 3).map(k => Math.round(k * shade[f]));
    ctx.fillStyle = ctx.strokeStyle = `rgb(${col[0]},${col[1]},${col[2]})`;
    ctx.beginPath(); ctx.moveTo(px[a], py[a]); ctx.lineTo(px[b], py[b]); ctx.lineTo(px[e], py[e]);
    ctx.closePath(); ctx.fill(); ctx.stroke();
  }
  ctx.strokeStyle = 'rgba(220,30,30,0.8)'; ctx.lineWidth = 1;
  for (const line of P) {
    ctx.beginPath();
    for (let i = 0; i < line.length; i += 3) {
      const x = line[i] - c[0], y = line[i + 1] - c[1], z = line[i + 2] - c[2];
      const X = W / 2 + s * (r[0] * x + r[1] * y + r[2] * z), Y = H / 2 - s * (u[0] * x + u[1] * y + u[2] * z);
      if (i === 0) ctx.moveTo(X, Y); else ctx.lineTo(X, Y);
    }
    ctx.stroke();
  }
  return order.length;
}
function legend() {
  const g = document.getElementById('legend').getContext('2d');
  for (let x = 0; x < 256; x++) {
    const col = colour(D.lo + (D.hi - D.lo) * x / 255).map(Math.round);
    g.fillStyle = `rgb(${col[0]},${col[1]},${col[2]})`; g.fillRect(x, 0, 1, 16);
  }
}
let dragging = null;
cv.addEventListener('mousedown', e => { dragging = [e.clientX, e.clientY]; });
window.addEventListener('mouseup', () => { dragging = null; });
window.addEventListener('mousemove', e => {
  if (!dragging) return;
  yaw -= 0.01 * (e.clientX - dragging[0]); pitch += 0.01 * (e.clientY - dragging[1]);
  pitch = Math.max(-1.5, Math.min(1.5, pitch)); dragging = [e.clientX, e.clientY]; draw();
});
cv.addEventListener('wheel', e => { e.preventDefault(); zoom *= e.deltaY < 0 ? 1.1 : 1 / 1.1; draw(); });
legend();
const n = draw();
document.getElementById('status').textContent = `drawn ${n} triangles`;
document.title = `coat drawn: ${n} triangles`;
"""


def _path_points(tcp: Sequence[np.ndarray]) -> list[list[float]]:
    """TCP polylines (m) as flat mm lists, thinned to at most ``_PATH_POINTS`` points."""
    total = sum(len(p) for p in tcp) or 1
    step = max(1, int(np.ceil(total / _PATH_POINTS)))
    return [np.round(np.asarray(p)[::step] * 1e3, 1).reshape(-1).tolist() for p in tcp if len(p)]


def coat_html(
    surface: Surface,
    thickness: np.ndarray,
    tcp: Sequence[np.ndarray],
    stats: dict,
    view: np.ndarray,
    title: str = "sprayplan coat",
) -> str:
    """The page's text: ``thickness`` (m) on ``surface``, the ``tcp`` polylines (m), the
    statistics table ``stats`` (coat.json's), first seen along ``view``."""
    film = thickness * 1e6
    band = stats.get("target_um")
    hi = float(max(np.percentile(film, 99.5), 1e-9))
    hi = max(hi, 1.25 * band[1]) if band else hi
    v = np.asarray(view, float) / np.linalg.norm(view)
    data = {
        "vertices": np.round(surface.vertices * 1e3, 2).reshape(-1).tolist(),
        "faces": surface.faces.reshape(-1).astype(int).tolist(),
        "thickness_um": np.round(film, 3).tolist(),
        "path_mm": _path_points(tcp),
        "lo": 0.0,
        "hi": hi,
        "yaw": float(np.arctan2(v[0], -v[1])),
        "pitch": float(np.arcsin(np.clip(v[2], -1.0, 1.0))),
    }
    keys = ("mean_um", "min_um", "max_um", "std_um", "cv", "in_band_share")
    rows = "".join(f"<tr><td>{k}</td><td>{stats[k]:.4g}</td></tr>" for k in keys if k in stats)
    blob = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>body{{font-family:sans-serif;margin:8px}} canvas{{border:1px solid #ccc}}
table{{border-collapse:collapse}} td{{padding:2px 8px;border-bottom:1px solid #eee}}</style>
</head><body>
<h3>{title}</h3>
<div style="display:flex;gap:16px;align-items:flex-start">
<canvas id="view" width="640" height="480"></canvas>
<div><p>dry film thickness, µm (drag to rotate, wheel to zoom; red: TCP path)</p>
<canvas id="legend" width="256" height="16"></canvas>
<div style="display:flex;justify-content:space-between;width:256px">
<span>{data["lo"]:.0f}</span><span>{hi:.0f} µm</span></div>
<table>{rows}</table><div id="status">drawing...</div></div></div>
<script type="application/json" id="coat-data">{blob}</script>
<script>{_JS}</script>
</body></html>
"""


def write_coat_html(path: Path, *args: object, **kwargs: object) -> Path:
    """Write :func:`coat_html` to ``path`` atomically."""
    return atomic_write_text(Path(path), coat_html(*args, **kwargs))
