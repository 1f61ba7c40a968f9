"""Exact geometry kernels: segment-segment, segment-box and segment-triangle signed distances.

All kernels are vectorised over leading axes, in SI units (m).

Signed distance
---------------
``d > 0`` is the clearance, ``d < 0`` a penetration, d in metres.  A capsule is a segment (its core)
swept by a ball, so ``d = sd(core, obstacle) - radius`` exactly.  The core's signed distance is
computed in closed form, vectorised with numpy:

* separated: the exact segment-box / segment-triangle / segment-segment distance (the minimum over
  end-point-to-face and segment-to-edge candidates; closest points are the witness points);
* intersecting a convex piece P (the box, or one triangle): the penetration depth, i.e. the
  shortest translation that separates them, from support functions: with
  ``M = P (+) (-core)``, ``sd = max_n -(h_P(n) + h_-core(n))`` over the facet normals of M (for a
  box +-e_k and +-(e_k x u); for a triangle +-n, +-(e_k x u), +-(n x e_k), +-(n x u)).  This is
  the EPA answer without iteration.
* A mesh's signed distance is the minimum over its triangles (a triangle soup has no inside); for
  a crossing capsule the depth is therefore that of the deepest single triangle, a lower bound of
  the translation that clears the whole surface.  For a watertight mesh a capsule lying entirely
  inside (touching no triangle) is detected with the angle-weighted pseudo-normal at the closest
  point (Baerentzen and Aanaes 2005), confirmed by the generalised winding number, and gets
  ``d = -(distance of the core to the surface + radius)``.

Why not fcl's own distance: python-fcl 0.7 (libccd and the independent GJK alike) stops GJK at a
tolerance that left errors up to 1.2e-4 m (capsule-box) and 2.9e-4 m (capsule-mesh) against exact
values in our measurements, returns -1 instead of a signed distance for meshes, and took 0.8 ms
per capsule-shell query (15 360 triangles).  fcl still holds the scene (``fcl.Capsule``,
``fcl.Box``, ``fcl.BVHModel``) and answers the boolean collision test
(:meth:`planner.collision.scene.Scene.collides_fcl`, about 1 us per pair), which
:func:`planner.collision.certify.validate` uses as an independent second opinion near contact.
"""

from __future__ import annotations

import numpy as np
import trimesh

_TINY = 1e-300
_NEG = -1e300


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)


