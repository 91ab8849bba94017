//! Progress of long runs on stderr: an indicatif bar on a terminal; where
//! stderr is not one (a batch log, a pipe), a line every `--progress-every`
//! seconds with the percentage, the rate and the time left, and one at the
//! end; nothing with `--quiet`. With `--verbose`, every ensemble stage is
//! said as it ends ([`Verbose`]).

use fullcar::ensemble::{
    Backend, BackendError, EnsembleResult, Progress, RideRecord, RideStage, Stage, Status, WorkLeft,
};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// How progress is shown.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    /// `--quiet`: nothing.
    pub quiet: bool,
    /// `--verbose`: every ensemble stage said too.
    pub verbose: bool,
    /// `--progress-every`: time between lines off a terminal.
    pub every: Duration,
}

static SETTINGS: OnceLock<Settings> = OnceLock::new();

/// Fixes how progress is shown, from `--quiet`, `--verbose` and `--progress-every`.
pub fn configure(settings: Settings) {
    let _ = SETTINGS.set(settings);
}

fn settings() -> Settings {
    *SETTINGS.get_or_init(|| Settings {
        quiet: false,
        verbose: false,
        every: Duration::from_secs(60),
    })
}

/// Whether `--verbose` was given.
pub fn verbose() -> bool {
    settings().verbose
}

/// Progress lines for a log: the count so far, when the last line was
/// written, and what the count is of.
struct Lines {
    /// A settling run's work clock, whose time left the line says.
    work: Option<std::sync::Arc<Work>>,
    label: String,
    unit: &'static str,
    total: u64,
    done: AtomicU64,
    start: Instant,
    last: Mutex<Instant>,
    every: Duration,
}

impl Lines {
    fn add(&self, n: u64) {
        let done = self.done.fetch_add(n, Ordering::Relaxed) + n;
        let now = Instant::now();
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        if now.duration_since(*last) >= self.every {
            *last = now;
            errln!("{}", self.line(done, now));
        }
    }

    fn line(&self, done: u64, now: Instant) -> String {
        let elapsed = now.duration_since(self.start).as_secs_f64();
        let rate = done as f64 / elapsed.max(1e-9);
        let pct = 100.0 * done as f64 / self.total.max(1) as f64;
        let eta = if let Some(work) = &self.work {
            match work.eta() {
                Some(_) => format!("{} (from the work left)", work.said()),
                None => "unknown".into(),
            }
        } else if rate > 0.0 {
            let left = self.total.saturating_sub(done) as f64 / rate;
            humantime::format_duration(Duration::from_secs(left.round() as u64)).to_string()
        } else {
            "unknown".into()
        };
        let rate = if rate >= 1e4 {
            format!("{rate:.3e}")
        } else {
            format!("{rate:.2}")
        };
        format!(
            "{}: {pct:.1}% ({done} of {} {}), {rate} {}/s, {} elapsed, eta {eta}",
            self.label,
            self.total,
            self.unit,
            self.unit,
            humantime::format_duration(Duration::from_secs(elapsed.round() as u64))
        )
    }
}

/// The bar's time left: unknown ("?") until some work is done and a second
/// has passed, since a rate from nothing says nothing (indicatif shows 0 s).
fn eta_known(state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write) {
    let _ = if state.pos() == 0 || state.elapsed() < Duration::from_secs(1) {
        write!(w, "?")
    } else {
        let left = Duration::from_secs(state.eta().as_secs());
        write!(w, "{}", humantime::format_duration(left))
    };
}

/// The clock of a settling run: member-steps done and the estimate of
/// those left (`Progress::work_left`), so its time left counts work.
#[derive(Debug)]
struct Work {
    done: AtomicU64,
    left: std::sync::atomic::AtomicI64,
    /// The most left (every undecided member to its budget).
    most: std::sync::atomic::AtomicI64,
    /// Members whose share of `left` is a lower bound.
    unsure: std::sync::atomic::AtomicI64,
    /// Whether the plan was said.
    planned: std::sync::atomic::AtomicBool,
    start: Instant,
}

