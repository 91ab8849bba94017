//! The hostile suite by class, beyond command lines: closed and full
//! streams, two writers of one target, inputs reached through links, a
//! checkpoint taken to another shard, edited run records, config values
//! against flags, options that cannot apply, and roads the step cannot
//! resolve. Each class has cases beyond the one an issue named.

use std::path::Path;
use std::process::{Command, Stdio};

fn fullcar() -> Command {
    Command::new(assert_cmd::cargo::cargo_bin("fullcar"))
}

fn at(dir: &Path, name: &str) -> String {
    dir.join(name).to_str().unwrap().to_string()
}

/// Runs `args` in `dir` with stdout to `stdout`; returns (exit code, stderr).
fn run_with(dir: &Path, args: &[&str], stdout: Stdio) -> (Option<i32>, String) {
    let o = fullcar()
        .current_dir(dir)
        .args(args)
        .stdout(stdout)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    (o.status.code(), err)
}

/// Runs `args` in `dir` expecting exit 1 and a message holding `says`.
fn refused(dir: &Path, args: &[&str], says: &str) {
    let (code, err) = run_with(dir, args, Stdio::null());
    assert_eq!(code, Some(1), "{args:?}: {err}");
    assert!(err.contains(says), "{args:?}: `{says}` not in {err}");
}

/// A stdout whose reader has gone: the write end of a pipe whose read end
/// is closed.
fn closed_pipe() -> Stdio {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    Stdio::from(writer)
}

/// A stdout on which every write fails with "no space left".
fn full_device() -> Stdio {
    Stdio::from(
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap(),
    )
}

const QUICK: [(&str, &[&str], &str); 5] = [
    (
        "ride",
        &[
            "ride",
            "--max-time",
            "20",
            "--settle",
            "0",
            "--out",
            "r.csv",
        ],
        "r.csv",
    ),
    (
        "lyapunov",
        &["lyapunov", "--frequency", "3.0", "--out", "l.json"],
        "l.json",
    ),
    (
        "sweep",
        &[
            "sweep", "--from", "3", "--to", "3.2", "--step", "0.1", "--out", "s.csv",
        ],
        "s.csv",
    ),
    (
        "orbit",
        &["orbit", "--frequency", "2", "--out", "o.json"],
        "o.json",
    ),
    ("params", &["params"], ""),
];

#[test]
fn a_closed_or_full_stdout_ends_the_run_cleanly_with_its_files_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (name, args, file) in QUICK {
        let (code, err) = run_with(d, args, closed_pipe());
        assert_eq!(code, Some(141), "{name} into a closed pipe: {err}");
        if !file.is_empty() {
            assert!(d.join(file).exists(), "{name}: {file} was not kept");
            let record = file.rsplit_once('.').unwrap().0.to_string() + ".run.json";
            let (code, _) = run_with(d, &["verify", &record], Stdio::null());
            assert_eq!(code, Some(0), "{name}: its record does not verify");
            std::fs::remove_file(d.join(file)).unwrap();
        }
        let (code, err) = run_with(d, args, full_device());
        assert_eq!(code, Some(1), "{name} into /dev/full: {err}");
        assert!(err.contains("cannot write the report to stdout"), "{err}");
        if !file.is_empty() {
            assert!(d.join(file).exists(), "{name}: {file} was not kept");
        }
    }
    // Text written to stdout at once (a completion script, a man page).
    for args in [&["completions", "bash"][..], &["man"]] {
        let (code, err) = run_with(d, args, full_device());
        assert_eq!(code, Some(1), "{args:?}: {err}");
    }
    assert!(
        !std::fs::read_dir(d)
            .unwrap()
            .flatten()
            .any(|e| e.file_name().to_string_lossy().contains(".partial-")),
        "a temporary file outlived its run"
    );
}

