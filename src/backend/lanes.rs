//! The CPU backend's inner engine: members integrated `LANES` at a time as
//! lane vectors ([`V`]), the right-hand side of `model::rhs` written once more
//! in vector form (held to the scalar model by tests). Parameter-only
//! quantities are lane constants; the road input is computed once per
//! distinct forcing phase of a step; the RK4 increments are accumulated as
//! the stages come, so no stage derivative is kept.

// Lane loops index several arrays by the same lane; iterator chains would
// hide that and have, in this code, kept the compiler from vectorising.
#![allow(clippy::needless_range_loop)]

use super::vector::{signed_pow_1_25_each, sin_cos_v, unrolled, Mask, V};
use crate::model::rhs::signed_pow;
use crate::model::{State, Vehicle, DOF, STATE_LEN};

/// Members per full batch: eight f64 lanes fill an AVX-512 register (two AVX2
/// ones). Every function here is generic over the lane count `L`; a batch of
/// one lane does exactly the same arithmetic per member, so results never
/// depend on how members were grouped.
pub const LANES: usize = 8;
pub type LaneState<const L: usize> = [V<L>; STATE_LEN];
/// The second half of a state's derivative; the first half is the state's
/// own rates.
pub type Accelerations<const L: usize> = [V<L>; DOF];

/// Component `i` of the derivative at `y`, whose accelerations are `a`.
#[inline(always)]
fn slope<const L: usize>(y: &LaneState<L>, a: &Accelerations<L>, i: usize) -> V<L> {
    if i < DOF {
        y[DOF + i]
    } else {
        a[i - DOF]
    }
}

/// A batch's parameter-only constants, lane by lane (padding lanes repeat the
/// last member). Levers follow `Vehicle`: ±s/2 left/right, −a front, +b rear.
pub struct VehicleLanes<const L: usize> {
    half_s: V<L>,
    a: V<L>,
    b: V<L>,
    ks: [V<L>; 4],
    ns: [V<L>; 4],
    delta_s: [V<L>; 4],
    c_ext: [V<L>; 4],
    c_comp: [V<L>; 4],
    kt: [V<L>; 4],
    nt: [V<L>; 4],
    delta_t: [V<L>; 4],
    ct: [V<L>; 4],
    inv_mu: [V<L>; 4],
    /// A·cos and A·sin of each corner's phase offset, and the same times
    /// c_t·ω.
    amp_cos: [V<L>; 4],
    amp_sin: [V<L>; 4],
    ct_rate_cos: [V<L>; 4],
    ct_rate_sin: [V<L>; 4],
    inv_m_s: V<L>,
    minus_g: V<L>,
    /// (s/2)/I_φ, a/I_θ and b/I_θ.
    roll_gain: V<L>,
    pitch_gain_f: V<L>,
    pitch_gain_r: V<L>,
    /// The largest tire force: 0 where the tire cannot pull, +∞ otherwise.
    tire_cap: V<L>,
    /// Every lane has the default exponents (1.5 suspension, 1.25 tire).
    default_exponents: bool,
}

/// What the road contributes under each wheel at one forcing phase: its
/// displacement plus the tire's static deflection (r + δ_t), and minus the
/// tire damping times its rate (−c_t·ṙ), so each right-hand side subtracts
/// and multiplies neither.
pub struct Road<const L: usize> {
    r_delta: [V<L>; 4],
    minus_ct_r_dot: [V<L>; 4],
}

/// What the ride meter reads in every lane ([`VehicleLanes::meter_parts`]).
pub struct MeterParts<const L: usize> {
    /// sin φ.
    pub sin_phi: V<L>,
    /// cos φ.
    pub cos_phi: V<L>,
    /// sin θ.
    pub sin_theta: V<L>,
    /// cos θ.
    pub cos_theta: V<L>,
    /// Suspension deflection Δ of each corner.
    pub travel: [V<L>; 4],
    /// Tire force T of each corner.
    pub tire: [V<L>; 4],
}

