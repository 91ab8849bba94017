//! The analytic Jacobian ∂f/∂y of the right-hand side [`Vehicle::derivative`]:
//! the tangent dynamics that periodic-orbit shooting and Floquet multipliers
//! rest on. Written term by term from the same forces (suspension power law
//! and the damper the right-hand side chose, tire power law with the
//! unilateral gate), for any exponents; held against central finite
//! differences at random states and against exp(A·T) at the equilibrium.
//!
//! Where the right-hand side is not differentiable — a damper at zero
//! deflection rate, a unilateral tire at zero force, a power law of exponent
//! below 1 at zero deflection — the Jacobian is the one-sided derivative of
//! the branch the right-hand side evaluates there.

use super::rhs::{BodyTrig, Vehicle};
use super::state::{State, DOF, STATE_LEN};

/// A 14 × 14 Jacobian, row-major: `j[i][k]` = ∂(dy_i)/∂y_k.
pub type Jacobian = [[f64; STATE_LEN]; STATE_LEN];

/// d/dw of sign(w)·|w|^n: n·|w|^(n−1) (1 for n = 1; 0 at w = 0 for n > 1).
pub fn signed_pow_slope(w: f64, n: f64) -> f64 {
    if n == 1.0 {
        1.0
    } else if w == 0.0 {
        if n > 1.0 {
            0.0
        } else {
            f64::INFINITY
        }
    } else {
        n * w.abs().powf(n - 1.0)
    }
}

impl Vehicle {
    /// ∂f/∂y at time `t` and state `y`.
    pub fn jacobian(&self, t: f64, y: &State) -> Jacobian {
        let mut dy = [0.0; STATE_LEN];
        self.derivative_and_jacobian(t, y, &mut dy)
    }

    /// The derivative at (`t`, `y`) into `dy`, and ∂f/∂y there, from one
    /// evaluation of what they share (the forcing phase and road, the
    /// body's sines and cosines, the deflections and the forces): the
    /// values [`Vehicle::derivative`] and [`Vehicle::jacobian`] give apart.
    #[inline(always)]
    pub fn derivative_and_jacobian(&self, t: f64, y: &State, dy: &mut State) -> Jacobian {
        let p = &self.params;
        let (r, r_dot) = self.road(self.road_phase(t));
        let trig = BodyTrig::of(y);
        let (d, d_dot) = self.deflections(&trig, y);
        let f = self.suspension_forces_of(&d, &d_dot);
        let tf = self.tire_forces_on(&r, &r_dot, y);
        self.accelerations(&trig, &f, &tf, y, dy);
        let mut j = [[0.0; STATE_LEN]; STATE_LEN];
        for (i, row) in j.iter_mut().enumerate().take(DOF) {
            row[DOF + i] = 1.0;
        }
        let df = self.suspension_gradients(&trig, y, &d, &d_dot);
        let dt = self.tire_gradients(&r, &r_dot, y);
        for k in 0..STATE_LEN {
            let sum: f64 = (0..4).map(|c| df[c][k]).sum();
            j[7][k] = -sum / p.m_s;
            let roll = (-df[0][k] + df[1][k]) + (-df[2][k] + df[3][k]);
            j[8][k] = self.half_s * trig.cos_phi * roll / p.i_phi;
            let pitch = p.a * (df[0][k] + df[1][k]) - p.b * (df[2][k] + df[3][k]);
            j[9][k] = trig.cos_theta * pitch / p.i_theta;
            for c in 0..4 {
                j[10 + c][k] = (df[c][k] - dt[c][k]) / self.mu[c];
            }
        }
        // The roll and pitch rows' own angle, through cos φ and cos θ.
        let roll_sum = (-f[0] + f[1]) + (-f[2] + f[3]);
        j[8][1] -= self.half_s * trig.sin_phi * roll_sum / p.i_phi;
        let pitch_sum = p.a * (f[0] + f[1]) - p.b * (f[2] + f[3]);
        j[9][2] -= trig.sin_theta * pitch_sum / p.i_theta;
        j
    }

