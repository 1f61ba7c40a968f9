"""One step of the ``speed`` method's NLP (CasADi + IPOPT) on one window of a stroke.

The unknowns, rows and objective are those of ``planner.redundancy.speed`` (its module notes).
Of the velocity, acceleration and jerk rows (one per grid point and joint) most are far from
their limits: at the step's solution on seed 000's square only 12 of 810 were active.  IPOPT's
time grows with the rows it carries (about 4 ms per iteration for 1000 rows here, against a
fraction of that for a few hundred), so the step carries only the rows that are near their
limits and adds the others as they are needed:

1. the start: the rows at least :data:`ROW_SHARE` of their limit at full speed on the joint
   path the step starts from (dr = 0, b = v^2), or at the start point of IPOPT;
2. IPOPT on those rows; then every row is evaluated at its solution, and the rows over their
   limit, with their neighbours on the grid, join the carried ones; again, warm-started from the
   last solution and its multipliers (a new row's 0) with a small barrier parameter
   (:data:`WARM_MU`): a third of the iterations of a cold start on the shell raster;
3. after :data:`ROUNDS` such rounds, the full problem.

The result meets every row, and it is a local optimum of the full problem: a point that is
optimal where fewer rows are imposed and meets the others is optimal with them too (their
multipliers are zero).  The joint position rows are linear; a row is left out only when the
trust region cannot move the joint to its limit (|q0 - limit| beyond sum |dq/du| * trust), which
leaves the problem's feasible set as it was.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from robots.model import Robot

#: Lowest path speed the NLP may choose, as a fraction of the commanded one (keeps sqrt(b)
#: differentiable). assumption: 1 %.
MIN_RATIO = 0.01
#: Weights of the proximal and smoothness terms per metre of path (the shortfall term has weight
#: 1 per grid point). assumption: small, so that speed comes first.
W_PROXIMAL = 1e-3
W_SMOOTH = 1e-6
#: Share of the joint velocity, acceleration and jerk limits the NLP and the speed cap use: the
#: time law and the sampled output meet the limits, the linearised NLP only near them.
#: assumption: 90 %.
LIMIT_SHARE = 0.9
#: A row is carried from the start when it is at least this share of its limit (module notes).
#: assumption: 30 %; the rows added later make the result independent of it.
ROW_SHARE = 0.3
#: Rounds of IPOPT on the carried rows before the full problem. assumption: 3.
ROUNDS = 3
#: A row over its limit by more than this share joins the carried ones. assumption: 1e-6, below
#: IPOPT's own constraint tolerance relative to the limits here.
OVER_SHARE = 1e-6
#: Grid points either side of an added row that join it (a row over its limit at one grid point
#: is near it at the next). assumption: 2.
NEIGHBOURS = 2
#: Samples at each end of a stroke whose third difference is not central (the one-sided first
#: difference at the end reaches one sample further with each difference): 3.
END_SAMPLES = 3
#: Start of the squared path speed, as a share of the commanded speed squared. assumption: 0.25
#: (a start well inside the bounds; IPOPT found the same solutions from it on the bench cases).
START_SHARE = 0.25
#: Barrier parameter IPOPT restarts from in a round after the first, warm-started from the last
#: round's solution and multipliers (a new row's multiplier 0). assumption: 1e-6, the fewest
#: iterations on the shell raster's steps (1e-8 and 1e-4 took more, IPOPT's default 0.1 the
#: most: 13 and 21 iterations against 34 and 78).
WARM_MU = 1e-6
#: How close to their bounds IPOPT may take the warm start's unknowns and multipliers.
#: assumption: 1e-6, with :data:`WARM_MU`.
WARM_PUSH = 1e-6


def path_speed_derivatives(b, h: np.ndarray, cat: Callable):
    """b' and b'' (G,) of the squared path speed b on the (non-uniform) grid with steps h (G-1,):
    central differences, one-sided at the ends; ``cat`` concatenates (numpy or CasADi), so that
    the NLP's expressions and the numpy evaluation of its rows are one formula."""
    db = cat(
        [
            (b[1:2] - b[0:1]) / h[0],
            (b[2:] - b[:-2]) / (h[1:] + h[:-1]),
            (b[-1:] - b[-2:-1]) / h[-1],
        ]
    )
    ddb_in = 2 * ((b[2:] - b[1:-1]) / h[1:] - (b[1:-1] - b[:-2]) / h[:-1]) / (h[1:] + h[:-1])
    ddb = cat([ddb_in[0:1], ddb_in, ddb_in[-1:]])
    return db, ddb


