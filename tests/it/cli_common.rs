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
    let (dimensions, rgb) = read_png(path);
    assert_eq!(dimensions, size, "{}", path.display());
    let pixels: Vec<[u8; 3]> = rgb.chunks(3).map(|p| [p[0], p[1], p[2]]).collect();
    let mut colours = std::collections::HashSet::new();
    for p in &pixels {
        colours.insert(*p);
    }
    assert!(
        colours.len() > 20,
        "{} has only {} colours",
        path.display(),
        colours.len()
    );
    let inked = pixels.iter().filter(|p| **p != [255, 255, 255]).count();
    assert!(
        inked * 50 > (size.0 * size.1) as usize,
        "{} is nearly blank",
        path.display()
    );
}

/// A PNG's size and RGB pixels (fullcar writes 8-bit RGB).
pub fn read_png(path: &Path) -> ((u32, u32), Vec<u8>) {
    let file = std::fs::File::open(path).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut buf = vec![
        0;
        reader
            .output_buffer_size()
            .expect("a frame that fits in memory")
    ];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    ((info.width, info.height), buf)
}

/// `dir/name` as a string argument.
pub fn p(dir: &Path, name: &str) -> String {
    dir.join(name).to_str().unwrap().to_string()
}
