//! Lane vectors for the CPU engine: `L` f64 values that every operation
//! treats alike, written as plain fixed-length loops so the compiler emits
//! one vector instruction per operation (and one FMA per `mul_add`), and the
//! elementary functions the engine needs on them (sine and cosine, |w|^1.25).
//! Nothing here loads through a selected address and choices are bit masks,
//! so each lane's arithmetic is the same whatever the others hold, and a
//! batch of one lane computes exactly what a lane of eight does (the one
//! branch, skipping the sine's range reduction, leaves the bits unchanged).

// Lane loops index several arrays by the same lane; iterator chains would
// hide that and have, in this code, kept the compiler from vectorising.
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, Mul, Neg, Sub};

/// Runs a block once per listed index as straight-line code. Loops over the
/// state's components or the four corners are written with it: as loops,
/// the compiler vectorises them across components (gathering lane values
/// from strided addresses) instead of across lanes.
macro_rules! unrolled {
    ($i:ident in [$($n:expr),*] $body:block) => {
        $({
            let $i: usize = $n;
            $body
        })*
    };
}
pub(crate) use unrolled;

#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub struct V<const L: usize>(pub [f64; L]);

/// All bits set in a lane where a test held, none where it did not.
pub type Mask<const L: usize> = [u64; L];

macro_rules! binary_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const L: usize> $trait for V<L> {
            type Output = V<L>;
            #[inline(always)]
            fn $method(self, o: V<L>) -> V<L> {
                let mut r = self.0;
                for l in 0..L {
                    r[l] = self.0[l] $op o.0[l];
                }
                V(r)
            }
        }
    };
}

binary_op!(Add, add, +);
binary_op!(Sub, sub, -);
binary_op!(Mul, mul, *);

impl<const L: usize> Neg for V<L> {
    type Output = V<L>;
    #[inline(always)]
    fn neg(self) -> V<L> {
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = -*x;
        }
        V(r)
    }
}

impl<const L: usize> V<L> {
    pub const ZERO: V<L> = V([0.0; L]);

    #[inline(always)]
    pub fn splat(x: f64) -> V<L> {
        V([x; L])
    }

    /// `self · b + c` with one rounding (an FMA instruction where the
    /// processor has one; the result is the same either way).
    #[inline(always)]
    pub fn mul_add(self, b: V<L>, c: V<L>) -> V<L> {
        let mut r = self.0;
        for l in 0..L {
            r[l] = self.0[l].mul_add(b.0[l], c.0[l]);
        }
        V(r)
    }

    #[inline(always)]
    pub fn abs(self) -> V<L> {
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = x.abs();
        }
        V(r)
    }

    #[inline(always)]
    pub fn sqrt(self) -> V<L> {
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = x.sqrt();
        }
        V(r)
    }

    /// The smaller of `cap` and `self` per lane; a NaN in `self` is kept.
    #[inline(always)]
    pub fn min_with(self, cap: V<L>) -> V<L> {
        let mut r = self.0;
        for l in 0..L {
            r[l] = if cap.0[l] < self.0[l] {
                cap.0[l]
            } else {
                self.0[l]
            };
        }
        V(r)
    }

    /// The larger of `self` and `other` per lane; a NaN in `other` is ignored.
    #[inline(always)]
    pub fn max_with(self, other: V<L>) -> V<L> {
        let mut r = self.0;
        for l in 0..L {
            r[l] = if other.0[l] > self.0[l] {
                other.0[l]
            } else {
                self.0[l]
            };
        }
        V(r)
    }

    /// The lanes of `self` where `mask` is set, +0 elsewhere.
    #[inline(always)]
    pub fn and(self, mask: &Mask<L>) -> V<L> {
        let mut r = self.0;
        for l in 0..L {
            r[l] = f64::from_bits(self.0[l].to_bits() & mask[l]);
        }
        V(r)
    }

    /// Mask of the lanes that are ≥ 0 (−0 included; NaN excluded).
    #[inline(always)]
    pub fn non_negative(self) -> Mask<L> {
        let mut m = [0; L];
        for l in 0..L {
            m[l] = if self.0[l] >= 0.0 { u64::MAX } else { 0 };
        }
        m
    }

    /// `if_set` in the lanes where `mask` is set, `otherwise` elsewhere.
    #[inline(always)]
    pub fn select(mask: &Mask<L>, if_set: V<L>, otherwise: V<L>) -> V<L> {
        let mut r = otherwise.0;
        for l in 0..L {
            let bits = (if_set.0[l].to_bits() & mask[l]) | (otherwise.0[l].to_bits() & !mask[l]);
            r[l] = f64::from_bits(bits);
        }
        V(r)
    }

    /// Applies a scalar function lane by lane (for the rare paths that have
    /// no vector form, such as general exponents).
    #[inline(always)]
    pub fn each(self, other: V<L>, f: impl Fn(f64, f64) -> f64) -> V<L> {
        let mut r = self.0;
        for l in 0..L {
            r[l] = f(self.0[l], other.0[l]);
        }
        V(r)
    }
}