#[test]
fn a_second_writer_of_a_target_is_refused_naming_the_first() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (out, lock) = (at(d, "s.csv"), d.join(".s.run.json.lock"));
    let mut first = fullcar()
        .args(["sweep", "--from", "2", "--to", "5", "--step", "0.01", "-q"])
        .args(["--out", &out])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while !lock.exists() {
        assert!(first.try_wait().unwrap().is_none(), "ended before its lock");
        assert!(started.elapsed().as_secs() < 30, "no lock taken");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let pid = first.id().to_string();
    // The same target, and the same record through another name of it.
    for second in [
        vec![
            "sweep", "--from", "3", "--to", "3.1", "--step", "0.1", "--out", &out,
        ],
        vec!["lyapunov", "--out", &at(d, "s.json")],
    ] {
        let (code, err) = run_with(d, &second, Stdio::null());
        assert_eq!(code, Some(1), "{second:?}: {err}");
        assert!(
            err.contains("another fullcar run is writing it") && err.contains(&pid),
            "{err}"
        );
    }
    assert!(first.wait().unwrap().success(), "the first writer failed");
    assert!(!lock.exists(), "the lock outlived its run");
    let (code, err) = run_with(d, &["verify", &at(d, "s.run.json")], Stdio::null());
    assert_eq!(code, Some(0), "the first run's record: {err}");
}

#[cfg(unix)]
#[test]
fn an_input_reached_through_a_link_is_never_overwritten() {
    use std::os::unix::fs::symlink;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut profile = String::from("x,left,right\n");
    for i in 0..400 {
        profile.push_str(&format!("{},0.001,0.002\n", i as f64 * 0.1));
    }
    std::fs::write(d.join("pd.csv"), &profile).unwrap();
    symlink("pd.csv", d.join("link.csv")).unwrap();
    std::fs::hard_link(d.join("pd.csv"), d.join("hard.csv")).unwrap();
    std::fs::write(d.join("car.json"), "d_n = 1.2\n").unwrap();
    symlink("car.json", d.join("car.toml")).unwrap();
    let ride = [
        "ride",
        "--road",
        "profile",
        "--speed",
        "5",
        "--max-time",
        "20",
    ];
    for (input, out) in [
        ("link.csv", "pd.csv"),
        ("hard.csv", "pd.csv"),
        ("pd.csv", "link.csv"),
    ] {
        let args: Vec<&str> = [&ride[..], &["--profile", input, "--out", out]].concat();
        refused(d, &args, "is the same file as");
    }
    refused(
        d,
        &["lyapunov", "--config", "car.toml", "--out", "car.json"],
        "is the same file as",
    );
    refused(
        d,
        &[
            "simulate",
            "--road",
            "profile",
            "--profile",
            "link.csv",
            "--speed",
            "5",
        ]
        .iter()
        .chain(&["--duration", "1", "--out", "pd.csv"])
        .copied()
        .collect::<Vec<_>>(),
        "is the same file as",
    );
    assert_eq!(std::fs::read_to_string(d.join("pd.csv")).unwrap(), profile);
    assert_eq!(
        std::fs::read_to_string(d.join("car.json")).unwrap(),
        "d_n = 1.2\n"
    );
}

#[test]
fn a_checkpoint_belongs_to_its_shard() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let map = [
        "chaos-map",
        "--x",
        "frequency:2:4:16",
        "--y",
        "d_n:0.6:1.2:8",
        "--transient",
        "5",
        "--max-periods",
        "400",
        "--checkpoint",
        "map.ckpt",
    ];
    // Shard 1 killed once its journal holds verdicts (paths absolute: the
    // killer runs it from the test's folder) ...
    let (ckpt, s1) = (at(d, "map.ckpt"), at(d, "s1.csv"));
    let mut first: Vec<&str> = map[..map.len() - 1].to_vec();
    first.extend([ckpt.as_str(), "--shard", "1/2", "--out", &s1]);
    let killed = (0..3).any(|_| crate::cli_runs::kill_when_journalled(&first, &ckpt, 3));
    assert!(killed, "shard 1 ended three times before its kill");
    // ... is not shard 2's to take up (it would write shard 1's verdicts at
    // its own cells), nor an unsharded run's; shard 1 resumes from it.
    let two: Vec<&str> = [&map[..], &["--shard", "2/2", "--out", "s2.csv"]].concat();
    refused(d, &two, "belongs to another run: shard");
    let whole: Vec<&str> = [&map[..], &["--out", "all.csv"]].concat();
    refused(d, &whole, "belongs to another run: shard");
    let one: Vec<&str> = [&map[..], &["--shard", "1/2", "--out", "s1.csv"]].concat();
    let (code, err) = run_with(d, &one, Stdio::null());
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("resuming from"), "{err}");
}

