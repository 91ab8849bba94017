"""JAX peer: one member's RK4 step written for a single state and `jax.vmap`ped
over members, the whole integration one `jax.lax.fori_loop` under `jax.jit`;
each member keeps its own whole-steps-per-period grid and the phase comes from
the step index. f64 (jax_enable_x64) so it can be checked against the
reference, then timed in f64 and in f32 (f32 is the precision of fullcar's
default GPU backend, so the GPU ratio is taken against it); runs on a GPU
when jax finds one.
Usage: python jax_peer.py MEMBERS PERIODS"""
import sys
import time
import numpy as np
import jax
import jax.numpy as jnp
from model import IDX, DEFAULTS, bench_params, check, derived

jax.config.update("jax_enable_x64", True)
SCALARS = ["m_s", "i_phi", "i_theta", "g", "a", "b", "half_s", "amp", "omega", "dt", "n"]
CORNERS = ["lat", "lon", "ks", "ns", "delta_s", "c_ext", "c_comp", "kt", "nt", "delta_t", "ct", "mu",
           "road_cos", "road_sin"]


def member(P, dtype=jnp.float64):
    """Per-member parameters as a dict of arrays with a leading member axis."""
    d = {k: jnp.asarray(P[:, IDX[k]], dtype=dtype) for k in SCALARS}
    d.update({k: jnp.asarray(P[:, IDX[k]:IDX[k] + 4], dtype=dtype) for k in CORNERS})
    return d


def spow(x, n):
    return jnp.sign(x) * jnp.abs(x) ** n


def rhs(p, phase, y):
    sp, cp, st, ct = jnp.sin(y[1]), jnp.cos(y[1]), jnp.sin(y[2]), jnp.cos(y[2])
    s0, c0 = jnp.sin(phase), jnp.cos(phase)
    d = p["lat"] * sp + p["lon"] * st + y[0] - y[3:7]
    dd = p["lat"] * cp * y[8] + p["lon"] * ct * y[9] + y[7] - y[10:14]
    f = p["ks"] * spow(d - p["delta_s"], p["ns"]) + jnp.where(dd >= 0, p["c_ext"], p["c_comp"]) * dd
    r = p["amp"] * (s0 * p["road_cos"] + c0 * p["road_sin"])
    rd = p["amp"] * p["omega"] * (c0 * p["road_cos"] - s0 * p["road_sin"])
    t = p["kt"] * spow(y[3:7] - r - p["delta_t"], p["nt"]) + p["ct"] * (y[10:14] - rd)
    acc_b = jnp.stack([
        -f.sum() / p["m_s"] - p["g"],
        p["half_s"] * cp * (-f[0] + f[1] - f[2] + f[3]) / p["i_phi"],
        ct * (p["a"] * (f[0] + f[1]) - p["b"] * (f[2] + f[3])) / p["i_theta"],
    ])
    return jnp.concatenate([y[7:], acc_b, (f - t) / p["mu"] - p["g"]])


def step(p, y, g, total):
    n = p["n"]
    k = jnp.mod(g, n)
    ph = lambda c: 2 * jnp.pi * (k + c) / n
    dt = p["dt"]
    k1 = rhs(p, ph(0.0), y)
    k2 = rhs(p, ph(0.5), y + 0.5 * dt * k1)
    k3 = rhs(p, ph(0.5), y + 0.5 * dt * k2)
    k4 = rhs(p, ph(1.0), y + dt * k3)
    return jnp.where(g < total, y + dt / 6 * (k1 + 2 * (k2 + k3) + k4), y)


@jax.jit
def integrate(p, Y, totals, steps):
    vstep = jax.vmap(step, in_axes=(0, 0, None, 0))
    return jax.lax.fori_loop(0, steps, lambda g, Y: vstep(p, Y, g.astype(Y.dtype), totals), Y)


def run(P, periods, dtype=jnp.float64):
    p = member(P, dtype)
    totals = jnp.asarray(P[:, IDX["n"]] * periods, dtype=dtype)
    Y = jnp.zeros((P.shape[0], 14), dtype=dtype)
    return integrate(p, Y, totals, int(totals.max()))


if __name__ == "__main__":
    members, periods = int(sys.argv[1]), int(sys.argv[2])
    P0 = np.array([derived(dict(DEFAULTS, frequency=6.0))])
    ends = [np.zeros(14)]
    p0 = member(P0)
    Y0 = jnp.zeros((1, 14))
    n0 = P0[0, IDX["n"]]
    for _ in range(30):
        Y0 = integrate(p0, Y0, jnp.asarray([n0]), int(n0))
        ends.append(np.asarray(Y0[0]))
    check(np.array(ends), "jax")
    P = np.array([derived(q) for q in bench_params(members)])
    steps = int(P[:, IDX["n"]].sum()) * periods
    finals = {}
    for name, dtype in [("f64", jnp.float64), ("f32", jnp.float32)]:
        run(P, 1, dtype).block_until_ready()  # compile for this ensemble shape
        t0 = time.perf_counter()
        Y = run(P, periods, dtype).block_until_ready()
        wall = time.perf_counter() - t0
        finals[name] = np.asarray(Y, dtype=np.float64)
        if not np.isfinite(finals[name]).all():
            sys.exit(f"jax {name}: non-finite states")
        print(f"jax: {members} members, {steps} member-steps in {wall:.3f} s: {steps / wall:.3e} member-steps/s "
              f"({name}, {jax.devices()[0].platform})")
    dev = np.abs(finals["f32"][:, :7] - finals["f64"][:, :7]).max()
    print(f"jax: f32 final displacements within {dev:.1e} of f64 (m or rad)")
