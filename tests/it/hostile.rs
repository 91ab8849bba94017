//! The hostile-input suite: hundreds of command lines a careless or hostile
//! user might type, one table row each — arguments, the exit code expected
//! (1: refused input, 2: a malformed command line) and a fragment the
//! message must hold. Every case runs in a folder of fixtures (an old output,
//! config files good and bad, a directory, a checkpoint of another run); after
//! it, no panic was printed and the folder is exactly as it was: nothing
//! written, nothing half-written, the old output unchanged.

use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// A command line (with `{d}` for the fixture folder), the exit code and a
/// fragment of the message.
#[derive(Debug, Clone)]
pub struct Case {
    pub args: Vec<String>,
    pub code: i32,
    pub says: String,
}

fn case(args: &[String], code: i32, says: &str) -> Case {
    Case {
        args: args.to_vec(),
        code,
        says: says.into(),
    }
}

fn words(text: &str) -> Vec<String> {
    text.split_whitespace().map(String::from).collect()
}

/// `base` with `flag` set to `value` (replaced if present, else appended).
fn with(base: &str, flag: &str, value: &str) -> Vec<String> {
    let mut a = words(base);
    match a.iter().position(|w| w == flag) {
        Some(i) if i + 1 < a.len() => a[i + 1] = value.into(),
        _ => {
            a.push(flag.into());
            a.push(value.into());
        }
    }
    a
}

/// The fixture folder every case starts from: `old.csv` and `old.png` (a
/// previous run's outputs), `old.json`, config files good and bad, a
/// directory whose name ends in .csv, and a checkpoint of another run.
fn fixtures(dir: &Path) {
    let w = |name: &str, bytes: &[u8]| std::fs::write(dir.join(name), bytes).unwrap();
    w("old.csv", b"frequency,max\n1,2\n");
    w("old.png", b"an old figure");
    w("old.json", b"{\"old\": true}");
    w("good.toml", b"d_n = 1.2\n");
    w("typo.toml", b"dn = 1.2\n");
    w("text.toml", b"d_n = \"x\"\n");
    w("broken.toml", b"d_n = [\n");
    w("binary.toml", &[0xff, 0xfe, 0x00, 0x01]);
    w("negative.toml", b"m_s = -1500\n");
    w("garbage.ckpt", b"garbage\n");
    std::fs::create_dir(dir.join("dir.csv")).unwrap();
    std::fs::create_dir(dir.join("dir.png")).unwrap();
    let other = fullcar::output::record::Identity::new("chaos-map", serde_json::json!({}));
    let header =
        serde_json::json!({ "format": fullcar::output::record::FORMAT, "identity": other });
    w("other.ckpt", format!("{header}\n").as_bytes());
}

/// Every file under `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().to_string();
        let bytes = if e.path().is_dir() {
            b"<dir>".to_vec()
        } else {
            std::fs::read(e.path()).unwrap()
        };
        out.insert(name, bytes);
    }
    out
}

