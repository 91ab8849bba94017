//! Bad analysis flags, grids and shards through the real binary: refused
//! with a message naming the value, before any work, with nothing written.

use super::cli_common::{check_refused, fullcar, p};

#[test]
fn bad_analysis_flags_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = p(dir.path(), "x.csv");
    let o: &str = &out;
    let sweep =
        |extra: &[&'static str]| -> Vec<&str> { [&["sweep", "--out", o][..], extra].concat() };
    let bif = |extra: &[&'static str]| -> Vec<&str> {
        [&["bifurcation", "--out", o][..], extra].concat()
    };
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (sweep(&["--from", "5", "--to", "1"]), &["reversed"]),
        (
            sweep(&["--from", "1", "--to", "2", "--step", "5"]),
            &["step 5"],
        ),
        (
            sweep(&["--from", "1", "--to", "2", "--step", "0"]),
            &["step 0"],
        ),
        (sweep(&["--from", "0", "--to", "2"]), &["--from"]),
        (
            sweep(&["--from", "1", "--to", "1"]),
            &["must be above --from"],
        ),
        (sweep(&["--vary", "d_n=1:0:3"]), &["reversed"]),
        (sweep(&["--vary", "dn=0:1:3"]), &["dn", "d_n"]),
        (sweep(&["--vary", "d_n=0:1:0"]), &["count 0"]),
        (sweep(&["--vary", "d_n=0:1"]), &["FROM:TO:COUNT"]),
        (sweep(&["--vary", "frequency=1:2:3"]), &["sweep's own axis"]),
        (sweep(&["--max-periods", "0"]), &["--max-periods"]),
        (
            sweep(&["--max-periods", "5"]),
            &["--max-periods 5", "first test"],
        ),
        (bif(&["--max-periods", "50"]), &["--max-periods 50"]),
        (
            sweep(&["--from", "1", "--to", "2", "--step", "1e-9"]),
            &["more than"],
        ),
        (sweep(&["--vary", "d_n=0:1:99999999999"]), &["more than"]),
        (bif(&["--count", "0"]), &["--count = 0"]),
        (bif(&["--param", "damping"]), &["damping"]),
        (bif(&["--from", "2", "--to", "1"]), &["reversed"]),
        (bif(&["--from", "-1", "--to", "1"]), &["d_n", "-1"]),
        (bif(&["--points", "0"]), &["--points"]),
        (
            bif(&["--count", "1000000", "--points", "100000"]),
            &["would be about", "free", "fewer --points"],
        ),
        (
            vec![
                "basin",
                "--x",
                "z_s:0:1:3000",
                "--y",
                "theta:0:1:3000",
                "--points",
                "1000",
                "--out",
                o,
            ],
            &["needs about", "available"],
        ),
        (vec!["poincare", "--points", "0", "--out", o], &["--points"]),
        (
            vec!["poincare", "--frequency", "-3", "--out", o],
            &["frequency"],
        ),
    ];
    check_refused(dir.path(), &cases);
}

#[test]
fn bad_grids_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = p(dir.path(), "x.csv");
    let o: &str = &out;
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (vec!["basin", "--x", "z_s:1:0:5", "--out", o], &["reversed"]),
        (vec!["basin", "--x", "z_s:0:1:0", "--out", o], &["count 0"]),
        (
            vec!["basin", "--x", "z_q:0:1:3", "--out", o],
            &["z_q", "z_s"],
        ),
        (
            vec!["basin", "--x", "z_s:0:1", "--out", o],
            &["STATE:FROM:TO:N"],
        ),
        (
            vec!["basin", "--x", "z_s:0:1:3", "--y", "z_s:0:1:3", "--out", o],
            &["both"],
        ),
        (
            vec!["chaos-map", "--x", "dn:0:1:3", "--out", o],
            &["dn", "d_n"],
        ),
        (
            vec!["chaos-map", "--y", "d_n:1:1:3", "--out", o],
            &["empty"],
        ),
        (
            vec!["chaos-map", "--x", "frequency:-1:2:3", "--out", o],
            &["frequency", "-1"],
        ),
        (
            vec![
                "chaos-map",
                "--x",
                "d_n:0.5:1:3",
                "--y",
                "d_n:0.5:1:3",
                "--out",
                o,
            ],
            &["both"],
        ),
    ];
    check_refused(dir.path(), &cases);
}

