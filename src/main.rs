//! The `fullcar` binary: the command line over the library. Argument
//! definitions, their validation into requests, and one module per command
//! live here ([`cli`]); everything they compute lives in the `fullcar` crate.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