/// Sine and cosine of the body's roll and pitch in every lane.
#[derive(Clone, Copy)]
struct BodyTrig<const L: usize> {
    sin_phi: V<L>,
    cos_phi: V<L>,
    sin_theta: V<L>,
    cos_theta: V<L>,
}

/// A batch's step size and the fractions RK4 uses of it.
pub struct StepSizes<const L: usize> {
    full: V<L>,
    half: V<L>,
    third: V<L>,
    sixth: V<L>,
}

impl<const L: usize> StepSizes<L> {
    pub fn new(dt: &[f64; L]) -> StepSizes<L> {
        let full = V(*dt);
        StepSizes {
            full,
            half: full * V::splat(0.5),
            third: full * V::splat(1.0 / 3.0),
            sixth: full * V::splat(1.0 / 6.0),
        }
    }
}

fn lanes<const L: usize>(v: &[Vehicle], f: impl Fn(&Vehicle) -> f64) -> V<L> {
    let mut out = [0.0; L];
    for (l, x) in out.iter_mut().enumerate() {
        *x = f(&v[l.min(v.len() - 1)]);
    }
    V(out)
}

fn corners<const L: usize>(v: &[Vehicle], f: impl Fn(&Vehicle) -> [f64; 4]) -> [V<L>; 4] {
    let mut out = [V::ZERO; 4];
    for (c, x) in out.iter_mut().enumerate() {
        *x = lanes(v, |m| f(m)[c]);
    }
    out
}

impl<const L: usize> VehicleLanes<L> {
    pub fn new(v: &[Vehicle]) -> VehicleLanes<L> {
        let p = |x: &Vehicle| x.params;
        VehicleLanes {
            half_s: lanes(v, |x| x.half_s),
            a: lanes(v, |x| p(x).a),
            b: lanes(v, |x| p(x).b),
            ks: corners(v, |x| x.ks),
            ns: corners(v, |x| x.ns),
            delta_s: corners(v, |x| x.delta_s),
            c_ext: corners(v, |x| x.c_ext),
            c_comp: corners(v, |x| x.c_comp),
            kt: corners(v, |x| x.kt),
            nt: corners(v, |x| x.nt),
            delta_t: corners(v, |x| x.delta_t),
            ct: corners(v, |x| x.ct),
            inv_mu: corners(v, |x| x.inv_mu),
            amp_cos: corners(v, |x| x.amp_cos),
            amp_sin: corners(v, |x| x.amp_sin),
            ct_rate_cos: corners(v, |x| {
                std::array::from_fn(|c| x.ct[c] * x.amp * x.omega * x.road_cos[c])
            }),
            ct_rate_sin: corners(v, |x| {
                std::array::from_fn(|c| x.ct[c] * x.amp * x.omega * x.road_sin[c])
            }),
            inv_m_s: lanes(v, |x| x.gains[0]),
            minus_g: lanes(v, |x| -p(x).g),
            roll_gain: lanes(v, |x| x.gains[1]),
            pitch_gain_f: lanes(v, |x| x.gains[2]),
            pitch_gain_r: lanes(v, |x| x.gains[3]),
            tire_cap: lanes(v, |x| if x.unilateral { 0.0 } else { f64::INFINITY }),
            default_exponents: v.iter().all(Vehicle::default_exponents),
        }
    }

