//! `--format parquet`: each large table written as Parquet holds what the
//! same run writes as CSV, read back with the parquet crate's reader, with typed
//! columns; shards are refused in Parquet and `merge` converts instead.

use crate::cli_common::{check_refused, ok, p};
use fullcar::output::parquet::{parquet_columns, parquet_to_csv, ColumnType};
use std::path::Path;

/// Runs `args` (without `--out`) once into CSV and once into Parquet, and
/// checks the Parquet reads back as the CSV, field for field; returns the
/// Parquet file's column types.
fn round_trip(dir: &Path, name: &str, args: &[&str]) -> Vec<(String, ColumnType)> {
    let csv = p(dir, &format!("{name}.csv"));
    let pq = p(dir, &format!("{name}.parquet"));
    ok(&[args, &["--out", &csv]].concat());
    ok(&[args, &["--format", "parquet", "--out", &pq]].concat());
    let want = std::fs::read_to_string(&csv).unwrap();
    let got = parquet_to_csv(Path::new(&pq)).unwrap();
    assert!(want.lines().count() > 1, "{name}: the CSV has rows");
    assert_eq!(got, want, "{name}: Parquet and CSV differ");
    parquet_columns(Path::new(&pq)).unwrap()
}

fn type_of<'a>(types: &'a [(String, ColumnType)], name: &str) -> &'a ColumnType {
    &types.iter().find(|(n, _)| n == name).unwrap().1
}

#[test]
fn every_large_table_round_trips_through_parquet() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let engine = ["--backend", "cpu"];
    let sweep = round_trip(
        d,
        "sweep",
        &[
            &["sweep", "--from", "3.3", "--to", "3.5", "--step", "0.05"][..],
            &["--vary", "d_n=0.9:1.1:2"],
            &engine,
        ]
        .concat(),
    );
    assert_eq!(type_of(&sweep, "frequency"), &ColumnType::Float);
    assert_eq!(type_of(&sweep, "d_n"), &ColumnType::Float);
    assert_eq!(type_of(&sweep, "class"), &ColumnType::Text);
    assert_eq!(type_of(&sweep, "periods"), &ColumnType::Integer);
    let bif = round_trip(
        d,
        "bif",
        &[
            &[
                "bifurcation",
                "--from",
                "0.8",
                "--to",
                "1.0",
                "--count",
                "3",
            ][..],
            &["--points", "5", "--transient", "50", "--states", "all"],
            &engine,
        ]
        .concat(),
    );
    assert_eq!(type_of(&bif, "k"), &ColumnType::Integer);
    assert_eq!(type_of(&bif, "z_s_dot"), &ColumnType::Float);
    let chaos = round_trip(
        d,
        "chaos",
        &[
            &["chaos-map", "--x", "frequency:3:4:2", "--y", "d_n:0.9:1:2"][..],
            &["--transient", "20", "--max-periods", "200"],
            &engine,
        ]
        .concat(),
    );
    assert_eq!(type_of(&chaos, "exponent_sign"), &ColumnType::Text);
    let basin = round_trip(
        d,
        "basin",
        &[
            &["basin", "--x", "z_s:-0.1:0.1:2", "--y", "z_s_dot:-1:1:2"][..],
            &["--transient", "30", "--points", "16"],
            &engine,
        ]
        .concat(),
    );
    assert_eq!(type_of(&basin, "attractor"), &ColumnType::Integer);
}

#[test]
fn shards_stay_csv_and_merge_writes_parquet() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sweep = [
        "sweep",
        "--from",
        "3.3",
        "--to",
        "3.4",
        "--step",
        "0.05",
        "--backend",
        "cpu",
    ];
    let whole = p(d, "whole.csv");
    ok(&[&sweep[..], &["--out", &whole]].concat());
    let mut shards = Vec::new();
    for k in 1..=2 {
        let s = p(d, &format!("s{k}.csv"));
        ok(&[&sweep[..], &["--shard", &format!("{k}/2"), "--out", &s]].concat());
        shards.push(s);
    }
    let merged = p(d, "merged.parquet");
    ok(&[
        "merge", &shards[0], &shards[1], "--format", "parquet", "--out", &merged,
    ]);
    let want = std::fs::read_to_string(&whole).unwrap();
    assert_eq!(parquet_to_csv(Path::new(&merged)).unwrap(), want);
    // The merged file is the one run's Parquet byte for byte: the columns'
    // types come from the shards' manifests, as the run declared them.
    let whole_pq = p(d, "whole.parquet");
    ok(&[&sweep[..], &["--format", "parquet", "--out", &whole_pq]].concat());
    assert!(std::fs::read(&whole_pq).unwrap() == std::fs::read(&merged).unwrap());
    // Manifests that do not state the types (an older fullcar's) still
    // merge to CSV; to Parquet they are refused, never typed by guess.
    for s in &shards {
        let path = format!("{s}.shard.json");
        let mut m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert!(m["columns"].is_array(), "{m}");
        m.as_object_mut().unwrap().remove("columns");
        std::fs::write(&path, serde_json::to_string(&m).unwrap()).unwrap();
    }
    let old = p(d, "old.csv");
    ok(&["merge", &shards[0], &shards[1], "--out", &old]);
    assert_eq!(std::fs::read_to_string(&old).unwrap(), want);
    let untyped = |args: &[&str], out: &str| {
        let run = crate::cli_common::fullcar()
            .args(["merge", &shards[0], &shards[1]])
            .args(args)
            .args(["--out", out])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(
            !run.status.success() && err.contains("column types are not known"),
            "{err}"
        );
        assert!(!Path::new(out).exists());
    };
    untyped(&["--format", "parquet"], &p(d, "old.parquet"));
    let refused = tempfile::tempdir().unwrap();
    let (csv_name, pq_name) = (p(refused.path(), "x.csv"), p(refused.path(), "x.parquet"));
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (
            [
                &sweep[..],
                &["--shard", "1/2", "--format", "parquet", "--out", &pq_name],
            ]
            .concat(),
            &["--shard", "merge --format parquet"],
        ),
        (
            [&sweep[..], &["--format", "parquet", "--out", &csv_name]].concat(),
            &["must end in .parquet"],
        ),
        (
            [&sweep[..], &["--format", "csv", "--out", &pq_name]].concat(),
            &["must end in .csv"],
        ),
        // The format named by the extension alone meets the shard's rule too.
        (
            [&sweep[..], &["--shard", "1/2", "--out", &pq_name]].concat(),
            &["--shard", "merge --format parquet"],
        ),
    ];
    check_refused(refused.path(), &cases);
    // `--out NAME.parquet` without `--format` writes Parquet, as `--plot`
    // goes by its extension: the same file as with `--format parquet`.
    let named = p(d, "named.parquet");
    ok(&[&sweep[..], &["--out", &named]].concat());
    assert!(std::fs::read(&named).unwrap() == std::fs::read(&whole_pq).unwrap());
    let merged_named = p(d, "merged_named.parquet");
    untyped(&[], &merged_named);
}