impl Work {
    /// Time for `steps` member-steps at the rate of the work done; None
    /// until a second has passed and some work is done.
    fn time_for(&self, steps: i64) -> Option<Duration> {
        let elapsed = self.start.elapsed().as_secs_f64();
        let done = self.done.load(Ordering::Relaxed) as f64;
        if elapsed < 1.0 || done == 0.0 {
            return None;
        }
        Some(Duration::from_secs_f64(
            (steps.max(0) as f64 * elapsed / done).round().min(1e12),
        ))
    }

    /// Time left by the estimate.
    fn eta(&self) -> Option<Duration> {
        self.time_for(self.left.load(Ordering::Relaxed))
    }

    /// The time left as said: the estimate; while some members' work is
    /// bounded only below, the range from it to the most (every undecided
    /// member to its budget); "?" while unknown.
    fn said(&self) -> String {
        let human = |d: Duration| humantime::format_duration(Duration::from_secs(d.as_secs()));
        let Some(eta) = self.eta() else {
            return "?".into();
        };
        if self.unsure.load(Ordering::Relaxed) > 0 {
            let most = self
                .time_for(self.most.load(Ordering::Relaxed))
                .unwrap_or(eta);
            format!("{} to {}", human(eta), human(most.max(eta)))
        } else {
            human(eta).to_string()
        }
    }
}

/// The bar's rate per second, in a few significant digits.
fn rate(state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write) {
    let per_sec = state.per_sec();
    let _ = if !per_sec.is_finite() || state.pos() == 0 {
        write!(w, "?/s")
    } else if per_sec >= 1e4 {
        write!(w, "{per_sec:.3e}/s")
    } else {
        write!(w, "{per_sec:.2}/s")
    };
}

/// A bar counting member-steps, or (for settling runs, whose work per
/// member is not known in advance) the points decided.
pub struct Bar {
    bar: ProgressBar,
    points: bool,
    lines: Option<Lines>,
    work: std::sync::Arc<Work>,
}

impl Bar {
    pub fn new(total: u64, label: &str) -> Bar {
        Bar::styled(
            total,
            label,
            "{prefix:>12} [{bar:40}] {percent:>3}% {human_pos}/{human_len} member-steps, {rate}, eta {eta_known}",
            false,
        )
    }

    /// A bar of `total` points to decide.
    pub fn points(total: u64, label: &str) -> Bar {
        Bar::styled(
            total,
            label,
            "{prefix:>12} [{bar:40}] {percent:>3}% {human_pos}/{human_len} decided, {rate}, eta {eta_work} (from the work left)",
            true,
        )
    }

    fn styled(total: u64, label: &str, template: &str, points: bool) -> Bar {
        let Settings { quiet, every, .. } = settings();
        let terminal = std::io::stderr().is_terminal();
        let target = if quiet {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        };
        let work = std::sync::Arc::new(Work {
            done: AtomicU64::new(0),
            left: std::sync::atomic::AtomicI64::new(0),
            most: std::sync::atomic::AtomicI64::new(0),
            unsure: std::sync::atomic::AtomicI64::new(0),
            planned: std::sync::atomic::AtomicBool::new(false),
            start: Instant::now(),
        });
        let lines = (!quiet && !terminal).then(|| Lines {
            work: points.then(|| work.clone()),
            label: label.trim().to_string(),
            unit: if points {
                "points decided"
            } else {
                "member-steps"
            },
            total,
            done: AtomicU64::new(0),
            start: Instant::now(),
            last: Mutex::new(Instant::now()),
            every,
        });
        let bar = ProgressBar::with_draw_target(Some(total), target);
        bar.set_style(
            ProgressStyle::with_template(template)
                .expect("valid template")
                .with_key("eta_known", eta_known)
                .with_key("eta_work", {
                    let work = work.clone();
                    move |_: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                        let _ = write!(w, "{}", work.said());
                    }
                })
                .with_key("rate", rate)
                .progress_chars("=> "),
        );
        bar.set_prefix(label.to_string());
        Bar {
            bar,
            points,
            lines,
            work,
        }
    }

    /// Clears the bar; off a terminal, writes the last progress line.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
        if let Some(l) = &self.lines {
            errln!("{}", l.line(l.done.load(Ordering::Relaxed), Instant::now()));
        }
    }
}

impl Progress for Bar {
    fn advance(&self, member_steps: u64) {
        self.work.done.fetch_add(member_steps, Ordering::Relaxed);
        if !self.points {
            self.bar.inc(member_steps);
        }
        if let Some(l) = &self.lines {
            // A settling run's line comes on time while no point is decided.
            l.add(if self.points { 0 } else { member_steps });
        }
    }