    /// What the ride meter reads at state `y` on `road`, in every lane: the
    /// body's sines and cosines, the suspension deflections Δ (as
    /// `Vehicle::deflections`) and the tire forces T.
    #[inline(always)]
    pub fn meter_parts(&self, road: &Road<L>, y: &LaneState<L>) -> MeterParts<L> {
        let (sin_phi, cos_phi) = sin_cos_v(y[1]);
        let (sin_theta, cos_theta) = sin_cos_v(y[2]);
        let roll = self.half_s * sin_phi;
        let side = [roll, -roll];
        let pitch = [-(self.a * sin_theta), self.b * sin_theta];
        let mut travel = [V::ZERO; 4];
        unrolled!(c in [0, 1, 2, 3] {
            travel[c] = side[c % 2] + pitch[c / 2] + y[0] - y[3 + c];
        });
        let tire = if self.default_exponents {
            self.tires::<true>(road, y)
        } else {
            self.tires::<false>(road, y)
        };
        MeterParts {
            sin_phi,
            cos_phi,
            sin_theta,
            cos_theta,
            travel,
            tire,
        }
    }

    /// What a road of heights `r` and rates `r_dot` (corner by corner, lane
    /// by lane) contributes under each wheel: any road, not only the
    /// sinusoid of [`VehicleLanes::road`].
    #[inline(always)]
    pub fn road_of(&self, r: &[[f64; L]; 4], r_dot: &[[f64; L]; 4]) -> Road<L> {
        let mut road = Road {
            r_delta: [V::ZERO; 4],
            minus_ct_r_dot: [V::ZERO; 4],
        };
        unrolled!(c in [0, 1, 2, 3] {
            road.r_delta[c] = V(r[c]) + self.delta_t[c];
            road.minus_ct_r_dot[c] = -(self.ct[c] * V(r_dot[c]));
        });
        road
    }

    /// What the road contributes under each wheel at forcing phase (sin ωt,
    /// cos ωt).
    #[inline(always)]
    pub fn road(&self, (s0, c0): &(V<L>, V<L>)) -> Road<L> {
        let mut road = Road {
            r_delta: [V::ZERO; 4],
            minus_ct_r_dot: [V::ZERO; 4],
        };
        unrolled!(c in [0, 1, 2, 3] {
            road.r_delta[c] = s0.mul_add(self.amp_cos[c], c0.mul_add(self.amp_sin[c], self.delta_t[c]));
            road.minus_ct_r_dot[c] = s0.mul_add(self.ct_rate_sin[c], -(*c0 * self.ct_rate_cos[c]));
        });
        road
    }

    /// Suspension forces F of every corner (the twin of
    /// `Vehicle::suspension_forces`).
    #[inline(always)]
    fn suspension<const DEFAULT_EXPONENTS: bool>(
        &self,
        trig: &BodyTrig<L>,
        y: &LaneState<L>,
    ) -> [V<L>; 4] {
        let BodyTrig {
            sin_phi,
            cos_phi,
            sin_theta,
            cos_theta,
        } = *trig;
        let roll = self.half_s * sin_phi;
        let roll_rate = self.half_s * cos_phi * y[8];
        let pitch = [-(self.a * sin_theta), self.b * sin_theta];
        let pitch_rate = [-(self.a * cos_theta * y[9]), self.b * cos_theta * y[9]];
        let side = [roll, -roll];
        let side_rate = [roll_rate, -roll_rate];
        let mut f = [V::ZERO; 4];
        unrolled!(c in [0, 1, 2, 3] {
            let d = side[c % 2] + pitch[c / 2] + y[0] - y[3 + c];
            let d_dot = side_rate[c % 2] + pitch_rate[c / 2] + y[7] - y[10 + c];
            let damping = V::select(&d_dot.non_negative(), self.c_ext[c], self.c_comp[c]);
            let x = d - self.delta_s[c];
            let spring = if DEFAULT_EXPONENTS {
                x * x.abs().sqrt()
            } else {
                x.each(self.ns[c], signed_pow)
            };
            f[c] = self.ks[c].mul_add(spring, damping * d_dot);
        });
        f
    }

