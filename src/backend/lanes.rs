//! The CPU backend's inner engine: members integrated `LANES` at a time with
//! every quantity stored as a lane array, so the compiler vectorises the
//! right-hand side across members (no calls in the lane loops: sine and cosine
//! are the same range-reduced polynomials as the f64 shader). Each lane keeps
//! its own step grid; period ends are handled lane by lane.

use crate::model::rhs::signed_pow;
use crate::model::{State, Vehicle, DOF, STATE_LEN};
use std::f64::consts::PI;

/// Members per full batch: eight f64 lanes fill an AVX-512 register (two AVX2
/// ones). Every function here is generic over the lane count `L`; a batch of
/// one lane does exactly the same arithmetic per member, so results never
/// depend on how members were grouped.
pub const LANES: usize = 8;
pub type Lane<const L: usize> = [f64; L];
pub type LaneState<const L: usize> = [Lane<L>; STATE_LEN];

const PIO2_HI: f64 = 1.570_796_326_734_125_6;
const PIO2_LO: f64 = 6.077_100_506_506_192e-11;

/// Adding and subtracting 1.5·2^52 rounds to the nearest integer (|t| < 2^51)
/// with plain additions, and leaves that integer in the low mantissa bits.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// Taylor coefficients of sin(r)/r and cos(r) in powers of r².
const SIN_TAYLOR: [f64; 9] = [
    1.0,
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362880.0,
    -1.0 / 39916800.0,
    1.0 / 6227020800.0,
    -1.0 / 1307674368000.0,
    1.0 / 355687428096000.0,
];
const COS_TAYLOR: [f64; 10] = [
    1.0,
    -0.5,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40320.0,
    -1.0 / 3628800.0,
    1.0 / 479001600.0,
    -1.0 / 87178291200.0,
    1.0 / 20922789888000.0,
    -1.0 / 6402373705728000.0,
];

/// (sin x, cos x) by Cody–Waite reduction to [−π/4, π/4] and Taylor series to
/// order 17/18 (truncation below 1e-19); branch-free and call-free so it
/// vectorises on any x86-64 (no `round`, no float-to-integer conversion).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let shifted = x * std::f64::consts::FRAC_2_PI + ROUND_MAGIC;
    let q = shifted.to_bits() & 3;
    let k = shifted - ROUND_MAGIC;
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let r2 = r * r;
    // Horner from the highest coefficient, as a flat loop the compiler unrolls.
    let mut s = SIN_TAYLOR[SIN_TAYLOR.len() - 1];
    for c in SIN_TAYLOR[..SIN_TAYLOR.len() - 1].iter().rev() {
        s = c + r2 * s;
    }
    let s = r * s;
    let mut c = COS_TAYLOR[COS_TAYLOR.len() - 1];
    for k in COS_TAYLOR[..COS_TAYLOR.len() - 1].iter().rev() {
        c = k + r2 * c;
    }
    let (s1, c1) = if q & 1 == 1 { (c, s) } else { (s, c) };
    let sin = if q & 2 == 2 { -s1 } else { s1 };
    let cos = if (q + 1) & 2 == 2 { -c1 } else { c1 };
    (sin, cos)
}

/// A batch's parameter-only constants, lane by lane (padding lanes repeat the
/// last member).
pub struct VehicleLanes<const L: usize> {
    lat: [Lane<L>; 4],
    lon: [Lane<L>; 4],
    ks: [Lane<L>; 4],
    ns: [Lane<L>; 4],
    delta_s: [Lane<L>; 4],
    c_ext: [Lane<L>; 4],
    c_comp: [Lane<L>; 4],
    kt: [Lane<L>; 4],
    nt: [Lane<L>; 4],
    delta_t: [Lane<L>; 4],
    ct: [Lane<L>; 4],
    inv_mu: [Lane<L>; 4],
    road_cos: [Lane<L>; 4],
    road_sin: [Lane<L>; 4],
    /// Reciprocals of the masses and inertias: multiplications in the loop.
    inv_m_s: Lane<L>,
    inv_i_phi: Lane<L>,
    inv_i_theta: Lane<L>,
    g: Lane<L>,
    half_s: Lane<L>,
    a: Lane<L>,
    b: Lane<L>,
    amp: Lane<L>,
    omega: Lane<L>,
    /// 0 for the paper's bilateral tire, 1 when the tire cannot pull.
    unilateral: Lane<L>,
    /// Every lane has the default exponents (1.5 suspension, 1.25 tire).
    default_exponents: bool,
}

