//! The f64 right-hand side of MODEL.md's equations of motion. Everything that
//! depends only on the parameters is computed once in [`Vehicle::new`]; the
//! WGSL twin in `shaders/model.wgsl` follows this file line by line.

use super::params::{Params, TireContact};
use super::state::{State, DOF};
use crate::integrate::Ode;
use std::f64::consts::PI;

/// Corner order everywhere: front-left, front-right, rear-left, rear-right.
pub const CORNERS: [&str; 4] = ["fl", "fr", "rl", "rr"];

/// `sgn(d)·|d|^n` with exact fast paths for the exponents the model uses.
#[inline(always)]
pub fn signed_pow(d: f64, n: f64) -> f64 {
    if n == 1.5 {
        d * d.abs().sqrt()
    } else if n == 1.25 {
        d * d.abs().sqrt().sqrt()
    } else if n == 1.0 {
        d
    } else {
        d.signum() * d.abs().powf(n)
    }
}

/// The parameter set with every parameter-only quantity precomputed: per-corner
/// spring factors 100^(n-1)·k, static deflections, damping times D_N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vehicle {
    /// The parameter set it was built from.
    pub params: Params,
    /// Half the track width s/2, and the lateral lever of each corner: +s/2
    /// on the left, −s/2 on the right.
    pub half_s: f64,
    /// Lateral lever of each corner (m).
    pub lat: [f64; 4],
    /// Longitudinal lever: −a at the front, +b at the rear.
    pub lon: [f64; 4],
    /// Suspension spring 100^(n−1)·k, exponent n, static deflection δ.
    pub ks: [f64; 4],
    /// Suspension spring exponent n of each corner.
    pub ns: [f64; 4],
    /// Static suspension deflection δ of each corner (m).
    pub delta_s: [f64; 4],
    /// Damping D_N·c in extension and in compression.
    pub c_ext: [f64; 4],
    /// Damping in compression.
    pub c_comp: [f64; 4],
    /// Tire spring 100^(n−1)·k, exponent, static deflection, damping D_N·c.
    pub kt: [f64; 4],
    /// Tire spring exponent.
    pub nt: [f64; 4],
    /// Static tire deflection (m).
    pub delta_t: [f64; 4],
    /// Tire damping D_N·c.
    pub ct: [f64; 4],
    /// Unsprung mass of each corner.
    pub mu: [f64; 4],
    /// Road: amplitude A, angular frequency ω, and cos/sin of each corner's phase offset.
    pub amp: f64,
    /// Road angular frequency ω = 2πf (rad/s).
    pub omega: f64,
    /// cos of each corner's road phase offset.
    pub road_cos: [f64; 4],
    /// sin of each corner's road phase offset.
    pub road_sin: [f64; 4],
    /// The derived quantities the vector and GPU engines multiply by instead
    /// of dividing (formed here once, in f64, for both): 1/μ of each wheel.
    pub inv_mu: [f64; 4],
    /// The body's gains 1/m_s, (s/2)/I_φ, a/I_θ, b/I_θ.
    pub gains: [f64; 4],
    /// A·cos of each corner's road phase offset.
    pub amp_cos: [f64; 4],
    /// A·sin of each corner's road phase offset.
    pub amp_sin: [f64; 4],
    /// A·ω·cos of each corner's offset (the road rate's terms).
    pub rate_cos: [f64; 4],
    /// A·ω·sin of each corner's offset.
    pub rate_sin: [f64; 4],
    /// The tire leaves the road when its deflection would go negative (see `tire_contact`).
    pub unilateral: bool,
}

fn static_deflection(weight: f64, k_eff: f64, n: f64) -> f64 {
    (weight / k_eff).powf(1.0 / n)
}

