"""numpy peer: the state of all members as a (14, N) array, the right-hand side
vectorised across members, RK4 with each member's own whole-steps-per-period
grid (members with fewer steps idle once done), phase from the step index.
Usage: python numpy_peer.py MEMBERS PERIODS"""
import sys
import time
import numpy as np
from model import IDX, DEFAULTS, bench_params, check, derived


def columns(P):
    g = lambda k: P[:, IDX[k]]
    c = lambda k: P[:, IDX[k]:IDX[k] + 4].T  # (4, N)
    return {k: g(k) for k in ["m_s", "i_phi", "i_theta", "g", "a", "b", "half_s", "amp", "omega", "dt", "n"]} | \
           {k: c(k) for k in ["lat", "lon", "ks", "ns", "delta_s", "c_ext", "c_comp", "kt", "nt", "delta_t",
                              "ct", "mu", "road_cos", "road_sin"]}


def rhs(p, phase, y):
    sp, cp, st, ct = np.sin(y[1]), np.cos(y[1]), np.sin(y[2]), np.cos(y[2])
    s0, c0 = np.sin(phase), np.cos(phase)
    d = p["lat"] * sp + p["lon"] * st + y[0] - y[3:7]
    dd = p["lat"] * cp * y[8] + p["lon"] * ct * y[9] + y[7] - y[10:14]
    x = d - p["delta_s"]
    f = p["ks"] * np.sign(x) * np.abs(x) ** p["ns"] + np.where(dd >= 0, p["c_ext"], p["c_comp"]) * dd
    r = p["amp"] * (s0 * p["road_cos"] + c0 * p["road_sin"])
    rd = p["amp"] * p["omega"] * (c0 * p["road_cos"] - s0 * p["road_sin"])
    w = y[3:7] - r - p["delta_t"]
    t = p["kt"] * np.sign(w) * np.abs(w) ** p["nt"] + p["ct"] * (y[10:14] - rd)
    dy = np.empty_like(y)
    dy[:7] = y[7:]
    dy[7] = -f.sum(axis=0) / p["m_s"] - p["g"]
    dy[8] = p["half_s"] * cp * (-f[0] + f[1] - f[2] + f[3]) / p["i_phi"]
    dy[9] = ct * (p["a"] * (f[0] + f[1]) - p["b"] * (f[2] + f[3])) / p["i_theta"]
    dy[10:14] = (f - t) / p["mu"] - p["g"]
    return dy


def integrate(P, Y, periods):
    p = columns(P)
    n = p["n"].astype(np.int64)
    total = n * periods
    dt = p["dt"]
    for step in range(int(total.max())):
        active = step < total
        k = step % n
        ph = lambda c: 2 * np.pi * (k + c) / n
        k1 = rhs(p, ph(0.0), Y)
        k2 = rhs(p, ph(0.5), Y + 0.5 * dt * k1)
        k3 = rhs(p, ph(0.5), Y + 0.5 * dt * k2)
        k4 = rhs(p, ph(1.0), Y + dt * k3)
        Y += np.where(active, dt / 6 * (k1 + 2 * (k2 + k3) + k4), 0.0)
    return Y


if __name__ == "__main__":
    members, periods = int(sys.argv[1]), int(sys.argv[2])
    P0 = np.array([derived(dict(DEFAULTS, frequency=6.0))])
    Y0 = np.zeros((14, 1))
    ends = [Y0[:, 0].copy()]
    for _ in range(30):
        integrate(P0, Y0, 1)
        ends.append(Y0[:, 0].copy())
    check(np.array(ends), "numpy")
    P = np.array([derived(p) for p in bench_params(members)])
    Y = np.zeros((14, members))
    t0 = time.perf_counter()
    integrate(P, Y, periods)
    wall = time.perf_counter() - t0
    steps = int(P[:, IDX["n"]].sum()) * periods
    print(f"numpy: {members} members, {steps} member-steps in {wall:.3f} s: {steps / wall:.3e} member-steps/s")