#[test]
fn bad_shards_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = p(dir.path(), "x.csv");
    for (args, needle) in [
        (vec!["chaos-map", "--shard", "0/3", "--out", &out], "K/N"),
        (
            vec![
                "chaos-map",
                "--x",
                "frequency:1:2:2",
                "--y",
                "d_n:1:2:1",
                "--shard",
                "1/5",
                "--out",
                &out,
            ],
            "cannot be split",
        ),
        (
            vec![
                "bifurcation",
                "--shard",
                "1/2",
                "--continuation",
                "up",
                "--out",
                &out,
            ],
            "--continuation",
        ),
        (
            vec!["sweep", "--shard", "1/2", "--plot", "x.png", "--out", &out],
            "--plot",
        ),
    ] {
        let o = fullcar().args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && stderr.contains(needle),
            "{args:?}: {stderr}"
        );
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{args:?} wrote a file"
        );
    }
}

#[test]
fn a_checkpoint_of_another_run_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let ckpt = p(dir.path(), "run.ckpt");
    let other = fullcar::output::record::Identity::new(
        "chaos-map",
        serde_json::json!({ "x": "frequency:1:2:2" }),
    );
    let header =
        serde_json::json!({ "format": fullcar::output::record::FORMAT, "identity": other });
    std::fs::write(&ckpt, format!("{header}\n")).unwrap();
    let out = fullcar()
        .args([
            "bifurcation",
            "--count",
            "3",
            "--points",
            "2",
            "--transient",
            "1",
            "--out",
            &p(dir.path(), "b.csv"),
            "--checkpoint",
            &ckpt,
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success()
            && stderr.contains("another run: command: \"bifurcation\" here, \"chaos-map\" there"),
        "{stderr}"
    );
}

/// `fullcar bench` refuses sizes, periods and repeat counts it cannot time.
#[test]
fn bench_refuses_what_it_cannot_time() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("b.json");
    let json = json.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (
            vec!["bench", "--repeat", "0", "--json", json],
            &["--repeat = 0"],
        ),
        (
            vec!["bench", "--periods", "0", "--json", json],
            &["--periods = 0"],
        ),
        (
            vec!["bench", "--members", "16,0", "--json", json],
            &["--members"],
        ),
    ];
    check_refused(dir.path(), &cases);
}

#[test]
fn orbit_refuses_what_it_cannot_shoot() {
    let dir = tempfile::tempdir().unwrap();
    let out = p(dir.path(), "o.json");
    check_refused(
        dir.path(),
        &[
            (vec!["orbit", "--period", "0", "--out", &out], &["--period"]),
            (
                vec!["orbit", "--period", "4000000000", "--out", &out],
                &["--period 4000000000", "32 periods"],
            ),
            (
                vec!["orbit", "--out", &p(dir.path(), "o.csv")],
                &["--out", ".json"],
            ),
            (
                vec![
                    "orbit",
                    "--frequency",
                    "3.4",
                    "--max-iterations",
                    "3",
                    "--out",
                    &out,
                ],
                &["did not converge in 3 iterations", "residual went from"],
            ),
        ],
    );
}

#[test]
fn the_spectrum_refuses_the_gpu_and_stray_trace_flags() {
    let dir = tempfile::tempdir().unwrap();
    check_refused(
        dir.path(),
        &[
            (
                vec!["lyapunov", "--spectrum", "--backend", "gpu"],
                &["f64 CPU reference"],
            ),
            (
                vec!["lyapunov", "--trace", &p(dir.path(), "t.csv")],
                &["--spectrum"],
            ),
            (
                vec!["lyapunov", "--spectrum", "--spectrum-periods", "0"],
                &["--spectrum-periods"],
            ),
        ],
    );
}