impl Vehicle {
    /// Precomputes everything the right-hand side needs from a parameter set.
    pub fn new(p: &Params) -> Vehicle {
        let front_share = p.m_s * p.b / (2.0 * (p.a + p.b));
        let rear_share = p.m_s * p.a / (2.0 * (p.a + p.b));
        let ksf = 100f64.powf(p.n_sf - 1.0) * p.k_sf;
        let ksr = 100f64.powf(p.n_sr - 1.0) * p.k_sr;
        let ktf = 100f64.powf(p.n_usf - 1.0) * p.k_usf;
        let ktr = 100f64.powf(p.n_usr - 1.0) * p.k_usr;
        let dsf = static_deflection(front_share * p.g, ksf, p.n_sf);
        let dsr = static_deflection(rear_share * p.g, ksr, p.n_sr);
        let dtf = static_deflection(p.g * (front_share + p.m_uf), ktf, p.n_usf);
        let dtr = static_deflection(p.g * (rear_share + p.m_ur), ktr, p.n_usr);
        let (alpha, beta) = (p.alpha.to_radians(), p.beta.to_radians());
        // r_fl = A sin(ωt+β), r_fr = A sin(ωt), r_rl = A sin(ωt+α+β), r_rr = A sin(ωt+α)
        let offsets = [beta, 0.0, alpha + beta, alpha];
        let h = p.s / 2.0;
        let fr = |f: f64, r: f64| [f, f, r, r];
        let (amp, omega) = (p.amplitude, 2.0 * PI * p.frequency);
        let (road_cos, road_sin) = (offsets.map(f64::cos), offsets.map(f64::sin));
        let mu = fr(p.m_uf, p.m_ur);
        Vehicle {
            params: *p,
            half_s: h,
            lat: [h, -h, h, -h],
            lon: [-p.a, -p.a, p.b, p.b],
            ks: fr(ksf, ksr),
            ns: fr(p.n_sf, p.n_sr),
            delta_s: fr(dsf, dsr),
            c_ext: fr(p.d_n * p.c_suf, p.d_n * p.c_sur),
            c_comp: fr(p.d_n * p.c_sdf, p.d_n * p.c_sdr),
            kt: fr(ktf, ktr),
            nt: fr(p.n_usf, p.n_usr),
            delta_t: fr(dtf, dtr),
            ct: fr(p.d_n * p.c_usf, p.d_n * p.c_usr),
            mu,
            amp,
            omega,
            road_cos,
            road_sin,
            inv_mu: mu.map(|m| 1.0 / m),
            gains: [1.0 / p.m_s, h / p.i_phi, p.a / p.i_theta, p.b / p.i_theta],
            amp_cos: road_cos.map(|c| amp * c),
            amp_sin: road_sin.map(|s| amp * s),
            rate_cos: road_cos.map(|c| amp * omega * c),
            rate_sin: road_sin.map(|s| amp * omega * s),
            unilateral: p.tire_contact == TireContact::Unilateral,
        }
    }

    /// Whether every corner has the model's default exponents (1.5 for the
    /// suspension, 1.25 for the tire), the ones the engines specialise for.
    pub fn default_exponents(&self) -> bool {
        self.ns.iter().all(|n| *n == 1.5) && self.nt.iter().all(|n| *n == 1.25)
    }

    /// Suspension deflection Δ and its rate for every corner.
    #[inline(always)]
    pub fn deflections(&self, trig: &BodyTrig, y: &State) -> ([f64; 4], [f64; 4]) {
        let mut d = [0.0; 4];
        let mut d_dot = [0.0; 4];
        for c in 0..4 {
            d[c] = self.lat[c] * trig.sin_phi + self.lon[c] * trig.sin_theta + y[0] - y[3 + c];
            d_dot[c] =
                self.lat[c] * trig.cos_phi * y[8] + self.lon[c] * trig.cos_theta * y[9] + y[7]
                    - y[10 + c];
        }
        (d, d_dot)
    }

    /// Suspension forces F (positive pulls body down, wheel up).
    #[inline(always)]
    pub fn suspension_forces(&self, trig: &BodyTrig, y: &State) -> [f64; 4] {
        let (d, d_dot) = self.deflections(trig, y);
        self.suspension_forces_of(&d, &d_dot)
    }

    /// Suspension forces F from the deflections and their rates.
    #[inline(always)]
    pub fn suspension_forces_of(&self, d: &[f64; 4], d_dot: &[f64; 4]) -> [f64; 4] {
        let mut f = [0.0; 4];
        for c in 0..4 {
            let damping = if d_dot[c] >= 0.0 {
                self.c_ext[c]
            } else {
                self.c_comp[c]
            };
            f[c] = self.ks[c] * signed_pow(d[c] - self.delta_s[c], self.ns[c]) + damping * d_dot[c];
        }
        f
    }

