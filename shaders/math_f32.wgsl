// Elementary functions for fp = f32: the hardware built-ins.

fn sin_cos(x: fp) -> vec2<fp> {
    return vec2<fp>(sin(x), cos(x));
}

fn fabs4(v: vec4<fp>) -> vec4<fp> {
    return abs(v);
}

// sgn(d)·|d|^n with exact fast paths for the exponents the model uses
// (twin of `signed_pow` in src/model/rhs.rs).
fn signed_pow(d: fp, n: fp) -> fp {
    if n == 1.5 {
        return d * sqrt(abs(d));
    }
    if n == 1.25 {
        return d * sqrt(sqrt(abs(d)));
    }
    if n == 1.0 {
        return d;
    }
    return sign(d) * pow(abs(d), n);
}