/// `sgn(w)·|w|^1.25` by Newton's method for |w|^(−1/4) from an exponent-bit
/// first guess: two fourth-order steps give full f64 precision (within 6 ulp
/// of the exact power, measured; `sqrt(sqrt(|w|))` costs two divider
/// operations, which made the right-hand side wait on the divider). |w|
/// below 1e-280 is raised to it, which changes the result by less than
/// 1e-300; NaN and infinity stay non-finite. Scalar code, to be called in a
/// loop the compiler vectorises.
#[inline(always)]
pub fn signed_pow_1_25(w: f64) -> f64 {
    const FIRST_GUESS: u64 = 0x4feb_1000_0000_0000;
    const TINY: f64 = 1e-280;
    const C1: f64 = 0.25;
    const C2: f64 = 5.0 / 32.0;
    const C3: f64 = 15.0 / 128.0;
    let a = w.abs();
    let a = if a > TINY { a } else { TINY };
    let mut u = f64::from_bits(FIRST_GUESS - (a.to_bits() >> 2));
    for _ in 0..2 {
        let u2 = u * u;
        // e = 1 − a·u⁴; u·(1 − e)^(−1/4) ≈ u·(1 + e/4 + 5e²/32 + 15e³/128).
        let e = (-a).mul_add(u2 * u2, 1.0);
        let p = C3.mul_add(e, C2).mul_add(e, C1);
        u = u.mul_add(p * e, u);
    }
    w * (a * (u * u * u))
}

/// [`signed_pow_1_25`] of every value in place, as one loop: the compiler
/// vectorises it whole, where the same arithmetic written per corner was
/// vectorised only in part.
#[inline(always)]
pub fn signed_pow_1_25_each(w: &mut [f64]) {
    for x in w.iter_mut() {
        *x = signed_pow_1_25(*x);
    }
}

pub(crate) const PIO2_HI: f64 = 1.570_796_326_734_125_6;
pub(crate) const PIO2_LO: f64 = 6.077_100_506_506_192e-11;

/// Adding and subtracting 1.5·2^52 rounds to the nearest integer (|t| < 2^51)
/// with plain additions, and leaves that integer in the low mantissa bits.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// Minimax coefficients on [−π/4, π/4] (fdlibm's `__kernel_sin` and
/// `__kernel_cos`): sin r = r + r³·S(r²), cos r = 1 − r²/2 + r⁴·C(r²), within
/// one ulp of the exact values (measured). The f64 shader evaluates the same
/// polynomials (emitted into its prelude by `backend::gpu::layout`).
pub(crate) const SIN_MINIMAX: [f64; 6] = [
    -0.16666666666666632,
    0.00833333333332249,
    -0.0001984126982985795,
    2.7557313707070068e-06,
    -2.5050760253406863e-08,
    1.58969099521155e-10,
];
pub(crate) const COS_MINIMAX: [f64; 6] = [
    0.0416666666666666,
    -0.001388888888887411,
    2.480158728947673e-05,
    -2.7557314351390663e-07,
    2.087572321298175e-09,
    -1.1359647557788195e-11,
];

/// Horner's rule from the highest coefficient, as a flat loop the compiler
/// unrolls.
#[inline(always)]
fn horner<const L: usize>(z: V<L>, coefficients: &[f64]) -> V<L> {
    let (last, rest) = coefficients.split_last().expect("coefficients");
    let mut p = V::splat(*last);
    for c in rest.iter().rev() {
        p = z.mul_add(p, V::splat(*c));
    }
    p
}

