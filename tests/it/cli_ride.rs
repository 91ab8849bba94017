//! `fullcar ride` and `simulate` on roads through the real binary: the
//! tidy table and its groups, the figures, Parquet, the config's `[road]`,
//! and refusals that name the offending value.

use crate::cli_common::{check_figure, fullcar, ok, p, read_csv};
use std::path::Path;

#[test]
fn a_ride_writes_a_row_per_member_and_the_groups_beside() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (out, png) = (p(d, "r.csv"), p(d, "r.png"));
    let said = ok(&[
        "ride",
        "--road",
        "iso8608",
        "--class",
        "D",
        "--speed",
        "10:20:2",
        "--realizations",
        "2",
        "--vary",
        "d_n=0.8:1.2:2",
        "--max-time",
        "20",
        "--out",
        &out,
        "--plot",
        &png,
    ]);
    let (header, rows) = read_csv(Path::new(&out));
    assert_eq!(rows.len(), 2 * 2 * 2, "speeds × realizations × values");
    for col in [
        "speed",
        "realization",
        "seed",
        "d_n",
        "wk_seat",
        "vdv_seat",
        "travel_max_rr",
        "off_ground_fl",
        "rel_se",
        "status",
    ] {
        assert!(
            header.iter().any(|h| h == col),
            "no column {col}: {header:?}"
        );
    }
    let at = |name: &str| header.iter().position(|h| h == name).unwrap();
    assert!(rows.iter().all(|r| r[at("status")] == "ok"));
    assert!(rows
        .iter()
        .all(|r| r[at("wk_seat")].parse::<f64>().unwrap() > 0.0));
    // Both realizations are driven at both speeds: the seeds repeat.
    let seeds: Vec<&str> = rows.iter().map(|r| r[at("seed")].as_str()).collect();
    assert_eq!(seeds, ["0", "0", "1", "1", "0", "0", "1", "1"]);
    let (sh, groups) = read_csv(&d.join("r.summary.csv"));
    assert_eq!(groups.len(), 4);
    let comfort = sh.iter().position(|h| h == "comfort").unwrap();
    assert!(
        groups.iter().all(|g| g[comfort].contains("uncomfortable")),
        "{groups:?}"
    );
    assert!(said.contains("seat a_w = "), "{said}");
    check_figure(Path::new(&png), (1400, 900));
    check_figure(&d.join("r.map.png"), (900, 800));
    assert!(d.join("r.run.json").exists());
}

#[test]
fn a_ride_table_round_trips_through_parquet_and_a_bump_is_one_event() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let args = [
        "ride",
        "--road",
        "bump",
        "--bump-height",
        "0.05",
        "--speed",
        "5:10:2",
    ];
    let (csv, pq) = (p(d, "b.csv"), p(d, "b.parquet"));
    ok(&[&args[..], &["--out", &csv]].concat());
    ok(&[&args[..], &["--format", "parquet", "--out", &pq]].concat());
    let want = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(
        fullcar::output::parquet::parquet_to_csv(Path::new(&pq)).unwrap(),
        want
    );
    let (sh, groups) = read_csv(&d.join("b.summary.csv"));
    let comfort = sh.iter().position(|h| h == "comfort").unwrap();
    assert!(groups.iter().all(|g| g[comfort] == "single event"));
}

