//! The analyses' outputs through the real binary: CSVs parse back with their
//! headers, figures have the expected size and are not blank, `--vary`
//! equals separate sweeps, `reproduce` writes every figure and its summary,
//! `bench` its rows and the crossover.

use super::cli_common::{check_figure, fullcar, ok, p, read_csv};
use std::path::Path;

#[test]
fn sweep_csv_jumps_and_figure() {
    let dir = tempfile::tempdir().unwrap();
    let (csv_path, png) = (p(dir.path(), "s.csv"), p(dir.path(), "s.png"));
    ok(&[
        "sweep", "--from", "2.8", "--to", "4", "--step", "0.1", "--out", &csv_path, "--plot", &png,
    ]);
    let (header, rows) = read_csv(Path::new(&csv_path));
    assert_eq!(
        header,
        "direction,frequency,class,periods,max_z_s,max_phi,max_theta,max_z_ufl,max_z_ufr,max_z_url,max_z_urr,lyapunov,lyapunov_se,exponent_sign,start,status"
            .split(',')
            .collect::<Vec<_>>()
    );
    assert_eq!(rows.len(), 2 * 13);
    assert_eq!(rows[0][0], "up");
    assert_eq!(rows[13][0], "down");
    assert_eq!(rows[13][1], "4");
    assert!(rows
        .iter()
        .all(|r| r[15] == "ok" && r[4].parse::<f64>().unwrap() > 0.0));
    assert!(rows
        .iter()
        .all(|r| fullcar::analysis::verdict::Class::parse(&r[2]).is_some()));
    assert!(rows.iter().all(|r| r[3].parse::<u32>().unwrap() >= 9));
    assert_eq!(
        (rows[0][14].as_str(), rows[1][14].as_str()),
        ("initial", "continued")
    );
    let (jh, _) = read_csv(&dir.path().join("s.jumps.csv"));
    assert_eq!(jh[0], "direction");
    let (bh, _) = read_csv(&dir.path().join("s.bands.csv"));
    assert_eq!(
        bh,
        [
            "direction",
            "frequency_from",
            "frequency_to",
            "rows",
            "class",
            "composition"
        ]
    );
    check_figure(Path::new(&png), (1400, 1000));
}

#[test]
fn vary_gives_the_rows_of_separate_sweeps() {
    let dir = tempfile::tempdir().unwrap();
    let vary = p(dir.path(), "vary.csv");
    let heat = p(dir.path(), "vary.png");
    let sweep = ["sweep", "--from", "3", "--to", "3.6", "--step", "0.2"];
    ok(&[
        &sweep[..],
        &["--vary", "d_n=0.8:1.2:3", "--out", &vary, "--plot", &heat],
    ]
    .concat());
    let (header, rows) = read_csv(Path::new(&vary));
    assert_eq!(header[1], "d_n");
    check_figure(Path::new(&heat), (1600, 800));
    for (i, v) in ["0.8", "1", "1.2"].iter().enumerate() {
        let single = p(dir.path(), &format!("single{i}.csv"));
        ok(&[
            &sweep[..],
            &["--set", &format!("d_n={v}"), "--out", &single],
        ]
        .concat());
        let (_, expected) = read_csv(Path::new(&single));
        let got: Vec<Vec<String>> = rows
            .iter()
            .filter(|r| r[1] == *v)
            .map(|r| [&r[..1], &r[2..]].concat())
            .collect();
        assert_eq!(got, expected, "d_n = {v}");
    }
}