/// (sin x, cos x) in every lane, by Cody–Waite reduction to [−π/4, π/4] and
/// minimax polynomials; branch-free and call-free so it vectorises on any
/// x86-64 (no `round`, no float-to-integer conversion). When every lane is
/// already within the polynomials' range (a body's roll and pitch, nearly
/// always) the reduction is skipped: it would leave x unchanged, so the
/// result is the same bits either way.
#[inline(always)]
pub fn sin_cos_v<const L: usize>(x: V<L>) -> (V<L>, V<L>) {
    let mut reduced = true;
    for l in 0..L {
        reduced &= x.0[l].abs() < SMALL_ANGLE;
    }
    if reduced {
        kernel(x)
    } else {
        reduce_sin_cos(x)
    }
}

/// Below this, rounding x·2/π to the nearest integer gives 0 (π/4 ≈ 0.785).
const SMALL_ANGLE: f64 = 0.78;

/// sin and cos of r in [−π/4, π/4].
#[inline(always)]
fn kernel<const L: usize>(r: V<L>) -> (V<L>, V<L>) {
    let z = r * r;
    let s = (r * z).mul_add(horner(z, &SIN_MINIMAX), r);
    let one_minus_half_z = V::splat(-0.5).mul_add(z, V::splat(1.0));
    let c = (z * z).mul_add(horner(z, &COS_MINIMAX), one_minus_half_z);
    (s, c)
}

/// sin and cos of any finite x: the kernel at x − kπ/2, then the quadrant.
#[inline(always)]
fn reduce_sin_cos<const L: usize>(x: V<L>) -> (V<L>, V<L>) {
    let shifted = x * V::splat(std::f64::consts::FRAC_2_PI) + V::splat(ROUND_MAGIC);
    let k = shifted - V::splat(ROUND_MAGIC);
    let r = (-k).mul_add(V::splat(PIO2_LO), (-k).mul_add(V::splat(PIO2_HI), x));
    let (s, c) = kernel(r);
    // Quadrant q (the low bits of `shifted`): swap sine and cosine when q is
    // odd, negate the sine in quadrants 2 and 3 and the cosine in 1 and 2.
    let (mut sin, mut cos) = (s, c);
    for l in 0..L {
        let q = shifted.0[l].to_bits() & 3;
        let swap = 0u64.wrapping_sub(q & 1);
        let (sb, cb) = (s.0[l].to_bits(), c.0[l].to_bits());
        sin.0[l] = f64::from_bits(((cb & swap) | (sb & !swap)) ^ ((q & 2) << 62));
        cos.0[l] = f64::from_bits(((sb & swap) | (cb & !swap)) ^ (((q + 1) & 2) << 62));
    }
    (sin, cos)
}

/// One lane of [`sin_cos_v`] (for its test against libm).
#[cfg(test)]
fn sin_cos(x: f64) -> (f64, f64) {
    let (s, c) = sin_cos_v(V([x]));
    (s.0[0], c.0[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_power_matches_libm_within_a_few_ulp() {
        let mut worst: f64 = 0.0;
        for i in -3000..3000 {
            let w = (i as f64 * 0.0137).sinh() * 1e-3;
            let exact = w.signum() * w.abs().powf(1.25);
            if exact != 0.0 {
                worst = worst.max(((signed_pow_1_25(w) - exact) / exact).abs());
            }
        }
        assert!(worst < 8.0 * f64::EPSILON, "relative error {worst:e}");
        assert_eq!(signed_pow_1_25(0.0), 0.0);
        assert!(signed_pow_1_25(f64::NAN).is_nan());
        assert!(!signed_pow_1_25(f64::INFINITY).is_finite());
    }

    #[test]
    fn polynomial_sin_cos_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in -20000..20000 {
            let x = i as f64 * 1.7e-3;
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 4e-16, "largest deviation {worst:e}");
    }

    #[test]
    fn select_and_masks_follow_the_sign() {
        let x = V([1.0, -2.0, 0.0, f64::NAN]);
        let m = x.non_negative();
        assert_eq!(m, [u64::MAX, 0, u64::MAX, 0]);
        let s = V::select(&m, V::splat(7.0), V::splat(3.0));
        assert_eq!(s, V([7.0, 3.0, 7.0, 3.0]));
        assert_eq!(x.and(&m).0[1], 0.0);
        let capped = V([1.0, -1.0, f64::NAN, 2.0]).min_with(V::splat(0.0));
        assert_eq!(capped.0[..2], [0.0, -1.0]);
        assert!(capped.0[2].is_nan());
    }
}
