//! Build script: records the git commit fullcar is built from (and whether
//! the tree had uncommitted changes) for the run records; nothing when not
//! built from a checkout.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    // A path that does not exist would rerun this script on every build.
    for path in [".git/HEAD", ".git/index", "src", "shaders"] {
        if std::path::Path::new(path).exists() {
            println!("cargo:rerun-if-changed={path}");
        }
    }
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_default();
    let dirty =
        git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    println!("cargo:rustc-env=FULLCAR_GIT_COMMIT={commit}");
    println!("cargo:rustc-env=FULLCAR_GIT_DIRTY={}", u8::from(dirty));
}