    /// (sin ωt, cos ωt): the forcing phase at time `t`.
    #[inline(always)]
    pub fn road_phase(&self, t: f64) -> (f64, f64) {
        (self.omega * t).sin_cos()
    }

    /// Road displacement and rate under each wheel at forcing phase `(s0, c0)`.
    #[inline(always)]
    pub fn road(&self, (s0, c0): (f64, f64)) -> ([f64; 4], [f64; 4]) {
        let mut r = [0.0; 4];
        let mut r_dot = [0.0; 4];
        for c in 0..4 {
            r[c] = self.amp * (s0 * self.road_cos[c] + c0 * self.road_sin[c]);
            r_dot[c] = self.amp * self.omega * (c0 * self.road_cos[c] - s0 * self.road_sin[c]);
        }
        (r, r_dot)
    }

    /// Tire forces T (positive pulls the wheel down) at forcing phase `phase`.
    #[inline(always)]
    pub fn tire_forces(&self, phase: (f64, f64), y: &State) -> [f64; 4] {
        let (r, r_dot) = self.road(phase);
        self.tire_forces_on(&r, &r_dot, y)
    }

    /// Tire forces T on a road of heights `r` and rates `r_dot` under the wheels.
    #[inline(always)]
    pub fn tire_forces_on(&self, r: &[f64; 4], r_dot: &[f64; 4], y: &State) -> [f64; 4] {
        let mut tf = [0.0; 4];
        for c in 0..4 {
            let spring = self.kt[c] * signed_pow(y[3 + c] - r[c] - self.delta_t[c], self.nt[c]);
            let force = spring + self.ct[c] * (y[10 + c] - r_dot[c]);
            tf[c] = if self.unilateral {
                force.min(0.0)
            } else {
                force
            };
        }
        tf
    }

    /// The state derivative: MODEL.md's equations of motion.
    #[inline(always)]
    pub fn derivative(&self, t: f64, y: &State, dy: &mut State) {
        let (r, r_dot) = self.road(self.road_phase(t));
        self.derivative_on(&r, &r_dot, y, dy);
    }

    /// The state derivative on a road of heights `r` and rates `r_dot`
    /// under the wheels (any road: [`super::road::RoadInput::wheels`]);
    /// returns the suspension and tire forces it used.
    #[inline(always)]
    pub fn derivative_on(
        &self,
        r: &[f64; 4],
        r_dot: &[f64; 4],
        y: &State,
        dy: &mut State,
    ) -> ([f64; 4], [f64; 4]) {
        let trig = BodyTrig::of(y);
        let f = self.suspension_forces(&trig, y);
        let tf = self.tire_forces_on(r, r_dot, y);
        self.accelerations(&trig, &f, &tf, y, dy);
        (f, tf)
    }

    /// The state derivative from the body's trig and the forces: the rates
    /// the state holds, and the accelerations the forces give.
    #[inline(always)]
    pub fn accelerations(
        &self,
        trig: &BodyTrig,
        f: &[f64; 4],
        tf: &[f64; 4],
        y: &State,
        dy: &mut State,
    ) {
        let p = &self.params;
        dy[..DOF].copy_from_slice(&y[DOF..]);
        dy[7] = -(f[0] + f[1] + f[2] + f[3]) / p.m_s - p.g;
        dy[8] = self.half_s * trig.cos_phi * ((-f[0] + f[1]) + (-f[2] + f[3])) / p.i_phi;
        dy[9] = trig.cos_theta * (p.a * (f[0] + f[1]) - p.b * (f[2] + f[3])) / p.i_theta;
        for c in 0..4 {
            dy[10 + c] = (f[c] - tf[c]) / self.mu[c] - p.g;
        }
    }

    /// The static load each tire carries (N): its share of the body's
    /// weight and its wheel's.
    pub fn static_loads(&self) -> [f64; 4] {
        let p = &self.params;
        let front = p.m_s * p.b / (2.0 * (p.a + p.b));
        let rear = p.m_s * p.a / (2.0 * (p.a + p.b));
        let share = [front, front, rear, rear];
        std::array::from_fn(|c| p.g * (share[c] + self.mu[c]))
    }
}

