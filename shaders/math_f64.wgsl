// Elementary functions for fp = f64, written with add, mul, div and sqrt only:
// WGSL's f64 sin, cos, exp, log and pow compile but return garbage on some
// drivers (naga emits invalid SPIR-V for them), and abs/min/max are avoided
// for the same reason.

fn fabs(x: fp) -> fp {
    return select(x, -x, x < fp(0.0));
}

fn fabs4(v: vec4<fp>) -> vec4<fp> {
    return select(v, -v, v < vec4<fp>(0.0));
}

// π/2 split in two (fdlibm's pio2_1, pio2_1t) for an exact range reduction.
const PIO2_HI: fp = 1.57079632673412561417e+00;
const PIO2_LO: fp = 6.07710050650619224932e-11;
const TWO_OVER_PI: fp = 6.36619772367581382433e-01;

// Taylor series on [-π/4, π/4]; the truncation error is below 1e-19.
fn sin_poly(r: fp) -> fp {
    let r2 = r * r;
    return r * (fp(1.0) + r2 * (fp(-1.0 / 6.0) + r2 * (fp(1.0 / 120.0) + r2 * (fp(-1.0 / 5040.0)
        + r2 * (fp(1.0 / 362880.0) + r2 * (fp(-1.0 / 39916800.0) + r2 * (fp(1.0 / 6227020800.0)
        + r2 * (fp(-1.0 / 1307674368000.0) + r2 * fp(1.0 / 355687428096000.0)))))))));
}

fn cos_poly(r: fp) -> fp {
    let r2 = r * r;
    return fp(1.0) + r2 * (fp(-0.5) + r2 * (fp(1.0 / 24.0) + r2 * (fp(-1.0 / 720.0)
        + r2 * (fp(1.0 / 40320.0) + r2 * (fp(-1.0 / 3628800.0) + r2 * (fp(1.0 / 479001600.0)
        + r2 * (fp(-1.0 / 87178291200.0) + r2 * (fp(1.0 / 20922789888000.0)
        + r2 * fp(-1.0 / 6402373705728000.0)))))))));
}

// (sin x, cos x) for |x| up to about 1e9.
fn sin_cos(x: fp) -> vec2<fp> {
    let t = x * TWO_OVER_PI;
    let k = i32(t + select(fp(-0.5), fp(0.5), t >= fp(0.0)));
    let kf = fp(k);
    let r = (x - kf * PIO2_HI) - kf * PIO2_LO;
    let s = sin_poly(r);
    let c = cos_poly(r);
    let quadrant = k & 3;
    if quadrant == 0 {
        return vec2<fp>(s, c);
    }
    if quadrant == 1 {
        return vec2<fp>(c, -s);
    }
    if quadrant == 2 {
        return vec2<fp>(-s, -c);
    }
    return vec2<fp>(-c, s);
}

// sgn(d)·|d|^n. Beyond the fast paths, n must be k/4 with 1 <= k <= 64 (the
// host checks this): |d|^n = (|d|^(1/4))^k by binary powering, unrolled so
// that no loop runs per call.
fn signed_pow(d: fp, n: fp) -> fp {
    let a = fabs(d);
    if n == fp(1.5) {
        return d * sqrt(a);
    }
    if n == fp(1.25) {
        return d * sqrt(sqrt(a));
    }
    if n == fp(1.0) {
        return d;
    }
    let k = u32(n * fp(4.0) + fp(0.5));
    var base = sqrt(sqrt(a));
    var r = fp(1.0);
    if (k & 1u) != 0u { r = r * base; }
    base = base * base;
    if (k & 2u) != 0u { r = r * base; }
    base = base * base;
    if (k & 4u) != 0u { r = r * base; }
    base = base * base;
    if (k & 8u) != 0u { r = r * base; }
    base = base * base;
    if (k & 16u) != 0u { r = r * base; }
    base = base * base;
    if (k & 32u) != 0u { r = r * base; }
    base = base * base;
    if (k & 64u) != 0u { r = r * base; }
    return select(r, -r, d < fp(0.0));
}
