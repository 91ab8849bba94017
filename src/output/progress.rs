//! Progress bars on stderr for long runs, hidden when stderr is not a terminal.

use crate::ensemble::Progress;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A bar counting member-steps.
pub struct Bar(ProgressBar);

impl Bar {
    pub fn new(total: u64, label: &str) -> Bar {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix:>12} [{bar:40}] {percent:>3}% {human_pos}/{human_len} member-steps, eta {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar.set_prefix(label.to_string());
        Bar(bar)
    }

    pub fn finish(&self) {
        self.0.finish_and_clear();
    }
}

impl Progress for Bar {
    fn advance(&self, member_steps: u64) {
        self.0.inc(member_steps);
    }
}