    /// Tire forces T of every corner (the twin of `Vehicle::tire_forces`).
    #[inline(always)]
    fn tires<const DEFAULT_EXPONENTS: bool>(&self, road: &Road<L>, y: &LaneState<L>) -> [V<L>; 4] {
        let mut spring = [[0.0; L]; 4];
        unrolled!(c in [0, 1, 2, 3] {
            let w = y[3 + c] - road.r_delta[c];
            spring[c] = if DEFAULT_EXPONENTS {
                w.0
            } else {
                w.each(self.nt[c], signed_pow).0
            };
        });
        if DEFAULT_EXPONENTS {
            signed_pow_1_25_each(spring.as_flattened_mut());
        }
        let mut tf = [V::ZERO; 4];
        unrolled!(c in [0, 1, 2, 3] {
            let damping = self.ct[c].mul_add(y[10 + c], road.minus_ct_r_dot[c]);
            tf[c] = self.kt[c]
                .mul_add(V(spring[c]), damping)
                .min_with(self.tire_cap);
        });
        tf
    }

    /// The derivative in every lane (the twin of `Vehicle::derivative`).
    #[inline(always)]
    pub fn derivative<const D: bool>(&self, road: &Road<L>, y: &LaneState<L>) -> Accelerations<L> {
        let (sin_phi, cos_phi) = sin_cos_v(y[1]);
        let (sin_theta, cos_theta) = sin_cos_v(y[2]);
        let trig = BodyTrig {
            sin_phi,
            cos_phi,
            sin_theta,
            cos_theta,
        };
        let f = self.suspension::<D>(&trig, y);
        let tf = self.tires::<D>(road, y);
        let mut dv = [V::ZERO; DOF];
        let total = f[0] + f[1] + f[2] + f[3];
        dv[0] = (-total).mul_add(self.inv_m_s, self.minus_g);
        dv[1] = cos_phi * self.roll_gain * ((f[1] - f[0]) + (f[3] - f[2]));
        let front = f[0] + f[1];
        let rear = f[2] + f[3];
        dv[2] = cos_theta * front.mul_add(self.pitch_gain_f, -(self.pitch_gain_r * rear));
        unrolled!(c in [0, 1, 2, 3] {
            dv[3 + c] = (f[c] - tf[c]).mul_add(self.inv_mu[c], self.minus_g);
        });
        dv
    }

    /// One RK4 step from the accelerations `a` at its start (the rest of
    /// the derivative there is the state's rates); `roads` at its middle
    /// and end.
    #[inline(always)]
    fn rk4_from<U: Unit, const D: bool>(
        &self,
        a: &Accelerations<L>,
        [middle, end]: [&Road<L>; 2],
        h: &StepSizes<L>,
        y: &mut LaneState<L>,
    ) {
        let mut inc = [V::ZERO; STATE_LEN];
        let mut tmp = [V::ZERO; STATE_LEN];
        unrolled!(i in [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13] {
            let k = slope(y, a, i);
            inc[i] = h.sixth * k;
            tmp[i] = k.mul_add(h.half, y[i]);
        });
        let a = U::derivative::<L, D>(self, middle, &tmp);
        let mut next = [V::ZERO; STATE_LEN];
        unrolled!(i in [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13] {
            let k = slope(&tmp, &a, i);
            inc[i] = k.mul_add(h.third, inc[i]);
            next[i] = k.mul_add(h.half, y[i]);
        });
        let a = U::derivative::<L, D>(self, middle, &next);
        unrolled!(i in [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13] {
            let k = slope(&next, &a, i);
            inc[i] = k.mul_add(h.third, inc[i]);
            tmp[i] = k.mul_add(h.full, y[i]);
        });
        let a = U::derivative::<L, D>(self, end, &tmp);
        unrolled!(i in [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13] {
            let k = slope(&tmp, &a, i);
            y[i] = y[i] + k.mul_add(h.sixth, inc[i]);
        });
    }

    /// One RK4 step in every lane; `roads` at the step's start, middle and end.
    #[inline(always)]
    pub fn step<U: Unit>(&self, roads: &[Road<L>; 3], h: &StepSizes<L>, y: &mut LaneState<L>) {
        let [start, middle, end] = roads;
        if self.default_exponents {
            let a = U::derivative::<L, true>(self, start, y);
            self.rk4_from::<U, true>(&a, [middle, end], h, y)
        } else {
            let a = U::derivative::<L, false>(self, start, y);
            self.rk4_from::<U, false>(&a, [middle, end], h, y)
        }
    }