def _thresholded(A: np.ndarray) -> np.ndarray:
    """A with entries below 1e-14 of its largest (or of 1) set to zero: round-off of a local
    basis, not structure."""
    return np.where(np.abs(A) > 1e-14 * max(1.0, float(np.abs(A).max(initial=0.0))), A, 0.0)


def _sparse(A: np.ndarray):
    """A CasADi matrix with A's zeros structural (the B-spline basis is local: a sparse
    Jacobian, which is what keeps IPOPT's factorisations small)."""
    import casadi as ca
    from scipy.sparse import csc_matrix

    m = csc_matrix(_thresholded(A))
    # lists, not numpy arrays: CasADi converts an int64 array element by element (10 ms for a
    # 400 x 60 matrix, measured, against 0.2 ms for lists)
    sparsity = ca.Sparsity(m.shape[0], m.shape[1], m.indptr.tolist(), m.indices.tolist())
    return ca.DM(sparsity, m.data.tolist())


def rows_with_variables(C: np.ndarray, low: np.ndarray):
    """The clearance rows (C, low) less those without a structural entry (after :func:`_sparse`'s
    threshold: a pair the unknowns do not move, e.g. a capsule on joint 1's axis turning about
    it), or None when no row is left: such a row reads 0 >= low with low <= 0, always met, and
    CasADi refuses a constraint without a decision variable."""
    size = np.abs(C)
    keep = size.max(axis=1, initial=0.0) > 1e-14 * max(1.0, float(size.max(initial=0.0)))
    return (C[keep], low[keep]) if keep.any() else None


