//! The `fullcar` binary: a thin wrapper; everything lives in the library.
fn main() -> std::process::ExitCode {
    fullcar::cli::main()
}
