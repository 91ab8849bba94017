//! Largest Lyapunov exponents: the generic method on the Lorenz system, the
//! vehicle's linear limit against eigenvalues, the signs of periodic and
//! chaotic cases, and the GPU against the CPU.

use super::gpu_common::gpu;
use fullcar::backend::CpuBackend;
use fullcar::ensemble::{
    Backend, EnsembleResult, Initial, NoProgress, PerPeriod, Precision, Schedule, Stage,
};
use fullcar::integrate::lyapunov::{largest_lyapunov, Estimate};
use fullcar::integrate::Ode;
use fullcar::model::{Params, State};
use nalgebra::DMatrix;

/// Lorenz (σ = 10, ρ = 28, β = 8/3): largest exponent 0.9056 within 2%.
const LORENZ_EXPONENT: f64 = 0.9056;
const LORENZ_TOL: f64 = 0.02;
/// The linear vehicle's exponent against the slowest decay rate, relative.
const LINEAR_TOL: f64 = 0.02;
/// GPU f32 against CPU f64 on chaotic members, relative.
const GPU_CHAOTIC_TOL: f64 = 0.10;

struct Lorenz;

impl Ode<3> for Lorenz {
    fn rhs(&self, _t: f64, y: &[f64; 3], dy: &mut [f64; 3]) {
        dy[0] = 10.0 * (y[1] - y[0]);
        dy[1] = y[0] * (28.0 - y[2]) - y[1];
        dy[2] = y[0] * y[1] - 8.0 / 3.0 * y[2];
    }
}

#[test]
fn lorenz_largest_exponent() {
    let e = largest_lyapunov(&Lorenz, [1.0, 1.0, 1.0], 0.005, 20, 100, 20_000, 1e-8);
    let rel = (e.value - LORENZ_EXPONENT).abs() / LORENZ_EXPONENT;
    assert!(rel < LORENZ_TOL, "Lorenz exponent {e:?}");
    assert!(e.converged() && e.se < 0.02, "{e:?}");
}

fn lyapunov_stage(params: Vec<Params>, transient: u32, recorded: u32) -> Stage {
    let n = params.len();
    Stage::new(
        params,
        Initial::Given(vec![[0.0; 14] as State; n]),
        Schedule {
            transient,
            recorded,
            ..Schedule::default()
        },
        PerPeriod {
            lyapunov: true,
            ..Default::default()
        },
    )
}

fn cpu(stage: &Stage) -> EnsembleResult {
    CpuBackend::new(0).unwrap().run(stage, &NoProgress).unwrap()
}

/// Member `m`'s exponent (1/s) from a result's growth record.
fn exponent(r: &EnsembleResult, stage: &Stage, m: usize) -> Estimate {
    r.growth_series(m).estimate(stage.params[m].period())
}