    fn decided(&self, points: u64) {
        if self.points {
            self.bar.inc(points);
            if let Some(l) = &self.lines {
                l.add(points);
            }
        }
    }

    fn work_left(&self, change: WorkLeft) {
        if !self.work.planned.swap(true, Ordering::Relaxed) && !settings().quiet {
            // The plan, said once before the work: a range, since settling decides.
            self.notice(&format!(
                "{}: {} points to decide, {:.2e} to {:.2e} member-steps as settling decides",
                self.bar.prefix().trim(),
                self.bar.length().unwrap_or(0),
                change.estimate.max(0) as f64,
                change.most.max(0) as f64,
            ));
        }
        self.work.left.fetch_add(change.estimate, Ordering::Relaxed);
        self.work.most.fetch_add(change.most, Ordering::Relaxed);
        self.work.unsure.fetch_add(change.unsure, Ordering::Relaxed);
    }

    fn notice(&self, message: &str) {
        self.bar.suspend(|| errln!("{message}"));
    }
}

/// An engine that says each stage it runs as the stage ends (`--verbose`):
/// its number, the members, the longest member's periods, the member-steps,
/// the engine, the seconds and the rate, and how many members failed. The
/// line goes through [`Progress::notice`], so it prints above a bar.
pub struct Verbose<B: ?Sized> {
    inner: Box<B>,
    stages: usize,
}

impl<B: ?Sized + Backend> Verbose<B> {
    /// `inner`, saying its stages.
    pub fn new(inner: Box<B>) -> Verbose<B> {
        Verbose { inner, stages: 0 }
    }
}

impl<B: ?Sized + Backend> Backend for Verbose<B> {
    fn describe(&self) -> String {
        self.inner.describe()
    }

    fn precision(&self) -> fullcar::ensemble::Precision {
        self.inner.precision()
    }

    fn run(
        &mut self,
        stage: &Stage,
        progress: &dyn Progress,
    ) -> Result<EnsembleResult, BackendError> {
        self.said(
            progress,
            |b| b.run(stage, progress),
            |n, engine, took, out| stage_line(n, stage, engine, took, out),
        )
    }

    fn ride(
        &mut self,
        stage: &RideStage,
        progress: &dyn Progress,
    ) -> Result<Vec<RideRecord>, BackendError> {
        self.said(
            progress,
            |b| b.ride(stage, progress),
            |n, engine, took, out| ride_line(n, stage, engine, took, out),
        )
    }
}

impl<B: ?Sized + Backend> Verbose<B> {
    /// Runs `work` on the inner engine, then says its `line` (the stage's
    /// number, the engine, the time it took and the outcome).
    fn said<T>(
        &mut self,
        progress: &dyn Progress,
        work: impl FnOnce(&mut B) -> Result<T, BackendError>,
        line: impl FnOnce(usize, &str, Duration, &Result<T, BackendError>) -> String,
    ) -> Result<T, BackendError> {
        let start = Instant::now();
        let out = work(&mut self.inner);
        self.stages += 1;
        progress.notice(&line(self.stages, &self.describe(), start.elapsed(), &out));
        out
    }
}

/// One `--verbose` line for a ride stage that took `took`.
fn ride_line(
    number: usize,
    stage: &RideStage,
    engine: &str,
    took: Duration,
    out: &Result<Vec<RideRecord>, BackendError>,
) -> String {
    let seconds = took.as_secs_f64();
    let outcome = match out {
        Ok(records) => {
            let steps: u64 = records.iter().map(|r| r.steps).sum();
            let failed = records.iter().filter(|r| r.status != Status::Ok).count();
            let converged = records.iter().filter(|r| r.converged).count();
            format!(
                "{steps:.3e} member-steps on {engine}, {seconds:.3} s ({:.3e} member-steps/s), {converged} converged, {failed} failed",
                steps as f64 / seconds.max(1e-9)
            )
        }
        Err(e) => format!("on {engine}, {seconds:.3} s, error: {e}"),
    };
    format!(
        "ride stage {number}: {} members, step {} s, {outcome}",
        stage.members.len(),
        stage.schedule.dt
    )
}