/// Runs one case; returns what went wrong, if anything.
fn check(c: &Case) -> Option<String> {
    let dir = tempfile::tempdir().unwrap();
    fixtures(dir.path());
    let before = snapshot(dir.path());
    let d = dir.path().to_str().unwrap();
    let args: Vec<String> = c.args.iter().map(|a| a.replace("{d}", d)).collect();
    let out = std::process::Command::new(assert_cmd::cargo::cargo_bin("fullcar"))
        .args(&args)
        .current_dir(dir.path())
        .env("FULLCAR_CACHE_DIR", dir.path().join("cache"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    if let Some(log) = std::env::var_os("FULLCAR_HOSTILE_LOG") {
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(log)
            .unwrap();
        let shown: Vec<&str> = c.args.iter().map(String::as_str).collect();
        writeln!(f, "$ fullcar {}\n{}", shown.join(" "), stderr.trim_end()).unwrap();
    }
    let mut wrong = Vec::new();
    if out.status.code() != Some(c.code) {
        wrong.push(format!("exit {:?}, expected {}", out.status.code(), c.code));
    }
    if !stderr.contains(&c.says) {
        wrong.push(format!("message lacks `{}`", c.says));
    }
    if stderr.contains("panicked") {
        wrong.push("panicked".into());
    }
    if stderr.matches("caused by").count() > 1 {
        wrong.push("repeated causes".into());
    }
    let after = snapshot(dir.path());
    if after != before {
        let changed: Vec<&String> = after
            .keys()
            .chain(before.keys())
            .filter(|k| after.get(*k) != before.get(*k))
            .collect();
        wrong.push(format!("the folder changed: {changed:?}"));
    }
    (!wrong.is_empty()).then(|| format!("{args:?}: {}\n  stderr: {stderr}", wrong.join("; ")))
}

/// Runs every case (in parallel), failing with the list of wrong ones.
pub fn run_all(cases: &[Case]) {
    let wrong: Vec<String> = cases.par_iter().filter_map(check).collect();
    assert!(
        wrong.is_empty(),
        "{} of {} hostile cases went wrong:\n{}",
        wrong.len(),
        cases.len(),
        wrong.join("\n")
    );
}

/// Minimal command lines, quick if ever accepted; `{d}/new.*` are outputs.
pub const BASES: [(&str, &str); 10] = [
    ("simulate", "simulate --periods 1 --out {d}/new.csv"),
    ("poincare", "poincare --transient 1 --points 2 --out {d}/new.csv"),
    ("lyapunov", "lyapunov --transient 1 --max-periods 40 --out {d}/new.json"),
    (
        "sweep",
        "sweep --from 3 --to 3.1 --step 0.05 --max-periods 20 --out {d}/new.csv",
    ),
    (
        "bifurcation",
        "bifurcation --count 2 --points 2 --transient 1 --max-periods 30 --out {d}/new.csv",
    ),
    (
        "chaos-map",
        "chaos-map --x frequency:3:4:2 --y d_n:1:2:2 --transient 1 --max-periods 30 --out {d}/new.csv",
    ),
    (
        "basin",
        "basin --x z_s:-0.1:0.1:2 --y z_s_dot:-1:1:2 --transient 1 --points 2 --max-periods 30 --out {d}/new.csv",
    ),
    (
        "sensitivity",
        "sensitivity --count 2 --params d_n --transient 1 --max-periods 30 --out {d}/new.csv",
    ),
    (
        "reproduce",
        "reproduce --step 1 --count 2 --points 2 --sensitivity-count 2 --out {d}/newdir",
    ),
    ("validate", "validate --per-set 1 --transient 1 --max-periods 30"),
];

fn base(name: &str) -> &'static str {
    BASES.iter().find(|b| b.0 == name).unwrap().1
}

/// Global options: the schedule and the parameters, on every command that
/// computes.
fn global_cases() -> Vec<Case> {
    let mut out = Vec::new();
    for (name, b) in BASES {
        for (v, code) in [
            ("0", 1),
            ("-1e-3", 1),
            ("nan", 1),
            ("inf", 1),
            ("x", 2),
            ("", 2),
        ] {
            out.push(case(&with(b, "--dt-max", v), code, "--dt-max"));
        }
        for (v, code) in [
            ("0", 1),
            ("-3", 2),
            ("x", 2),
            ("1e3", 2),
            ("99999999999", 2),
        ] {
            out.push(case(&with(b, "--min-steps", v), code, "--min-steps"));
        }
        if name == "validate" {
            // A built-in ensemble: it has no parameter options.
            for s in ["d_n=1.2", "x"] {
                out.push(case(&with(b, "--set", s), 2, "unexpected argument '--set'"));
            }
            out.push(case(
                &with(b, "--config", "{d}/good.toml"),
                2,
                "unexpected argument '--config'",
            ));
            continue;
        }
        for (s, says) in [
            ("d_n", "KEY=VALUE"),
            ("dn=1", "did you mean `d_n`"),
            ("Dn=0.8", "did you mean `d_n`"),
            ("z_s=0.1", "give it as --initial z_s=0.1"),
            ("=1", "KEY=VALUE"),
            ("d_n=", "d_n"),
            ("d_n=x", "d_n"),
            ("d_n=nan", "d_n"),
            ("d_n=inf", "d_n"),
            ("d_n=-1", "d_n"),
            ("m_s=0", "m_s"),
            ("m_s=-1500", "m_s"),
            ("g=1e999", "g"),
            ("tire_contact=sticky", "tire_contact"),
            ("tire_contact=1", "tire_contact"),
            ("d_n\u{1b}[31m=1", "\\u{1b}"),
        ] {
            out.push(case(&with(b, "--set", s), 1, says));
        }
        for (file, says) in [
            ("{d}/missing.toml", "missing.toml"),
            ("{d}/typo.toml", "did you mean `d_n`"),
            ("{d}/text.toml", "d_n"),
            ("{d}/broken.toml", "broken.toml"),
            ("{d}/binary.toml", "binary.toml"),
            ("{d}/negative.toml", "m_s"),
            ("{d}/dir.csv", "dir.csv"),
        ] {
            out.push(case(&with(b, "--config", file), 1, says));
        }
    }
    out
}

/// Values to try, each with the exit code it must give.
type Values<'a> = &'a [(&'a str, i32)];

/// Numeric options of each command: values that do not parse (exit 2) and
/// values that parse but make no sense (exit 1), each naming the option.
fn numeric_cases() -> Vec<Case> {
    // (command, flag, values that must be refused with their exit codes)
    let counts: &[(&str, i32)] = &[("0", 1), ("-1", 2), ("x", 2), ("1.5", 2), ("", 2)];
    let budgets: &[(&str, i32)] = &[("0", 1), ("-1", 2), ("x", 2), ("1", 1)];
    let unsigned: &[(&str, i32)] = &[("-1", 2), ("x", 2), ("1.5", 2), ("99999999999", 2)];
    let frequencies: &[(&str, i32)] = &[
        ("0", 1),
        ("-3", 1),
        ("nan", 1),
        ("inf", 1),
        ("1e999", 1),
        ("x", 2),
        ("", 2),
    ];
    let table: &[(&str, &str, Values, &str)] = &[
        ("simulate", "--periods", counts, "--periods"),
        ("simulate", "--every", counts, "--every"),
        ("simulate", "--transient", unsigned, "--transient"),
        ("simulate", "--frequency", frequencies, "frequency"),
        ("poincare", "--points", counts, "--points"),
        ("poincare", "--transient", unsigned, "--transient"),
        ("poincare", "--frequency", frequencies, "frequency"),
        ("lyapunov", "--max-periods", budgets, "--max-periods"),
        ("lyapunov", "--transient", unsigned, "--transient"),
        ("lyapunov", "--frequency", frequencies, "frequency"),
        ("sweep", "--max-periods", budgets, "--max-periods"),
        ("sweep", "--transient", unsigned, "--transient"),
        ("sweep", "--from", frequencies, "--from"),
        ("bifurcation", "--count", counts, "--count"),
        ("bifurcation", "--points", counts, "--points"),
        ("bifurcation", "--max-periods", budgets, "--max-periods"),
        ("bifurcation", "--transient", unsigned, "--transient"),
        ("chaos-map", "--max-periods", budgets, "--max-periods"),
        ("chaos-map", "--transient", unsigned, "--transient"),
        ("basin", "--points", counts, "--points"),
        ("basin", "--max-periods", budgets, "--max-periods"),
        ("basin", "--transient", unsigned, "--transient"),
        ("basin", "--frequency", frequencies, "frequency"),
        ("sensitivity", "--max-periods", budgets, "--max-periods"),
        ("sensitivity", "--transient", unsigned, "--transient"),
        ("sensitivity", "--frequency", frequencies, "frequency"),
        ("reproduce", "--points", counts, "--points"),
        ("validate", "--max-periods", budgets, "--max-periods"),
        ("validate", "--per-set", counts, "--per-set"),
    ];
    let mut out = Vec::new();
    for (command, flag, values, says) in table {
        for (v, code) in values.iter() {
            out.push(case(&with(base(command), flag, v), *code, says));
        }
    }
    let more: &[(&str, &str, &str, i32, &str)] = &[
        ("sweep", "--step", "0", 1, "step 0"),
        ("sweep", "--step", "-0.1", 1, "step -0.1"),
        ("sweep", "--step", "nan", 1, "step NaN"),
        ("sweep", "--step", "1e-12", 1, "more than"),
        ("sweep", "--step", "5", 1, "no larger than the range"),
        ("sweep", "--to", "2", 1, "reversed"),
        ("sweep", "--to", "inf", 1, "not a finite number"),
        ("sweep", "--to", "x", 2, "--to"),
        ("sweep", "--from", "3.1", 1, "step"),
        ("sweep", "--direction", "sideways", 2, "--direction"),
        ("bifurcation", "--from", "3", 1, "reversed"),
        ("bifurcation", "--to", "nan", 1, "not a finite number"),
        ("bifurcation", "--count", "99999999", 1, "more than"),
        ("bifurcation", "--param", "dn", 1, "did you mean `d_n`"),
        ("sweep", "--from", "3Hz", 2, "write 3, not 3Hz"),
        (
            "simulate",
            "--dt-max",
            "1ms",
            2,
            "give 1ms as a bare number",
        ),
        ("bifurcation", "--param", "tire_contact", 1, "tire_contact"),
        ("bifurcation", "--from", "-1", 1, "d_n"),
        ("bifurcation", "--continuation", "both", 2, "--continuation"),
        ("sensitivity", "--count", "1", 1, "--count 1"),
        ("sensitivity", "--count", "x", 2, "--count"),
        ("sensitivity", "--scale-from", "0", 1, "--scale-from"),
        ("sensitivity", "--scale-from", "-1", 1, "--scale-from"),
        ("sensitivity", "--scale-from", "nan", 1, "--scale-from"),
        ("sensitivity", "--scale-to", "inf", 1, "--scale-to"),
        ("sensitivity", "--scale-from", "3", 1, "below --scale-to"),
        ("sensitivity", "--params", "dn", 1, "did you mean `d_n`"),
        ("sensitivity", "--params", "frequency", 1, "--frequency"),
        ("reproduce", "--step", "0", 1, "--step"),
        ("reproduce", "--step", "-1", 1, "--step"),
        ("reproduce", "--step", "nan", 1, "--step"),
        ("reproduce", "--count", "0", 1, "--count"),
        (
            "reproduce",
            "--sensitivity-count",
            "1",
            1,
            "--sensitivity-count",
        ),
        ("validate", "--precision", "f16", 2, "--precision"),
        ("simulate", "--method", "euler", 2, "--method"),
    ];
    for (command, flag, v, code, says) in more {
        out.push(case(&with(base(command), flag, v), *code, says));
    }
    out
}

/// Grids: every axis flag with malformed, reversed, empty, overflowing and
/// oversized specs.
fn grid_cases() -> Vec<Case> {
    let mut out = Vec::new();
    let specs: &[(&str, &str, &str)] = &[
        ("frequency:1:2", "KEY:FROM:TO:N", "form"),
        ("frequency", "KEY:FROM:TO:N", "form"),
        ("frequency:2:1:3", "reversed", "reversed"),
        ("frequency:1:1:3", "empty", "empty"),
        ("frequency:1:2:0", "at least 1", "count"),
        ("frequency:1:2:1e12", "more than", "size"),
        ("frequency:1:2:2.5", "whole number", "whole"),
        ("frequency:1:2:-2", "whole number", "negative"),
        ("frequency:x:2:2", "not a finite number", "number"),
        ("frequency:nan:2:2", "not a finite number", "nan"),
        ("frequency:1:inf:2", "not a finite number", "inf"),
        ("frequency:0:2:2", "frequency", "rule"),
        ("freq:1:2:2", "did you mean `frequency`", "key"),
        ("tire_contact:1:2:2", "tire_contact", "text key"),
        ("d_n:-1e308:1e308:3", "overflows", "span"),
    ];
    for (spec, says, _) in specs {
        out.push(case(&with(base("chaos-map"), "--x", spec), 1, says));
        let y = spec.replace("frequency", "d_n").replace("freq:", "dn:");
        let says_y = says.replace("frequency", "d_n");
        if !y.starts_with("d_n:0:") {
            out.push(case(&with(base("chaos-map"), "--y", &y), 1, &says_y));
        }
    }
    out.push(case(
        &with(base("chaos-map"), "--y", "frequency:1:2:2"),
        1,
        "both vary",
    ));
    out.push(case(
        &with(
            &with(base("chaos-map"), "--x", "frequency:1:2:1000000").join(" "),
            "--y",
            "d_n:1:2:10000000",
        ),
        1,
        "cells",
    ));
    let states: &[(&str, &str)] = &[
        ("z_s:-1e308:1e308:3", "overflows"),
        ("zs:-1:1:2", "did you mean `z_s`"),
        ("z_s:1:-1:2", "reversed"),
        ("z_s:-1:1:0", "at least 1"),
        ("z_s:-1:1", "STATE:FROM:TO:N"),
        ("z_s:nan:1:2", "not a finite number"),
        ("z_s:-1:1:1e12", "more than"),
    ];
    for (spec, says) in states {
        out.push(case(&with(base("basin"), "--x", spec), 1, says));
        let says_y = if spec.contains("z_s") {
            says.replace("z_s", "phi")
        } else {
            says.to_string()
        };
        out.push(case(
            &with(base("basin"), "--y", &spec.replace("z_s", "phi")),
            1,
            &says_y,
        ));
    }
    out.push(case(&with(base("basin"), "--y", "z_s:-1:1:2"), 1, "both"));
    for (spec, says) in [
        ("d_n=0.5:1:3x", "whole number"),
        ("d_n:0.5:1:3", "KEY=FROM:TO:COUNT"),
        ("frequency=1:2:2", "the sweep's own axis"),
        ("dn=0.5:1:3", "did you mean `d_n`"),
        ("d_n=1:0.5:3", "reversed"),
        ("d_n=-1:1:3", "d_n"),
        ("d_n=0.5:1:0", "at least 1"),
    ] {
        out.push(case(&with(base("sweep"), "--vary", spec), 1, says));
    }
    for (v, says) in [
        ("d_n=x", "NAME=VALUE"),
        ("zz=1", "unknown state name `zz`"),
        ("z_s", "NAME=VALUE"),
        ("z_s=nan", "not a finite number"),
        ("z_s=inf", "not a finite number"),
        ("z_s=1e999", "not a finite number"),
        ("z_s=", "not a finite number"),
    ] {
        for command in ["simulate", "poincare", "lyapunov", "bifurcation", "basin"] {
            let says = if v == "d_n=x" {
                "unknown state name `d_n`"
            } else {
                says
            };
            out.push(case(&with(base(command), "--initial", v), 1, says));
        }
    }
    // An entry a basin's axis sets would be dropped: refused instead.
    for (axis, v) in [("--x", "z_s=0.01"), ("--y", "z_s_dot=-1")] {
        out.push(case(
            &with(base("basin"), "--initial", v),
            1,
            &format!("basin's {axis} axis"),
        ));
    }
    out
}

/// Output paths: missing folders, wrong extensions, directories, names too
/// long, and two outputs (or an output and the checkpoint) on one path.
fn path_cases() -> Vec<Case> {
    let mut out = Vec::new();
    let long = format!("{{d}}/{}.csv", "x".repeat(250));
    for name in [
        "simulate",
        "poincare",
        "sweep",
        "bifurcation",
        "chaos-map",
        "basin",
        "sensitivity",
    ] {
        let b = base(name);
        for (v, says) in [
            ("{d}/nowhere/x.csv", "does not exist"),
            ("{d}/x.txt", "must end in .csv"),
            ("{d}/.csv", "no name before .csv"),
            ("{d}/dir.csv", "is a directory"),
            ("{d}/sub/", "names a folder"),
            (long.as_str(), "too long"),
        ] {
            out.push(case(&with(b, "--out", v), 1, says));
        }
        for (v, says) in [
            ("{d}/x.jpg", "must end in .png"),
            ("{d}/nowhere/x.png", "does not exist"),
            ("{d}/dir.png", "is a directory"),
        ] {
            let a = with(&with(b, "--out", "{d}/old.csv").join(" "), "--plot", v);
            out.push(case(&a, 1, says));
        }
    }
    for name in ["sweep", "bifurcation", "chaos-map", "basin"] {
        let b = with(base(name), "--out", "{d}/old.csv").join(" ");
        for (v, says) in [
            ("{d}/old.csv", "same file as --out"),
            ("{d}/./old.csv", "same file as --out"),
            ("{d}/old.run.json", "same file as the run record"),
            ("{d}/garbage.ckpt", "not a usable checkpoint"),
            ("{d}/other.ckpt", "belongs to another run"),
            ("{d}/dir.csv", "dir.csv"),
        ] {
            out.push(case(&with(&b, "--checkpoint", v), 1, says));
        }
        for (v, says, code) in [
            ("0/3", "K/N", 1),
            ("4/3", "K/N", 1),
            ("x", "K/N", 1),
            ("1/0", "K/N", 1),
            ("-1/3", "K/N", 1),
            ("1/99999999999999999999", "K/N", 1),
            ("1/1000", "cannot be split", 1),
        ] {
            out.push(case(&with(&b, "--shard", v), code, says));
        }
        out.push(case(
            &with(&with(&b, "--shard", "1/2").join(" "), "--plot", "{d}/x.png"),
            1,
            "--plot cannot be used with --shard",
        ));
    }
    out.push(case(
        &with(base("sweep"), "--checkpoint", "{d}/new.jumps.csv"),
        1,
        "same file as the jumps file",
    ));
    out.push(case(
        &with(base("basin"), "--checkpoint", "{d}/new.attractors.csv"),
        1,
        "same file as the attractor table",
    ));
    out.push(case(
        &with(base("lyapunov"), "--out", "{d}/x.csv"),
        1,
        "must end in .json",
    ));
    out.push(case(
        &with(base("reproduce"), "--out", "{d}/old.csv"),
        1,
        "old.csv",
    ));
    out.push(case(
        &words("bifurcation --shard 1/2 --continuation up --out {d}/new.csv"),
        1,
        "--continuation",
    ));
    out
}

/// The other commands, engines and threads, and the command line itself.
fn misc_cases() -> Vec<Case> {
    let mut out = Vec::new();
    for (a, code, says) in [
        ("", 2, "Usage"),
        ("frobnicate", 2, "unrecognized subcommand"),
        ("simulate", 2, "--out"),
        ("simulate --periods", 2, "--periods"),
        ("simulate --out {d}/new.csv --unknown 1", 2, "--unknown"),
        ("merge --out {d}/new.csv", 2, "SHARD.csv"),
        (
            "merge {d}/old.csv --out {d}/new.csv",
            1,
            "no shard manifest",
        ),
        ("merge {d}/missing.csv --out {d}/new.csv", 1, "missing.csv"),
        ("merge {d}/old.csv --out {d}/old.csv", 1, "same file"),
        ("merge {d}/old.csv --out {d}/x.txt", 1, "must end in .csv"),
        (
            "merge --set d_n=1 {d}/old.csv --out {d}/new.csv",
            2,
            "unexpected argument '--set'",
        ),
        (
            "merge --config {d}/good.toml {d}/old.csv --out {d}/new.csv",
            2,
            "unexpected argument '--config'",
        ),
        ("info --dt-max 1e-4", 2, "`--dt-max` is an option of"),
        ("info --set d_n=1", 2, "unexpected argument '--set'"),
        (
            "params --min-steps 50",
            2,
            "unexpected argument '--min-steps'",
        ),
        ("params --size 800x600", 2, "not of `params`"),
        ("validate --set d_n=1", 2, "unexpected argument '--set'"),
        ("orbit --plot {d}/o.png", 2, "unexpected argument '--plot'"),
        ("params --set d_n=x", 1, "d_n"),
        ("params --config {d}/missing.toml", 1, "missing.toml"),
        ("verify", 2, "NAME.run.json"),
        ("verify {d}/old.json", 1, "not a fullcar run record"),
        ("verify {d}/missing.run.json", 1, "missing.run.json"),
        ("verify {d}/dir.csv", 1, "dir.csv"),
        (
            "verify --set d_n=1 {d}/old.json",
            2,
            "unexpected argument '--set'",
        ),
        ("bench --set d_n=1", 2, "unexpected argument '--set'"),
        ("bench --members 0 --no-save", 1, "--members"),
        ("bench --members 4,x --no-save", 2, "--members"),
        ("bench --periods 0 --no-save", 1, "--periods"),
        ("bench --repeat 0 --no-save", 1, "--repeat"),
        (
            "bench --threads 100000 --backend cpu --no-save",
            1,
            "--threads 100000",
        ),
        ("bench --json {d}/x.csv --no-save", 1, "must end in .json"),
        (
            "bench --members 99999999999 --no-save --backend cpu",
            1,
            "memory",
        ),
        ("bench --backend quantum", 2, "--backend"),
    ] {
        out.push(case(&words(a), code, says));
    }
    for name in [
        "poincare",
        "sweep",
        "bifurcation",
        "chaos-map",
        "basin",
        "sensitivity",
        "lyapunov",
    ] {
        let b = base(name);
        out.push(case(&with(b, "--threads", "100000"), 1, "--threads 100000"));
        out.push(case(&with(b, "--threads", "-1"), 2, "--threads"));
        out.push(case(
            &with(&with(b, "--backend", "cpu").join(" "), "--precision", "f32"),
            1,
            "--precision f32",
        ));
        out.push(case(&with(b, "--backend", "tpu"), 2, "--backend"));
    }
    out.push(case(
        &words("simulate --periods 2000000000 --min-steps 4000000000 --out {d}/new.csv"),
        1,
        "memory",
    ));
    out.push(case(&words("validate --per-set 999999999999"), 1, "memory"));
    out
}

/// The cases by class.
pub fn classes() -> Vec<(&'static str, Vec<Case>)> {
    vec![
        (
            "global options (schedule, --set, --config) on every command",
            global_cases(),
        ),
        ("numeric options per command", numeric_cases()),
        ("grids, axes, --vary and --initial", grid_cases()),
        (
            "output paths, collisions, checkpoints and shards",
            path_cases(),
        ),
        (
            "other commands, engines, threads, the command line",
            misc_cases(),
        ),
    ]
}

pub fn all_cases() -> Vec<Case> {
    classes().into_iter().flat_map(|c| c.1).collect()
}

#[test]
fn hostile_command_lines_are_refused_and_leave_the_folder_as_it_was() {
    for (class, cases) in classes() {
        eprintln!("{:>4}  {class}", cases.len());
    }
    let cases = all_cases();
    assert!(cases.len() >= 300, "only {} cases", cases.len());
    run_all(&cases);
}

#[test]
fn a_runaway_simulation_says_so_in_its_output_and_on_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let o = std::process::Command::new(assert_cmd::cargo::cargo_bin("fullcar"))
        .args([
            "simulate",
            "--set",
            "d_n=0",
            "--set",
            "amplitude=10",
            "--periods",
            "20",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("failed (runaway)"), "{stderr}");
    let text = std::fs::read_to_string(&out).unwrap();
    let last = text.lines().last().unwrap();
    assert!(last.ends_with(",runaway"), "{last}");
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[1..lines.len() - 1].iter().all(|l| l.ends_with(",ok")));
}

fn fullcar_cmd() -> std::process::Command {
    std::process::Command::new(assert_cmd::cargo::cargo_bin("fullcar"))
}

/// Runs `args` expecting success; returns stderr.
fn ok(args: &[&str]) -> String {
    let o = fullcar_cmd().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{args:?}: {stderr}");
    stderr
}

/// Runs `args` expecting a refusal holding `says`; returns stderr.
fn refused(args: &[&str], says: &str) -> String {
    let o = fullcar_cmd().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "{args:?}: {stderr}");
    assert!(stderr.contains(says), "{args:?}: `{says}` not in {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

fn at(dir: &Path, name: &str) -> String {
    dir.join(name).to_str().unwrap().to_string()
}

const MAP: [&str; 9] = [
    "chaos-map",
    "--x",
    "frequency:3:4:4",
    "--y",
    "d_n:1:1.5:2",
    "--transient",
    "5",
    "--max-periods",
    "64",
];

#[test]
fn tampered_truncated_swapped_or_foreign_shards_are_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for k in 1..=2 {
        ok(&[
            &MAP[..],
            &[
                "--shard",
                &format!("{k}/2"),
                "--out",
                &at(d, &format!("s{k}.csv")),
            ],
        ]
        .concat());
    }
    // A shard of another run (another grid), in the place of shard 2.
    let mut other = MAP;
    other[4] = "d_n:1:1.6:2";
    ok(&[&other[..], &["--shard", "2/2", "--out", &at(d, "o2.csv")]].concat());
    let (s1, s2, merged) = (at(d, "s1.csv"), at(d, "s2.csv"), at(d, "m.csv"));
    let merge = |a: &str, b: &str, says: &str| {
        refused(&["merge", a, b, "--out", &merged], says);
        assert!(
            !Path::new(&merged).exists(),
            "a refused merge wrote its output"
        );
    };
    let original = std::fs::read(&s2).unwrap();
    let text = String::from_utf8(original.clone()).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // truncated: the last row gone
    std::fs::write(&s2, lines[..lines.len() - 1].join("\n") + "\n").unwrap();
    merge(
        &s1,
        &s2,
        "s2.csv is not the file its shard manifest describes",
    );
    // edited: one digit changed
    let edited = text.replacen("1.5,", "1.6,", 1);
    assert_ne!(edited, text);
    std::fs::write(&s2, edited).unwrap();
    merge(
        &s1,
        &s2,
        "s2.csv is not the file its shard manifest describes",
    );
    // reordered rows
    let mut rows = lines.clone();
    rows.swap(1, 2);
    std::fs::write(&s2, rows.join("\n") + "\n").unwrap();
    merge(
        &s1,
        &s2,
        "s2.csv is not the file its shard manifest describes",
    );
    // swapped bodies: shard 1's rows under shard 2's manifest
    std::fs::write(&s2, std::fs::read(&s1).unwrap()).unwrap();
    merge(
        &s1,
        &s2,
        "s2.csv is not the file its shard manifest describes",
    );
    std::fs::write(&s2, &original).unwrap();
    // a shard of another run, and a repeated one
    merge(&s1, &at(d, "o2.csv"), "o2.csv belongs to another run");
    merge(&s1, &s1, "s1.csv is given twice");
    // a manifest that lies about its slice
    let m2 = format!("{s2}.shard.json");
    let manifest = std::fs::read_to_string(&m2).unwrap();
    std::fs::write(
        &m2,
        manifest.replace("\"first_member\": 4", "\"first_member\": 3"),
    )
    .unwrap();
    merge(&s1, &s2, "is not a slice of the run");
    std::fs::write(&m2, "{ not json").unwrap();
    merge(&s1, &s2, "is not a shard manifest");
    std::fs::write(&m2, &manifest).unwrap();
    ok(&["merge", &s1, &s2, "--out", &merged]);
    assert!(ok(&["verify", &at(d, "m.run.json")]).is_empty());
}

#[test]
fn verify_says_which_files_changed() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, png) = (at(dir.path(), "t.csv"), at(dir.path(), "t.png"));
    ok(&["simulate", "--periods", "1", "--out", &csv, "--plot", &png]);
    let record = at(dir.path(), "t.run.json");
    let o = fullcar_cmd().args(["verify", &record]).output().unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("ok       ") && text.contains("all 2 files as written"),
        "{text}"
    );
    std::fs::write(&png, "not the figure").unwrap();
    let o = fullcar_cmd().args(["verify", &record]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text.contains("CHANGED  ") && text.contains("t.png"),
        "{text}"
    );
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&record).unwrap()).unwrap();
    assert_eq!(r["identity"]["determinants"]["run"]["params"]["d_n"], 1.0);
    assert_eq!(r["counts"]["ok"], 1);
    assert!(r["command_line"][1] == "simulate" && r["fullcar"]["version"] == "0.1.0");
}