#[test]
fn simulate_drives_any_road_and_writes_what_the_car_feels() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = p(d, "s.csv");
    ok(&[
        "simulate",
        "--road",
        "sine-speed",
        "--wavelength",
        "5",
        "--speed",
        "12",
        "--duration",
        "2",
        "--every",
        "10",
        "--derived",
        "--out",
        &out,
    ]);
    let (header, rows) = read_csv(Path::new(&out));
    assert_eq!(rows.len(), 201);
    let at = |name: &str| header.iter().position(|h| h == name).unwrap();
    // The front right wheel's road: A sin(2π x/λ), x = 12 t.
    for r in &rows {
        let t: f64 = r[at("t")].parse().unwrap();
        let road: f64 = r[at("road_fr")].parse().unwrap();
        let want = 0.08 * (2.0 * std::f64::consts::PI * 12.0 * t / 5.0).sin();
        assert!((road - want).abs() < 1e-12, "t = {t}");
    }
    assert!(header.iter().any(|h| h == "tire_load_rl"));
    // The sine road's derived columns come from its own sinusoid.
    ok(&["simulate", "--periods", "2", "--derived", "--out", &out]);
    let (header, _) = read_csv(Path::new(&out));
    assert!(header.iter().any(|h| h == "z_s_ddot"));
    // A measured profile, from a config file's [road].
    let profile = p(d, "road.csv");
    let mut text = String::from("distance,left,right\n");
    for i in 0..400 {
        let x = i as f64 * 0.1;
        text += &format!(
            "{x},{},{}\n",
            0.01 * (x * 0.7).sin(),
            0.01 * (x * 0.9).cos()
        );
    }
    std::fs::write(&profile, text).unwrap();
    let cfg = p(d, "car.toml");
    std::fs::write(
        &cfg,
        format!("d_n = 1.2\n[road]\nkind = \"profile\"\nprofile = \"{profile}\"\nspeed = 10\n"),
    )
    .unwrap();
    let said = ok(&[
        "simulate",
        "--config",
        &cfg,
        "--duration",
        "100",
        "--every",
        "100",
        "--out",
        &out,
    ]);
    assert!(said.contains("where the profile ends"), "{said}");
    let (_, rows) = read_csv(Path::new(&out));
    // 39.9 m of profile, the front wheels starting a wheelbase in: 3.68 s.
    assert!((rows.len() as i64 - 37).abs() <= 1, "{} rows", rows.len());
}

#[test]
fn ride_and_road_refusals_name_the_value() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = p(d, "x.csv");
    let good = p(d, "good.toml");
    std::fs::write(&good, "[road]\nkind = \"iso8608\"\n").unwrap();
    let ride = |extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = ["ride", "--out", &out]
            .iter()
            .map(|s| s.to_string())
            .collect();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (ride(&["--road", "sine"]), vec!["sine-speed"]),
        (ride(&["--road", "gravel"]), vec!["gravel"]),
        (
            ride(&["--road", "bump", "--realizations", "3"]),
            vec!["--realizations 3", "same every time"],
        ),
        (
            ride(&["--road", "bump", "--class", "C"]),
            vec!["--class", "bump"],
        ),
        (ride(&["--class", "Q"]), vec!["`Q`"]),
        (ride(&["--coherence", "1.5"]), vec!["coherence", "1.5"]),
        (ride(&["--speed", "-3"]), vec!["--speed -3"]),
        (ride(&["--seat", "0.3"]), vec!["--seat 0.3"]),
        (
            ride(&["--precision", "f32"]),
            vec!["--precision f32", "f64"],
        ),
        (ride(&["--road", "profile"]), vec!["--profile"]),
        (
            ride(&["--road", "profile", "--profile", &p(d, "missing.csv")]),
            vec!["missing.csv"],
        ),
        (ride(&["--max-time", "3"]), vec!["--max-time 3"]),
        (ride(&["--max-time", "inf"]), vec!["--max-time inf"]),
        (ride(&["--speed", "nan"]), vec!["--speed NaN"]),
        (ride(&["--speed", "5:1e400:3"]), vec!["--speed"]),
        (ride(&["--tolerance", "nan"]), vec!["--tolerance NaN"]),
        (ride(&["--dt", "0"]), vec!["--dt 0"]),
        (ride(&["--settle", "-1"]), vec!["--settle -1"]),
        (ride(&["--seat", "nan,0"]), vec!["--seat nan,0"]),
        (ride(&["--vary", "dn=1:2:3"]), vec!["did you mean `d_n`"]),
        (
            ride(&["--vary", "speed=5:10:2"]),
            vec!["--speed FROM:TO:COUNT"],
        ),
        (ride(&["--metric", "wk-seat"]), vec!["--plot"]),
        (
            vec![
                "sweep".into(),
                "--config".into(),
                good.clone(),
                "--out".into(),
                out.clone(),
            ],
            vec!["[road]", "iso8608", "simulate"],
        ),
        (
            vec![
                "simulate".into(),
                "--speed".into(),
                "20".into(),
                "--out".into(),
                out.clone(),
            ],
            vec!["--speed", "sine"],
        ),
    ];
    // The config file lives in the folder, so check the output alone.
    for (args, says) in &cases {
        let o = fullcar().args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        for s in says {
            assert!(stderr.contains(s), "{args:?}: `{s}` not in {stderr}");
        }
        assert!(!Path::new(&out).exists(), "{args:?} wrote its output");
    }
}

