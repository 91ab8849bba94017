use fullcar::analysis::grid::frequency_steps;
use fullcar::analysis::sweep::*;
use fullcar::backend::CpuBackend;
use fullcar::ensemble::*;
use fullcar::model::Params;
#[test]
fn explore() {
    let req = SweepRequest {
        base: Params::default(),
        frequencies: frequency_steps(0.5, 15.0, 0.1).unwrap(),
        directions: vec![Direction::Up, Direction::Down],
        vary: None,
        transient: 10,
        record: 5,
        dt_max: 1e-3,
        min_steps: 100,
    };
    let t = std::time::Instant::now();
    let rows = req
        .run(&mut CpuBackend::new(0).unwrap(), &NoProgress)
        .unwrap();
    eprintln!("took {:?}", t.elapsed());
    let n = req.frequencies.len();
    for i in 0..n {
        let u = &rows[i];
        let d = &rows[2 * n - 1 - i];
        eprintln!(
            "f {:.2} up {:.4} down {:.4} {}",
            u.frequency,
            u.max_abs[0],
            d.max_abs[0],
            if (u.max_abs[0] - d.max_abs[0]).abs() > 0.1 * u.max_abs[0] {
                "<<<"
            } else {
                ""
            }
        );
    }
    for j in detect_jumps(&rows) {
        eprintln!("{j:?}");
    }
}