/// One `--verbose` line for a stage that took `took`.
fn stage_line(
    number: usize,
    stage: &Stage,
    engine: &str,
    took: Duration,
    out: &Result<EnsembleResult, BackendError>,
) -> String {
    let steps = fullcar::ensemble::member_steps(stage);
    let seconds = took.as_secs_f64();
    let longest = (0..stage.params.len())
        .map(|m| stage.length(m))
        .max()
        .unwrap_or(0);
    let outcome = match out {
        Ok(r) => {
            let failed = r.status.iter().filter(|s| **s != Status::Ok).count();
            format!("{failed} failed")
        }
        Err(e) => format!("error: {e}"),
    };
    format!(
        "stage {number}: {} members, {} + up to {longest} periods, {steps:.3e} member-steps on {engine}, {seconds:.3} s ({:.3e} member-steps/s), {outcome}",
        stage.params.len(),
        stage.schedule.transient,
        steps as f64 / seconds.max(1e-9),
    )
}

/// Progress of one trajectory's shooting or continuation (`orbit`,
/// `continue`), whose work is not known in advance: the maps it integrates
/// are watched as they pass, and a spinner on a terminal (a line every
/// `--progress-every` seconds off one) says the parameter reached, the
/// member-steps so far and the time.
pub struct Watched<'a> {
    inner: &'a dyn fullcar::analysis::maps::PeriodMaps,
    key: &'static str,
    label: String,
    steps: AtomicU64,
    at: Mutex<f64>,
    spinner: ProgressBar,
    lines: bool,
    start: Instant,
    last: Mutex<Instant>,
    every: Duration,
}

impl<'a> Watched<'a> {
    /// Watches `inner`'s maps for a run labelled `label`, saying where in
    /// `key` it has got to.
    pub fn new(
        inner: &'a dyn fullcar::analysis::maps::PeriodMaps,
        key: &'static str,
        label: &str,
    ) -> Watched<'a> {
        let Settings { quiet, every, .. } = settings();
        let terminal = std::io::stderr().is_terminal();
        let spinner = if quiet || !terminal {
            ProgressBar::hidden()
        } else {
            let s = ProgressBar::new_spinner();
            s.enable_steady_tick(Duration::from_millis(200));
            s
        };
        Watched {
            inner,
            key,
            label: label.to_string(),
            steps: AtomicU64::new(0),
            at: Mutex::new(f64::NAN),
            spinner,
            lines: !quiet && !terminal,
            start: Instant::now(),
            last: Mutex::new(Instant::now()),
            every,
        }
    }

    fn said(&self) -> String {
        let at = *self.at.lock().unwrap_or_else(|e| e.into_inner());
        format!(
            "{}: {} = {at:.6}, {:.3e} member-steps, {} elapsed",
            self.label,
            self.key,
            self.steps.load(Ordering::Relaxed) as f64,
            humantime::format_duration(Duration::from_secs(self.start.elapsed().as_secs()))
        )
    }

    /// Clears the spinner; off a terminal, writes the last line.
    pub fn finish(&self) {
        self.spinner.finish_and_clear();
        if self.lines {
            errln!("{}", self.said());
        }
    }
}

impl fullcar::analysis::maps::PeriodMaps for Watched<'_> {
    fn run(
        &self,
        jobs: &[fullcar::analysis::maps::Job],
    ) -> Vec<Result<fullcar::analysis::maps::Mapped, Status>> {
        let out = self.inner.run(jobs);
        let mut steps = 0u64;
        for job in jobs {
            let per_period = job
                .steps
                .grid(job.params.frequency)
                .map_or(0, |g| u64::from(g.steps_per_period));
            let lanes = if job.tangent { 15 } else { 1 };
            steps += per_period * u64::from(job.k) * lanes;
        }
        self.steps.fetch_add(steps, Ordering::Relaxed);
        if let Some(v) = jobs.last().and_then(|j| j.params.get(self.key)) {
            *self.at.lock().unwrap_or_else(|e| e.into_inner()) = v;
        }
        self.spinner.set_message(self.said());
        let now = Instant::now();
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        if self.lines && now.duration_since(*last) >= self.every {
            *last = now;
            errln!("{}", self.said());
        }
        out
    }

    fn concurrent(&self) -> bool {
        self.inner.concurrent()
    }
}