    /// ∂F_c/∂y for each corner's suspension force F_c, at deflections `d`
    /// and rates `d_dot`.
    #[inline(always)]
    fn suspension_gradients(
        &self,
        trig: &BodyTrig,
        y: &State,
        d: &[f64; 4],
        d_dot: &[f64; 4],
    ) -> [State; 4] {
        let mut g = [[0.0; STATE_LEN]; 4];
        for (c, gc) in g.iter_mut().enumerate() {
            let spring = self.ks[c] * signed_pow_slope(d[c] - self.delta_s[c], self.ns[c]);
            let damping = if d_dot[c] >= 0.0 {
                self.c_ext[c]
            } else {
                self.c_comp[c]
            };
            // Δ = lat·sin φ + lon·sin θ + z_s − z_u; Δ̇ its rate.
            let (lat, lon) = (self.lat[c], self.lon[c]);
            gc[0] = spring;
            gc[1] = spring * lat * trig.cos_phi - damping * lat * trig.sin_phi * y[8];
            gc[2] = spring * lon * trig.cos_theta - damping * lon * trig.sin_theta * y[9];
            gc[3 + c] = -spring;
            gc[7] = damping;
            gc[8] = damping * lat * trig.cos_phi;
            gc[9] = damping * lon * trig.cos_theta;
            gc[10 + c] = -damping;
        }
        g
    }

    /// ∂T_c/∂y for each corner's tire force T_c on the road `r`, `r_dot`.
    #[inline(always)]
    fn tire_gradients(&self, r: &[f64; 4], r_dot: &[f64; 4], y: &State) -> [State; 4] {
        let mut g = [[0.0; STATE_LEN]; 4];
        for (c, gc) in g.iter_mut().enumerate() {
            let w = y[3 + c] - r[c] - self.delta_t[c];
            let force = self.kt[c] * super::rhs::signed_pow(w, self.nt[c])
                + self.ct[c] * (y[10 + c] - r_dot[c]);
            if self.unilateral && force > 0.0 {
                continue; // the tire has left the road: no force, no slope
            }
            gc[3 + c] = self.kt[c] * signed_pow_slope(w, self.nt[c]);
            gc[10 + c] = self.ct[c];
        }
        g
    }
}

/// The vehicle's tangent: the Jacobian of [`Vehicle::derivative`] and its
/// product with a tangent frame.
impl crate::integrate::tangent::TangentOde<14> for Vehicle {
    fn jacobian(&self, t: f64, y: &State) -> Jacobian {
        Vehicle::jacobian(self, t, y)
    }

    /// One evaluation of the derivative and the Jacobian together; the
    /// product's rows 0–6 are rows 7–13 of `m` (the Jacobian's first seven
    /// rows are unit rows: the same bits as the general product, 0 + 1·x).
    #[inline(always)]
    fn rhs_and_tangent(&self, t: f64, y: &State, dy: &mut State, m: &Jacobian, out: &mut Jacobian) {
        let j = self.derivative_and_jacobian(t, y, dy);
        for i in 0..DOF {
            out[i] = m[DOF + i].map(|x| 0.0 + x);
        }
        for i in DOF..2 * DOF {
            let row = &mut out[i];
            *row = [0.0; 2 * DOF];
            for (k, &jik) in j[i].iter().enumerate() {
                if jik != 0.0 {
                    for (o, mk) in row.iter_mut().zip(&m[k]) {
                        *o += jik * mk;
                    }
                }
            }
        }
    }
}

/// `a · b` for 14 × 14 matrices.
pub fn mat_mul(a: &Jacobian, b: &Jacobian) -> Jacobian {
    let mut out = [[0.0; STATE_LEN]; STATE_LEN];
    for (i, row) in out.iter_mut().enumerate() {
        for (k, &aik) in a[i].iter().enumerate() {
            if aik != 0.0 {
                for (o, bkj) in row.iter_mut().zip(&b[k]) {
                    *o += aik * bkj;
                }
            }
        }
    }
    out
}

/// The identity matrix.
pub fn identity() -> Jacobian {
    let mut m = [[0.0; STATE_LEN]; STATE_LEN];
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_law_slopes() {
        assert_eq!(signed_pow_slope(0.3, 1.0), 1.0);
        assert_eq!(signed_pow_slope(0.0, 1.5), 0.0);
        assert!((signed_pow_slope(-0.04, 1.5) - 1.5 * 0.2).abs() < 1e-15);
        assert!((signed_pow_slope(0.0016, 1.25) - 1.25 * 0.2).abs() < 1e-15);
    }

    #[test]
    fn products_with_the_identity() {
        let mut a = identity();
        a[3][5] = 2.0;
        assert_eq!(mat_mul(&a, &identity()), a);
        assert_eq!(mat_mul(&identity(), &a), a);
        assert_eq!(mat_mul(&a, &a)[3][5], 4.0);
    }
}