/// Starts `args`, waits until `marker` exists, and kills the run with `sig`.
fn start_and_signal(
    args: &[String],
    marker: &dyn Fn() -> bool,
    sig: i32,
) -> std::process::ExitStatus {
    let mut child = fullcar_cmd()
        .args(args)
        .stderr(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while !marker() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "{args:?} ended too soon"
        );
        assert!(
            started.elapsed().as_secs() < 60,
            "{args:?}: nothing to wait for"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(
        child.try_wait().unwrap().is_none(),
        "{args:?} ended too soon"
    );
    // SAFETY: signalling our own child process.
    unsafe { libc::kill(child.id() as i32, sig) };
    child.wait().unwrap()
}

fn partials(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.contains(".partial-") || n.contains(".backup-"))
        .collect()
}

const LONG: [&str; 9] = [
    "bifurcation",
    "--from",
    "0.8",
    "--to",
    "1.2",
    "--count",
    "48",
    "--transient",
    "300",
];

/// A run whose verdicts come out one after another over a second or two:
/// its period-1 values decide within a few hundred periods, its chaotic
/// ones after 4096. A kill after its first checkpoint lines catches it
/// mid-run, and resuming it costs a fraction of [`LONG`].
const TRICKLE: [&str; 9] = [
    "bifurcation",
    "--from",
    "0.3",
    "--to",
    "2",
    "--count",
    "12",
    "--transient",
    "300",
];