/// Slowest decay rate max Re(λ) of the linearised first-order system.
fn slowest_decay(p: &Params) -> f64 {
    let h = p.s / 2.0;
    let lat = [h, -h, h, -h];
    let lon = [-p.a, -p.a, p.b, p.b];
    let ks = [p.k_sf, p.k_sf, p.k_sr, p.k_sr];
    let cs = [p.c_suf, p.c_suf, p.c_sur, p.c_sur].map(|c| c * p.d_n);
    let kt = [p.k_usf, p.k_usf, p.k_usr, p.k_usr];
    let ct = [p.c_usf, p.c_usf, p.c_usr, p.c_usr].map(|c| c * p.d_n);
    let m = [p.m_s, p.i_phi, p.i_theta, p.m_uf, p.m_uf, p.m_ur, p.m_ur];
    let (mut k, mut c) = (DMatrix::<f64>::zeros(7, 7), DMatrix::<f64>::zeros(7, 7));
    for corner in 0..4 {
        let mut g = [0.0; 7];
        g[0] = 1.0;
        g[1] = lat[corner];
        g[2] = lon[corner];
        g[3 + corner] = -1.0;
        for i in 0..7 {
            for j in 0..7 {
                k[(i, j)] += ks[corner] * g[i] * g[j];
                c[(i, j)] += cs[corner] * g[i] * g[j];
            }
        }
        k[(3 + corner, 3 + corner)] += kt[corner];
        c[(3 + corner, 3 + corner)] += ct[corner];
    }
    let mut a = DMatrix::<f64>::zeros(14, 14);
    for i in 0..7 {
        a[(i, 7 + i)] = 1.0;
        for j in 0..7 {
            a[(7 + i, j)] = -k[(i, j)] / m[i];
            a[(7 + i, 7 + j)] = -c[(i, j)] / m[i];
        }
    }
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn linear_damped_exponent_is_the_slowest_decay_rate() {
    let p = Params {
        amplitude: 0.0,
        frequency: 1.0,
        ..super::common::linear_params()
    };
    let expected = slowest_decay(&p);
    assert!(expected < 0.0);
    let stage = lyapunov_stage(vec![p], 20, 200);
    let e = exponent(&cpu(&stage), &stage, 0);
    let rel = (e.value - expected).abs() / expected.abs();
    assert!(
        rel < LINEAR_TOL,
        "exponent {e:?} vs max Re(eigenvalue) {expected}"
    );
}

#[test]
fn periodic_case_is_negative_and_the_papers_chaos_positive() {
    let periodic = Params {
        frequency: 1.0,
        ..Params::default()
    };
    let chaotic = Params {
        frequency: 3.4,
        ..Params::default()
    };
    let stage = lyapunov_stage(vec![periodic, chaotic], 100, 3000);
    let r = cpu(&stage);
    let (p, c) = (exponent(&r, &stage, 0), exponent(&r, &stage, 1));
    assert!(p.value < -3.0 * p.se && p.value < 0.0, "1 Hz: {p:?}");
    assert!(c.value > 3.0 * c.se && c.value > 0.0, "3.4 Hz: {c:?}");
}

/// The batch-means standard error is honest: over independent initial
/// states on the 3.4 Hz attractor, the spread of the exponents is about the
/// error each run reports (the per-period error overstated it three- to
/// fourfold, measured), within a factor of two.
#[test]
fn the_exponents_error_matches_the_spread_of_independent_runs() {
    const RUNS: usize = 10;
    let chaotic = Params {
        frequency: 3.4,
        ..Params::default()
    };
    let mut stage = lyapunov_stage(vec![chaotic; RUNS], 200, 2000);
    stage.initial = Initial::Given(
        (0..RUNS)
            .map(|k| {
                let mut y = [0.0; 14];
                y[0] = 0.013 * k as f64;
                y[9] = 0.05 * k as f64;
                y
            })
            .collect(),
    );
    let r = cpu(&stage);
    let e: Vec<Estimate> = (0..RUNS).map(|m| exponent(&r, &stage, m)).collect();
    let mean = e.iter().map(|x| x.value).sum::<f64>() / RUNS as f64;
    let spread =
        (e.iter().map(|x| (x.value - mean).powi(2)).sum::<f64>() / (RUNS - 1) as f64).sqrt();
    let reported = e.iter().map(|x| x.se).sum::<f64>() / RUNS as f64;
    assert!(
        reported > spread / 2.0 && reported < spread * 2.0,
        "reported {reported:.4} vs spread {spread:.4} of {e:?}"
    );
    assert!(mean > 0.1, "3.4 Hz is chaotic: {mean}");
}

#[test]
fn gpu_exponents_agree_with_cpu() {
    let Some(mut g) = gpu(Precision::F32) else {
        return;
    };
    // A finite-time exponent of a chaotic member scatters by about 16% over
    // 1000 periods (measured), and f32 and f64 follow different trajectories
    // on the same attractor; so chaotic sets are compared by the mean over 12
    // initial states of 3000 periods each (pooled standard error about 2.5%).
    let sets = [(2.0, 1.0, 4), (3.4, 1.0, 12), (3.4, 0.6, 12)];
    let mut params = Vec::new();
    let mut initial = Vec::new();
    for (f, d_n, count) in sets {
        for k in 0..count {
            params.push(Params {
                frequency: f,
                d_n,
                ..Params::default()
            });
            let mut y = [0.0; 14];
            y[0] = 0.01 * k as f64;
            y[3] = -0.004 * k as f64;
            initial.push(y);
        }
    }
    let mut stage = lyapunov_stage(params, 100, 3000);
    stage.initial = Initial::Given(initial);
    let a = cpu(&stage);
    let b = g.run(&stage, &NoProgress).unwrap();
    let values = |r: &EnsembleResult| -> Vec<f64> {
        (0..r.len()).map(|m| exponent(r, &stage, m).value).collect()
    };
    let (la, lb) = (values(&a), values(&b));
    let mut first = 0;
    for (f, d_n, count) in sets {
        let members = first..first + count;
        for m in members.clone() {
            let (x, y) = (la[m], lb[m]);
            assert_eq!(
                x.signum(),
                y.signum(),
                "member {m} (f {f}, d_n {d_n}): cpu {x} gpu {y}"
            );
        }
        let mean = |v: &[f64]| v[members.clone()].iter().sum::<f64>() / count as f64;
        let (x, y) = (mean(&la), mean(&lb));
        if x > 0.0 {
            let rel = (x - y).abs() / x;
            assert!(
                rel < GPU_CHAOTIC_TOL,
                "f {f}, d_n {d_n}: mean exponent cpu {x} gpu {y} ({rel:.3})"
            );
        }
        first += count;
    }
}

/// A periodic verdict's exponent is the orbit's own, not an average over
/// the transient before it: at 3.4 Hz, D_N 0.35 settles on period 1 after
/// a short transient and D_N 0.425 and 0.45 after a chaotic one (1,000 to
/// 4,400 periods, measured); each member's exponent agrees with the
/// largest Floquet exponent ln|μ|/(kT) of the orbit Newton shooting finds
/// where the member ended, within three of its standard errors and the
/// resolution, and its sign is negative. Before, D_N 0.45 said period-1
/// with an exponent of +0.355 ± 0.050 1/s (the orbit's is −0.17), and D_N
/// 0.35 −0.109 ± 0.0045 against −0.134.
#[test]
fn a_periodic_verdicts_exponent_is_its_orbits_floquet_exponent() {
    use fullcar::analysis::chaos::{exponent_of, policy, MAX_PERIODS};
    use fullcar::analysis::orbit::OrbitRequest;
    use fullcar::analysis::verdict::{Class, Sign, EXPONENT_RESOLUTION};
    use fullcar::analysis::Steps;
    for d_n in [0.35, 0.425, 0.45] {
        let p = Params {
            frequency: 3.4,
            d_n,
            ..Params::default()
        };
        let rule = policy(Steps::default(), MAX_PERIODS);
        let mut cpu = CpuBackend::new(0).unwrap();
        let cell = exponent_of(&mut cpu, p, [0.0; 14], &rule, &NoProgress).unwrap();
        let Class::Periodic(k) = cell.class else {
            panic!("D_N {d_n}: {cell:?}");
        };
        let e = cell.exponent.expect("an exponent");
        let orbit = OrbitRequest {
            params: p,
            initial: [0.0; 14],
            steps: Steps::default().with_transient(cell.periods),
            period: k as u32,
            max_iterations: 40,
        }
        .run()
        .unwrap();
        let floquet = orbit.multipliers[0].modulus.ln() / (k as f64 * p.period());
        assert!(
            (e.value - floquet).abs() <= 3.0 * e.se + EXPONENT_RESOLUTION,
            "D_N {d_n}: {:.4} ± {:.4} against the orbit's {floquet:.4}",
            e.value,
            e.se
        );
        assert_eq!(cell.sign(), Sign::Negative, "D_N {d_n}: {e:?}");
    }
}
