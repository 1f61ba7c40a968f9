import numpy as np, time, robots
for name in ("irb2400", "kr6r700", "suspended7"):
    r = robots.load(name)
    print(r, r.lower, r.upper, r.joint_names)
    rng = np.random.default_rng(0)
    q = rng.uniform(r.lower, r.upper, (10000, r.dof))
    T = r.fk(q); red = r.redundancy_of(q)
    t = time.perf_counter(); s = r.ik_all(T, red); dt = time.perf_counter() - t
    print("rate", len(q)/dt)
    br = r.branch_of(q)
    row = s[np.arange(len(q)), br]
    d = np.abs(np.mod(row - q + np.pi, 2*np.pi) - np.pi)
    print("missing", np.isnan(row).any(-1).sum(), np.nanmax(d))
    print(r.model.nq)
    Tc = r.chain.joint_frames(q[:100])[:, -1]
    print("chain", np.abs(Tc - T[:100]).max())
