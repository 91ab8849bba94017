//! Progress bars on stderr for long runs, hidden when stderr is not a terminal.

use fullcar::ensemble::Progress;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A bar counting member-steps, or (for settling runs, whose work per
/// member is not known in advance) the points decided.
pub struct Bar {
    bar: ProgressBar,
    points: bool,
}

impl Bar {
    pub fn new(total: u64, label: &str) -> Bar {
        Bar::styled(
            total,
            label,
            "{prefix:>12} [{bar:40}] {percent:>3}% {human_pos}/{human_len} member-steps, eta {eta}",
            false,
        )
    }

    /// A bar of `total` points to decide.
    pub fn points(total: u64, label: &str) -> Bar {
        Bar::styled(
            total,
            label,
            "{prefix:>12} [{bar:40}] {percent:>3}% {human_pos}/{human_len} decided, eta {eta}",
            true,
        )
    }

    fn styled(total: u64, label: &str, template: &str, points: bool) -> Bar {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template(template)
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_prefix(label.to_string());
        Bar { bar, points }
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Progress for Bar {
    fn advance(&self, member_steps: u64) {
        if !self.points {
            self.bar.inc(member_steps);
        }
    }

    fn decided(&self, points: u64) {
        if self.points {
            self.bar.inc(points);
        }
    }

    fn notice(&self, message: &str) {
        self.bar.suspend(|| eprintln!("{message}"));
    }
}
