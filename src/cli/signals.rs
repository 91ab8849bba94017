//! SIGINT, SIGTERM and SIGHUP end a run cleanly: its temporary files are
//! removed (no `.partial-` file outlives an interrupted run) and the process
//! exits with 128 + the signal's number, as a shell expects. A checkpoint
//! journal is kept: it is what the next run resumes from.

/// Installs the handler (once per process; later calls do nothing). Unix
/// only: elsewhere an interrupted run's temporary files stay until the next
/// run writing the same target removes them.
#[cfg(not(unix))]
pub fn install() {}

/// Installs the handler (once per process; later calls do nothing).
#[cfg(unix)]
pub fn install() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    use signal_hook::iterator::Signals;
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let Ok(mut signals) = Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
            return;
        };
        std::thread::spawn(move || {
            if let Some(sig) = signals.forever().next() {
                fullcar::output::atomic::remove_live_files();
                errln!("\ninterrupted (signal {sig}): temporary files removed, no output written");
                std::process::exit(128 + sig);
            }
        });
    });
}