#[test]
fn poincare_and_bifurcation_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let (pc, pp) = (p(dir.path(), "p.csv"), p(dir.path(), "p.png"));
    ok(&[
        "poincare",
        "--frequency",
        "3.4",
        "--transient",
        "20",
        "--points",
        "50",
        "--out",
        &pc,
        "--plot",
        &pp,
    ]);
    let (header, rows) = read_csv(Path::new(&pc));
    assert_eq!(header[0], "period");
    assert_eq!(header[1..], fullcar::model::STATE_NAMES);
    assert_eq!(rows.len(), 50);
    // The first point is the end of the first period after the transient.
    assert_eq!((rows[0][0].as_str(), rows[49][0].as_str()), ("21", "70"));
    check_figure(Path::new(&pp), (1600, 900));

    let (bc, bp) = (p(dir.path(), "b.csv"), p(dir.path(), "b.png"));
    ok(&[
        "bifurcation",
        "--from",
        "0.8",
        "--to",
        "1.6",
        "--count",
        "5",
        "--transient",
        "20",
        "--points",
        "10",
        "--out",
        &bc,
        "--plot",
        &bp,
    ]);
    let (header, rows) = read_csv(Path::new(&bc));
    assert_eq!(
        header,
        "d_n,k,z_s,phi,theta,z_ufl,z_ufr,z_url,z_urr,class,periods,lyapunov,lyapunov_se,status"
            .split(',')
            .collect::<Vec<_>>()
    );
    assert_eq!(rows.len(), 50, "ten settled points per value");
    assert!(rows
        .iter()
        .all(|r| fullcar::analysis::verdict::Class::parse(&r[9]).is_some()));
    check_figure(Path::new(&bp), (1600, 1100));
    // --states all adds the seven rates after the displacements; the
    // displacements are the same numbers.
    let all = p(dir.path(), "all.csv");
    ok(&[
        "bifurcation",
        "--from",
        "0.8",
        "--to",
        "1.6",
        "--count",
        "5",
        "--transient",
        "20",
        "--points",
        "10",
        "--states",
        "all",
        "--out",
        &all,
    ]);
    let (h_all, r_all) = read_csv(Path::new(&all));
    assert_eq!(h_all.len(), header.len() + 7);
    assert_eq!(h_all[9], "z_s_dot");
    assert_eq!(h_all[16], "class");
    assert_eq!(r_all.len(), rows.len());
    assert_eq!(r_all[7][..9], rows[7][..9]);

    let cont = p(dir.path(), "c.csv");
    ok(&[
        "bifurcation",
        "--param",
        "amplitude",
        "--from",
        "0.01",
        "--to",
        "0.05",
        "--count",
        "3",
        "--transient",
        "5",
        "--points",
        "4",
        "--continuation",
        "down",
        "--out",
        &cont,
    ]);
    let (header, rows) = read_csv(Path::new(&cont));
    assert_eq!(header[0], "amplitude");
    assert_eq!(
        rows[0][0], "0.05",
        "down continuation visits the largest value first"
    );
}

