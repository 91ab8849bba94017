//! The CPU's f64 peak, measured: independent chains of fused multiply-adds
//! on lane vectors, compiled for the vector unit the engine uses, on every
//! thread at once (so the clock is the one the cores hold when all of them
//! run wide vector code, which a nominal clock from /proc/cpuinfo need not
//! be).

use super::units::VectorUnit;
use super::vector::V;
use std::time::Instant;

/// FMA instructions per chain and thread in one timed run (about 15 ms for
/// twelve AVX-512 chains at two FMAs a cycle and 3.3 GHz).
const FMAS_PER_CHAIN: u64 = 8_000_000;
/// Timed runs; the fastest is kept (a peak is what the machine can do, and
/// interference only ever slows a run).
const RUNS: usize = 3;

/// `CHAINS` independent FMA chains of `L`-lane vectors, `n` FMAs each.
/// Returns a sum of the chains so that none can be left out.
#[inline(always)]
fn chains<const L: usize, const CHAINS: usize>(n: u64, seed: f64) -> f64 {
    let mut acc = [V::<L>::splat(seed); CHAINS];
    for (j, a) in acc.iter_mut().enumerate() {
        a.0[0] += j as f64;
    }
    let (b, c) = (V::splat(0.999_999_9), V::splat(1e-9));
    for _ in 0..n {
        for a in acc.iter_mut() {
            *a = a.mul_add(b, c);
        }
    }
    acc.iter().map(|a| a.0.iter().sum::<f64>()).sum()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
fn chains_avx512(n: u64, seed: f64) -> f64 {
    // 12 registers of 8 lanes: enough chains to cover an FMA's latency on
    // two ports, with registers to spare.
    chains::<8, 12>(n, seed)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn chains_avx2(n: u64, seed: f64) -> f64 {
    // 10 of the 16 ymm registers.
    chains::<4, 10>(n, seed)
}

/// Lanes and chains of the kernel for `unit`, or `None` where there is no
/// FMA instruction to measure (the portable build's `mul_add` is a call).
fn shape(unit: VectorUnit) -> Option<(u64, u64)> {
    match unit {
        VectorUnit::Avx512 => Some((8, 12)),
        VectorUnit::Avx2 => Some((4, 10)),
        VectorUnit::Portable => None,
    }
}

/// Runs the kernel of `unit` once on this thread.
fn kernel(unit: VectorUnit, n: u64, seed: f64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `measured_peak_flops` runs a unit only where `available`.
    unsafe {
        match unit {
            VectorUnit::Avx512 => return chains_avx512(n, seed),
            VectorUnit::Avx2 => return chains_avx2(n, seed),
            VectorUnit::Portable => {}
        }
    }
    let _ = (n, seed);
    unreachable!("no FMA kernel for the portable unit")
}

/// The f64 FLOP rate of `threads` threads running FMA chains on `unit` at
/// once (each FMA two operations per lane), the fastest of a few runs; `None`
/// for a unit this processor lacks or one without an FMA instruction.
pub fn measured_peak_flops(unit: VectorUnit, threads: usize) -> Option<f64> {
    let (lanes, chain_count) = shape(unit)?;
    if !unit.available() || threads == 0 {
        return None;
    }
    let flops_per_thread = (FMAS_PER_CHAIN * chain_count * lanes * 2) as f64;
    let mut best: f64 = 0.0;
    for run in 0..RUNS {
        let rates: Vec<f64> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..threads)
                .map(|t| {
                    s.spawn(move || {
                        let started = Instant::now();
                        let sum = kernel(unit, FMAS_PER_CHAIN, (run + t) as f64);
                        let wall = started.elapsed().as_secs_f64();
                        std::hint::black_box(sum);
                        flops_per_thread / wall
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("FMA thread"))
                .collect()
        });
        best = best.max(rates.iter().sum());
    }
    Some(best)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fma_kernel_computes_its_chains() {
        // One chain of x ↦ 0.9999999·x + 1e-9 from x0, n times, in closed form.
        let n = 1000;
        let (b, c): (f64, f64) = (0.999_999_9, 1e-9);
        let fixed = c / (1.0 - b);
        let one = |x0: f64| fixed + (x0 - fixed) * b.powi(n as i32);
        // Lanes start at the seed, plus j in lane 0 of chain j.
        let expected: f64 = (0..12).map(|j| 7.0 * one(2.0) + one(2.0 + j as f64)).sum();
        let got = chains::<8, 12>(n, 2.0);
        assert!(
            (got - expected).abs() < 1e-9 * expected,
            "{got} vs {expected}"
        );
    }

    #[test]
    fn measured_peak_is_a_plausible_fma_rate() {
        let unit = VectorUnit::detect();
        let Some(peak) = measured_peak_flops(unit, 1) else {
            assert_eq!(unit, VectorUnit::Portable);
            return;
        };
        // One core: above 1 GFLOP/s even on a loaded machine, below what
        // 4 FMA ports at 6 GHz could do (a kernel the compiler had
        // removed would read as far faster).
        let (lanes, _) = shape(unit).unwrap();
        let ceiling = 6e9 * 4.0 * 2.0 * lanes as f64;
        assert!(peak > 1e9 && peak < ceiling, "{peak:e} FLOP/s");
        assert_eq!(measured_peak_flops(VectorUnit::Portable, 1), None);
    }
}