#[test]
fn sigint_and_sigterm_leave_no_temporary_files_and_sigkill_leftovers_are_cleared() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = at(d, "b.csv");
    std::fs::write(&out, "old").unwrap();
    let args: Vec<String> = [&LONG[..], &["--out", &out]]
        .concat()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let started = || !partials(d).is_empty();
    for (sig, code) in [(libc::SIGINT, 130), (libc::SIGTERM, 143)] {
        let status = start_and_signal(&args, &started, sig);
        assert_eq!(status.code(), Some(code), "signal {sig}");
        assert!(
            partials(d).is_empty(),
            "signal {sig} left {:?}",
            partials(d)
        );
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "old");
    }
    let status = start_and_signal(&args, &started, libc::SIGKILL);
    assert!(status.code().is_none());
    assert!(
        !partials(d).is_empty(),
        "SIGKILL leaves its temporary files"
    );
    // The next run writing the same outputs clears them (a short one here).
    let quick: Vec<&str> = vec![
        "bifurcation",
        "--count",
        "2",
        "--points",
        "2",
        "--transient",
        "1",
        "--max-periods",
        "30",
        "--out",
        &out,
    ];
    ok(&quick);
    assert!(partials(d).is_empty(), "left: {:?}", partials(d));
    assert_ne!(std::fs::read_to_string(&out).unwrap(), "old");
}