#[test]
fn reproduce_writes_every_figure_and_a_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = p(dir.path(), "paper");
    // At twice the default step (and a coarse sweep) the run takes the
    // same paths at half the cost; the fold at 3.8386 Hz moves by 7e-6 Hz.
    let text = ok(&[
        "reproduce",
        "--out",
        &out,
        "--dt-max",
        "2e-3",
        "--step",
        "0.1",
        "--count",
        "6",
        "--points",
        "20",
        "--sensitivity-count",
        "3",
    ]);
    for f in [
        "fig2_sweep.csv",
        "fig2_sweep.jumps.csv",
        "fig2_sweep.bands.csv",
        "fig2_sweep.png",
        "fig2_branches.csv",
        "fig2_branches.points.json",
        "fig2_branches.png",
        "fig3_poincare.csv",
        "fig3_poincare.png",
        "fig4_bifurcation.csv",
        "fig4_bifurcation.png",
        "fig5_sensitivity.csv",
        "fig5_sensitivity.ranking.csv",
        "fig5_sensitivity.windows.csv",
        "fig5_sensitivity.png",
        "overview.png",
        "summary.txt",
        "summary.json",
        "fig2_sweep.summary.json",
        "run.json",
    ] {
        assert!(Path::new(&out).join(f).exists(), "{f} missing");
    }
    // The run record names every file written, and they verify.
    let record: serde_json::Value =
        serde_json::from_slice(&std::fs::read(Path::new(&out).join("run.json")).unwrap()).unwrap();
    assert_eq!(record["files"].as_array().unwrap().len(), 19);
    check_figure(&Path::new(&out).join("overview.png"), (2100, 650));
    ok(&["verify", &format!("{out}/run.json")]);
    let summary = std::fs::read_to_string(Path::new(&out).join("summary.txt")).unwrap();
    for needle in [
        "jumps up",
        "continued through their folds",
        "fold            3.8386",
        "paper 4.00 Hz",
        "unstable region",
        "beats",
        "Fig. 3",
        "D_N",
        "Why fullcar",
        "Fig. 5",
        "Run time",
    ] {
        assert!(summary.contains(needle), "`{needle}` not in {summary}");
    }
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(Path::new(&out).join("summary.json")).unwrap(),
    )
    .unwrap();
    for key in [
        "settings",
        "sweep",
        "at_3_4_hz",
        "bifurcation_d_n",
        "stiffness_check",
        "sensitivity_3_4_hz",
        "timing_s",
    ] {
        assert!(json.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(
        json["sweep"]["paper_comparison"].as_array().unwrap().len(),
        4
    );
    assert!(json["sweep"]["explanations"].is_array());
    assert!(text.contains("Fig. 4"));
}

#[test]
fn lyapunov_chaos_map_and_basin_outputs() {
    let text = ok(&["lyapunov", "--frequency", "1"]);
    assert!(
        text.contains("largest Lyapunov exponent")
            && text.contains("exponent: negative")
            && text.contains("verdict: period-1"),
        "{text}"
    );
    let short = ok(&["lyapunov", "--frequency", "3.4", "--max-periods", "200"]);
    assert!(short.contains("verdict: undecided"), "{short}");

    let dir = tempfile::tempdir().unwrap();
    let (cm, cp) = (p(dir.path(), "cm.csv"), p(dir.path(), "cm.png"));
    ok(&[
        "chaos-map",
        "--x",
        "frequency:2:5:4",
        "--y",
        "d_n:0.5:1.5:3",
        "--transient",
        "10",
        "--max-periods",
        "300",
        "--out",
        &cm,
        "--plot",
        &cp,
    ]);
    let (header, rows) = read_csv(Path::new(&cm));
    assert_eq!(
        header,
        [
            "frequency",
            "d_n",
            "class",
            "periods",
            "lyapunov",
            "lyapunov_se",
            "exponent_sign",
            "status"
        ]
    );
    assert_eq!(rows.len(), 12);
    assert!(rows
        .iter()
        .all(|r| r[4].parse::<f64>().unwrap().is_finite()));
    assert!(rows
        .iter()
        .all(|r| ["positive", "negative", "zero", "undecided"].contains(&r[6].as_str())));
    check_figure(Path::new(&cp), (900, 800));

    let (bc, bp) = (p(dir.path(), "b.csv"), p(dir.path(), "b.png"));
    let text = ok(&[
        "basin",
        "--x",
        "z_s:-0.3:0.3:4",
        "--y",
        "theta:-0.1:0.1:3",
        "--transient",
        "30",
        "--points",
        "20",
        "--out",
        &bc,
        "--plot",
        &bp,
    ]);
    assert!(text.contains("fraction"), "{text}");
    let (header, rows) = read_csv(Path::new(&bc));
    assert_eq!(
        header,
        ["z_s", "theta", "attractor", "class", "periods", "lyapunov"]
    );
    assert_eq!(rows.len(), 12);
    let (ah, arows) = read_csv(&dir.path().join("b.attractors.csv"));
    assert_eq!(
        &ah[..7],
        ["id", "class", "period", "members", "fraction", "lyapunov", "max_z_s"]
    );
    assert_eq!(ah.len(), 7 + 14);
    let members: usize = arows.iter().map(|r| r[3].parse::<usize>().unwrap()).sum();
    assert_eq!(members, 12);
    check_figure(Path::new(&bp), (1200, 950));
}

/// `fullcar bench`: a row per engine and size with the fields issue 6 names,
/// member-steps matching the ensemble, and the GPU/CPU crossover line when a
/// GPU ran.
#[test]
fn bench_writes_its_rows_and_the_crossover() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    let cache = dir.path().join("cache");
    let out = fullcar()
        .args(["bench", "--members", "16,64", "--periods", "1", "--json"])
        .arg(&json)
        .env("FULLCAR_CACHE_DIR", &cache)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let fields = [
        "backend",
        "precision",
        "device",
        "members",
        "steps",
        "wall_s",
        "member_steps_per_s",
        "speedup_vs_cpu1",
        "peak_fraction",
    ];
    for r in &rows {
        for f in fields {
            assert!(r.get(f).is_some(), "row lacks {f}: {r}");
        }
        let (steps, wall) = (r["steps"].as_f64().unwrap(), r["wall_s"].as_f64().unwrap());
        let rate = r["member_steps_per_s"].as_f64().unwrap();
        assert!(steps > 0.0 && wall > 0.0, "{r}");
        assert!((rate - steps / wall).abs() <= 1e-9 * rate, "{r}");
    }
    let of = |backend: &'static str| rows.iter().filter(move |r| r["backend"] == backend);
    assert_eq!(of("cpu1").count(), 1);
    assert_eq!(of("cpu1").next().unwrap()["speedup_vs_cpu1"], 1.0);
    assert_eq!(of("cpu").count(), 2);
    // 16 members at 2-6 Hz on the 1e-3 s grid: 167-500 steps each, one period.
    let cpu16 = of("cpu").find(|r| r["members"] == 16).unwrap();
    let steps16 = cpu16["steps"].as_u64().unwrap();
    assert!((16 * 167..=16 * 500).contains(&steps16), "{cpu16}");
    for r in of("cpu") {
        // The peak is estimated from /proc/cpuinfo (Linux) and measured with
        // FMA chains (x86-64); CI runs on Linux.
        let peak = r["peak_fraction"].as_f64();
        assert_eq!(peak.is_some(), cfg!(target_os = "linux"), "{r}");
        assert!(peak.is_none_or(|p| p > 0.0 && p < 1.0), "{r}");
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        assert!(stderr.contains("measured (FMA chains on"), "{stderr}");
        assert!(stderr.contains("estimate"), "{stderr}");
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    if super::gpu_common::require_gpu() {
        assert_eq!(of("gpu").count(), 2, "{stdout}");
        assert!(of("gpu").all(|r| r["peak_fraction"].is_null()));
        // The software adapter's crossover is printed, and not saved for
        // `auto`, which never uses one.
        let said = [
            "the gpu overtakes",
            "the gpu is faster",
            "the cpu is faster",
            "trade places",
        ];
        assert!(said.iter().any(|s| stdout.contains(s)), "{stdout}");
        assert!(stdout.contains("is a software adapter"), "{stdout}");
        assert!(!cache.exists(), "a software crossover was saved");
    }
}

#[test]
fn orbit_writes_its_multipliers_and_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let out = p(dir.path(), "o.json");
    let said = ok(&[
        "orbit",
        "--frequency",
        "4.6",
        "--transient",
        "300",
        "--out",
        &out,
    ]);
    assert!(
        said.contains("period-1 orbit at 4.6 Hz: unstable"),
        "{said}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(json["stability"], "unstable");
    assert_eq!(json["multipliers"].as_array().unwrap().len(), 14);
    assert!(json["residual"].as_f64().unwrap() < 1e-9);
    let lead = &json["multipliers"][0];
    assert!(lead["re"].as_f64().unwrap() < -1.0, "{lead}");
    let (header, rows) = read_csv(&dir.path().join("o.multipliers.csv"));
    assert_eq!(header, ["index", "re", "im", "modulus", "modulus_error"]);
    assert_eq!(rows.len(), 14);
    assert!(dir.path().join("o.run.json").exists());
}

#[test]
fn lyapunov_spectrum_writes_fourteen_exponents_and_their_trace() {
    let dir = tempfile::tempdir().unwrap();
    let (out, trace) = (p(dir.path(), "s.json"), p(dir.path(), "s.csv"));
    let said = ok(&[
        "lyapunov",
        "--spectrum",
        "--spectrum-periods",
        "200",
        "--out",
        &out,
        "--trace",
        &trace,
    ]);
    assert!(
        said.contains("time average of the Jacobian's trace"),
        "{said}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let exps = json["exponents"].as_array().unwrap();
    assert_eq!(exps.len(), 14);
    let values: Vec<f64> = exps.iter().map(|e| e["value"].as_f64().unwrap()).collect();
    assert!(
        values.windows(2).all(|w| w[0] >= w[1]),
        "largest first: {values:?}"
    );
    let (sum, tr) = (
        json["sum"].as_f64().unwrap(),
        json["trace_mean"].as_f64().unwrap(),
    );
    assert!((sum - tr).abs() < 0.1, "{sum} vs {tr}");
    let (header, rows) = read_csv(Path::new(&trace));
    assert_eq!(header.len(), 16);
    assert_eq!(rows.len(), 200);
}

#[test]
fn continue_writes_the_branch_and_its_period_doubling() {
    let dir = tempfile::tempdir().unwrap();
    let (out, png) = (p(dir.path(), "b.csv"), p(dir.path(), "b.png"));
    let said = ok(&[
        "continue",
        "--from",
        "4.2",
        "--to",
        "4.6",
        "--transient",
        "300",
        "--follow-doublings",
        "1",
        "--out",
        &out,
        "--plot",
        &png,
    ]);
    check_figure(Path::new(&png), (1600, 1100));
    assert!(
        said.contains("period-2 branch over frequency (born at the doubling at 4.38"),
        "{said}"
    );
    assert!(said.contains("reached the end of the range"), "{said}");
    assert!(
        said.contains("period-doubling at frequency = 4.38"),
        "{said}"
    );
    let (header, rows) = read_csv(Path::new(&out));
    assert_eq!(header.len(), 5 + 7 + 28);
    assert_eq!(
        header[..5],
        ["branch", "period", "point", "frequency", "stability"]
    );
    assert!(rows.len() >= 10);
    assert!(rows.iter().any(|r| r[4] == "stable") && rows.iter().any(|r| r[4] == "unstable"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("b.points.json")).unwrap())
            .unwrap();
    assert_eq!(json["branches"][1]["period"], 2);
    assert!(
        rows.iter().any(|r| r[0] == "1" && r[1] == "2"),
        "period-2 rows"
    );
    let b = &json["branches"][0]["bifurcations"][0];
    assert_eq!(b["type"], "period-doubling");
    assert!(b["bracket_width"].as_f64().unwrap() <= 1e-6 * 4.4);
}

/// `continue --vary`: one CSV led by the varied key, every value's points
/// in the JSON, and the two-parameter figure; the folds at D_N = 1 are the
/// single continuation's (3.8386 Hz, measured).
#[test]
fn continue_vary_writes_every_value_and_the_two_parameter_figure() {
    let dir = tempfile::tempdir().unwrap();
    let (out, png) = (p(dir.path(), "v.csv"), p(dir.path(), "v.png"));
    let said = ok(&[
        "continue",
        "--from",
        "3",
        "--to",
        "3.9",
        "--vary",
        "d_n=1:1.1:2",
        "--backend",
        "cpu",
        "--out",
        &out,
        "--plot",
        &png,
    ]);
    check_figure(Path::new(&png), (1400, 900));
    assert!(
        said.contains("d_n = 1: 1 branch") && said.contains("fold 3.8386"),
        "{said}"
    );
    assert!(said.contains("d_n = 1.1: 1 branch"), "{said}");
    let (header, rows) = read_csv(Path::new(&out));
    assert_eq!(
        header[..6],
        ["d_n", "branch", "period", "point", "frequency", "stability"]
    );
    for v in ["1", "1.1"] {
        assert!(rows.iter().any(|r| r[0] == v), "no rows of d_n = {v}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("v.points.json")).unwrap())
            .unwrap();
    assert_eq!(json["vary"], "d_n");
    assert_eq!(json["values"].as_array().unwrap().len(), 2);
    let b = &json["values"][0]["result"]["branches"][0]["bifurcations"][0];
    assert_eq!(b["type"], "fold");
    assert!((b["value"].as_f64().unwrap() - 3.8386).abs() < 1e-3, "{b}");
    assert_eq!(b["stable_side"], "below");
}

/// Off a terminal (here a pipe) a long run writes a progress line every
/// `--progress-every` seconds and one at the end; `--quiet` writes none.
#[test]
fn piped_runs_log_progress_lines_at_the_set_interval() {
    let dir = tempfile::tempdir().unwrap();
    let out = p(dir.path(), "s.csv");
    let lines = |extra: &[&str]| {
        let mut args = vec![
            "sweep",
            "--from",
            "3.0",
            "--to",
            "3.5",
            "--step",
            "0.01",
            "--direction",
            "up",
            "--out",
            &out,
        ];
        args.extend_from_slice(extra);
        let said = ok(&args);
        said.lines()
            .filter(|l| l.starts_with("sweep: ") && l.contains("points decided"))
            .count()
    };
    assert_eq!(
        lines(&["--progress-every", "1000"]),
        1,
        "only the last line"
    );
    assert!(
        lines(&["--progress-every", "0.001"]) >= 10,
        "a line as often as asked"
    );
    assert_eq!(lines(&["--quiet"]), 0);
    // -v says each ensemble stage: numbered, with its members and rate.
    let said = ok(&[
        "sweep",
        "--from",
        "3.0",
        "--to",
        "3.1",
        "--step",
        "0.05",
        "--direction",
        "up",
        "--out",
        &out,
        "-v",
    ]);
    let stages: Vec<&str> = said.lines().filter(|l| l.starts_with("stage ")).collect();
    assert!(stages.len() >= 2, "{said}");
    assert!(stages[0].starts_with("stage 1: 1 members,"), "{said}");
    assert!(stages
        .iter()
        .all(|l| l.contains("member-steps/s") && l.ends_with("0 failed")));
}

#[test]
fn completions_and_the_man_page_come_from_the_definitions() {
    let bash = ok(&["completions", "bash"]);
    assert!(
        bash.contains("_fullcar()") && bash.contains("continue"),
        "bash completion"
    );
    assert!(
        bash.contains("--follow-doublings"),
        "every flag is completed"
    );
    let zsh = ok(&["completions", "zsh"]);
    assert!(
        zsh.starts_with("#compdef fullcar"),
        "{}",
        &zsh[..40.min(zsh.len())]
    );
    let fish = ok(&["completions", "fish"]);
    assert!(fish.contains("complete -c fullcar"));
    // Values are completed where they are names: parameter keys, `KEY=`,
    // state entries `NAME=`, panels, road kinds.
    // One fish entry a flag (its value list spans lines).
    let entries: Vec<&str> = fish.split("\ncomplete ").collect();
    let line = |flag: &str| {
        let flag = format!("-l {flag} ");
        entries
            .iter()
            .find(|l| l.contains("using_subcommand bifurcation") && l.contains(&flag))
            .unwrap_or_else(|| panic!("no completion of {flag}"))
            .to_string()
    };
    assert!(line("param").contains("k_sf"), "{}", line("param"));
    assert!(line("set").contains("d_n="), "{}", line("set"));
    assert!(line("initial").contains("z_s=") && line("initial").contains("phi_dot="));
    let has = |flag: &str, values: &[&str]| {
        entries
            .iter()
            .any(|l| l.contains(flag) && values.iter().all(|v| l.contains(v)))
    };
    assert!(has("-l vars ", &["theta", "all"]));
    assert!(has("-l road ", &["iso8608"]));
    assert!(ok(&["--help"]).contains("Start with `fullcar reproduce`"));
    let man = ok(&["man"]);
    assert!(
        man.contains(".TH fullcar 1") && man.contains("sweep"),
        "a roff page"
    );
    // A page per command, named as the top page's SEE ALSO names it, with
    // every one of its flags.
    for (command, flags) in [
        ("sweep", &["--vary", "--no-predictor", "--checkpoint"][..]),
        ("ride", &["--seat", "--metric", "--bump-height"]),
        ("chaos-map", &["--x", "--shard"]),
    ] {
        let page = ok(&["man", command]);
        let head = format!(".TH fullcar-{command} 1");
        assert!(
            page.contains(&head),
            "{command}: {}",
            &page[..200.min(page.len())]
        );
        for f in flags {
            assert!(page.contains(&f.replace('-', "\\-")), "{command}: {f}");
        }
        assert!(page.is_ascii(), "{command}");
    }
    let out = crate::cli_common::fullcar()
        .args(["man", "swep"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("`swep` is not a command") && err.contains("sweep"),
        "{err}"
    );
}

/// `--plot` writes the format its extension names: SVG and PDF besides PNG.
#[test]
fn figures_come_in_the_format_of_their_extension() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["svg", "pdf"] {
        let (out, fig) = (
            p(dir.path(), &format!("p{ext}.csv")),
            p(dir.path(), &format!("p.{ext}")),
        );
        ok(&[
            "poincare",
            "--frequency",
            "3.4",
            "--transient",
            "5",
            "--points",
            "20",
            "--out",
            &out,
            "--plot",
            &fig,
        ]);
        let bytes = std::fs::read(&fig).unwrap();
        let head: &[u8] = if ext == "svg" { b"<svg" } else { b"%PDF-" };
        assert!(bytes.starts_with(head), "{fig} is no {ext}");
    }
}

/// `--vars` chooses a sweep figure's panels: `all` draws the seven
/// displacements, two across.
#[test]
fn a_sweep_figure_draws_the_panels_asked_for() {
    let dir = tempfile::tempdir().unwrap();
    let (out, png) = (p(dir.path(), "s.csv"), p(dir.path(), "s.png"));
    ok(&[
        "sweep", "--from", "3", "--to", "3.2", "--step", "0.1", "--vars", "all", "--out", &out,
        "--plot", &png,
    ]);
    check_figure(Path::new(&png), (1400, 50 + 475 * 4));
    ok(&[
        "sweep", "--from", "3", "--to", "3.2", "--step", "0.1", "--vars", "z_s", "--out", &out,
        "--plot", &png,
    ]);
    check_figure(Path::new(&png), (900, 50 + 475));
    // --size draws any figure at the size asked for.
    ok(&[
        "sweep", "--from", "3", "--to", "3.2", "--step", "0.1", "--out", &out, "--plot", &png,
        "--size", "800x600",
    ]);
    check_figure(Path::new(&png), (800, 600));
    // --dpi draws the same figure with dpi/100 times the pixels and says so
    // in the file (pixels per metre).
    ok(&[
        "sweep", "--from", "3", "--to", "3.2", "--step", "0.1", "--out", &out, "--plot", &png,
        "--size", "800x600", "--dpi", "250",
    ]);
    check_figure(Path::new(&png), (2000, 1500));
    let bytes = std::fs::read(&png).unwrap();
    let at = bytes
        .windows(4)
        .position(|w| w == b"pHYs")
        .expect("a pHYs chunk");
    let per_metre = u32::from_be_bytes(bytes[at + 4..at + 8].try_into().unwrap());
    assert_eq!(per_metre, (250.0f64 / 0.0254).round() as u32);
}