#[test]
fn an_edited_run_record_is_read_safely() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (code, err) = run_with(
        d,
        &["simulate", "--periods", "1", "--out", "t.csv"],
        Stdio::null(),
    );
    assert_eq!(code, Some(0), "{err}");
    let text = std::fs::read_to_string(d.join("t.run.json")).unwrap();
    let record: serde_json::Value = serde_json::from_str(&text).unwrap();
    let edit = |name: &str, f: &dyn Fn(&mut serde_json::Value)| {
        let mut r = record.clone();
        f(&mut r);
        std::fs::write(d.join(name), serde_json::to_string(&r).unwrap()).unwrap();
        name.to_string()
    };
    let file = |path: &str| serde_json::json!({"path": path, "bytes": 4, "sha256": "00"});
    let short = edit("a.run.json", &|r| r["identity"]["hash"] = "abc".into());
    let wide = edit("b.run.json", &|r| {
        r["fullcar"]["commit"] = "ééééééééééééé".into()
    });
    let controls = edit("c.run.json", &|r| {
        r["started"] = "\u{1b}[2J\nerror: forged".into();
        r["files"]
            .as_array_mut()
            .unwrap()
            .push(file("x\u{1b}[31m.csv"));
    });
    let outside = edit("d.run.json", &|r| {
        for p in ["/etc/passwd", "../x.csv", "/dev/zero"] {
            r["files"].as_array_mut().unwrap().push(file(p));
        }
    });
    #[cfg(unix)]
    nix_fifo(&d.join("pipe"));
    let fifo = edit("e.run.json", &|r| {
        r["files"].as_array_mut().unwrap().push(file("pipe"));
        r["files"].as_array_mut().unwrap().push(file("."));
    });
    let o = |name: &str, extra: &[&str]| {
        let o = fullcar()
            .current_dir(d)
            .arg("verify")
            .arg(name)
            .args(extra)
            .output()
            .unwrap();
        let (out, err) = (
            String::from_utf8_lossy(&o.stdout).to_string(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        );
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(
            !out.contains('\u{1b}') && !err.contains('\u{1b}'),
            "{out}{err}"
        );
        (o.status.code(), out, err)
    };
    assert_eq!(o(&short, &[]).0, Some(0));
    assert_eq!(o(&wide, &[]).0, Some(0));
    let (code, out, _) = o(&controls, &[]);
    assert_eq!(code, Some(1));
    assert!(out.contains("\\u{1b}[2J\\u{a}error: forged"), "{out}");
    let (code, out, _) = o(&outside, &[]);
    assert_eq!(code, Some(1), "../x.csv is missing: {out}");
    assert!(
        out.contains("OUTSIDE  /etc/passwd")
            && out.contains("OUTSIDE  /dev/zero")
            && out.contains("MISSING  ../x.csv")
            && out.contains("2 files outside the record's folder not read (give --anywhere"),
        "{out}"
    );
    let (code, out, _) = o(&outside, &["--anywhere"]);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("CHANGED  /etc/passwd") && out.contains("NOT-FILE /dev/zero"),
        "{out}"
    );
    let (code, out, _) = o(&fifo, &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("NOT-FILE pipe") && out.contains("NOT-FILE ."),
        "{out}"
    );
    for not_a_record in ["/dev/zero", "pipe", "."] {
        let (code, _, err) = o(not_a_record, &[]);
        assert_eq!(code, Some(1), "{not_a_record}");
        assert!(err.contains("not a regular file"), "{err}");
    }
}

#[cfg(unix)]
fn nix_fifo(path: &Path) {
    let status = Command::new("mkfifo").arg(path).status().unwrap();
    assert!(status.success());
}

#[cfg(not(unix))]
fn nix_fifo(_: &Path) {}