/// What the car feels at one instant, beside its state (`simulate --derived`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derived {
    /// The road height under each wheel (m).
    pub road: [f64; 4],
    /// The body's accelerations z̈_s (m/s²), φ̈ and θ̈ (rad/s²).
    pub accel: [f64; 3],
    /// The suspension forces F (N, positive pulls the body down).
    pub suspension: [f64; 4],
    /// The tire loads −T (N, positive pushes the wheel up; 0 or less: off the ground).
    pub tire_load: [f64; 4],
}

impl Vehicle {
    /// [`Derived`] at state `y` on a road of heights `r` and rates `r_dot`.
    pub fn derived(&self, r: &[f64; 4], r_dot: &[f64; 4], y: &State) -> Derived {
        let mut dy = [0.0; 14];
        let (f, tf) = self.derivative_on(r, r_dot, y, &mut dy);
        Derived {
            road: *r,
            accel: [dy[7], dy[8], dy[9]],
            suspension: f,
            tire_load: tf.map(|t| -t),
        }
    }
}

/// Sine and cosine of the body's roll and pitch, computed once per evaluation.
#[derive(Debug, Clone, Copy)]
pub struct BodyTrig {
    /// sin φ (roll).
    pub sin_phi: f64,
    /// cos φ.
    pub cos_phi: f64,
    /// sin θ (pitch).
    pub sin_theta: f64,
    /// cos θ.
    pub cos_theta: f64,
}

impl BodyTrig {
    /// The sines and cosines of state `y`'s roll and pitch.
    #[inline(always)]
    pub fn of(y: &State) -> BodyTrig {
        let (sin_phi, cos_phi) = y[1].sin_cos();
        let (sin_theta, cos_theta) = y[2].sin_cos();
        BodyTrig {
            sin_phi,
            cos_phi,
            sin_theta,
            cos_theta,
        }
    }
}

impl Ode<14> for Vehicle {
    #[inline(always)]
    fn rhs(&self, t: f64, y: &State, dy: &mut State) {
        self.derivative(t, y, dy)
    }
}

impl Vehicle {
    /// Total mechanical energy relative to static equilibrium: kinetic energy,
    /// spring potentials and gravity (exact invariant when damping and A are 0).
    pub fn energy(&self, y: &State) -> f64 {
        let p = &self.params;
        let mut kinetic = p.m_s * y[7] * y[7] + p.i_phi * y[8] * y[8] + p.i_theta * y[9] * y[9];
        for c in 0..4 {
            kinetic += self.mu[c] * y[10 + c] * y[10 + c];
        }
        let potential_of = |k: f64, n: f64, d: f64| k * d.abs().powf(n + 1.0) / (n + 1.0);
        let (d, _) = self.deflections(&BodyTrig::of(y), y);
        let mut potential = p.m_s * p.g * y[0];
        for c in 0..4 {
            potential += potential_of(self.ks[c], self.ns[c], d[c] - self.delta_s[c])
                - potential_of(self.ks[c], self.ns[c], -self.delta_s[c]);
            potential += potential_of(self.kt[c], self.nt[c], y[3 + c] - self.delta_t[c])
                - potential_of(self.kt[c], self.nt[c], -self.delta_t[c]);
            potential += self.mu[c] * p.g * y[3 + c];
        }
        0.5 * kinetic + potential
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unilateral_tire_never_pulls() {
        let mut p = Params {
            amplitude: 0.0,
            ..Default::default()
        };
        let mut y = [0.0; 14];
        y[3] = 0.05; // front-left wheel 5 cm up, beyond the 2 cm static tire deflection
        let bilateral = Vehicle::new(&p).tire_forces((0.0, 1.0), &y);
        p.tire_contact = TireContact::Unilateral;
        let unilateral = Vehicle::new(&p).tire_forces((0.0, 1.0), &y);
        assert!(bilateral[0] > 0.0, "bilateral tire pulls: {}", bilateral[0]);
        assert_eq!(unilateral[0], 0.0);
        assert_eq!(
            unilateral[1], bilateral[1],
            "wheels on the road are unaffected"
        );
    }

    #[test]
    fn zero_state_is_an_equilibrium() {
        let p = Params {
            amplitude: 0.0,
            ..Default::default()
        };
        let mut dy = [1.0; 14];
        Vehicle::new(&p).derivative(0.3, &[0.0; 14], &mut dy);
        assert!(dy.iter().all(|d| d.abs() < 1e-12), "{dy:?}");
    }
}
