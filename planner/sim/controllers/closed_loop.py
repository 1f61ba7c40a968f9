"""The closed-loop simulation: a controller against a plant along a sampled joint reference.

In: a plant and a controller (:mod:`planner.sim.controllers.interfaces`), uniform sample times
[s] and the reference ``q, q', q''`` per sample.  Out: :class:`Tracking` (measured and exact
joints, commands, applied inputs, errors in rad, wall time in s).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Final, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.sim.controllers.interfaces import Controller, Plant, Reference
from planner.sim.plants import Disturbance, RigidBodyPlant, RobotOrderPlant
from planner.sim.plants.validation import sample_times
from robots.errors import InfeasibleError, InputError

FloatArray = NDArray[np.float64]

_CHECK_BLOCK: Final[int] = 256  # samples between finiteness checks of the commands (speed)


@dataclass(frozen=True)
class Tracking:
    """Result of :func:`simulate` (arrays of shape ``(N, n_axes)`` unless noted).

    Attributes
    ----------
    t
        Sample times, s, shape ``(N,)``.
    q, qd
        Measured joint positions [rad] and rates [rad/s] at each sample.
    q_true
        Exact plant positions [rad] (differs from ``q`` only with encoder quantisation).
    u
        Controller command held over each sample (plant units).
    u_applied
        The input that acted on the plant (after the plant's saturation).
    error
        Joint tracking error ``q_ref - q_true`` [rad].
    wall_time
        Wall-clock seconds spent in the time loop.
    cpu_time
        CPU seconds of this process spent in the time loop (``time.process_time``; a figure
        that a loaded machine inflates less than ``wall_time``).
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    q_true: FloatArray
    u: FloatArray
    u_applied: FloatArray
    error: FloatArray
    wall_time: float
    cpu_time: float = float("nan")

    @property
    def max_abs_error(self) -> FloatArray:
        """Largest ``|error|`` per axis, rad."""
        return np.max(np.abs(self.error), axis=0)

    @property
    def mean_abs_error(self) -> FloatArray:
        """Mean ``|error|`` per axis, rad."""
        return np.mean(np.abs(self.error), axis=0)

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float((self.t[-1] - self.t[0]) / max(self.wall_time, 1e-12))

    @property
    def realtime_factor_cpu(self) -> float:
        """Simulated seconds per CPU second of the time loop."""
        return float((self.t[-1] - self.t[0]) / max(self.cpu_time, 1e-12))


def _check_trajectory(
    t: ArrayLike, refs: dict[str, ArrayLike], n: int
) -> tuple[FloatArray, list[FloatArray], float]:
    tt = sample_times(
        np.asarray(t, dtype=float),
        "expected a 1-D array of at least 2 sample times, found shape {shape}",
        "expected finite sample times, found non-finite values",
    )
    dt = np.diff(tt)
    h = float(dt[0])
    if h <= 0 or np.max(np.abs(dt - h)) > 1e-9 * max(1.0, float(np.max(np.abs(tt)))):
        raise InputError(
            f"expected uniformly spaced increasing samples, found steps in "
            f"[{dt.min():.3g}, {dt.max():.3g}] s",
            where="t",
        )
    out = []
    for name, r in refs.items():
        arr = np.asarray(r, dtype=float)
        if arr.shape != (tt.size, n):
            raise InputError(f"expected shape ({tt.size}, {n}), found {arr.shape}", where=name)
        if not np.all(np.isfinite(arr)):
            raise InputError("expected finite values, found non-finite entries", where=name)
        out.append(arr)
    return tt, out, h


def simulate(
    plant: Plant,
    controller: Controller,
    t: ArrayLike,
    q_ref: ArrayLike,
    qd_ref: ArrayLike,
    qdd_ref: ArrayLike,
    *,
    disturbance: Disturbance | None = None,
    q0: ArrayLike | None = None,
    qd0: ArrayLike | None = None,
    engine: Literal["auto", "python", "compiled"] = "auto",
) -> Tracking:
    """Run ``controller`` against ``plant`` along a sampled joint reference.

    At each sample ``k`` the plant is measured, the controller computes ``u_k``, and the plant
    is stepped from ``t_k`` to ``t_{k+1}`` with ``u_k`` held (no computation delay).

    Parameters
    ----------
    plant
        An :class:`~planner.sim.plants.AxisPlant`, :class:`~planner.sim.plants.RigidBodyPlant` or alike.
    controller
        :class:`~planner.sim.controllers.MDC`, :class:`~planner.sim.controllers.PID`,
        :class:`~planner.sim.controllers.DualLoop` or alike.
    t
        Uniform sample times, s, shape ``(N,)``; the control period is ``t[1] - t[0]``.
    q_ref, qd_ref, qdd_ref
        Reference positions [rad], rates [rad/s], accelerations [rad/s^2], shape ``(N, n_axes)``.
    disturbance
        Passed to ``plant.step`` (e.g. :func:`planner.sim.plants.table7_disturbance`).
    q0, qd0
        Initial plant state; default the reference's first sample.
    engine
        ``"auto"`` (default): the compiled loop of
        :mod:`~planner.sim.controllers.closed_loop_compiled` where it covers the plant,
        controller and disturbance (the dual loop on the rigid plant), else the Python loop;
        ``"python"``: always the Python loop (the reference); ``"compiled"``: the compiled
        loop or an ``InputError`` where it does not apply.  Both give the same ``Tracking``
        to rounding (``tests/test_sim_compiled.py``).

    Returns
    -------
    Tracking

    Raises
    ------
    InputError
        Non-uniform or non-finite ``t``, reference arrays of the wrong shape or non-finite.
    InfeasibleError
        The closed loop diverged (overflow or a non-finite command), or a controller rejects
        its gains at this rate (:class:`~planner.sim.controllers.DualLoop`).
    """
    if engine not in ("auto", "python", "compiled"):
        raise InputError(
            f"expected 'auto', 'python' or 'compiled', found {engine!r}", where="engine"
        )
    n = plant.n_axes
    tt, (qr, qdr, qddr), h = _check_trajectory(
        t, {"q_ref": q_ref, "qd_ref": qd_ref, "qdd_ref": qdd_ref}, n
    )
    plant.reset(qr[0] if q0 is None else q0, qdr[0] if qd0 is None else qd0)
    controller.reset(h, n)
    nt = tt.size
    q_m, qd_m, q_t, u_c, u_a = (np.empty((nt, n)) for _ in range(5))
    runner = _compiled(plant, controller, disturbance, engine)
    start, cpu_start = time.perf_counter(), time.process_time()
    if runner is not None:
        runner(tt, qr, qdr, qddr, q_m, qd_m, u_c)
        q_t[:] = q_m  # the covered plants measure their exact state
        u_a[:] = plant.applied_input(u_c)
    else:
        with np.errstate(over="raise", invalid="raise"):
            try:
                _run(plant, controller, tt, qr, qdr, qddr, h, disturbance, q_m, qd_m, q_t, u_c, u_a)
            except FloatingPointError as exc:
                raise InfeasibleError(f"closed loop diverged: {exc}") from exc
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    return Tracking(tt, q_m, qd_m, q_t, u_c, u_a, qr - q_t, wall, cpu)


def _compiled(
    plant: Plant, controller: Controller, disturbance: Disturbance | None, engine: str
) -> Callable[..., None] | None:
    """The compiled loop (numba imported only for a rigid plant), or ``None`` for the Python one."""
    runner = None
    if engine != "python" and isinstance(plant, (RigidBodyPlant, RobotOrderPlant)):
        from planner.sim.controllers.closed_loop_compiled import compiled_run

        runner = compiled_run(plant, controller, disturbance)
    if runner is None and engine == "compiled":
        raise InputError(
            f"the compiled loop does not cover {type(plant).__name__} with "
            f"{type(controller).__name__} and this disturbance",
            where="engine",
        )
    return runner


def _check_commands(u_c: FloatArray, start: int, stop: int, tt: FloatArray) -> None:
    """Raise for the first non-finite command among samples ``start..stop-1``."""
    block = u_c[start:stop]
    if not np.all(np.isfinite(block)):
        k = start + int(np.flatnonzero(~np.all(np.isfinite(block), axis=1))[0])
        raise InfeasibleError(
            f"closed loop diverged: non-finite command at sample {k} (t={tt[k]:g} s)"
        )


def _run(
    plant: Plant,
    controller: Controller,
    tt: FloatArray,
    qr: FloatArray,
    qdr: FloatArray,
    qddr: FloatArray,
    h: float,
    disturbance: Disturbance | None,
    q_m: FloatArray,
    qd_m: FloatArray,
    q_t: FloatArray,
    u_c: FloatArray,
    u_a: FloatArray,
) -> None:
    """The time loop of :func:`simulate` (fills the output arrays in place).

    This is the hot loop (one pass per control period, 240,000 for a minute at 4 kHz), so the
    commands are checked for finiteness in blocks rather than one by one: a non-finite command
    is still reported at its own sample, with the plant stepped at most one block past it.
    """
    nt = tt.size
    measure, command = plant.measure, controller.command
    # Plant.step minus its input check (the commands are checked here in blocks); a plant with
    # its own ``step`` is stepped through it
    if getattr(type(plant), "step", None) is Plant.step:
        advance = plant._advance
    else:

        def advance(u: FloatArray, t0: float, hh: float, d: Disturbance | None) -> None:
            plant.step(u, t0, hh, d, checked=True)

    # the bundled plants measure their exact state when they have no encoder: reuse it
    exact = getattr(plant, "_resolution", 0) is None
    checked_to = 0
    for k in range(nt):
        y, yd = measure()
        u = command(k, y, yd, Reference(qr[k], qdr[k], qddr[k]))
        u_c[k] = u
        q_m[k] = y
        qd_m[k] = yd
        q_t[k] = y if exact else plant.position
        if k - checked_to >= _CHECK_BLOCK:
            _check_commands(u_c, checked_to, k + 1, tt)
            checked_to = k + 1
        if k + 1 < nt:
            advance(u_c[k], tt[k], h, disturbance)
    _check_commands(u_c, checked_to, nt, tt)
    u_a[:] = plant.applied_input(u_c)