/// The effective value of `key` in a run record's identity.
fn recorded(dir: &Path, record: &str, key: &str) -> f64 {
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join(record)).unwrap()).unwrap();
    r["identity"]["determinants"]["run"]["params"][key]
        .as_f64()
        .unwrap()
}

#[test]
fn a_configs_values_meet_the_flags_by_one_rule() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("car.toml"), "frequency = 2.5\nd_n = 1.1\n").unwrap();
    std::fs::write(d.join("twice.toml"), "d_n = 1.1\nD_N = 1.2\n").unwrap();
    let cfg = ["--config", "car.toml"];
    // Without the flag, the config's frequency holds (it was ignored by
    // sensitivity and basin); with it, the flag wins and says so.
    let small_basin = ["basin", "--x", "z_s:-0.1:0.1:2", "--y", "z_s_dot:-1:1:2"];
    let cases: [(&[&str], &str); 3] = [
        (&small_basin, "b.run.json"),
        (
            &[
                "sensitivity",
                "--params",
                "m_s",
                "--count",
                "2",
                "--max-periods",
                "300",
            ],
            "sens.run.json",
        ),
        (&["lyapunov"], "l.run.json"),
    ];
    for (i, (args, record)) in cases.iter().enumerate() {
        let out = record.replace(".run.json", if i == 2 { ".json" } else { ".csv" });
        let a: Vec<&str> = [args, &cfg[..], &["--out", &out]].concat();
        let (code, err) = run_with(d, &a, Stdio::null());
        assert_eq!(code, Some(0), "{a:?}: {err}");
        assert_eq!(recorded(d, record, "frequency"), 2.5, "{a:?}");
        assert_eq!(recorded(d, record, "d_n"), 1.1, "{a:?}");
        if out.ends_with(".csv") {
            // The record's counts are the table's rows (sensitivity's baseline too).
            let r: serde_json::Value =
                serde_json::from_slice(&std::fs::read(d.join(record)).unwrap()).unwrap();
            let counted: u64 = r["counts"]
                .as_object()
                .unwrap()
                .values()
                .map(|v| v.as_u64().unwrap())
                .sum();
            let rows = std::fs::read_to_string(d.join(&out))
                .unwrap()
                .lines()
                .count() as u64
                - 1;
            assert_eq!(counted, rows, "{a:?}: {}", r["counts"]);
        }
    }
    let a: Vec<&str> = [
        &small_basin[..],
        &cfg,
        &["--frequency", "2.7", "--out", "b.csv"],
    ]
    .concat();
    let (code, err) = run_with(d, &a, Stdio::null());
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("--frequency 2.7 is used for frequency, not 2.5 of config file"),
        "{err}"
    );
    assert_eq!(recorded(d, "b.run.json", "frequency"), 2.7);
    // A key the command varies: a --set of it is refused, a config's said unused.
    for args in [
        &["sweep", "--set", "frequency=9"][..],
        &["bifurcation", "--set", "D_N=1.3"],
        &["chaos-map", "--set", "d_n=1"],
        &[
            "continue",
            "--from",
            "2",
            "--to",
            "3",
            "--set",
            "frequency=3",
        ],
        &["ride", "--set", "frequency=3"],
        &["ride", "--road", "bump", "--set", "amplitude=0.02"],
    ] {
        let a: Vec<&str> = [args, &["--out", "x.csv"]].concat();
        refused(d, &a, "cannot apply; drop the --set");
    }
    refused(
        d,
        &["ride", "--vary", "beta=0:90:3", "--out", "x.csv"],
        "does not read beta",
    );
    let (code, err) = run_with(
        d,
        &[
            "sweep", "--config", "car.toml", "--from", "3", "--to", "3.1", "--step", "0.1",
            "--out", "s.csv",
        ],
        Stdio::null(),
    );
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("frequency of config file car.toml is not used"),
        "{err}"
    );
    refused(d, &["params", "--config", "twice.toml"], "sets `d_n` twice");
    refused(
        d,
        &["params", "--config", "/dev/zero"],
        "is not a regular file",
    );
    refused(d, &["params", "--config", "."], "is not a regular file");
}

