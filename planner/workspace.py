"""Where a robot can place its TCP with a given spray axis (``cli.py workspace``).

In: a closed-form robot (SRS, PUMA or UR-type family, with or without a rail) and a spray axis
(world frame, gun -> part).  Out: a :class:`Workspace` - the bounding box of the reachable TCP
positions on a 3-D grid and two slices through it (a vertical x-z plane and a horizontal x-y
plane through the box centre) - and, on request, a PNG of the slices.

A TCP position is reachable when, for at least one redundancy value (arm angle psi over
[-pi, pi], or rail position over the rail's range; a few values each) and one spin of the gun
about its spray axis (a few values: the gun is axially symmetric, so the spin is free), some IK
branch exists within the joint limits.  The IK is the robot's batched closed form
(:meth:`robots.model.Robot.ik_all`), solved only for the positions not yet found reachable.

The candidate region is the box of the TCP positions of random configurations within the joint
limits (forward kinematics), widened by 5 %; the grid covers it.  The box is that of the reachable
points of the grid and of the (finer) slices: the true boundary lies within one grid step outside
it.  SI units inside (m, rad);
:meth:`Workspace.box_mm` and the picture use mm.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from planner.path.poses import tcp_poses
from robots.errors import InputError
from robots.model import Robot

__all__ = ["Workspace", "reachable", "workspace", "candidate_box", "plot_workspace"]

#: Redundancy values tried per position. assumption: 8 arm angles (45 deg apart) or rail
#: positions find nearly every reachable pose; a pose reachable only in a narrower psi window
#: may be missed (it is then also hard to plan).
N_REDUNDANCY = 8
#: Gun spins about the spray axis tried per position (180 deg apart). assumption: the wrist's
#: last joint absorbs the spin (on an SRS arm it changes only theta7); two values cover its limits.
N_SPIN = 2
#: Random configurations for the candidate region.
N_CLOUD = 20_000
#: Poses solved per batch (memory: a few hundred MB at most for 8 branches x 7 joints).
BATCH = 50_000


@dataclass(frozen=True)
class Workspace:
    """Reachable TCP positions of one robot with one spray axis (SI units).

    ``box`` is (3, 2) [[xmin, xmax], [ymin, ymax], [zmin, zmax]] m (NaN when nothing is
    reachable); ``step`` the grid step of the 3-D grid, m; ``slices`` maps ``"xz"`` and ``"xy"``
    to (u values, v values, reachable mask (len v, len u), fixed coordinate) of each slice.
    """

    robot: str
    axis: np.ndarray
    box: np.ndarray
    step: float
    n_points: int
    n_reachable: int
    slices: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, float]]

    def box_mm(self) -> np.ndarray:
        """The bounding box, mm (3, 2)."""
        return self.box * 1000.0

    def contains(self, points: np.ndarray, tol: float = 0.0) -> np.ndarray:
        """Whether points (N, 3) m lie within the box (widened by ``tol`` m)."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        return np.all((p >= self.box[:, 0] - tol) & (p <= self.box[:, 1] + tol), axis=1)

    def summary(self) -> str:
        """The lines ``cli.py workspace`` prints."""
        ax = ", ".join(f"{v:+.3f}" for v in self.axis)
        lines = [f"robot {self.robot}, spray axis ({ax}) (world frame, gun -> part)"]
        if self.n_reachable == 0:
            lines.append("no reachable TCP position with this spray axis")
            return "\n".join(lines)
        lines.append(
            f"reachable: {self.n_reachable} of {self.n_points} grid points "
            f"(grid step {self.step * 1000:.0f} mm)"
        )
        for name, (lo, hi) in zip("xyz", self.box_mm()):
            lines.append(f"{name} [{lo:.0f}, {hi:.0f}] mm")
        return "\n".join(lines)


def _unit(axis) -> np.ndarray:
    a = np.asarray(axis, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) < 1e-9:
        raise InputError(
            f"expected 3 finite numbers, not all zero, found {a.tolist()}", where="--axis"
        )
    return a / np.linalg.norm(a)


def _check_robot(robot: Robot) -> None:
    if hasattr(robot.arm, "pinocchio_model"):  # a URDF arm without a closed form
        raise InputError(
            "the workspace needs a closed-form robot (srs, puma, ur or opw family, or a URDF "
            "found to be one); this URDF arm is solved numerically, too slowly for a grid",
            source=robot.source,
        )


def _redundancy_values(robot: Robot, n: int) -> list[float | None]:
    rng = robot.redundancy_range
    if rng is None:
        return [None]
    lo, hi = rng
    if robot.redundancy == "arm_angle":  # a circle: n values without repeating -pi = pi
        return list(np.linspace(lo, hi, n, endpoint=False))
    return list(np.linspace(lo, hi, n))