fn lanes<const L: usize>(v: &[Vehicle], f: impl Fn(&Vehicle) -> f64) -> Lane<L> {
    std::array::from_fn(|l| f(&v[l.min(v.len() - 1)]))
}

fn corners<const L: usize>(v: &[Vehicle], f: impl Fn(&Vehicle) -> [f64; 4]) -> [Lane<L>; 4] {
    std::array::from_fn(|c| lanes(v, |x| f(x)[c]))
}

impl<const L: usize> VehicleLanes<L> {
    pub fn new(v: &[Vehicle]) -> VehicleLanes<L> {
        VehicleLanes {
            lat: corners(v, |x| x.lat),
            lon: corners(v, |x| x.lon),
            ks: corners(v, |x| x.ks),
            ns: corners(v, |x| x.ns),
            delta_s: corners(v, |x| x.delta_s),
            c_ext: corners(v, |x| x.c_ext),
            c_comp: corners(v, |x| x.c_comp),
            kt: corners(v, |x| x.kt),
            nt: corners(v, |x| x.nt),
            delta_t: corners(v, |x| x.delta_t),
            ct: corners(v, |x| x.ct),
            inv_mu: corners(v, |x| x.mu.map(|m| 1.0 / m)),
            road_cos: corners(v, |x| x.road_cos),
            road_sin: corners(v, |x| x.road_sin),
            inv_m_s: lanes(v, |x| 1.0 / x.params.m_s),
            inv_i_phi: lanes(v, |x| 1.0 / x.params.i_phi),
            inv_i_theta: lanes(v, |x| 1.0 / x.params.i_theta),
            g: lanes(v, |x| x.params.g),
            half_s: lanes(v, |x| x.half_s),
            a: lanes(v, |x| x.params.a),
            b: lanes(v, |x| x.params.b),
            amp: lanes(v, |x| x.amp),
            omega: lanes(v, |x| x.omega),
            unilateral: lanes(v, |x| if x.unilateral { 1.0 } else { 0.0 }),
            default_exponents: v
                .iter()
                .all(|x| x.ns.iter().all(|n| *n == 1.5) && x.nt.iter().all(|n| *n == 1.25)),
        }
    }

    /// The derivative in every lane; `phase` is (sin ωt, cos ωt) per lane. The
    /// lane-wise twin of `Vehicle::derivative`.
    #[inline(always)]
    fn derivative<const DEFAULT_EXPONENTS: bool>(
        &self,
        phase: &(Lane<L>, Lane<L>),
        y: &LaneState<L>,
        dy: &mut LaneState<L>,
    ) {
        for l in 0..L {
            let (sin_phi, cos_phi) = sin_cos(y[1][l]);
            let (sin_theta, cos_theta) = sin_cos(y[2][l]);
            let (s0, c0) = (phase.0[l], phase.1[l]);
            let mut f = [0.0; 4];
            let mut tf = [0.0; 4];
            for c in 0..4 {
                let d =
                    self.lat[c][l] * sin_phi + self.lon[c][l] * sin_theta + y[0][l] - y[3 + c][l];
                let d_dot = self.lat[c][l] * cos_phi * y[8][l]
                    + self.lon[c][l] * cos_theta * y[9][l]
                    + y[7][l]
                    - y[10 + c][l];
                let damping = if d_dot >= 0.0 {
                    self.c_ext[c][l]
                } else {
                    self.c_comp[c][l]
                };
                let x = d - self.delta_s[c][l];
                let spring = if DEFAULT_EXPONENTS {
                    x * x.abs().sqrt()
                } else {
                    signed_pow(x, self.ns[c][l])
                };
                f[c] = self.ks[c][l] * spring + damping * d_dot;
                let r = self.amp[l] * (s0 * self.road_cos[c][l] + c0 * self.road_sin[c][l]);
                let r_dot = self.amp[l]
                    * self.omega[l]
                    * (c0 * self.road_cos[c][l] - s0 * self.road_sin[c][l]);
                let w = y[3 + c][l] - r - self.delta_t[c][l];
                let tire = if DEFAULT_EXPONENTS {
                    w * w.abs().sqrt().sqrt()
                } else {
                    signed_pow(w, self.nt[c][l])
                };
                let force = self.kt[c][l] * tire + self.ct[c][l] * (y[10 + c][l] - r_dot);
                tf[c] = if self.unilateral[l] > 0.5 {
                    force.min(0.0)
                } else {
                    force
                };
            }
            for i in 0..DOF {
                dy[i][l] = y[DOF + i][l];
            }
            dy[7][l] = -(f[0] + f[1] + f[2] + f[3]) * self.inv_m_s[l] - self.g[l];
            dy[8][l] =
                self.half_s[l] * cos_phi * ((-f[0] + f[1]) + (-f[2] + f[3])) * self.inv_i_phi[l];
            dy[9][l] = cos_theta
                * (self.a[l] * (f[0] + f[1]) - self.b[l] * (f[2] + f[3]))
                * self.inv_i_theta[l];
            for c in 0..4 {
                dy[10 + c][l] = (f[c] - tf[c]) * self.inv_mu[c][l] - self.g[l];
            }
        }
    }