#[test]
fn options_that_cannot_apply_are_refused_not_dropped() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: [(&[&str], &str); 8] = [
        (
            &["lyapunov", "--spectrum", "--max-periods", "500"],
            "--max-periods does not apply",
        ),
        (
            &["lyapunov", "--spectrum", "--threads", "2"],
            "--threads does not apply",
        ),
        (
            &["simulate", "--road", "bump", "--periods", "5"],
            "--periods does not apply",
        ),
        (
            &["simulate", "--road", "iso8608", "--min-steps", "200"],
            "--min-steps does not apply",
        ),
        (
            &["simulate", "--duration", "3"],
            "--duration does not apply",
        ),
        (&["sweep", "--size", "800x600"], "--size does not apply"),
        (
            &["ride", "--road", "bump", "--max-time", "30"],
            "--max-time does not apply",
        ),
        (
            &["ride", "--road", "bump", "--tolerance", "0.1"],
            "--tolerance does not apply",
        ),
    ];
    for (args, says) in cases {
        let a: Vec<&str> = [args, &["--out", "x.csv"]].concat();
        refused(d, &a, says);
    }
    refused(
        d,
        &["basin", "--dpi", "200", "--out", "x.csv"],
        "--dpi does not apply",
    );
    assert_eq!(
        std::fs::read_dir(d).unwrap().count(),
        0,
        "a refused run wrote"
    );
}

#[test]
fn a_step_that_cannot_resolve_the_road_is_refused_on_every_road_kind() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut profile = String::new();
    for i in 0..400 {
        profile.push_str(&format!("{},0,0\n", i as f64 * 0.005));
    }
    std::fs::write(d.join("fine.csv"), profile).unwrap();
    let cases: [&[&str]; 5] = [
        // 20 m/s over 2 cm: a 1,000 Hz road (the 999 Hz class).
        &[
            "ride",
            "--road",
            "sine-speed",
            "--set",
            "amplitude=0.01",
            "--speed",
            "20",
        ],
        &["ride", "--road", "iso8608", "--speed", "60"],
        &[
            "ride",
            "--road",
            "profile",
            "--profile",
            "fine.csv",
            "--speed",
            "20",
        ],
        &["ride", "--road", "bump", "--speed", "30"],
        &[
            "simulate",
            "--road",
            "iso8608",
            "--speed",
            "60",
            "--duration",
            "1",
        ],
    ];
    // Every road kind in space is among the cases: a kind added to the
    // list without one fails here, not silently.
    for kind in fullcar::model::RoadKind::NAMES {
        let covered = cases.iter().any(|a| a[0] == "ride" && a[2] == kind);
        assert!(
            covered || kind == "sine",
            "no ride case for the `{kind}` road"
        );
    }
    for args in cases {
        let mut a: Vec<&str> = args.to_vec();
        if args[2] == "sine-speed" {
            a.extend(["--wavelength", "0.02"]);
        }
        if args[2] == "bump" {
            a.extend(["--bump-length", "0.05"]);
        }
        a.extend(["--out", "x.csv"]);
        refused(d, &a, "steps in the road's shortest wave");
    }
    // A settling that carries the car over the bump would leave it unrecorded.
    refused(
        d,
        &["ride", "--road", "bump", "--settle", "1", "--out", "x.csv"],
        "past the bump",
    );
}