/// The paper's road is unchanged, bit for bit, by the roads beside it: the
/// outputs of the scalar reference (simulate, RK4 and adaptive), the
/// vectorised CPU engine (poincare) and shooting (orbit) hash as they did
/// when built from the commit before roads existed (e10e344, x86-64 Linux).
// The hashes hold the bits of x86-64 Linux builds: f64 sin, cos and powf
// come from the platform's libm, which may round an ulp differently
// elsewhere; other platforms are held by the tolerance tests instead.
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
#[test]
fn sine_road_outputs_are_unchanged_bit_for_bit() {
    use sha2::{Digest, Sha256};
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let runs: [(&[&str], &str, &str); 4] = [
        (
            &[
                "simulate",
                "--frequency",
                "3.4",
                "--periods",
                "20",
                "--every",
                "7",
            ],
            "sim.csv",
            "a202bdef8a845a8f88c231eb6c48c60044bddc0811eb5f3e923fd516bb6c3271",
        ),
        (
            &[
                "simulate",
                "--frequency",
                "2.2",
                "--periods",
                "5",
                "--method",
                "adaptive",
            ],
            "ad.csv",
            "2994a8a2cd19943e30dd28d403201e61a23004acfb191f6a2acda67dd4d942a5",
        ),
        (
            &[
                "poincare",
                "--frequency",
                "3.4",
                "--points",
                "50",
                "--transient",
                "50",
                "--backend",
                "cpu",
            ],
            "p.csv",
            "f80c3cb6058fffef0919e17869c8f484c0641cf9ce548453f3a2ccd4273332a3",
        ),
        (
            &["orbit", "--frequency", "3.0"],
            "orbit.json",
            "9d56ed5e6b36f030197eb61acde367cb9dc6c0b734aa586c51463a2e5ad8fbc4",
        ),
    ];
    for (args, name, want) in runs {
        let out = p(d, name);
        ok(&[args, &["--out", &out, "-q"]].concat());
        let got = format!("{:x}", Sha256::digest(std::fs::read(&out).unwrap()));
        assert_eq!(got, want, "{args:?}: the output changed");
    }
}

/// `ride --backend gpu` drives the GPU's f64 ride kernel and writes what
/// the CPU writes, to the kernel's agreement (2e-10 relative measured on
/// lavapipe); the run record names the GPU engine.
#[test]
fn a_ride_on_the_gpu_writes_what_the_cpu_writes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ride = |backend: &str, out: &str| {
        fullcar()
            .args([
                "ride",
                "--speed",
                "12:24:2",
                "--realizations",
                "2",
                "--vary",
                "d_n=0.8:1.2:2",
                "--max-time",
                "20",
                "--backend",
                backend,
                "--out",
                out,
            ])
            .output()
            .unwrap()
    };
    let (cpu, gpu) = (p(d, "cpu.csv"), p(d, "gpu.csv"));
    assert!(ride("cpu", &cpu).status.success());
    let out = ride("gpu", &gpu);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() && !crate::gpu_common::require_gpu() {
        crate::gpu_common::skip_notice(&stderr);
        return;
    }
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("backend: gpu f64"), "{stderr}");
    let (h1, want) = read_csv(Path::new(&cpu));
    let (h2, got) = read_csv(Path::new(&gpu));
    assert_eq!((h1.clone(), want.len()), (h2, got.len()));
    for (a, b) in got.iter().zip(&want) {
        for ((x, y), name) in a.iter().zip(b).zip(&h1) {
            match (x.parse::<f64>(), y.parse::<f64>()) {
                (Ok(x), Ok(y)) => assert!(
                    (x - y).abs() <= 1e-7 * y.abs().max(1e-6),
                    "{name}: gpu {x}, cpu {y}"
                ),
                _ => assert_eq!(x, y, "{name}"),
            }
        }
    }
    let record = std::fs::read_to_string(p(d, "gpu.run.json")).unwrap();
    assert!(record.contains("\"gpu f64\""), "{record}");
}

/// `ride -v` says its stage (members, member-steps, engine, rate) as it
/// ends; before the line existed, the verbose engine had no ride path.
#[test]
fn a_verbose_ride_says_its_stage() {
    let dir = tempfile::tempdir().unwrap();
    let out = fullcar()
        .args(["ride", "-v", "--max-time", "20", "--realizations", "2"])
        .args(["--backend", "cpu", "--out", &p(dir.path(), "v.csv")])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("ride stage 1: 2 members") && stderr.contains("member-steps/s"),
        "{stderr}"
    );
}
