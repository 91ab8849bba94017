"""numba peer: @njit, prange across members, RK4 with a whole number of steps
per period and the phase from the step index; no allocation in the step loop.
Usage: python numba_peer.py MEMBERS PERIODS"""
import math
import sys
import time
import numpy as np
import numba as nb
from model import IDX, NP, DEFAULTS, bench_params, check, derived

I = {k: v for k, v in IDX.items()}
M_S, I_PHI, I_THETA, G, A, B, HALF_S, AMP, OMEGA, DT, N = (I[k] for k in
    ["m_s", "i_phi", "i_theta", "g", "a", "b", "half_s", "amp", "omega", "dt", "n"])
LAT, LON, KS, NS, DS, CE, CC, KT, NT, DTT, CT, MU, RC, RS = (I[k] for k in
    ["lat", "lon", "ks", "ns", "delta_s", "c_ext", "c_comp", "kt", "nt", "delta_t", "ct", "mu",
     "road_cos", "road_sin"])


@nb.njit(inline="always")
def spow(d, n):
    return math.copysign(abs(d) ** n, d)


@nb.njit(inline="always")
def rhs(p, phase, y, dy):
    sp, cp = math.sin(y[1]), math.cos(y[1])
    st, ct = math.sin(y[2]), math.cos(y[2])
    s0, c0 = math.sin(phase), math.cos(phase)
    fsum = 0.0
    roll = 0.0
    pitch = 0.0
    for c in range(4):
        d = p[LAT + c] * sp + p[LON + c] * st + y[0] - y[3 + c]
        dd = p[LAT + c] * cp * y[8] + p[LON + c] * ct * y[9] + y[7] - y[10 + c]
        damp = p[CE + c] if dd >= 0.0 else p[CC + c]
        f = p[KS + c] * spow(d - p[DS + c], p[NS + c]) + damp * dd
        r = p[AMP] * (s0 * p[RC + c] + c0 * p[RS + c])
        rd = p[AMP] * p[OMEGA] * (c0 * p[RC + c] - s0 * p[RS + c])
        t = p[KT + c] * spow(y[3 + c] - r - p[DTT + c], p[NT + c]) + p[CT + c] * (y[10 + c] - rd)
        fsum += f
        roll += -f if c % 2 == 0 else f
        pitch += p[A] * f if c < 2 else -p[B] * f
        dy[10 + c] = (f - t) / p[MU + c] - p[G]
    for i in range(7):
        dy[i] = y[7 + i]
    dy[7] = -fsum / p[M_S] - p[G]
    dy[8] = p[HALF_S] * cp * roll / p[I_PHI]
    dy[9] = ct * pitch / p[I_THETA]


@nb.njit(parallel=True)
def integrate(P, Y, periods, out_max):
    for m in nb.prange(P.shape[0]):
        p = P[m]
        y = Y[m]
        k1 = np.empty(14); k2 = np.empty(14); k3 = np.empty(14); k4 = np.empty(14); tmp = np.empty(14)
        n = int(p[N]); dt = p[DT]
        for q in range(7):
            out_max[m, q] = abs(y[q])
        for _ in range(periods):
            for k in range(n):
                ph0 = 2 * math.pi * k / n
                phh = 2 * math.pi * (k + 0.5) / n
                ph1 = 2 * math.pi * (k + 1) / n
                rhs(p, ph0, y, k1)
                for i in range(14):
                    tmp[i] = y[i] + 0.5 * dt * k1[i]
                rhs(p, phh, tmp, k2)
                for i in range(14):
                    tmp[i] = y[i] + 0.5 * dt * k2[i]
                rhs(p, phh, tmp, k3)
                for i in range(14):
                    tmp[i] = y[i] + dt * k3[i]
                rhs(p, ph1, tmp, k4)
                for i in range(14):
                    y[i] += dt / 6 * (k1[i] + 2 * (k2[i] + k3[i]) + k4[i])
                for q in range(7):
                    out_max[m, q] = max(out_max[m, q], abs(y[q]))


def run(params, periods):
    P = np.array([derived(p) for p in params])
    Y = np.zeros((len(params), 14))
    out = np.zeros((len(params), 7))
    integrate(P, Y, periods, out)
    return P, Y, out


def reference_run():
    P = np.array([derived(dict(DEFAULTS, frequency=6.0))])
    Y = np.zeros((1, 14))
    ends = [Y[0].copy()]
    out = np.zeros((1, 7))
    for _ in range(30):
        integrate(P, Y, 1, out)
        ends.append(Y[0].copy())
    return np.array(ends)


if __name__ == "__main__":
    members, periods = int(sys.argv[1]), int(sys.argv[2])
    check(reference_run(), "numba")
    params = bench_params(members)
    run(params[:8], 1)  # compile
    t0 = time.perf_counter()
    P, _, _ = run(params, periods)
    wall = time.perf_counter() - t0
    steps = int(P[:, N].sum()) * periods
    print(f"numba: {members} members, {steps} member-steps in {wall:.3f} s: {steps / wall:.3e} member-steps/s "
          f"({nb.get_num_threads()} threads)")