def _unit(v: np.ndarray, eps: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors and a validity mask (norm > eps)."""
    n = np.linalg.norm(v, axis=-1)
    ok = n > eps
    return v / np.where(ok, n, 1.0)[..., None], ok


def _seg_seg(
    p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closest points of segments [p1, q1] and [p2, q2] (Ericson, Real-Time Collision Detection
    5.1.9), degenerate segments included.  Returns (distance, c1, c2)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = _dot(d1, d1), _dot(d2, d2), _dot(d2, r)
    c, b = _dot(d1, r), _dot(d1, d2)
    eps = 1e-24
    a_ok, e_ok = a > eps, e > eps
    sa, se = np.where(a_ok, a, 1.0), np.where(e_ok, e, 1.0)
    denom = a * e - b * b
    # why: nearly parallel segments make s ill-conditioned (error ~ eps / sin(angle)), while
    # s = 0 (then t and s re-clamped below) errs by at most length * sin(angle): switching at
    # sin^2 = 1e-15 keeps both below ~3e-8 m per metre of segment.
    nonpar = denom > 1e-15 * a * e
    s = np.where(nonpar, np.clip((b * f - c * e) / np.where(nonpar, denom, 1.0), 0.0, 1.0), 0.0)
    t = (b * s + f) / se
    s = np.where(
        t < 0.0, np.clip(-c / sa, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / sa, 0.0, 1.0), s)
    )
    t = np.clip(t, 0.0, 1.0)
    # degenerate cases
    s = np.where(~a_ok, 0.0, np.where(~e_ok, np.clip(-c / sa, 0.0, 1.0), s))
    t = np.where(~e_ok, 0.0, np.where(~a_ok, np.clip(f / se, 0.0, 1.0), t))
    c1 = p1 + s[..., None] * d1
    c2 = p2 + t[..., None] * d2
    return np.linalg.norm(c1 - c2, axis=-1), c1, c2


def _seg_point(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance from points p to segments [a, b]."""
    u = b - a
    uu = _dot(u, u)
    t = np.clip(_dot(p - a, u) / np.where(uu > 1e-24, uu, 1.0), 0.0, 1.0)
    return np.linalg.norm(a + t[..., None] * u - p, axis=-1)


def _support_depth(
    a: np.ndarray, b: np.ndarray, normals: np.ndarray, valid: np.ndarray, h_piece: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Penetration of segments into convex pieces: sd = max_n -(h_P(n) + max(-n.a, -n.b)).

    ``normals`` (M, K, 3) candidate unit normals, ``valid`` (M, K), ``h_piece`` (M, K) the support
    values h_P(n).  Returns (sd (M,) <= 0 when the origin lies in P (+) (-segment), n* (M, 3),
    index of n* (M,))."""
    hs = np.maximum(-_dot(normals, a[:, None, :]), -_dot(normals, b[:, None, :]))
    val = np.where(valid, -(h_piece + hs), _NEG)
    k = np.argmax(val, axis=1)
    idx = np.arange(a.shape[0])
    sd, n = val[idx, k], normals[idx, k]
    none = sd <= 0.5 * _NEG  # no valid normal (a point against a degenerate sliver): touching
    if none.any():
        sd = np.where(none, 0.0, sd)
        n = np.where(none[:, None], np.array([0.0, 0.0, 1.0]), n)
    return sd, n, k


def _deepest_core_point(a: np.ndarray, b: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Core point furthest along -n (the segment's support point), midpoint on a tie."""
    da, db = _dot(n, a), _dot(n, b)
    tie = np.abs(da - db) <= 1e-12 * (1.0 + np.abs(da) + np.abs(db))
    return np.where(tie[:, None], 0.5 * (a + b), np.where((da < db)[:, None], a, b))


_BOX_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
# the 12 box edges as pairs of corner indices (corners differing in one sign)
_BOX_EDGES = np.array(
    [
        (i, j)
        for i in range(8)
        for j in range(i + 1, 8)
        if np.sum(_BOX_SIGNS[i] != _BOX_SIGNS[j]) == 1
    ]
)


def _point_box_sd(p: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Signed distance of points p (box frame) to the box of half sizes h."""
    q = np.abs(p) - h
    return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)


def _segment_meets_box(a: np.ndarray, b: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Slab test: does the segment [a, b] meet the solid box of half sizes h (box frame)? (M,)."""
    m = a.shape[0]
    u = b - a
    t0, t1 = np.zeros(m), np.ones(m)
    hit = np.ones(m, dtype=bool)
    for k in range(3):
        dk, ak, hk = u[:, k], a[:, k], h[:, k]
        par = np.abs(dk) < 1e-15
        hit &= ~par | (np.abs(ak) <= hk)
        sd_ = np.where(par, 1.0, dk)
        ta, tb = (-hk - ak) / sd_, (hk - ak) / sd_
        t0 = np.where(par, t0, np.maximum(t0, np.minimum(ta, tb)))
        t1 = np.where(par, t1, np.minimum(t1, np.maximum(ta, tb)))
    hit &= t0 <= t1
    return hit


def _seg_box_apart(
    ao: np.ndarray, bo: np.ndarray, ho: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Segments clear of the box: the minimum over the end points clamped to the box and the
    distances to the 12 box edges.  Returns (distance m, unit normal, segment point, box point)."""
    cand_d, cand_c, cand_y = [], [], []
    for p in (ao, bo):
        yp = np.clip(p, -ho, ho)
        cand_d.append(np.linalg.norm(p - yp, axis=-1))
        cand_c.append(p)
        cand_y.append(yp)
    corners = _BOX_SIGNS[None, :, :] * ho[:, None, :]  # (M, 8, 3)
    for i, j in _BOX_EDGES:
        d_, c_, y_ = _seg_seg(ao, bo, corners[:, i], corners[:, j])
        cand_d.append(d_)
        cand_c.append(c_)
        cand_y.append(y_)
    dmin, cc, yy = _nearest(cand_d, cand_c, cand_y)
    nn, ok = _unit(cc - yy, 1e-300)
    return dmin, np.where(ok[:, None], nn, 0.0), cc, yy


def _seg_box_depth(
    ai: np.ndarray, bi: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segments meeting the box: the support-function penetration depth over the normals +-e_k
    and +-(e_k x u).  Returns (sd <= 0 m, unit normal, segment witness point)."""
    ui, uok = _unit(bi - ai)
    E = np.eye(3)
    cand = [E[k] * s for k in range(3) for s in (1.0, -1.0)]
    normals = np.broadcast_to(np.array(cand), (ai.shape[0], 6, 3))
    cr = np.stack([np.cross(E[k], ui) for k in range(3)], axis=1)  # (M, 3, 3)
    crn, crok = _unit(cr)
    crok &= uok[:, None]
    normals = np.concatenate([normals, crn, -crn], axis=1)
    valid = np.concatenate([np.ones((ai.shape[0], 6), bool), crok, crok], axis=1)
    hP = np.einsum("mkj,mj->mk", np.abs(normals), hi)
    s_, ns, kk = _support_depth(ai, bi, normals, valid, hP)
    s_ = np.minimum(s_, 0.0)
    ci = _deepest_core_point(ai, bi, ns)
    # an edge-segment normal (e_k x u): the depth is the signed distance of the two lines,
    # so the witness is the segment point closest to the supporting box edge (a midpoint
    # would give a wrong rotation gradient)
    ee = kk >= 6
    if ee.any():
        axis = (kk[ee] - 6) % 3
        m = ns[ee]
        corner = np.sign(m) * hi[ee]
        e0, e1 = corner.copy(), corner.copy()
        rows_ = np.arange(axis.size)
        e0[rows_, axis] = -hi[ee][rows_, axis]
        e1[rows_, axis] = hi[ee][rows_, axis]
        _, cl, _ = _seg_seg(ai[ee], bi[ee], e0, e1)
        ci[ee] = cl
    return s_, ns, ci


def _seg_box(
    a: np.ndarray, b: np.ndarray, h: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact signed distance of segments [a, b] to boxes of half sizes h, all in the box frame.

    Returns (sd, n, c, y): signed distance of the segment (m), unit normal (the direction in which
    moving the segment increases sd), the segment point c and the box point y with c - y = sd n.
    """
    m = a.shape[0]
    # slab test: does the segment meet the solid box?
    hit = _segment_meets_box(a, b, h)
    sd = np.empty(m)
    n = np.zeros((m, 3))
    c = np.empty((m, 3))
    y = np.empty((m, 3))
    out = ~hit
    if out.any():
        sd[out], n[out], c[out], y[out] = _seg_box_apart(a[out], b[out], h[out])
    if hit.any():
        s_, ns, ci = _seg_box_depth(a[hit], b[hit], h[hit])
        sd[hit], n[hit], c[hit] = s_, ns, ci
        y[hit] = ci - s_[:, None] * ns
    return sd, n, c, y


def _bary(
    p: np.ndarray, v0: np.ndarray, e1: np.ndarray, e2: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Barycentric coordinates (u, v, w) of the projection of p on triangle planes, and validity."""
    w_ = p - v0
    d00, d01, d11 = _dot(e1, e1), _dot(e1, e2), _dot(e2, e2)
    d20, d21 = _dot(w_, e1), _dot(w_, e2)
    den = d00 * d11 - d01 * d01
    ok = den > 1e-14 * d00 * d11
    sden = np.where(ok, den, 1.0)
    v = (d11 * d20 - d01 * d21) / sden
    w = (d00 * d21 - d01 * d20) / sden
    return 1.0 - v - w, v, w, ok & (den > _TINY)


def _triangle_normals(e1: np.ndarray, e2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals of triangles with edges e1, e2 from one vertex, and a non-degeneracy mask."""
    nrm_raw = np.cross(e1, e2)
    nrm, nok = _unit(nrm_raw, 0.0)
    nok &= np.linalg.norm(nrm_raw, axis=-1) > 1e-14 * np.linalg.norm(e1, axis=-1) * np.linalg.norm(
        e2, axis=-1
    )
    return nrm, nok


def _seg_tri_apart(
    a: np.ndarray,
    b: np.ndarray,
    v0: np.ndarray,
    v1: np.ndarray,
    v2: np.ndarray,
    e1: np.ndarray,
    e2: np.ndarray,
    nrm: np.ndarray,
    nok: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unsigned distance: minimum over the segment-edge distances and the end points projecting
    inside the triangle (edges e1 = v1 - v0, e2 = v2 - v0, unit normals nrm valid where nok).
    Returns (distance m, segment point, triangle point)."""
    cand_d, cand_c, cand_y = [], [], []
    for p, q_ in ((v0, v1), (v1, v2), (v2, v0)):
        d_, c_, y_ = _seg_seg(a, b, p, q_)
        cand_d.append(d_)
        cand_c.append(c_)
        cand_y.append(y_)
    for p in (a, b):
        bu, bv, bw, ok = _bary(p, v0, e1, e2)
        inside = ok & nok & (bu >= 0) & (bv >= 0) & (bw >= 0)
        h_ = _dot(p - v0, nrm)
        cand_d.append(np.where(inside, np.abs(h_), np.inf))
        cand_c.append(p)
        cand_y.append(p - h_[:, None] * nrm)
    return _nearest(cand_d, cand_c, cand_y)


def _nearest(
    cand_d: list[np.ndarray], cand_c: list[np.ndarray], cand_y: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per row, the candidate of least distance: (distance m, segment point, obstacle point) from
    the candidates' distances (M,) and point pairs (M, 3)."""
    D = np.stack(cand_d, axis=1)
    k = np.argmin(D, axis=1)
    idx = np.arange(D.shape[0])
    return D[idx, k], np.stack(cand_c, axis=1)[idx, k], np.stack(cand_y, axis=1)[idx, k]


def _seg_crosses_tri(
    a: np.ndarray,
    b: np.ndarray,
    v0: np.ndarray,
    e1: np.ndarray,
    e2: np.ndarray,
    nrm: np.ndarray,
    nok: np.ndarray,
) -> np.ndarray:
    """Segments crossing the triangle's interior (end points on both sides, crossing inside)."""
    s0, s1 = _dot(a - v0, nrm), _dot(b - v0, nrm)
    crossing = nok & (s0 * s1 < 0.0)
    tc = s0 / np.where(crossing, s0 - s1, 1.0)
    x = a + tc[:, None] * (b - a)
    bu, bv, bw, ok = _bary(x, v0, e1, e2)
    crossing &= ok & (bu >= 0) & (bv >= 0) & (bw >= 0)
    return crossing


def _tri_depth_normals(
    V: np.ndarray, ni: np.ndarray, niok: np.ndarray, ui: np.ndarray, uok: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Facet normals of triangle (+) (-segment): +-n, +-(e_k x u), +-(n x e_k), +-(n x u), (M, 16,
    3), and their validity (M, 16)."""
    edges = np.stack([V[:, 1] - V[:, 0], V[:, 2] - V[:, 1], V[:, 0] - V[:, 2]], axis=1)
    c1, c1ok = _unit(np.cross(edges, ui[:, None, :]))
    c1ok &= uok[:, None]
    c2, c2ok = _unit(np.cross(ni[:, None, :], edges))
    c2ok &= niok[:, None]
    c3, c3ok = _unit(np.cross(ni, ui))
    c3ok &= niok & uok
    normals = np.concatenate(
        [ni[:, None], -ni[:, None], c1, -c1, c2, -c2, c3[:, None], -c3[:, None]], axis=1
    )
    valid = np.concatenate(
        [niok[:, None], niok[:, None], c1ok, c1ok, c2ok, c2ok, c3ok[:, None], c3ok[:, None]],
        axis=1,
    )
    return normals, valid


def _seg_tri_depth(
    ai: np.ndarray, bi: np.ndarray, V: np.ndarray, ni: np.ndarray, niok: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segments touching or crossing triangles V (M, 3, 3): the support-function penetration
    depth of the (convex) triangle.  Returns (sd <= 0 m, unit normal, segment witness point)."""
    ui, uok = _unit(bi - ai)
    normals, valid = _tri_depth_normals(V, ni, niok, ui, uok)
    proj = np.einsum("mkj,mvj->mkv", normals, V)
    hP = np.max(proj, axis=2)
    s_, ns, kk = _support_depth(ai, bi, normals, valid, hP)
    s_ = np.minimum(s_, 0.0)
    ci = _deepest_core_point(ai, bi, ns)
    rows_ = np.arange(kk.size)
    # edge x segment normals: witness = segment point closest to that triangle edge (the
    # depth is the signed distance of the two lines there)
    ee = (kk >= 2) & (kk < 8)
    if ee.any():
        e = (kk[ee] - 2) % 3
        va = V[rows_[ee], e]
        vb = V[rows_[ee], (e + 1) % 3]
        _, cl, _ = _seg_seg(ai[ee], bi[ee], va, vb)
        ci[ee] = cl
    # n x u normals: the triangle's supporting vertex against the whole segment
    vu = kk >= 14
    if vu.any():
        vtx = V[rows_[vu], np.argmax(proj[rows_[vu], kk[vu]], axis=1)]
        u_ = bi[vu] - ai[vu]
        uu = np.maximum(_dot(u_, u_), _TINY)
        tt = np.clip(_dot(vtx - ai[vu], u_) / uu, 0.0, 1.0)
        ci[vu] = ai[vu] + tt[:, None] * u_
    return s_, ns, ci


def _seg_tri(
    a: np.ndarray, b: np.ndarray, v0: np.ndarray, v1: np.ndarray, v2: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact signed distance of segments [a, b] to triangles (v0, v1, v2); see :func:`_seg_box`.

    Separated: minimum over segment-edge distances and end points projecting inside the triangle.
    Intersecting: the support-function penetration depth of the (convex) triangle.

    Computed in the frame of each segment's own end point ``a`` (the witness points are moved
    back): a triangle far from the world origin (large coordinates) then enters the dot and cross
    products only through its offsets from the segment, never as products of large coordinates.
    """
    sd, n, c, y = _seg_tri_local(a - a, b - a, v0 - a, v1 - a, v2 - a)
    return sd, n, c + a, y + a


def _seg_tri_local(
    a: np.ndarray, b: np.ndarray, v0: np.ndarray, v1: np.ndarray, v2: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_seg_tri` in the frame it is given."""
    e1, e2 = v1 - v0, v2 - v0
    nrm, nok = _triangle_normals(e1, e2)
    dist, c, y = _seg_tri_apart(a, b, v0, v1, v2, e1, e2, nrm, nok)
    # crossing of the triangle's interior
    crossing = _seg_crosses_tri(a, b, v0, e1, e2, nrm, nok)
    hit = crossing | (dist <= 1e-12)  # why: below this c - y is rounding noise, not a normal
    sd = dist.copy()
    n, ok_n = _unit(c - y, 1e-300)
    n = np.where(ok_n[:, None], n, 0.0)
    if hit.any():
        V = np.stack([v0[hit], v1[hit], v2[hit]], axis=1)  # (M, 3, 3)
        s_, ns, ci = _seg_tri_depth(a[hit], b[hit], V, nrm[hit], nok[hit])
        sd[hit], n[hit], c[hit] = s_, ns, ci
        y[hit] = ci - s_[:, None] * ns
    return sd, n, c, y


def _triangles(mesh: trimesh.Trimesh) -> np.ndarray:
    return np.asarray(mesh.vertices, dtype=float)[np.asarray(mesh.faces)]


def _winding_number(tri: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Generalised winding number (Jacobson et al. 2013) of points (k, 3) w.r.t. triangles (F, 3, 3)."""
    out = np.empty(pts.shape[0])
    for i, p in enumerate(pts):  # why: O(F) per point; used only for a few confirmation points
        A, B, C = tri[:, 0] - p, tri[:, 1] - p, tri[:, 2] - p
        la, lb, lc = (np.linalg.norm(X, axis=1) for X in (A, B, C))
        det = _dot(A, np.cross(B, C))
        den = la * lb * lc + _dot(A, B) * lc + _dot(B, C) * la + _dot(C, A) * lb
        out[i] = np.sum(2.0 * np.arctan2(det, den)) / (4.0 * np.pi)
    return out