#[test]
fn sweep_panels_are_displacements_of_a_figure() {
    let dir = tempfile::tempdir().unwrap();
    let (out, png) = (p(dir.path(), "s.csv"), p(dir.path(), "s.png"));
    let line = |vars: &str, plot: bool| {
        let mut v: Vec<String> = "sweep --from 3 --to 3.2 --step 0.1 --vars"
            .split(' ')
            .map(String::from)
            .collect();
        v.extend([vars.to_string(), "--out".into(), out.clone()]);
        if plot {
            v.extend(["--plot".to_string(), png.clone()]);
        }
        v
    };
    let cases = [
        (line("thta", true), vec!["thta", "theta"]),
        (line("z_s_dot", true), vec!["not rates"]),
        (line("z_s", false), vec!["--vars", "--plot"]),
        (
            [line("z_s", true), vec!["--size".into(), "10x10".into()]].concat(),
            vec!["--size 10x10", "200 to 20000"],
        ),
        (
            [line("z_s", true), vec!["--size".into(), "big".into()]].concat(),
            vec!["--size big", "WIDTHxHEIGHT"],
        ),
        (
            [line("z_s", true), vec!["--dpi".into(), "5".into()]].concat(),
            vec!["--dpi 5", "25 to 1200"],
        ),
    ];
    let refused: Vec<(Vec<&str>, &[&str])> = cases
        .iter()
        .map(|(v, says)| (v.iter().map(String::as_str).collect(), says.as_slice()))
        .collect();
    check_refused(dir.path(), &refused);
}

#[test]
fn continue_refuses_bad_ranges_and_keys() {
    let dir = tempfile::tempdir().unwrap();
    let out = p(dir.path(), "b.csv");
    check_refused(
        dir.path(),
        &[
            (
                vec!["continue", "--from", "4", "--to", "4", "--out", &out],
                &["--from 4", "--to 4", "different"],
            ),
            (
                vec![
                    "continue", "--param", "dn", "--from", "0.5", "--to", "1", "--out", &out,
                ],
                &["--param", "d_n"],
            ),
            (
                vec![
                    "continue", "--from", "1", "--to", "2", "--ds-max", "0", "--out", &out,
                ],
                &["--ds-max"],
            ),
            (
                vec![
                    "continue", "--param", "d_n", "--from", "-1", "--to", "1", "--out", &out,
                ],
                &["--from/--to", "d_n"],
            ),
            (
                vec![
                    "continue",
                    "--from",
                    "3",
                    "--to",
                    "4",
                    "--vary",
                    "frequency=1:2:3",
                    "--out",
                    &out,
                ],
                &["--vary frequency", "another key"],
            ),
            (
                vec![
                    "continue",
                    "--from",
                    "3",
                    "--to",
                    "4",
                    "--vary",
                    "d_n=-1:1:3",
                    "--out",
                    &out,
                ],
                &["--vary", "d_n"],
            ),
            (
                vec![
                    "continue",
                    "--from",
                    "3",
                    "--to",
                    "4",
                    "--backend",
                    "cpu",
                    "--out",
                    &out,
                ],
                &["--backend", "continue --vary"],
            ),
            (
                vec![
                    "continue",
                    "--from",
                    "3",
                    "--to",
                    "4",
                    "--vary",
                    "d_n=1:1.1:2",
                    "--backend",
                    "gpu",
                    "--precision",
                    "f32",
                    "--out",
                    &out,
                ],
                &["f64"],
            ),
        ],
    );
}

#[test]
fn a_flag_of_another_command_points_there() {
    let out = fullcar()
        .args(["sweep", "--dt-max", "1e-3", "--frequency", "3"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("`--frequency` is an option of") && stderr.contains("`poincare`"),
        "{stderr}"
    );
    assert!(stderr.contains("not of `sweep`"), "{stderr}");
}
