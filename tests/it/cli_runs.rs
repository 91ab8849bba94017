//! Runs split and interrupted through the real binary: shards merge into the
//! whole run byte for byte, and killed runs resume from their checkpoints to
//! the same output.

use super::cli_common::{fullcar, ok, p};
use std::path::Path;

/// Runs `args` whole and in `n` shards; the merged shards equal the whole run
/// byte for byte (for every output file named in `files`).
fn check_shards(args: &[&str], n: usize, files: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let whole = p(dir.path(), "whole.csv");
    ok(&[args, &["--out", &whole]].concat());
    let mut shards = Vec::new();
    for k in (1..=n).rev() {
        let out = p(dir.path(), &format!("part{k}.csv"));
        ok(&[args, &["--out", &out, "--shard", &format!("{k}/{n}")]].concat());
        shards.push(out);
    }
    for suffix in files {
        let merged = p(dir.path(), &format!("merged{suffix}"));
        let parts: Vec<String> = shards.iter().map(|s| s.replace(".csv", suffix)).collect();
        ok(&[
            &["merge", "--out", &merged][..],
            &parts.iter().map(String::as_str).collect::<Vec<_>>(),
        ]
        .concat());
        let a = std::fs::read(dir.path().join(format!("whole{suffix}"))).unwrap();
        let b = std::fs::read(&merged).unwrap();
        assert!(
            a == b,
            "{args:?}: merged {suffix} differs from the whole run"
        );
        // A basin's merge writes the merged run's attractor table too: the
        // whole run's, byte for byte (the shards' ids are their own).
        if args[0] == "basin" {
            let table =
                |stem: &str| std::fs::read(dir.path().join(format!("{stem}.attractors.csv")));
            assert_eq!(
                table("whole").unwrap(),
                table("merged").expect("merge wrote no attractor table"),
                "{args:?}: the merged attractor table differs from the whole run's"
            );
        }
    }
    // An incomplete or mixed set is refused, naming what is missing or
    // given twice (shards[0] is shard n/n).
    let refusal = |parts: &[&str]| {
        let out = fullcar()
            .args([&["merge", "--out", &p(dir.path(), "bad.csv")][..], parts].concat())
            .output()
            .unwrap();
        assert!(!out.status.success());
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let missing = refusal(&[&shards[0]]);
    assert!(missing.contains("complete set"), "{missing}");
    assert!(missing.contains(&format!("shard 1/{n}")), "{missing}");
    let twice = refusal(&[&shards[0], &shards[0]]);
    assert!(twice.contains("given twice"), "{twice}");
}

#[test]
fn shards_merge_into_the_whole_run_byte_for_byte() {
    check_shards(
        &[
            "chaos-map",
            "--x",
            "frequency:2:4:5",
            "--y",
            "d_n:0.6:1.2:2",
            "--transient",
            "5",
            "--max-periods",
            "64",
        ],
        3,
        &[".csv"],
    );
    check_shards(
        &[
            "bifurcation",
            "--from",
            "1.4",
            "--to",
            "2",
            "--count",
            "7",
            "--transient",
            "5",
            "--points",
            "3",
        ],
        2,
        &[".csv"],
    );
    check_shards(
        &[
            "sweep",
            "--from",
            "3",
            "--to",
            "3.4",
            "--step",
            "0.2",
            "--vary",
            "d_n=0.8:1.2:3",
            "--max-periods",
            "64",
        ],
        4,
        &[".csv", ".jumps.csv", ".bands.csv"],
    );
    // Basin shards carry raw results; merge classifies all members again.
    check_shards(
        &[
            "basin",
            "--frequency",
            "3.2",
            "--x",
            "z_s:-0.5:0.5:5",
            "--y",
            "z_s_dot:-5:5:4",
            "--transient",
            "300",
            "--points",
            "100",
        ],
        3,
        &[".csv"],
    );
}

/// Starts `args`, kills it (SIGKILL) once its checkpoint exists, starts it
/// again to the end, and compares the output with an uninterrupted run.
fn check_resume(args: &[&str]) {
    check_resume_at(args, 0);
}

/// [`check_resume`], killed once the checkpoint holds `lines` lines (so a
/// track is cut in its middle, its exponent's state to be restored).
fn check_resume_at(args: &[&str], lines: usize) {
    let dir = tempfile::tempdir().unwrap();
    let (whole, resumed, ckpt) = (
        p(dir.path(), "whole.csv"),
        p(dir.path(), "resumed.csv"),
        p(dir.path(), "run.ckpt"),
    );
    ok(&[args, &["--out", &whole]].concat());
    let full: Vec<&str> = [args, &["--out", &resumed, "--checkpoint", &ckpt]].concat();
    // The kill must land mid-run; a run that ends first (a busy machine's
    // timing) is tried again, at most three times.
    let killed = (0..3).any(|_| {
        let _ = std::fs::remove_file(&resumed);
        let _ = std::fs::remove_file(&ckpt);
        kill_when_journalled(&full, &ckpt, lines)
    });
    assert!(
        killed,
        "{args:?} ended three times before it could be killed"
    );
    assert!(!Path::new(&resumed).exists(), "a killed run left an output");
    let text = ok(&full);
    assert!(text.contains("resuming from"), "{text}");
    assert_eq!(
        std::fs::read(&whole).unwrap(),
        std::fs::read(&resumed).unwrap(),
        "{args:?}"
    );
    assert!(
        !Path::new(&ckpt).exists(),
        "the checkpoint outlived the finished run"
    );
}

/// Starts `full`, and kills it (SIGKILL) once `ckpt` holds `lines` lines;
/// false if it ended first.
pub fn kill_when_journalled(full: &[&str], ckpt: &str, lines: usize) -> bool {
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("fullcar"))
        .args(full)
        .stderr(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    let journalled = || std::fs::read_to_string(ckpt).map(|t| t.lines().count());
    while !journalled().is_ok_and(|n| n >= lines) {
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        assert!(started.elapsed().as_secs() < 60, "no checkpoint written");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    // Killed, not ended by itself.
    !status.success()
}

#[test]
fn killed_runs_resume_to_the_same_output() {
    check_resume(&[
        "chaos-map",
        "--x",
        "frequency:2:4:8",
        "--y",
        "d_n:0.6:1.2:8",
        "--transient",
        "5",
        "--max-periods",
        "400",
    ]);
    // A sweep settled as windows: its verdicts reach the journal as their
    // junctions are resolved, and the resumed run resolves them alike.
    const SWEEP: [&str; 9] = [
        "sweep",
        "--from",
        "3",
        "--to",
        "4",
        "--step",
        "0.01",
        "--direction",
        "up",
    ];
    check_resume(&SWEEP);
    // One track each, cut in its middle: the resumed track carries on the
    // state and the exponent's direction from its journalled verdicts.
    check_resume_at(&[&SWEEP[..], &["--serial"]].concat(), 40);
    check_resume_at(
        &["bifurcation", "--continuation", "up", "--count", "120"],
        40,
    );
    // Period-1, chaotic and quasi-periodic values: verdicts decided over
    // a few hundred to a few thousand periods, so the kill lands mid-run.
    check_resume(&[
        "bifurcation",
        "--from",
        "0.3",
        "--to",
        "2",
        "--count",
        "12",
        "--transient",
        "300",
        "--points",
        "100",
    ]);
}