class NLPStep:
    """One NLP step around a joint path: the linear maps of the B-spline coefficients.

    Parameters
    ----------
    robot : Robot
    s : (N,) arc length of the window and its pad, m.
    q : (N, dof) joint path there, rad (or m for a rail).
    blocks : list of (Q (N, dof), B (N, K_b)): each unknown's dq/du and its B-spline rows.
    grid : (G,) sample indices of the time-law grid.
    v : float, commanded TCP speed, m/s.
    """

    def __init__(self, robot: Robot, s, q, blocks, grid, v: float) -> None:
        self.robot, self.grid, self.v = robot, grid, v
        # dq_j(samples) = sum over the blocks (Q, basis) of Q_j * (basis @ z_block): (dof, N, K)
        # with z the blocks' coefficients one after the other, then path derivatives per column
        M = np.concatenate([Q.T[:, :, None] * B[None, :, :] for Q, B in blocks], axis=2)
        self.sizes = [B.shape[1] for _, B in blocks]
        self.q0 = q[grid]
        self.Mq = M[:, grid, :]
        d1q, d1M = np.gradient(q, s, axis=0), np.gradient(M, s, axis=1)
        d2q, d2M = np.gradient(d1q, s, axis=0), np.gradient(d1M, s, axis=1)
        d3q, d3M = np.gradient(d2q, s, axis=0), np.gradient(d2M, s, axis=1)
        # the differences are one-sided at the samples' ends and their error compounds: a grid
        # point within END_SAMPLES of an end (a stroke's end: a window's pad keeps its grid
        # away from its own ends) takes the derivatives of the first sample inside, as the
        # speed cap does (else a spurious jerk row there binds b)
        at = _inner(grid, s.size)
        self.c = [d[at] for d in (d1q, d2q, d3q)]  # (G, dof) each
        self.A = [d[:, at, :] for d in (d1M, d2M, d3M)]  # (dof, G, K) each
        self.h = np.diff(s[grid])
        self.limits = LIMIT_SHARE * np.stack(
            [robot.velocity_limit, robot.acceleration_limit, robot.jerk_limit]
        )  # (3, dof)
        inside = _inner(np.arange(grid[0], grid[-1] + 1), s.size)
        self.raisable = _raisable((d1q, d2q, d3q), (d1M, d2M, d3M), inside, self.limits, v)
        # the joints that move (the pinned wrist does not: no rows)
        self.joints = [j for j in range(robot.dof) if np.any(self.Mq[j]) or np.any(self.c[0][:, j])]
        self._still = np.ones(robot.dof, bool)
        self._still[self.joints] = False

    def ratios(self, z: np.ndarray, b: np.ndarray) -> np.ndarray:
        """|velocity|, |acceleration| and |jerk| over their limits (3, dof, G) at (z, b); 0 for
        a joint without rows."""
        db, ddb = path_speed_derivatives(b, self.h, np.concatenate)
        root = np.sqrt(b)
        d1, d2, d3 = (self.c[k].T + self.A[k] @ z for k in range(3))  # (dof, G) each
        values = np.stack(
            [
                np.abs(d1) * root,
                np.abs(d2 * b + 0.5 * d1 * db),
                np.abs((d3 * b + 1.5 * d2 * db + 0.5 * d1 * ddb) * root),
            ]
        )
        out = values / self.limits[:, :, None]
        out[:, self._still] = 0.0
        return out

    def _bounds(self, trust) -> np.ndarray:
        """|z| bound (K,), one value per block repeated over its coefficients."""
        return np.repeat(np.broadcast_to(np.asarray(trust, float), (len(self.sizes),)), self.sizes)

    def solve(self, trust, margin: float, lower: np.ndarray, upper: np.ndarray, clear=None):
        """(z, b) of the NLP, or None when IPOPT does not succeed; ``trust``: |z| bound, one per
        block (rad or m); ``clear``: the clearance rows (C, low) as C z >= low on every block, or
        None.  The rows are carried as the module notes say; the result meets all of them."""
        G, K = self.grid.size, self.A[0].shape[2]
        b_start = np.full(G, START_SHARE * self.v**2)
        near = np.maximum(
            self.ratios(np.zeros(K), np.full(G, self.v**2)),
            self.ratios(np.zeros(K), b_start),
        )
        carried = near >= ROW_SHARE
        start = (np.zeros(K), b_start)
        duals = None
        for _ in range(ROUNDS):
            found = self._solve_rows(carried, trust, margin, lower, upper, clear, start, duals)
            if found is None:
                break  # the full problem decides
            found, duals = found[:2], found[2]
            over = (self.ratios(*found) > 1.0 + OVER_SHARE) & ~carried
            if not over.any():
                return found
            carried |= _widened(over, NEIGHBOURS)
            start = found
        found = self._solve_rows(None, trust, margin, lower, upper, clear, (np.zeros(K), b_start))
        return None if found is None else found[:2]

    def _solve_rows(self, carried, trust, margin, lower, upper, clear, start, duals=None):
        """IPOPT on the rows ``carried`` (3, dof, G) bool (None: all), from ``start`` (z, b) and,
        warm, from the multipliers ``duals`` of an earlier round: (z, b, multipliers), the
        multipliers by row block over its full index space (0 where a row is not carried), or
        None when IPOPT does not succeed."""
        import casadi as ca

        G, K = self.grid.size, self.A[0].shape[2]
        opti = ca.Opti()
        z = opti.variable(K)
        b = opti.variable(G)
        vmax2 = self.v**2
        db, ddb = path_speed_derivatives(b, self.h, lambda parts: ca.vertcat(*parts))
        root = ca.sqrt(b)
        cost = ca.sumsqr(1 - root / self.v)
        cost += W_PROXIMAL * ca.sumsqr(z)
        edges = np.cumsum([0, *self.sizes])
        for a, e in zip(edges[:-1], edges[1:]):  # smoothness within each block
            if e - a > 2:
                cost += W_SMOOTH * ca.sumsqr(ca.diff(z[int(a) : int(e)], 2))
        js = self.joints
        n = len(js)
        # every moving joint's rows at once: (joint, grid point) flattened, joint-major
        d1, d2, d3 = (
            self.c[k][:, js].T.ravel() + ca.mtimes(_sparse(self.A[k][js].reshape(n * G, K)), z)
            for k in range(3)
        )
        bb, dbb, ddbb, rootb = (ca.repmat(x, n, 1) for x in (b, db, ddb, root))
        lim = np.repeat(self.limits[:, js], G, axis=1)  # (3, n G)
        rows = [
            (d1**2 * bb, np.full(n * G, -np.inf), lim[0] ** 2),
            (d2 * bb + 0.5 * d1 * dbb, -lim[1], lim[1]),
            ((d3 * bb + 1.5 * d2 * dbb + 0.5 * d1 * ddbb) * rootb, -lim[2], lim[2]),
        ]
        parts = []  # (name, size of the full index space, rows carried), in the order of g
        for kind, (expr, lo, hi) in enumerate(rows):
            idx = np.arange(n * G) if carried is None else np.nonzero(carried[kind, js].ravel())[0]
            if idx.size:
                opti.subject_to(opti.bounded(lo[idx], expr[idx.tolist()], hi[idx]))
                parts.append((kind, n * G, idx))
        # the joint position rows, only where the trust region reaches a limit (module notes)
        bound = self._bounds(trust)
        reach = np.abs(self.Mq[js]) @ bound  # (n, G): how far the unknowns move q
        lo_q = (lower[js] + margin)[:, None]
        hi_q = (upper[js] - margin)[:, None]
        q0 = self.q0[:, js].T
        Mq = _thresholded(self.Mq[js].reshape(n * G, K))
        near = ((q0 - reach < lo_q) | (q0 + reach > hi_q)).ravel() & np.any(Mq != 0, axis=1)
        idx = np.nonzero(near)[0]
        if idx.size:
            qj = q0.ravel()[idx] + ca.mtimes(_sparse(Mq[idx]), z)
            lo_q, hi_q = np.broadcast_to(lo_q, q0.shape), np.broadcast_to(hi_q, q0.shape)
            opti.subject_to(opti.bounded(lo_q.ravel()[idx], qj, hi_q.ravel()[idx]))
            parts.append(("q", n * G, idx))
        opti.subject_to(opti.bounded((MIN_RATIO * self.v) ** 2, b, vmax2))
        parts.append(("b", G, np.arange(G)))
        opti.subject_to(opti.bounded(-bound, z, bound))
        parts.append(("z", K, np.arange(K)))
        clear = None if clear is None else rows_with_variables(*clear)
        if clear is not None:
            opti.subject_to(ca.mtimes(_sparse(clear[0]), z) >= clear[1])
            parts.append(("c", clear[1].size, np.arange(clear[1].size)))
        warm = {}
        if duals is not None:  # a later round: from the last one's solution and multipliers
            opti.set_initial(opti.lam_g, _carried_multipliers(parts, duals))
            warm = _WARM_START
        opti.minimize(cost)
        opti.set_initial(z, start[0])
        opti.set_initial(b, start[1])
        opti.solver(
            "ipopt",
            # the bounds on b and z (rows of one unknown each) passed to IPOPT as bounds of the
            # unknowns, not as rows: a smaller KKT system (same optima, 8-15 % less time on the
            # shell raster's steps, measured)
            {"print_time": False, "detect_simple_bounds": True},
            {"print_level": 0, "sb": "yes", "max_iter": 200, "tol": 1e-6, **warm},
        )
        try:
            sol = opti.solve()
        except RuntimeError:  # IPOPT did not converge: the QP's result stands
            return None
        lam = np.atleast_1d(np.asarray(sol.value(opti.lam_g)).ravel())
        z_, b_ = (np.asarray(sol.value(x)).ravel() for x in (z, b))
        return z_, b_, _multipliers_by_block(parts, lam)


