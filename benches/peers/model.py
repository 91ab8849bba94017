"""The fullcar model (docs/MODEL.md) for the peer programs: default
parameters, the per-member derived constants, the benchmark ensemble of
`fullcar bench` (frequencies 2-6 Hz, D_N 0.5-1.5), and a check against the
independent reference trajectory in tests/data."""
import math
import os
import numpy as np

DEFAULTS = dict(
    m_s=1500.0, i_phi=460.0, i_theta=2160.0, m_uf=59.0, m_ur=59.0,
    k_sf=35000.0, k_sr=38000.0, n_sf=1.5, n_sr=1.5,
    c_suf=1000.0, c_sdf=720.0, c_sur=1000.0, c_sdr=720.0,
    k_usf=190000.0, k_usr=190000.0, n_usf=1.25, n_usr=1.25,
    c_usf=10.0, c_usr=10.0, a=1.4, b=1.7, s=1.5, g=9.81, d_n=1.0,
    amplitude=0.08, frequency=3.4, alpha=58.0, beta=9.0,
)

# Layout of one member's derived constants (a row of the P matrix).
SCALARS = ["m_s", "i_phi", "i_theta", "g", "a", "b", "half_s", "amp", "omega", "dt", "n"]
CORNER = ["lat", "lon", "ks", "ns", "delta_s", "c_ext", "c_comp", "kt", "nt", "delta_t", "ct", "mu",
          "road_cos", "road_sin"]
NP = len(SCALARS) + 4 * len(CORNER)
IDX = {k: i for i, k in enumerate(SCALARS)}
for j, k in enumerate(CORNER):
    IDX[k] = len(SCALARS) + 4 * j


def derived(p, dt_max=1e-3, min_steps=100):
    """One row of constants, computed once per member (as fullcar's Vehicle::new)."""
    front = p["m_s"] * p["b"] / (2 * (p["a"] + p["b"]))
    rear = p["m_s"] * p["a"] / (2 * (p["a"] + p["b"]))
    ksf = 100 ** (p["n_sf"] - 1) * p["k_sf"]
    ksr = 100 ** (p["n_sr"] - 1) * p["k_sr"]
    ktf = 100 ** (p["n_usf"] - 1) * p["k_usf"]
    ktr = 100 ** (p["n_usr"] - 1) * p["k_usr"]
    dsf = (front * p["g"] / ksf) ** (1 / p["n_sf"])
    dsr = (rear * p["g"] / ksr) ** (1 / p["n_sr"])
    dtf = (p["g"] * (front + p["m_uf"]) / ktf) ** (1 / p["n_usf"])
    dtr = (p["g"] * (rear + p["m_ur"]) / ktr) ** (1 / p["n_usr"])
    al, be = math.radians(p["alpha"]), math.radians(p["beta"])
    off = [be, 0.0, al + be, al]
    h = p["s"] / 2
    T = 1 / p["frequency"]
    n = max(min_steps, math.ceil(T / dt_max))
    fr = lambda f, r: [f, f, r, r]
    row = np.zeros(NP)
    vals = dict(m_s=p["m_s"], i_phi=p["i_phi"], i_theta=p["i_theta"], g=p["g"], a=p["a"], b=p["b"],
                half_s=h, amp=p["amplitude"], omega=2 * math.pi * p["frequency"], dt=T / n, n=n)
    for k, v in vals.items():
        row[IDX[k]] = v
    corners = dict(lat=[h, -h, h, -h], lon=[-p["a"], -p["a"], p["b"], p["b"]], ks=fr(ksf, ksr),
                   ns=fr(p["n_sf"], p["n_sr"]), delta_s=fr(dsf, dsr),
                   c_ext=fr(p["d_n"] * p["c_suf"], p["d_n"] * p["c_sur"]),
                   c_comp=fr(p["d_n"] * p["c_sdf"], p["d_n"] * p["c_sdr"]), kt=fr(ktf, ktr),
                   nt=fr(p["n_usf"], p["n_usr"]), delta_t=fr(dtf, dtr),
                   ct=fr(p["d_n"] * p["c_usf"], p["d_n"] * p["c_usr"]), mu=fr(p["m_uf"], p["m_ur"]),
                   road_cos=[math.cos(o) for o in off], road_sin=[math.sin(o) for o in off])
    for k, v in corners.items():
        row[IDX[k]:IDX[k] + 4] = v
    return row


def bench_params(members):
    """The members of fullcar's bench ensemble (analysis/bench.rs)."""
    out = []
    for m in range(members):
        u = m / max(members, 2)
        d_n = 0.5 + ((m * 7919) % max(members, 1)) / max(members, 1)
        out.append(dict(DEFAULTS, frequency=2.0 + 4.0 * u, d_n=d_n))
    return out


def reference():
    """Period ends (10 rows a period) of the 6 Hz reference trajectory."""
    path = os.path.join(os.path.dirname(__file__), "..", "..", "tests", "data", "trajectory_f6hz.csv")
    data = np.loadtxt(path, delimiter=",", comments="#", skiprows=3)
    return data[::10, 1:15]


def check(period_ends, name, tol=1e-6):
    """Exits non-zero unless `period_ends` (31 x 14) match the reference within tol (m)."""
    err = np.max(np.abs(period_ends[:, :7] - reference()[:, :7]))
    ok = err < tol
    print(f"{name}: reference check {'ok' if ok else 'FAILED'} (max displacement error {err:.2e} m)")
    if not ok:
        raise SystemExit(1)
