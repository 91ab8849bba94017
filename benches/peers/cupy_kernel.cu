// The CuPy peer's hand-written CUDA kernel: one thread per member, the state
// and the four RK4 slopes in registers, each member on its own
// whole-steps-per-period grid with the forcing phase from the step index (the
// same scheme as fullcar and the other peers). REAL is double or float; the
// member constants arrive as doubles in rows of NP (indices I_* below are
// defined by cupy_peer.py from model.py's layout).
//
// The same source compiles as host C++ (cupy_peer.py --host-check) so the
// kernel can be checked against the reference without a GPU.

#ifndef REAL
#define REAL double
#endif

struct Consts {
    REAL m_s, i_phi, i_theta, g, a, b, half_s, amp, omega;
    REAL lat[4], lon[4], ks[4], ns[4], delta_s[4], c_ext[4], c_comp[4];
    REAL kt[4], nt[4], delta_t[4], ct[4], mu[4], road_cos[4], road_sin[4];
};

__device__ inline REAL spow(REAL d, REAL n) { return copysign(pow(fabs(d), n), d); }

__device__ inline void rhs(const Consts& p, REAL phase, const REAL* y, REAL* dy) {
    REAL sp = sin(y[1]), cp = cos(y[1]), st = sin(y[2]), ct = cos(y[2]);
    REAL s0 = sin(phase), c0 = cos(phase);
    REAL fsum = 0, roll = 0, pitch = 0;
    for (int c = 0; c < 4; ++c) {
        REAL d = p.lat[c] * sp + p.lon[c] * st + y[0] - y[3 + c];
        REAL dd = p.lat[c] * cp * y[8] + p.lon[c] * ct * y[9] + y[7] - y[10 + c];
        REAL damp = dd >= 0 ? p.c_ext[c] : p.c_comp[c];
        REAL f = p.ks[c] * spow(d - p.delta_s[c], p.ns[c]) + damp * dd;
        REAL r = p.amp * (s0 * p.road_cos[c] + c0 * p.road_sin[c]);
        REAL rd = p.amp * p.omega * (c0 * p.road_cos[c] - s0 * p.road_sin[c]);
        REAL t = p.kt[c] * spow(y[3 + c] - r - p.delta_t[c], p.nt[c]) + p.ct[c] * (y[10 + c] - rd);
        fsum += f;
        roll += (c % 2 == 0) ? -f : f;
        pitch += (c < 2) ? p.a * f : -p.b * f;
        dy[10 + c] = (f - t) / p.mu[c] - p.g;
    }
    for (int i = 0; i < 7; ++i) dy[i] = y[7 + i];
    dy[7] = -fsum / p.m_s - p.g;
    dy[8] = p.half_s * cp * roll / p.i_phi;
    dy[9] = ct * pitch / p.i_theta;
}

__device__ inline Consts load(const double* q) {
    Consts p;
    p.m_s = q[I_M_S]; p.i_phi = q[I_I_PHI]; p.i_theta = q[I_I_THETA]; p.g = q[I_G];
    p.a = q[I_A]; p.b = q[I_B]; p.half_s = q[I_HALF_S]; p.amp = q[I_AMP]; p.omega = q[I_OMEGA];
    for (int c = 0; c < 4; ++c) {
        p.lat[c] = q[I_LAT + c]; p.lon[c] = q[I_LON + c]; p.ks[c] = q[I_KS + c];
        p.ns[c] = q[I_NS + c]; p.delta_s[c] = q[I_DELTA_S + c]; p.c_ext[c] = q[I_C_EXT + c];
        p.c_comp[c] = q[I_C_COMP + c]; p.kt[c] = q[I_KT + c]; p.nt[c] = q[I_NT + c];
        p.delta_t[c] = q[I_DELTA_T + c]; p.ct[c] = q[I_CT + c]; p.mu[c] = q[I_MU + c];
        p.road_cos[c] = q[I_ROAD_COS + c]; p.road_sin[c] = q[I_ROAD_SIN + c];
    }
    return p;
}

// Integrates member m for `periods` periods from Y[m], recording max |q|.
__device__ inline void member(const double* P, REAL* Y, REAL* out_max, int m, int periods) {
    const double* q = P + (long)m * NP;
    Consts p = load(q);
    const int n = (int)q[I_N];
    const REAL dt = q[I_DT];
    const REAL two_pi = (REAL)6.283185307179586;
    REAL y[14], k1[14], k2[14], k3[14], k4[14], tmp[14];
    for (int i = 0; i < 14; ++i) y[i] = Y[(long)m * 14 + i];
    REAL mx[7];
    for (int i = 0; i < 7; ++i) mx[i] = fabs(y[i]);
    for (int period = 0; period < periods; ++period) {
        for (int k = 0; k < n; ++k) {
            REAL ph0 = two_pi * k / n, phh = two_pi * (k + (REAL)0.5) / n,
                 ph1 = two_pi * (k + 1) / n;
            rhs(p, ph0, y, k1);
            for (int i = 0; i < 14; ++i) tmp[i] = y[i] + (REAL)0.5 * dt * k1[i];
            rhs(p, phh, tmp, k2);
            for (int i = 0; i < 14; ++i) tmp[i] = y[i] + (REAL)0.5 * dt * k2[i];
            rhs(p, phh, tmp, k3);
            for (int i = 0; i < 14; ++i) tmp[i] = y[i] + dt * k3[i];
            rhs(p, ph1, tmp, k4);
            for (int i = 0; i < 14; ++i)
                y[i] += dt / 6 * (k1[i] + 2 * (k2[i] + k3[i]) + k4[i]);
            for (int i = 0; i < 7; ++i) mx[i] = fmax(mx[i], fabs(y[i]));
        }
    }
    for (int i = 0; i < 14; ++i) Y[(long)m * 14 + i] = y[i];
    for (int i = 0; i < 7; ++i) out_max[(long)m * 7 + i] = mx[i];
}

#ifndef HOST_CHECK
extern "C" __global__ void integrate(const double* P, REAL* Y, REAL* out_max, int members,
                                     int periods) {
    int m = blockIdx.x * blockDim.x + threadIdx.x;
    if (m < members) member(P, Y, out_max, m, periods);
}
#endif