#[test]
fn a_resume_refuses_an_edited_config_and_accepts_reordered_flags_and_other_threads() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (cfg, ckpt, whole, resumed) = (
        at(d, "c.toml"),
        at(d, "run.ckpt"),
        at(d, "whole.csv"),
        at(d, "resumed.csv"),
    );
    std::fs::write(&cfg, "amplitude = 0.08\n").unwrap();
    let base: Vec<&str> = [&TRICKLE[..], &["--config", &cfg, "--points", "50"]].concat();
    ok(&[&base[..], &["--out", &whole]].concat());
    let run: Vec<String> = [&base[..], &["--out", &resumed, "--checkpoint", &ckpt]]
        .concat()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let status = start_and_signal(&run, &|| Path::new(&ckpt).exists(), libc::SIGKILL);
    assert!(status.code().is_none());
    std::fs::write(&cfg, "amplitude = 0.09\n").unwrap();
    let run_refs: Vec<&str> = run.iter().map(String::as_str).collect();
    refused(&run_refs, "run.params.amplitude: 0.09 here, 0.08 there");
    std::fs::write(&cfg, "amplitude = 0.08\n").unwrap();
    // The same run with its flags in another order and on one thread.
    let mut reordered: Vec<&str> = vec![
        "bifurcation",
        "--config",
        &cfg,
        "--checkpoint",
        &ckpt,
        "--threads",
        "1",
        "--out",
        &resumed,
        "--points",
        "50",
    ];
    reordered.extend(&TRICKLE[1..]);
    let said = ok(&reordered);
    assert!(said.contains("resuming from"), "{said}");
    assert_eq!(
        std::fs::read(&whole).unwrap(),
        std::fs::read(&resumed).unwrap()
    );
    assert!(!Path::new(&ckpt).exists());
}

