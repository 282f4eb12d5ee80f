//! Time tables: `delayed` history buffers and file-input sampling.
//!
//! Owns the ring buffers of recorded `(t, value)` samples and both lookups.
//!
//! Delays (reference 3.7): the expression is recorded at begin and after every step (after
//! events). During the step from `t_n` with step `h`, and in the values shown after it,
//! `delayed[x](d)` is the history at `τ = t_n + h - d`, linearly interpolated between the
//! recorded samples around `τ` (exact when `d` is a whole number of steps), the newest sample
//! when `τ` is newer than it (`d < h`), and `initial` (evaluated at begin) when `τ` is before
//! the first sample. So `delayed[t](h)` is 0, 0, h, 2h, ... at t = 0, h, 2h, 3h. A ring keeps
//! `ceil(d / h) + 2` samples; it is sized when the step size changes (the first step), so
//! recording never allocates afterwards.
//!
//! File inputs: sampled at begin and after every step at the new time, and held through the
//! next step (so a step sees its start time's sample). Linear interpolation between rows or
//! the nearest earlier row; before the first row the first value. With `repeat`, time wraps
//! into `[t_first, t_last)` with period `t_last - t_first`; otherwise the last row is held.

use crate::ir::program::{DelayCode, InputCode};
use std::collections::VecDeque;

/// The history of one delay.
#[derive(Clone, Debug, Default)]
pub(super) struct Ring {
    samples: VecDeque<(f64, f64)>,
    keep: usize,
    /// The `initial` value, evaluated at begin.
    pub initial: f64,
}

impl Ring {
    /// Forgets the history (keeps the allocation) and records the first sample.
    pub fn reset(&mut self, initial: f64, t: f64, x: f64) {
        self.samples.clear();
        self.initial = initial;
        self.keep = self.keep.max(2);
        self.samples.push_back((t, x));
    }

    /// Sizes the ring for steps of `h` (allocates only when it must grow).
    pub fn size_for(&mut self, d: &DelayCode, h: f64) {
        let n = if d.per_step {
            libm::ceil(d.delay).min(1e7) as usize
        } else if h > 0.0 && h.is_finite() {
            libm::ceil(d.delay / h).min(1e7) as usize
        } else {
            1
        };
        self.keep = n + 2;
        if self.samples.capacity() < self.keep + 1 {
            self.samples.reserve(self.keep + 1 - self.samples.len());
        }
    }

    /// Records a sample, dropping the oldest ones beyond what the delay needs.
    pub fn record(&mut self, t: f64, x: f64) {
        while self.samples.len() >= self.keep.max(2) {
            self.samples.pop_front();
        }
        self.samples.push_back((t, x));
    }

    /// The value at time `tau` (see the module doc); `tol` absorbs rounding of grid times.
    pub fn at(&self, tau: f64, tol: f64) -> f64 {
        let (Some(&(t0, x0)), Some(&(t1, x1))) = (self.samples.front(), self.samples.back()) else {
            return self.initial;
        };
        if tau < t0 - tol {
            return self.initial;
        }
        if tau <= t0 {
            return x0;
        }
        if tau >= t1 {
            return x1;
        }
        let i = self.samples.partition_point(|s| s.0 <= tau);
        let (ta, xa) = self.samples[i - 1];
        let (tb, xb) = self.samples[i];
        if tau == ta {
            xa
        } else {
            xa + (xb - xa) * ((tau - ta) / (tb - ta))
        }
    }
}

/// Writes every column of `inp` sampled at `t` into `slots`.
pub(super) fn sample(inp: &InputCode, t: f64, slots: &mut [f64]) {
    let times = &inp.times;
    let (first, last) = (times[0], times[times.len() - 1]);
    let mut t = t;
    if inp.repeat && last > first && (t > last || t < first) {
        t = first + crate::ir::scalar::fmod_floored(t - first, last - first);
    }
    let i = times.partition_point(|&x| x <= t);
    let base = inp.base as usize;
    for (c, col) in inp.columns.iter().enumerate() {
        slots[base + c] = match i {
            0 => col[0],
            i if i >= times.len() => col[times.len() - 1],
            i if inp.interpolate => {
                let (ta, tb) = (times[i - 1], times[i]);
                col[i - 1] + (col[i] - col[i - 1]) * ((t - ta) / (tb - ta))
            }
            i => col[i - 1],
        };
    }
}