    #[inline(always)]
    fn rk4<const D: bool>(
        &self,
        phases: &[(Lane<L>, Lane<L>); 3],
        dt: &Lane<L>,
        y: &mut LaneState<L>,
    ) {
        let mut k = [[[0.0; L]; STATE_LEN]; 4];
        let mut tmp = *y;
        self.derivative::<D>(&phases[0], y, &mut k[0]);
        for (stage, (phase, h)) in [(1, 0.5), (1, 0.5), (2, 1.0)].into_iter().enumerate() {
            for i in 0..STATE_LEN {
                for l in 0..L {
                    tmp[i][l] = y[i][l] + h * dt[l] * k[stage][i][l];
                }
            }
            self.derivative::<D>(&phases[phase], &tmp, &mut k[stage + 1]);
        }
        for i in 0..STATE_LEN {
            for l in 0..L {
                y[i][l] +=
                    dt[l] / 6.0 * (k[0][i][l] + 2.0 * (k[1][i][l] + k[2][i][l]) + k[3][i][l]);
            }
        }
    }

    /// One RK4 step in every lane; `phases` at the step's start, middle and end.
    #[inline(always)]
    pub fn step(&self, phases: &[(Lane<L>, Lane<L>); 3], dt: &Lane<L>, y: &mut LaneState<L>) {
        if self.default_exponents {
            self.rk4::<true>(phases, dt, y)
        } else {
            self.rk4::<false>(phases, dt, y)
        }
    }
}

/// Forcing phases (sin, cos) of each lane at the middle and the end of step
/// `k` of `n` (half-steps 2k+1 and 2k+2); the start of a step is the end of
/// the one before, so the caller carries it rather than computing it again.
#[inline(always)]
pub fn phases_ahead<const L: usize>(k: &[u32; L], n: &[u32; L]) -> [(Lane<L>, Lane<L>); 2] {
    // Plain loops, not `array::from_fn`: everything here must inline into the
    // vector-compiled batch loop.
    let mut out = [([0.0; L], [0.0; L]); 2];
    for (j, (s, c)) in out.iter_mut().enumerate() {
        for l in 0..L {
            let angle = PI * (2 * k[l] + 1 + j as u32) as f64 / n[l] as f64;
            (s[l], c[l]) = sin_cos(angle);
        }
    }
    out
}

/// The forcing phase at the start of every period: (sin 0, cos 0).
pub const PHASE_ZERO: (f64, f64) = (0.0, 1.0);

/// Copies lane `l` out of a lane state.
#[inline(always)]
pub fn lane_of<const L: usize>(y: &LaneState<L>, l: usize) -> State {
    let mut s = [0.0; STATE_LEN];
    for (i, v) in s.iter_mut().enumerate() {
        *v = y[i][l];
    }
    s
}

/// Writes `s` into lane `l`.
#[inline(always)]
pub fn set_lane<const L: usize>(y: &mut LaneState<L>, l: usize, s: &State) {
    for i in 0..STATE_LEN {
        y[i][l] = s[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