/// A change made to a journal line.
type Edit = Box<dyn Fn(&mut serde_json::Value)>;

/// A journal line with its verdict changed by `edit` and its checksum made
/// to match again (a forger who knows the scheme).
fn forge(header: &str, line: &str, edit: &dyn Fn(&mut serde_json::Value)) -> String {
    use fullcar::analysis::journal::VerdictRecord;
    let h: serde_json::Value = serde_json::from_str(header).unwrap();
    let hash = h["identity"]["hash"].as_str().unwrap().to_string();
    let mut l: serde_json::Value = serde_json::from_str(line).unwrap();
    edit(&mut l);
    let v: Result<VerdictRecord, _> = serde_json::from_value(l["verdict"].clone());
    let (Some(t), Some(p), Ok(v)) = (l["track"].as_u64(), l["point"].as_u64(), v) else {
        return l.to_string();
    };
    let body = serde_json::to_string(&(t, p, &v)).unwrap();
    l["sum"] = fullcar::output::record::sha256_hex(format!("{hash}\n{body}").as_bytes()).into();
    l.to_string()
}

#[test]
fn forged_checkpoint_lines_are_refused_or_harmless_never_a_panic() {
    use serde_json::json;
    let edits: Vec<(&str, Edit)> = vec![
        (
            "no points",
            Box::new(|l| l["verdict"]["points"] = json!([])),
        ),
        (
            "3 exponent fields",
            Box::new(|l| l["verdict"]["exponent"] = json!([1, 2, 3])),
        ),
        (
            "short max_abs",
            Box::new(|l| l["verdict"]["max_abs"] = json!([1])),
        ),
        (
            "short final state",
            Box::new(|l| l["verdict"]["final_state"] = json!([1, 2])),
        ),
        (
            "period-99",
            Box::new(|l| l["verdict"]["class"] = json!("period-99")),
        ),
        (
            "period-0",
            Box::new(|l| l["verdict"]["class"] = json!("period-0")),
        ),
        (
            "a strange class",
            Box::new(|l| l["verdict"]["class"] = json!("wobbly")),
        ),
        (
            "huge periods",
            Box::new(|l| l["verdict"]["periods"] = json!(u32::MAX)),
        ),
        (
            "NaN state",
            Box::new(|l| l["verdict"]["final_state"] = json!(vec![f64::NAN.to_bits(); 14])),
        ),
        (
            "a far track",
            Box::new(|l| l["track"] = json!(1_000_000_000u64)),
        ),
        ("a later point", Box::new(|l| l["point"] = json!(7))),
        ("a negative track", Box::new(|l| l["track"] = json!(-1))),
    ];
    let commands: [&[&str]; 2] = [
        &[
            "chaos-map",
            "--x",
            "frequency:2:4:8",
            "--y",
            "d_n:0.6:1.2:8",
            "--transient",
            "5",
            "--max-periods",
            "400",
        ],
        &TRICKLE,
    ];
    for command in commands {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let (out, ckpt) = (at(d, "o.csv"), at(d, "run.ckpt"));
        let run: Vec<String> = [command, &["--out", &out, "--checkpoint", &ckpt]]
            .concat()
            .iter()
            .map(|s| s.to_string())
            .collect();
        let has_lines = || std::fs::read_to_string(&ckpt).is_ok_and(|t| t.lines().count() >= 3);
        start_and_signal(&run, &has_lines, libc::SIGKILL);
        let text = std::fs::read_to_string(&ckpt).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (what, edit) in &edits {
            let forged = forge(lines[0], lines[1], edit.as_ref());
            std::fs::write(&ckpt, format!("{}\n{forged}\n", lines[0])).unwrap();
            let o = fullcar_cmd().args(&run).output().unwrap();
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert!(
                !stderr.contains("panicked"),
                "{command:?}, {what}: {stderr}"
            );
            assert!(
                o.status.success() || (o.status.code() == Some(1) && stderr.contains("run.ckpt")),
                "{command:?}, {what}: {stderr}"
            );
        }
    }
}

#[test]
fn gpu_probing_prints_nothing_of_the_vulkan_loader() {
    let dir = tempfile::tempdir().unwrap();
    let out = at(dir.path(), "p.csv");
    let o = fullcar_cmd()
        .args([
            "poincare",
            "--transient",
            "1",
            "--points",
            "2",
            "--backend",
            "auto",
            "--out",
            &out,
        ])
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("FULLCAR_GPU_DEBUG")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(!stderr.contains("XDG_RUNTIME_DIR"), "{stderr}");
    assert_eq!(stderr.matches("backend:").count(), 1, "{stderr}");
}