def _within_limits(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Whether configurations (..., dof) lie within the joint limits, revolute joints modulo
    2 pi (what :meth:`Robot.apply_limits` accepts), NaN rows False; vectorised."""
    lo, hi = robot.lower, robot.upper
    with np.errstate(invalid="ignore"):
        turns = np.where(robot.revolute, np.ceil((lo - q - 1e-12) / (2.0 * np.pi)), 0.0)
        shifted = q + 2.0 * np.pi * turns
        ok = (shifted >= lo - 1e-12) & (shifted <= hi + 1e-12)
    return ok.all(axis=-1)


def reachable(
    robot: Robot,
    points: np.ndarray,
    axis,
    *,
    n_redundancy: int = N_REDUNDANCY,
    n_spin: int = N_SPIN,
) -> np.ndarray:
    """Whether the TCP can be placed at each point (N, 3) m with the spray axis ``axis``.

    Tries ``n_redundancy`` redundancy values and ``n_spin`` spins about the axis; a point counts
    as reachable when any IK branch of any of them lies within the joint limits.
    """
    _check_robot(robot)
    z = _unit(axis)
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    base = tcp_poses(pts[:1], z[None, :])[0, :3, :3]  # x, y, z = spray axis
    found = np.zeros(len(pts), dtype=bool)
    for spin in np.linspace(0.0, 2.0 * np.pi, max(1, n_spin), endpoint=False):
        c, s = np.cos(spin), np.sin(spin)
        R = base @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        for r in _redundancy_values(robot, max(1, n_redundancy)):
            todo = np.flatnonzero(~found)
            if todo.size == 0:
                return found
            for a in range(0, todo.size, BATCH):
                idx = todo[a : a + BATCH]
                T = np.broadcast_to(np.eye(4), (idx.size, 4, 4)).copy()
                T[:, :3, :3] = R
                T[:, :3, 3] = pts[idx]
                q = robot.ik_all(T, r, limits=False)  # (n, branches, dof), NaN: no branch
                found[idx] = _within_limits(robot, q).any(axis=-1)
    return found


def candidate_box(robot: Robot, n: int = N_CLOUD, seed: int = 0) -> np.ndarray:
    """(3, 2) m: the box of the TCP positions of ``n`` random configurations within the joint
    limits (a rail over its range), widened by 5 % - where reachable points can lie."""
    rng = np.random.default_rng(seed)
    q = robot.lower + (robot.upper - robot.lower) * rng.random((n, robot.dof))
    p = robot.fk(q)[:, :3, 3]
    lo, hi = p.min(axis=0), p.max(axis=0)
    pad = 0.05 * (hi - lo).max()
    return np.stack([lo - pad, hi + pad], axis=1)


def _grid(box: np.ndarray, step: float) -> list[np.ndarray]:
    return [np.arange(lo, hi + 0.5 * step, step) for lo, hi in box]


def _slice(robot, box, step, z, fixed_axis: int, fixed: float, **kw):
    """A plane slice: (u values, v values, mask (len v, len u), fixed coordinate)."""
    free = [i for i in range(3) if i != fixed_axis]
    u, v = _grid(box[free], step)
    U, V = np.meshgrid(u, v)
    pts = np.empty(U.shape + (3,))
    pts[..., free[0]], pts[..., free[1]], pts[..., fixed_axis] = U, V, fixed
    mask = reachable(robot, pts.reshape(-1, 3), z, **kw).reshape(U.shape)
    return u, v, mask, fixed


def workspace(
    robot: Robot,
    axis,
    *,
    step: float = 0.1,
    slice_step: float | None = None,
    n_redundancy: int = N_REDUNDANCY,
    n_spin: int = N_SPIN,
) -> Workspace:
    """The reachable box and two slices of ``robot`` with spray axis ``axis``.

    Parameters
    ----------
    robot
        A closed-form robot (not a URDF arm).
    axis
        Spray axis, world frame (normalised here).
    step
        3-D grid step, m (the box is exact to one step).
    slice_step
        Grid step of the two slices, m (default ``step / 2``).
    n_redundancy, n_spin
        Redundancy values and gun spins tried per position.
    """
    _check_robot(robot)
    z = _unit(axis)
    if not (np.isfinite(step) and step > 0):
        raise InputError(f"expected a grid step > 0, found {step}", where="--step")
    box0 = candidate_box(robot)
    n_max = 2_000_000
    if np.prod((box0[:, 1] - box0[:, 0]) / step + 1) > n_max:
        raise InputError(
            f"expected at most {n_max} grid points, found more; use a larger step",
            where="--step",
        )
    xs, ys, zs = _grid(box0, step)
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    kw = {"n_redundancy": n_redundancy, "n_spin": n_spin}
    ok = reachable(robot, pts, z, **kw)
    box = np.full((3, 2), np.nan)
    if ok.any():
        box = np.stack([pts[ok].min(axis=0), pts[ok].max(axis=0)], axis=1)
    centre = np.where(np.isnan(box[:, 0]), box0.mean(axis=1), box.mean(axis=1))
    ss = step / 2 if slice_step is None else slice_step
    slices = {
        "xz": _slice(robot, box0, ss, z, 1, float(centre[1]), **kw),
        "xy": _slice(robot, box0, ss, z, 2, float(centre[2]), **kw),
    }
    for key, fixed_axis in (("xz", 1), ("xy", 2)):  # the slices' finer points widen the box
        u, v, mask, fixed = slices[key]
        if mask.any():
            free = [i for i in range(3) if i != fixed_axis]
            U, V = np.meshgrid(u, v)
            for i, vals in zip(free, (U[mask], V[mask])):
                box[i, 0] = np.fmin(box[i, 0], vals.min())
                box[i, 1] = np.fmax(box[i, 1], vals.max())
            box[fixed_axis] = [
                np.fmin(box[fixed_axis, 0], fixed),
                np.fmax(box[fixed_axis, 1], fixed),
            ]
    return Workspace(robot.name, z, box, step, len(pts), int(ok.sum()), slices)


def plot_workspace(ws: Workspace, path: str | Path) -> None:
    """Write the two slices (x-z vertical, x-y horizontal, mm) with the box as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    fig, axes = plt.subplots(1, 2, figsize=(11, 5), constrained_layout=True)
    labels = {"xz": ("x", "z", "y"), "xy": ("x", "y", "z")}
    idx = {"x": 0, "y": 1, "z": 2}
    for ax, key in zip(axes, ("xz", "xy")):
        u, v, mask, fixed = ws.slices[key]
        lu, lv, lf = labels[key]
        du = (u[1] - u[0]) * 500.0 if u.size > 1 else 1.0
        dv = (v[1] - v[0]) * 500.0 if v.size > 1 else 1.0
        extent = (u[0] * 1e3 - du, u[-1] * 1e3 + du, v[0] * 1e3 - dv, v[-1] * 1e3 + dv)
        ax.imshow(mask, origin="lower", extent=extent, cmap="Greens", vmin=0, vmax=1.4)
        if ws.n_reachable:
            bu, bv = ws.box_mm()[idx[lu]], ws.box_mm()[idx[lv]]
            ax.add_patch(
                plt.Rectangle(
                    (bu[0], bv[0]),
                    bu[1] - bu[0],
                    bv[1] - bv[0],
                    fill=False,
                    ls="--",
                    color="k",
                    label="reachable box",
                )
            )
        # the world origin (suspended7: the ceiling mount)
        ax.plot([0.0], [0.0], "r+", ms=12, label="world origin")
        green = Patch(facecolor=plt.get_cmap("Greens")(1 / 1.4), label="TCP reachable")
        handles, _ = ax.get_legend_handles_labels()
        ax.legend(handles=[green, *handles], loc="upper right", fontsize=8)
        ax.set_xlabel(f"{lu} [mm]")
        ax.set_ylabel(f"{lv} [mm]")
        ax.set_title(f"{lu}-{lv} slice at {lf} = {fixed * 1e3:.0f} mm (green: reachable)")
        ax.set_aspect("equal")
    a = ", ".join(f"{c:+.2f}" for c in ws.axis)
    fig.suptitle(
        f"{ws.robot}: where the TCP can be with the spray axis ({a}) (gun -> part), "
        "within the joint limits"
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main_workspace(args: Any) -> int:
    """``cli.py workspace``: the box (printed), workspace.png and workspace.json; the exit code
    (0, or 1 when nothing is reachable)."""
    import robots
    from planner.io.trajio import OutputDir

    robot = robots.load(args.robot)
    out = OutputDir(args.outdir, force=args.force)
    with out:
        ws = workspace(robot, args.axis, step=args.step / 1000.0)
        plot_workspace(ws, out.path("workspace.png"))
        out.write_json(
            "workspace.json",
            {
                "robot": ws.robot,
                "axis": ws.axis.tolist(),
                "step_mm": ws.step * 1000.0,
                "grid_points": ws.n_points,
                "reachable_points": ws.n_reachable,
                "box_mm": None if ws.n_reachable == 0 else ws.box_mm().tolist(),
            },
        )
        out.commit()
    print(ws.summary())
    print(f"wrote {args.outdir}/workspace.png, workspace.json")
    return 0 if ws.n_reachable else 1