#: IPOPT's options of a warm start (:data:`WARM_MU`, :data:`WARM_PUSH`).
_WARM_START = {
    "warm_start_init_point": "yes",
    "mu_init": WARM_MU,
    **{f"warm_start_{x}_push": WARM_PUSH for x in ("bound", "mult_bound", "slack_bound")},
}


def _multipliers_by_block(parts, lam: np.ndarray) -> dict:
    """IPOPT's multipliers ``lam`` of the rows ``parts`` ((name, full size, rows carried) in the
    order of g) by block, each over its block's full index space (0 where a row is not carried),
    so that a later round with more rows can start from them."""
    out, at = {}, 0
    for name, size, idx in parts:
        full = np.zeros(size)
        full[idx] = lam[at : at + idx.size]
        out[name], at = full, at + idx.size
    return out


def _carried_multipliers(parts, duals: dict) -> np.ndarray:
    """The start multipliers of the rows ``parts`` from an earlier round's ``duals``
    (:func:`_multipliers_by_block`): its values where it carried a row, 0 for a new row."""
    return np.concatenate([duals.get(name, np.zeros(size))[idx] for name, size, idx in parts])


def _inner(idx: np.ndarray, n: int) -> np.ndarray:
    """Sample indices ``idx`` of n samples with those within :data:`END_SAMPLES` of an end moved
    to the first sample inside (where np.gradient's third difference is central)."""
    return np.clip(idx, END_SAMPLES, n - 1 - END_SAMPLES) if n > 2 * END_SAMPLES else idx


