//! Shared helpers: reference trajectories and small integration drivers.

use fullcar::integrate::{rk4_period, StepGrid};
use fullcar::model::{Params, State, Vehicle};

/// A reference trajectory file from tests/data: times and states.
pub fn load_reference(name: &str) -> (Vec<f64>, Vec<State>) {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let (mut t, mut ys) = (Vec::new(), Vec::new());
    for rec in rdr.records() {
        let rec = rec.unwrap();
        let v: Vec<f64> = rec.iter().map(|x| x.parse().unwrap()).collect();
        t.push(v[0]);
        ys.push(v[1..15].try_into().unwrap());
    }
    (t, ys)
}

/// Parameters from defaults with `(key, value)` overrides.
pub fn params_with(overrides: &[(&str, f64)]) -> Params {
    let mut p = Params::default();
    for (k, v) in overrides {
        p.set(k, &fullcar::model::params::Value::Number(*v))
            .unwrap();
    }
    p
}

/// RK4 over `periods` forcing periods; returns the state at every period end.
pub fn rk4_period_ends(p: &Params, grid: &StepGrid, y0: State, periods: u32) -> Vec<State> {
    let v = Vehicle::new(p);
    let mut y = y0;
    let mut out = vec![y];
    for _ in 0..periods {
        rk4_period(&v, grid, &mut y, |_, _| {});
        out.push(y);
    }
    out
}

/// Largest absolute difference over the seven displacements.
pub fn max_displacement_diff(a: &State, b: &State) -> f64 {
    (0..7).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

/// The model's linear limit: every spring exponent 1 and one damping
/// coefficient per axle (extension = compression), other parameters default.
pub fn linear_params() -> Params {
    Params {
        n_sf: 1.0,
        n_sr: 1.0,
        n_usf: 1.0,
        n_usr: 1.0,
        c_sdf: 1000.0,
        c_sdr: 1000.0,
        ..Params::default()
    }
}

/// A small deterministic generator (xorshift64*), for random states.
pub struct Rng(pub u64);

impl Rng {
    /// Uniform on [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform on [-a, a].
    pub fn within(&mut self, a: f64) -> f64 {
        a * (2.0 * self.unit() - 1.0)
    }
}
