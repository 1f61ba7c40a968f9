"""``planner.timing.connect`` against Ruckig's own ``calculate`` for the same moves (issue 17).

100 seeded random 7-joint moves between states with non-zero velocity (positions in [-1, 1] rad,
rates in [-0.3, 0.3] rad/s, limits 1.5 rad/s, 5 rad/s^2, 40 rad/s^3: assumption, the order of
suspended7's).  Each move is timed as the best of 30 repeats (wall, per call); the table gives
the median over the moves and the worst move, and the mean CPU time per call over all moves and
30 more repeats of each (``time.process_time`` around the loop: allocation and freeing included,
which the best of 30 may skip).  Both sides get the same states and limits; Ruckig's side writes
the six state vectors as lists into one reused InputParameter and calculates into one reused
Trajectory, ``connect`` returns a Move holding a Trajectory of its own.  Target: ``connect`` <= 2x
Ruckig per move.
``connect`` reads a move's pieces (for sampling) on their first use, not inside the call: that
cost is timed separately and reported, since a plan pays it when it samples the move.

    python -m benchmarks.bench_connect
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402
import ruckig  # noqa: E402

from planner.timing import JointState, connect  # noqa: E402

DOF = 7
MOVES = 100  # assumption: enough moves for a stable median
REPEATS = 30  # assumption: best of 30 hides the scheduler's noise
TARGET = 2.0  # issue 17: connect <= 2x Ruckig's own time per move


def _moves(rng: np.random.Generator) -> list[tuple[JointState, JointState]]:
    def state() -> JointState:
        return JointState(rng.uniform(-1, 1, DOF), rng.uniform(-0.3, 0.3, DOF), np.zeros(DOF))

    return [(state(), state()) for _ in range(MOVES)]


def _wall(call, a: JointState, b: JointState) -> float:
    """Wall time (s) of one ``call(a, b)``."""
    t0 = time.perf_counter()
    call(a, b)
    return time.perf_counter() - t0


def _cpu_per_call(call, a: JointState, b: JointState) -> float:
    """Mean CPU time (s) of ``call(a, b)`` over REPEATS calls."""
    c0 = time.process_time()
    for _ in range(REPEATS):
        call(a, b)
    return (time.process_time() - c0) / REPEATS


def run() -> dict[str, float]:
    """Median and worst ratio, the medians in us (connect, Ruckig, pieces on first use), and the
    mean CPU time per call in us of each side and their ratio."""
    vmax, amax, jmax = np.full(DOF, 1.5), np.full(DOF, 5.0), np.full(DOF, 40.0)
    otg, inp, traj = ruckig.Ruckig(DOF), ruckig.InputParameter(DOF), ruckig.Trajectory(DOF)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = (
        vmax.tolist(),
        amax.tolist(),
        jmax.tolist(),
    )

    def ours_call(a: JointState, b: JointState) -> None:
        connect(a, b, vmax, amax, jmax)

    def theirs_call(a: JointState, b: JointState) -> None:
        inp.current_position, inp.current_velocity = a.q.tolist(), a.qd.tolist()
        inp.current_acceleration = a.qdd.tolist()
        inp.target_position, inp.target_velocity = b.q.tolist(), b.qd.tolist()
        inp.target_acceleration = b.qdd.tolist()
        otg.calculate(inp, traj)

    def pieces(a: JointState, b: JointState) -> float:
        move = connect(a, b, vmax, amax, jmax)
        t0 = time.perf_counter()
        move.knots  # noqa: B018  (the pieces are read here, on first use)
        return time.perf_counter() - t0

    ours_s, theirs_s, pieces_s, cpu_o, cpu_t = [], [], [], 0.0, 0.0
    for a, b in _moves(np.random.default_rng(0)):
        ours_s.append(min(_wall(ours_call, a, b) for _ in range(REPEATS)))
        theirs_s.append(min(_wall(theirs_call, a, b) for _ in range(REPEATS)))
        pieces_s.append(min(pieces(a, b) for _ in range(10)))
        cpu_o += _cpu_per_call(ours_call, a, b) / MOVES
        cpu_t += _cpu_per_call(theirs_call, a, b) / MOVES
    o, t, p = np.array(ours_s), np.array(theirs_s), np.array(pieces_s)
    return {
        "cpu_connect_us": cpu_o * 1e6,
        "cpu_ruckig_us": cpu_t * 1e6,
        "cpu_ratio": cpu_o / cpu_t,
        "connect_us": float(np.median(o) * 1e6),
        "ruckig_us": float(np.median(t) * 1e6),
        "pieces_us": float(np.median(p) * 1e6),
        "ratio_median": float(np.median(o / t)),
        "ratio_worst": float(np.max(o / t)),
    }


def main() -> None:
    r = run()
    met = "yes" if r["ratio_median"] <= TARGET else "NO"
    print("| connect [us] | Ruckig calculate [us] | ratio median / worst | target | met |")
    print("|---:|---:|---|---|---|")
    print(
        f"| {r['connect_us']:.1f} | {r['ruckig_us']:.1f} | {r['ratio_median']:.2f} / "
        f"{r['ratio_worst']:.2f} | <= {TARGET:g}x | {met} |"
    )
    print(
        f"mean CPU per call: connect {r['cpu_connect_us']:.1f} us, Ruckig {r['cpu_ruckig_us']:.1f} "
        f"us, ratio {r['cpu_ratio']:.2f}"
    )
    print(
        f"pieces read on first use (when a plan samples the move): {r['pieces_us']:.1f} us median; "
        f"load average {os.getloadavg()[0]:.2f} (1 min)"
    )


if __name__ == "__main__":
    main()