#[test]
fn runs_of_unbounded_work_are_refused_before_they_start() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for args in [
        &["ride", "--dt", "1e-12"][..],
        &["orbit", "--frequency", "1e-4"],
        &["continue", "--from", "0.001", "--to", "0.002"],
        &["lyapunov", "--frequency", "1e-3", "--max-periods", "100000"],
        &["chaos-map", "--x", "frequency:0.001:1:64"],
        &["basin", "--frequency", "0.001"],
        &["bifurcation", "--set", "frequency=0.001"],
        &["sensitivity", "--frequency", "0.0005"],
        &[
            "sweep", "--from", "0.00001", "--to", "0.1", "--step", "0.0001",
        ],
    ] {
        let out = if ["orbit", "lyapunov"].contains(&args[0]) {
            "x.json"
        } else {
            "x.csv"
        };
        let a: Vec<&str> = [args, &["--out", out]].concat();
        refused(d, &a, "more than the work ceiling");
    }
    // The ceiling is the user's to move, and a malformed one is refused.
    let o = fullcar()
        .current_dir(d)
        .env("FULLCAR_MAX_WORK", "1e3")
        .args(["orbit", "--out", "o.json"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("work ceiling of 5.0e1"), "{err}");
    let o = fullcar()
        .current_dir(d)
        .env("FULLCAR_MAX_WORK", "lots")
        .args(["orbit", "--out", "o.json"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("FULLCAR_MAX_WORK=\"lots\""));
    assert_eq!(
        std::fs::read_dir(d).unwrap().count(),
        0,
        "a refused run wrote"
    );
}

#[test]
fn smaller_promises_hold() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A config's road kind in any case, as --road takes it.
    std::fs::write(
        d.join("road.toml"),
        "[road]\nkind = \"ISO8608\"\nspeed = 10\n",
    )
    .unwrap();
    let (code, err) = run_with(
        d,
        &[
            "simulate",
            "--config",
            "road.toml",
            "--duration",
            "0.5",
            "--out",
            "t.csv",
        ],
        Stdio::null(),
    );
    assert_eq!(code, Some(0), "{err}");
    // A road simulation ends at the duration asked, with a row there, for
    // any --every and a duration that is not a whole number of steps.
    for (every, duration) in [("7", "2.5"), ("1", "1.0005"), ("300", "0.2")] {
        for method in ["rk4", "adaptive"] {
            let a = [
                "simulate",
                "--road",
                "iso8608",
                "--speed",
                "10",
                "--duration",
                duration,
                "--every",
                every,
                "--method",
                method,
                "--out",
                "end.csv",
            ];
            let (code, err) = run_with(d, &a, Stdio::null());
            assert_eq!(code, Some(0), "{a:?}: {err}");
            let text = std::fs::read_to_string(d.join("end.csv")).unwrap();
            let last: f64 = text
                .lines()
                .last()
                .unwrap()
                .split(',')
                .next()
                .unwrap()
                .parse()
                .unwrap();
            assert_eq!(last, duration.parse::<f64>().unwrap(), "{a:?}");
        }
    }
    // The man page is plain troff: no character beyond ASCII.
    let o = fullcar().arg("man").output().unwrap();
    assert!(o.status.success() && o.stdout.is_ascii() && !o.stdout.is_empty());
    // A checkpoint in a folder that does not exist: refused before any work.
    refused(
        d,
        &["chaos-map", "--checkpoint", "no/such/ck", "--out", "m.csv"],
        "folder no/such does not exist",
    );
    // merge never writes over a shard's own run record.
    let map = [
        "chaos-map",
        "--x",
        "frequency:3:4:2",
        "--y",
        "d_n:1:1.5:2",
        "--transient",
        "5",
    ];
    for k in ["1/2", "2/2"] {
        let out = format!("s{}.csv", &k[..1]);
        let a: Vec<&str> = [
            &map[..],
            &["--max-periods", "64", "--shard", k, "--out", &out],
        ]
        .concat();
        let (code, err) = run_with(d, &a, Stdio::null());
        assert_eq!(code, Some(0), "{err}");
    }
    let before = std::fs::read(d.join("s1.run.json")).unwrap();
    refused(
        d,
        &[
            "merge",
            "s1.csv",
            "s2.csv",
            "--format",
            "parquet",
            "--out",
            "s1.parquet",
        ],
        "is the same file as",
    );
    assert_eq!(std::fs::read(d.join("s1.run.json")).unwrap(), before);
}

#[cfg(unix)]
#[test]
fn an_interrupted_reproduce_leaves_no_folder_it_made() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("new/figures");
    let mut child = fullcar()
        .args(["reproduce", "-q", "--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while !out.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "reproduce ended at once"
        );
        assert!(started.elapsed().as_secs() < 30, "no folder made");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    assert_eq!(child.wait().unwrap().code(), Some(130));
    assert!(
        !d.join("new").exists(),
        "an interrupted reproduce left its folders"
    );
}
