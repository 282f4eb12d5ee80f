//! cli/progress: the progress bar of long runs (indicatif, on stderr).
//!
//! Owns: when a bar is shown (stderr is a terminal, no `-q`, and the run has already taken a
//! second of wall time, so short runs never draw one) and what it shows: simulated time over
//! the duration and the real-time factor. The clock is read every [`EVERY`] steps only, so a
//! run pays one integer test per step; indicatif limits the redraws to 20 per second.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Steps between two looks at the clock (a quarter of a simulated second at 1/60 s).
pub const EVERY: usize = 15;

/// Wall time before a bar appears.
const DELAY: Duration = Duration::from_secs(1);

/// The progress of one run of `steps` steps of `dt` s. Clears its bar when dropped.
pub struct Progress {
    label: String,
    enabled: bool,
    start: Instant,
    steps: usize,
    dt: f64,
    bar: Option<ProgressBar>,
}

impl Progress {
    /// A run called `label` (shown before the bar); `allowed` false (`-q`) never shows one.
    pub fn new(label: impl Into<String>, steps: usize, dt: f64, allowed: bool) -> Self {
        let enabled = allowed && std::io::stderr().is_terminal();
        Progress { label: label.into(), enabled, start: Instant::now(), steps, dt, bar: None }
    }

    /// Step `n` of the run is done.
    #[inline]
    pub fn step(&mut self, n: usize) {
        if self.enabled && n.is_multiple_of(EVERY) {
            self.update(n);
        }
    }

    #[cold]
    fn update(&mut self, n: usize) {
        let wall = self.start.elapsed();
        if self.bar.is_none() {
            if wall < DELAY {
                return;
            }
            self.bar = Some(self.make_bar());
        }
        let sim = n as f64 * self.dt;
        let factor = sim / wall.as_secs_f64().max(1e-9);
        if let Some(bar) = &self.bar {
            bar.set_position(n as u64);
            bar.set_message(format!("{sim:.1}/{:.1} s, {factor:.0}x real time", self.steps as f64 * self.dt));
        }
    }

    fn make_bar(&self) -> ProgressBar {
        let bar = ProgressBar::with_draw_target(Some(self.steps as u64), ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template("{prefix} [{bar:24}] {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        bar.set_style(style);
        bar.set_prefix(self.label.clone());
        bar
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}
