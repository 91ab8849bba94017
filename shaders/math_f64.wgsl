// Elementary functions for fp = f64, written with add, mul, div, sqrt and fma only:
// WGSL's f64 sin, cos, exp, log and pow compile but return garbage on some
// drivers (naga emits invalid SPIR-V for them), and abs/min/max are avoided
// for the same reason.

fn fabs(x: fp) -> fp {
    return select(x, -x, x < fp(0.0));
}

fn fabs4(v: vec4<fp>) -> vec4<fp> {
    return select(v, -v, v < vec4<fp>(0.0));
}

const TWO_OVER_PI: fp = 6.36619772367581382433e-01;

// sin and cos of r in [−π/4, π/4]: sin r = r + r³·S(r²), cos r = 1 − r²/2 +
// r⁴·C(r²), with the CPU engine's minimax polynomials S and C (`sin_minimax`,
// `cos_minimax` and the two halves of π/2 are emitted into the prelude from
// src/backend/vector.rs), within one ulp.
fn sin_cos_kernel(r: fp) -> vec2<fp> {
    let z = r * r;
    let s = fma(r * z, sin_minimax(z), r);
    let c = fma(z * z, cos_minimax(z), fma(fp(-0.5), z, fp(1.0)));
    return vec2<fp>(s, c);
}

// (sin x, cos x) for |x| up to about 1e9: x − kπ/2 in two FMAs (π/2 split
// in two, as the CPU engine reduces), then the quadrant.
fn sin_cos(x: fp) -> vec2<fp> {
    let t = x * TWO_OVER_PI;
    let k = i32(t + select(fp(-0.5), fp(0.5), t >= fp(0.0)));
    let kf = fp(k);
    let r = fma(-kf, PIO2_LO, fma(-kf, PIO2_HI, x));
    let sc = sin_cos_kernel(r);
    let s = sc.x;
    let c = sc.y;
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
