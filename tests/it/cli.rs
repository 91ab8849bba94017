//! The real `fullcar` binary: good runs write what they promise; bad input
//! exits non-zero with a message naming the problem and writes nothing.

use super::cli_common::{fullcar, ok};
use std::path::Path;

/// Runs `args` expecting failure; returns stderr. Checks no panic and that
/// `must_not_exist` was not written.
fn refused(args: &[&str], must_not_exist: &Path) -> String {
    let out = fullcar().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(!stderr.contains("panicked"), "{args:?} panicked: {stderr}");
    assert!(
        !must_not_exist.exists(),
        "{args:?} wrote {}",
        must_not_exist.display()
    );
    let leftovers: Vec<_> = std::fs::read_dir(must_not_exist.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".partial-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    stderr
}

/// Width and height from a PNG's IHDR chunk.
pub fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG", "{} is not a PNG", path.display());
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn simulate_writes_csv_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let csv_path = dir.path().join("run.csv");
    let png_path = dir.path().join("run.png");
    fullcar()
        .args([
            "simulate",
            "--frequency",
            "6",
            "--periods",
            "3",
            "--transient",
            "1",
        ])
        .args(["--every", "10", "--initial", "z_s=0.01", "--out"])
        .arg(&csv_path)
        .arg("--plot")
        .arg(&png_path)
        .assert()
        .success();
    let mut rdr = csv::Reader::from_path(&csv_path).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header[0], "t");
    assert_eq!(header[1..15], fullcar::model::STATE_NAMES.map(String::from));
    assert_eq!(header[15], "status");
    let records: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert!(records.iter().all(|r| &r[15] == "ok"));
    let rows: Vec<Vec<f64>> = records
        .iter()
        .map(|r| r.iter().take(15).map(|x| x.parse().unwrap()).collect())
        .collect();
    // 167 steps per period at 6 Hz, 501 recorded steps: the start row, the 50
    // multiples of 10, and the three period ends (167, 334, 501).
    assert_eq!(rows.len(), 1 + 50 + 3);
    assert!(
        (rows[0][0] - 1.0 / 6.0).abs() < 1e-12,
        "starts after the transient"
    );
    assert!((rows.last().unwrap()[0] - 4.0 / 6.0).abs() < 1e-12);
    assert!(rows.iter().flatten().all(|v| v.is_finite()));
    assert_eq!(png_size(&png_path), (1400, 1100));
}

#[test]
fn params_shows_overrides_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("car.toml");
    std::fs::write(
        &cfg,
        "d_n = 0.5\nm_s = 1200\ntire_contact = \"unilateral\"\n",
    )
    .unwrap();
    let out = fullcar()
        .arg("params")
        .arg("--config")
        .arg(&cfg)
        .args(["--set", "d_n=0.8", "--set", "d_n=0.9"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let line = |key: &str| {
        text.lines()
            .find(|l| l.split_whitespace().next() == Some(key))
            .unwrap_or_else(|| panic!("no row {key} in\n{text}"))
            .split_whitespace()
            .nth(1)
            .unwrap()
            .to_string()
    };
    assert_eq!(line("d_n"), "0.9");
    assert_eq!(line("m_s"), "1200");
    assert_eq!(line("tire_contact"), "unilateral");
    assert_eq!(line("k_usf"), "190000");
    assert!(text.contains("N/m") && text.contains("sprung mass"));
}

#[test]
fn bad_input_is_refused_with_a_message_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let o = out.to_str().unwrap();
    let bad_toml = dir.path().join("bad.toml");
    std::fs::write(&bad_toml, "d_n = 1.0\nm_s = = 3\n").unwrap();
    let unknown_toml = dir.path().join("unknown.toml");
    std::fs::write(&unknown_toml, "i_thta = 2000\n").unwrap();
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (
            vec!["simulate", "--frequency", "-2", "--out", o],
            &["frequency", "-2", "> 0"],
        ),
        (
            vec!["simulate", "--frequency", "0", "--out", o],
            &["frequency", "0"],
        ),
        (
            vec!["simulate", "--set", "d_n=nan", "--out", o],
            &["d_n", "NaN"],
        ),
        (
            vec!["simulate", "--set", "m_s=-1", "--out", o],
            &["m_s", "-1", "> 0"],
        ),
        (
            vec!["simulate", "--set", "dn=1", "--out", o],
            &["dn", "did you mean `d_n`"],
        ),
        (
            vec!["simulate", "--set", "m_s=heavy", "--out", o],
            &["m_s", "heavy"],
        ),
        (
            vec![
                "simulate",
                "--config",
                bad_toml.to_str().unwrap(),
                "--out",
                o,
            ],
            &["line 2"],
        ),
        (
            vec![
                "simulate",
                "--config",
                unknown_toml.to_str().unwrap(),
                "--out",
                o,
            ],
            &["i_thta", "i_theta"],
        ),
        (
            vec!["simulate", "--initial", "z_sprung=0.1", "--out", o],
            &["z_sprung"],
        ),
        (
            vec!["simulate", "--initial", "z_s=abc", "--out", o],
            &["z_s", "abc"],
        ),
        (
            vec!["simulate", "--periods", "0", "--out", o],
            &["--periods", "0"],
        ),
        (vec!["simulate", "--every", "0", "--out", o], &["--every"]),
        (
            vec!["simulate", "--dt-max", "-1", "--out", o],
            &["dt-max", "-1"],
        ),
        (
            vec!["simulate", "--set", "tire_contact=sticky", "--out", o],
            &["tire_contact", "sticky"],
        ),
        (
            vec!["simulate", "--out", "/nonexistent-dir/x.csv"],
            &["nonexistent-dir"],
        ),
    ];
    for (args, needles) in cases {
        let stderr = refused(&args, &out);
        for needle in needles {
            assert!(
                stderr.contains(needle),
                "{args:?}: `{needle}` not in: {stderr}"
            );
        }
    }
}