def _raisable(d, dM, samples: np.ndarray, limits: np.ndarray, v: float) -> bool:
    """Whether a step can raise the speed cap anywhere: some sample of the window that is slow
    at the commanded speed v (a velocity, acceleration or jerk row over its limit at constant
    speed, |dq/ds| v, |d2q/ds2| v^2, |d3q/ds3| v^3: the rows of
    ``planner.redundancy.speed.speed_cap``) has only rows over their limit that the unknowns
    move.  A joint the unknowns do not move (its path derivative's columns zero: an SRS arm's
    elbow q4, fixed by the pose, or the pinned wrist) keeps the speed wherever it binds, whatever
    the step: a window slow only there has nothing to gain, and its NLP is not solved.

    ``d``: the joint path's derivatives (N, dof) x 3; ``dM``: their columns (dof, N, K) x 3;
    ``samples``: the window's sample indices; ``limits`` (3, dof)."""
    slow = np.zeros(samples.size, bool)
    fixed = np.zeros(samples.size, bool)
    for k in range(3):
        value = np.abs(d[k][samples])  # (n, dof)
        over = value * v ** (k + 1) > limits[k]
        # assumption: a row moved by less than 1e-9 of its value per unit of the unknowns is
        # not moved (the closed forms' round-off, against trust regions of 0.1-0.5)
        moved = np.abs(dM[k][:, samples, :]).sum(axis=2).T > 1e-9 * value
        slow |= over.any(axis=1)
        fixed |= (over & ~moved).any(axis=1)
    return bool(np.any(slow & ~fixed))


def _widened(mask: np.ndarray, width: int) -> np.ndarray:
    """``mask`` (..., G) with each True spread ``width`` grid points either side."""
    out = mask.copy()
    for k in range(1, width + 1):
        out[..., k:] |= mask[..., :-k]
        out[..., :-k] |= mask[..., k:]
    return out
