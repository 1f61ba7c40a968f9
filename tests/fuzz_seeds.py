"""Valid seed files of every reader the fuzz target feeds (mutated by :mod:`tests.fuzz_inputs`).

In: nothing (the bundled robot TOMLs are read from ``robots/``, the job seeds from
``tests/seeds/``).  Out: per reader kind the valid seed bytes (:data:`SEEDS`), the file extension
of each kind, and the helper files the seeds refer to (:func:`write_support`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SEED_DIR = ROOT / "tests" / "seeds"

KINDS = ("waypoints", "trajectory", "job", "robot", "urdf", "mesh")
EXT = {
    "waypoints": "csv",
    "trajectory": "csv",
    "job": "toml",
    "robot": "toml",
    "urdf": "urdf",
    "mesh": "stl",
}

WAYPOINTS = b"""# sprayplan waypoints: fuzz seed (mm)
stroke,x,y,z,nx,ny,nz,speed,gx,gy,gz
0,-800,-100,-1300,-0.70710678,0,-0.70710678,200,0,1,0
0,-800,0,-1300,-0.70710678,0,-0.70710678,200,0,1,0
0,-800,100,-1300,-0.70710678,0,-0.70710678,200,0,1,0
1,-750,100,-1200,-1,0,0,,,,
1,-750,-100,-1200,-1,0,0,,,,
"""
WAYPOINTS_PLAIN = b"""x,y,z,nx,ny,nz
-750,-50,-1300,-1,0,-1
-750,0,-1300,-1,0,-1
-750,50,-1300,-1,0,-1
"""


def _trajectory_seed(dof: int = 7, n: int = 12) -> bytes:
    """A valid trajectory.csv (s, rad) of a slow sine on every joint of suspended7."""
    t = np.arange(n) * 0.004
    w = 2.0
    centre = np.array([3.14, 0.3, 0.1, 1.2, 0.1, 0.5, 0.2])[:dof]
    q = centre + 0.01 * np.sin(w * t)[:, None]
    qd = np.broadcast_to(0.01 * w * np.cos(w * t)[:, None], q.shape)
    qdd = np.broadcast_to(-0.01 * w * w * np.sin(w * t)[:, None], q.shape)
    head = (
        ["t"]
        + [f"q{i + 1}" for i in range(dof)]
        + [f"qd{i + 1}" for i in range(dof)]
        + [f"qdd{i + 1}" for i in range(dof)]
    )
    rows = [",".join(f"{v:.17g}" for v in row) for row in np.column_stack([t, q, qd, qdd])]
    return (
        "# sprayplan trajectory; robot=suspended7\n"
        + ",".join(head)
        + "\n"
        + "\n".join(rows)
        + "\n"
    ).encode()


TRAJECTORY = _trajectory_seed()
#: The job seeds, one TOML file each in ``tests/seeds`` (a path job with every options table, and
#: one job per pattern kind).
JOBS = [
    (SEED_DIR / f"job_{n}.toml").read_bytes()
    for n in ("path_options", "circle", "rectangle", "raster_plane", "raster_mesh")
]
ROBOTS = [
    (ROOT / "robots" / f"{n}.toml").read_bytes()
    for n in ("suspended7", "puma-rail", "rv2fb-rail", "spray6")
]
ROBOTS.append(b"""kind = "srs"
l_bs = 0.4
l_se = 0.7
l_ew = 0.5
l_wt = 0.3
lower = [-3, -2, -3, -2, -3, -2, -3]
upper = [3, 2, 3, 2, 3, 2, 3]
velocity = 1.5
[tool]
xyz = [0.0, 0.0, 0.1]
[[capsule]]
frame = 3
p0 = [0.0, 0.0, 0.0]
p1 = [0.0, 0.0, 0.7]
radius = 0.07
[rail]
lower = -1.0
upper = 1.0
velocity = 0.5
acceleration = 1.0
jerk = 10.0
""")
URDF = b"""<?xml version="1.0"?>
<robot name="two">
  <link name="base"/>
  <link name="l1"><inertial><mass value="2.0"/><origin xyz="0 0 0.1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="tool"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
</robot>
"""
URDF_TOML = b'kind = "urdf"\nurdf = "in.urdf"\ntcp_frame = "tool"\n'
STL_ASCII = b"""solid tet
facet normal 0 0 -1
 outer loop
  vertex 0 0 0
  vertex 100 0 0
  vertex 0 100 0
 endloop
endfacet
facet normal 0 -1 0
 outer loop
  vertex 0 0 0
  vertex 0 0 100
  vertex 100 0 0
 endloop
endfacet
facet normal -1 0 0
 outer loop
  vertex 0 0 0
  vertex 0 100 0
  vertex 0 0 100
 endloop
endfacet
facet normal 1 1 1
 outer loop
  vertex 100 0 0
  vertex 0 0 100
  vertex 0 100 0
 endloop
endfacet
endsolid tet
"""


def _binary_stl() -> bytes:
    """The tetrahedron above as a binary STL (80-byte header, count, 50 bytes per facet)."""
    import struct

    tris = [
        ((0, 0, -1), (0, 0, 0), (100, 0, 0), (0, 100, 0)),
        ((0, -1, 0), (0, 0, 0), (0, 0, 100), (100, 0, 0)),
        ((-1, 0, 0), (0, 0, 0), (0, 100, 0), (0, 0, 100)),
        ((1, 1, 1), (100, 0, 0), (0, 0, 100), (0, 100, 0)),
    ]
    out = b"binary tet".ljust(80, b" ") + struct.pack("<I", len(tris))
    for tri in tris:
        out += struct.pack("<12fH", *[c for v in tri for c in v], 0)
    return out


STL_BINARY = _binary_stl()
OBJ = b"v 0 0 0\nv 100 0 0\nv 0 100 0\nv 0 0 100\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
SEEDS: dict[str, list[bytes]] = {
    "waypoints": [WAYPOINTS, WAYPOINTS_PLAIN],
    "trajectory": [TRAJECTORY],
    "job": JOBS,
    "robot": ROBOTS,
    "urdf": [URDF],
    "mesh": [STL_ASCII, STL_BINARY, OBJ],
}
MESH_EXT = {STL_ASCII: "stl", STL_BINARY: "stl", OBJ: "obj"}


def write_support(workdir: Path) -> None:
    """Valid helper files the seeds refer to (ok.csv, ok.stl, ok_robot.toml)."""
    (workdir / "ok.csv").write_bytes(WAYPOINTS_PLAIN)
    (workdir / "ok.stl").write_bytes(STL_ASCII)
    (workdir / "ok_robot.toml").write_bytes(ROBOTS[0])