    /// One RK4 step in every lane from the accelerations `a` at its start
    /// (as [`VehicleLanes::accelerations`] gave them at the last step's
    /// end, so a ride evaluates them once a step); `roads` at its middle
    /// and end.
    #[inline(always)]
    pub fn step_from<U: Unit>(
        &self,
        a: &Accelerations<L>,
        roads: [&Road<L>; 2],
        h: &StepSizes<L>,
        y: &mut LaneState<L>,
    ) {
        if self.default_exponents {
            self.rk4_from::<U, true>(a, roads, h, y)
        } else {
            self.rk4_from::<U, false>(a, roads, h, y)
        }
    }

    /// The accelerations in every lane on `road` at `y`, by the unit's
    /// compiled right-hand side.
    #[inline(always)]
    pub fn accelerations<U: Unit>(&self, road: &Road<L>, y: &LaneState<L>) -> Accelerations<L> {
        if self.default_exponents {
            U::derivative::<L, true>(self, road, y)
        } else {
            U::derivative::<L, false>(self, road, y)
        }
    }
}

/// Forcing phases (sin, cos) of each lane at the middle and the end of step
/// `k` (half-steps 2k+1 and 2k+2 of a period of `π/half_step` half-steps).
/// The start of a step is the end of the one before, so the caller carries
/// it; the end comes from the step index; the middle is the start turned by
/// one half-step (`turn`: its sine and cosine), which errs by an ulp or two
/// and never accumulates, as each step starts from a phase computed from
/// its index.
#[inline(always)]
pub fn phases_ahead<const L: usize>(
    k: &[u32; L],
    half_step: &V<L>,
    start: &(V<L>, V<L>),
    turn: &(V<L>, V<L>),
) -> [(V<L>, V<L>); 2] {
    let mut twice_k = V::ZERO;
    for l in 0..L {
        twice_k.0[l] = 2.0 * k[l] as f64;
    }
    let (s, c) = *start;
    let (sd, cd) = *turn;
    let middle = (s.mul_add(cd, c * sd), c.mul_add(cd, -(s * sd)));
    let end = (twice_k + V::splat(2.0)) * *half_step;
    [middle, sin_cos_v(end)]
}

/// The forcing phase at the start of every period: (sin 0, cos 0).
pub const PHASE_ZERO: (f64, f64) = (0.0, 1.0);

/// Copies lane `l` out of a lane state.
#[inline(always)]
pub fn lane_of<const L: usize>(y: &LaneState<L>, l: usize) -> State {
    let mut s = [0.0; STATE_LEN];
    for (i, v) in s.iter_mut().enumerate() {
        *v = y[i].0[l];
    }
    s
}

/// Writes `s` into lane `l`.
#[inline(always)]
pub fn set_lane<const L: usize>(y: &mut LaneState<L>, l: usize, s: &State) {
    for i in 0..STATE_LEN {
        y[i].0[l] = s[i];
    }
}

/// Sets or clears lane `l` of a mask.
#[inline(always)]
pub fn set_mask<const L: usize>(m: &mut Mask<L>, l: usize, on: bool) {
    m[l] = if on { u64::MAX } else { 0 };
}

/// The right-hand side as compiled for one vector unit (the units are in
/// `backend::units`, which compiles [`VehicleLanes::derivative`] and the
/// batch loop with each unit's processor features).
pub trait Unit: Sized {
    /// [`VehicleLanes::derivative`], compiled for this unit.
    fn derivative<const L: usize, const D: bool>(
        v: &VehicleLanes<L>,
        road: &Road<L>,
        y: &LaneState<L>,
    ) -> Accelerations<L>;
}
