//! Every byte the binary prints goes through here: the report on stdout
//! ([`outln!`], [`out!`]) and notes, progress and errors on stderr
//! ([`errln!`], [`err!`]).
//!
//! Two rules hold for every command, by construction rather than by each
//! command's care:
//! - **No report before the files.** While any output of the run is
//!   reserved but not yet committed, report text is held in memory; it goes
//!   to stdout once nothing is pending (or when the command ends). So a
//!   report never describes a file that is not in place, and a closed
//!   stdout cannot cost a run its files.
//! - **A stream that cannot be written ends the run cleanly, never a
//!   panic.** A failed write on stdout or stderr is remembered and that
//!   stream is written no more; the run goes on, commits its files, and the
//!   process then exits with 141 for a closed pipe (128 + SIGPIPE, as a
//!   shell expects of `fullcar … | head`) or 1 for any other write error
//!   (a full disk behind `> /dev/full`), said on stderr where stderr works.

use std::fmt::Arguments;
use std::io::{ErrorKind, Write};
use std::sync::Mutex;

/// The state of the two streams: report text held back, and the first write
/// error on each stream.
struct Streams {
    held: Vec<u8>,
    stdout: Option<ErrorKind>,
    stderr: Option<ErrorKind>,
}

static STREAMS: Mutex<Streams> = Mutex::new(Streams {
    held: Vec::new(),
    stdout: None,
    stderr: None,
});

fn streams() -> std::sync::MutexGuard<'static, Streams> {
    STREAMS.lock().unwrap_or_else(|e| e.into_inner())
}

/// Writes report text: held while outputs are pending, else written with
/// whatever was held before it.
pub fn report(args: Arguments) {
    let mut s = streams();
    let _ = s.held.write_fmt(args);
    if !fullcar::output::atomic::has_live_files() {
        release(&mut s);
    }
}

/// Report bytes (a completion script, a man page), under the same rules.
pub fn report_bytes(bytes: &[u8]) {
    let mut s = streams();
    s.held.extend_from_slice(bytes);
    if !fullcar::output::atomic::has_live_files() {
        release(&mut s);
    }
}

/// Writes what is held to stdout, unless stdout has failed before.
fn release(s: &mut Streams) {
    let held = std::mem::take(&mut s.held);
    if s.stdout.is_some() || held.is_empty() {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(&held).and_then(|()| out.flush()) {
        s.stdout = Some(e.kind());
    }
}

/// Writes a note to stderr at once (stderr is not held back: progress and
/// warnings belong to the moment).
pub fn note(args: Arguments) {
    let mut s = streams();
    if s.stderr.is_some() {
        return;
    }
    let mut err = std::io::stderr().lock();
    if let Err(e) = err.write_fmt(args).and_then(|()| err.flush()) {
        s.stderr = Some(e.kind());
    }
}

/// At the end of a command: writes what is held, and the exit code a failed
/// stream calls for (141 for a closed pipe, 1 for another write error), if
/// one failed.
pub fn finish() -> Option<u8> {
    let mut s = streams();
    release(&mut s);
    let code = |kind: ErrorKind| {
        if kind == ErrorKind::BrokenPipe {
            141
        } else {
            1
        }
    };
    match (s.stdout, s.stderr) {
        (Some(kind), stderr) => {
            if stderr.is_none() && kind != ErrorKind::BrokenPipe {
                let _ = writeln!(
                    std::io::stderr(),
                    "error: cannot write the report to stdout ({}); what the run wrote is kept",
                    std::io::Error::from(kind)
                );
            }
            Some(code(kind))
        }
        (None, Some(kind)) => Some(code(kind)),
        (None, None) => None,
    }
}

/// `println!` for the report.
macro_rules! outln {
    () => { $crate::cli::say::report(format_args!("\n")) };
    ($($arg:tt)*) => {
        $crate::cli::say::report(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` for the report.
macro_rules! out {
    ($($arg:tt)*) => { $crate::cli::say::report(format_args!($($arg)*)) };
}

/// `eprintln!` that never panics.
macro_rules! errln {
    () => { $crate::cli::say::note(format_args!("\n")) };
    ($($arg:tt)*) => {
        $crate::cli::say::note(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `eprint!` that never panics.
macro_rules! err {
    ($($arg:tt)*) => { $crate::cli::say::note(format_args!($($arg)*)) };
}
