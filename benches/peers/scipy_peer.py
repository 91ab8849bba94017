"""SciPy peer: solve_ivp (RK45, rtol 1e-9, atol 1e-12) per member, one member
after another, on the first few members of the benchmark ensemble. Throughput
is counted in the member-steps fullcar's grid would take for the same span.
Usage: python scipy_peer.py MEMBERS PERIODS"""
import math
import sys
import time
import numpy as np
from scipy.integrate import solve_ivp
from model import IDX, DEFAULTS, bench_params, check, derived
from numpy_peer import columns, rhs as rhs_vec


def solve(row, periods, t_eval=None):
    p = columns(row[None, :])
    omega = row[IDX["omega"]]
    f = lambda t, y: rhs_vec(p, omega * t, y[:, None])[:, 0]
    T = 2 * math.pi / omega
    return solve_ivp(f, (0.0, periods * T), np.zeros(14), method="RK45", rtol=1e-9, atol=1e-12, t_eval=t_eval)


if __name__ == "__main__":
    members, periods = min(int(sys.argv[1]), 8), int(sys.argv[2])
    row = derived(dict(DEFAULTS, frequency=6.0))
    sol = solve(row, 30, t_eval=np.arange(31) / 6.0)
    check(sol.y.T, "scipy")
    rows = [derived(p) for p in bench_params(int(sys.argv[1]))[:members]]
    t0 = time.perf_counter()
    for r in rows:
        solve(r, periods)
    wall = time.perf_counter() - t0
    steps = int(sum(r[IDX["n"]] for r in rows)) * periods
    print(f"scipy: {members} members, {steps} member-steps (fullcar's grid) in {wall:.3f} s: "
          f"{steps / wall:.3e} member-steps/s")
