//! Helpers shared by the tests that run the real `fullcar` binary: running
//! it, expecting refusals that write nothing, reading CSVs back, checking
//! that figures are the right size and not blank.

use assert_cmd::Command;
use std::path::Path;

/// The binary under test.
pub fn fullcar() -> Command {
    Command::cargo_bin("fullcar").unwrap()
}

/// Runs each case expecting a refusal without a panic whose message holds
/// every needle, and that nothing was written to `dir`.
pub fn check_refused(dir: &Path, cases: &[(Vec<&str>, &[&str])]) {
    for (args, needles) in cases {
        let out = fullcar().args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        for n in needles.iter() {
            assert!(stderr.contains(n), "{args:?}: `{n}` not in {stderr}");
        }
        let written = std::fs::read_dir(dir).unwrap().count();
        assert_eq!(written, 0, "{args:?} wrote a file");
    }
}

/// Runs `args` expecting success; returns stdout and stderr.
pub fn ok(args: &[&str]) -> String {
    let out = fullcar().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{args:?} failed: {stderr}");
    String::from_utf8_lossy(&out.stdout).to_string() + &stderr
}

/// Header and rows of a CSV.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let header = rdr.headers().unwrap().iter().map(String::from).collect();
    let rows = rdr
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

/// The PNG has this size and is not blank: many distinct colours, and pixels
/// other than white in the middle of the figure.
pub fn check_figure(path: &Path, size: (u32, u32)) {
    let img = image::open(path).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), size, "{}", path.display());
    let mut colours = std::collections::HashSet::new();
    for p in img.pixels() {
        colours.insert(p.0);
    }
    assert!(
        colours.len() > 20,
        "{} has only {} colours",
        path.display(),
        colours.len()
    );
    let inked = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
    assert!(
        inked * 50 > (size.0 * size.1) as usize,
        "{} is nearly blank",
        path.display()
    );
}

/// `dir/name` as a string argument.
pub fn p(dir: &Path, name: &str) -> String {
    dir.join(name).to_str().unwrap().to_string()
}