#[test]
fn an_unknown_cpu_vector_unit_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep.csv");
    let o = out.to_str().unwrap();
    let args = ["sweep", "--from", "1", "--to", "1.2", "--step", "0.1"];
    let output = fullcar()
        .env("FULLCAR_CPU_UNIT", "avx1024")
        .args(args)
        .args(["--backend", "cpu", "--out", o])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(
        stderr.contains("FULLCAR_CPU_UNIT") && stderr.contains("avx1024"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn a_failed_run_does_not_replace_an_existing_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("keep.csv");
    std::fs::write(&out, "precious\n").unwrap();
    let status = fullcar()
        .args(["simulate", "--set", "m_s=0", "--out"])
        .arg(&out)
        .output()
        .unwrap()
        .status;
    assert!(!status.success());
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "precious\n");
}

#[test]
fn info_lists_adapters_and_the_auto_choice() {
    let out = fullcar().arg("info").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("cpu: f64 reference"), "{text}");
    assert!(text.contains("auto: "), "{text}");
    if super::gpu_common::require_gpu() {
        assert!(
            text.contains("adapter 0:") && text.contains("f64 in shaders"),
            "{text}"
        );
    }
}

#[test]
fn validate_passes_on_the_available_gpu() {
    let out = fullcar()
        .args(["validate", "--per-set", "8"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success()
        && stderr.contains("needs a GPU adapter")
        && !super::gpu_common::require_gpu()
    {
        super::gpu_common::skip_notice(&stderr);
        return;
    }
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("period-1") && stdout.contains("verdict: PASS"),
        "{stdout}"
    );
    assert!(stdout.contains("roads: "), "{stdout}");
    if super::gpu_common::require_gpu() {
        for road in ["sine-speed", "iso8608", "bump", "profile"] {
            assert!(
                stdout
                    .lines()
                    .any(|l| l.starts_with(road) && l.ends_with("pass")),
                "{road}: {stdout}"
            );
        }
    }
}

#[test]
fn a_missing_gpu_is_a_clear_error() {
    // No adapter exists for this backend on Linux.
    let out = fullcar()
        .env("WGPU_BACKEND", "metal")
        .arg("validate")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        stderr.contains("needs a GPU adapter") && stderr.contains("no GPU adapter found"),
        "{stderr}"
    );
}

/// The paper's spellings of keys are accepted where a key is asked for.
#[test]
fn the_papers_spellings_are_keys() {
    let table = ok(&["params", "--set", "D_N=1.2", "--set", "A=0.05"]);
    let value = |key: &str| {
        table
            .lines()
            .find(|l| l.split_whitespace().next() == Some(key))
            .and_then(|l| l.split_whitespace().nth(1))
            .unwrap_or_default()
            .to_string()
    };
    assert_eq!(
        (value("d_n"), value("amplitude")),
        ("1.2".into(), "0.05".into()),
        "{table}"
    );
}

/// Where the paper's bilateral tire pulls its wheel down (a negative load,
/// beyond what a real tire does), `simulate` says so after its files are
/// written, counts the rows in the run record, and checks the claim
/// against the derived columns it wrote; with `tire_contact = unilateral`
/// no load is negative and nothing is said.
#[test]
fn a_pulling_tire_is_said_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec![
            "simulate",
            "--frequency",
            "3.4",
            "--transient",
            "60",
            "--periods",
            "3",
            "--derived",
        ];
        args.extend(extra);
        args.extend(["--out", out.to_str().unwrap()]);
        let said = ok(&args);
        let (header, rows) = crate::cli_common::read_csv(&out);
        let loads: Vec<usize> = (0..header.len())
            .filter(|&i| header[i].starts_with("tire_load_"))
            .collect();
        let negative = rows
            .iter()
            .filter(|r| loads.iter().any(|&i| r[i].parse::<f64>().unwrap() < 0.0))
            .count();
        let record: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join(name.replace(".csv", ".run.json"))).unwrap(),
        )
        .unwrap();
        let counted = record["counts"]["rows where a tire pulls its wheel down"].as_u64();
        (said, negative, counted)
    };
    let (said, negative, counted) = run("bilateral.csv", &[]);
    assert!(negative > 0, "the paper's tire pulls at 3.4 Hz");
    assert_eq!(counted, Some(negative as u64));
    assert!(
        said.contains(&format!("in {negative} rows a tire pulls its wheel down")),
        "{said}"
    );
    assert!(said.contains("tire_contact=unilateral"), "{said}");
    let (said, negative, counted) = run("unilateral.csv", &["--set", "tire_contact=unilateral"]);
    assert_eq!((negative, counted), (0, None));
    assert!(!said.contains("pulls its wheel"), "{said}");
}
