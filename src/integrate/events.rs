//! Events and state machines (reference 1.13), checked after every step.
//!
//! Owns: the machine states and gate slots, edge detection (an armed event fires when its
//! condition was false after the previous step, or after the last firing, and is true now),
//! crossing location for `within` events, and firing (every `set` value computed before any
//! is assigned, then the state switch or termination).
//!
//! Timing follows Codyn (codyn-selectors.md 7): conditions are checked on the new states with
//! `t` at the step's start under Euler and at its end under RK4 (the runner settles the
//! values at that time first); a batch's condition values, before its `set`s, are the
//! reference of the next step; an event whose node left its state during the batch is
//! skipped. For `within`, Codyn redoes the step with a shorter time step, emitting an
//! irregular output time: the runner does that with `set_shorten_steps` ([`Runner::shortened`]
//! gives the fraction; plain runs use it). Otherwise (coupled runs, whose steps are the
//! plant's) a `within ε` event locates its crossing inside the step by
//! regula falsi on the signed distance of its condition (linear estimate first, alternating
//! with bisection, at most 40 trials from the step's saved start state) until
//! `|distance| <= ε`, fires there, and integrates the rest of the step, so the output grid
//! stays regular. Events that become true in the same interval all fire, in declaration
//! order; at most 8 crossings are located per step. A fired `Terminate` makes later steps
//! no-ops; a located one leaves the run at the crossing (so `Runner::time` is then the
//! crossing time, off the grid).

use super::rk::Part;
use super::Runner;
use crate::ir::program::Logic;
use crate::ir::scalar::{b2f, truth};
use crate::ir::EventTarget;

/// Crossings located per step at most.
const MAX_SPLITS: usize = 8;
/// Trials per crossing at most.
const MAX_TRIALS: usize = 40;

impl Runner {
    /// Sets every gate slot from the machine states.
    pub(super) fn set_gates(&mut self) {
        for g in &self.program.gates {
            let cur = self.machine[g.machine as usize];
            self.slots[g.slot as usize] = b2f(g.states.contains(&cur));
        }
    }

    /// Remembers every event's condition and distance (the reference for edge detection).
    pub(super) fn store_refs(&mut self) {
        for (i, e) in self.program.events.iter().enumerate() {
            self.ev_ref[i] = (truth(self.slots[e.cond as usize]), self.slots[e.dist as usize]);
            for (k, l) in e.logic.iter().enumerate() {
                if let Logic::Leaf(s) = l {
                    self.leaf_ref[i][k] = truth(self.slots[*s as usize]);
                }
            }
        }
    }

    /// Whether event `i` is active in its node's current state.
    fn armed(&self, i: usize) -> bool {
        let e = &self.program.events[i];
        e.from.as_ref().is_none_or(|f| f.contains(&self.machine[e.machine as usize]))
    }

    /// Marks the events that fire now; returns whether any does.
    fn detect(&mut self) -> bool {
        let mut any = false;
        for i in 0..self.program.events.len() {
            let e = &self.program.events[i];
            let fire = self.armed(i) && truth(self.slots[e.cond as usize]) && self.happened(i);
            self.ev_fire[i] = fire;
            any |= fire;
        }
        any
    }

    /// Whether event `i`'s condition happened since the previous check (Codyn 7): a
    /// comparison when it holds now and did not before, `a && b` when both did or one did
    /// and the other holds, `a || b` when either did.
    fn happened(&self, i: usize) -> bool {
        let e = &self.program.events[i];
        let mut stack: Vec<(bool, bool)> = Vec::with_capacity(4);
        for (k, l) in e.logic.iter().enumerate() {
            let v = match l {
                Logic::Leaf(s) => {
                    let now = truth(self.slots[*s as usize]);
                    (now, now && !self.leaf_ref[i][k])
                }
                op => {
                    let (b, a) = (stack.pop().unwrap_or_default(), stack.pop().unwrap_or_default());
                    match op {
                        Logic::And => (a.0 && b.0, (a.1 && b.1) || (a.1 && b.0) || (a.0 && b.1)),
                        _ => (a.0 || b.0, a.1 || b.1),
                    }
                }
            };
            stack.push(v);
        }
        stack.pop().is_some_and(|(_, h)| h)
    }

    /// The firing `within` event with the earliest estimated crossing fraction.
    fn earliest(&self) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for (i, e) in self.program.events.iter().enumerate() {
            if !self.ev_fire[i] || e.within.is_none() {
                continue;
            }
            let f = crossing(self.ev_ref[i].1, self.slots[e.dist as usize]).map_or(1.0, |f| f.clamp(0.0, 1.0));
            if best.is_none_or(|(_, b)| f < b) {
                best = Some((i, f));
            }
        }
        best
    }

    /// The fraction of the step `h` to redo it with, when a firing `within ε` event's signed
    /// distance overshoots ε (Codyn 7: `f = m_prev / (m_prev - m_now)`, + 1e-10 for a strict
    /// comparison). With several, the smallest (Codyn takes the last one collected, in an
    /// order set by memory addresses).
    pub(super) fn shortened(&mut self, h: f64) -> Option<f64> {
        if h <= super::MIN_STEP || !self.detect() {
            return None;
        }
        let mut best: Option<f64> = None;
        for (i, e) in self.program.events.iter().enumerate() {
            let Some(eps) = e.within.filter(|_| self.ev_fire[i]) else { continue };
            let g1 = self.slots[e.dist as usize];
            if let Some(f) = crossing(self.ev_ref[i].1, g1).filter(|_| g1 > eps) {
                let f = (f + if e.strict { 1e-10 } else { 0.0 }).clamp(0.0, 1.0);
                best = Some(best.map_or(f, |b| b.min(f)));
            }
        }
        best.filter(|&f| f < 1.0 - 1e-9)
    }

    /// Processes the events of the step from `tn` (state saved in `y_save`) to `self.t`.
    pub(super) fn process_events(&mut self, tn: f64, h: f64) {
        let t_end = self.t;
        let mut ta = tn;
        for split in 0..=MAX_SPLITS {
            if !self.detect() {
                break;
            }
            let span = t_end - ta;
            match self.earliest() {
                Some((e, f)) if !self.shorten && split < MAX_SPLITS && f < 1.0 && span * f > 1e-12 * h => {
                    let tc = self.locate(e, ta, span, f, h);
                    self.detect();
                    self.ev_fire[e] = true;
                    self.fire(tc, h);
                    self.store_refs();
                    if self.terminated {
                        self.t = tc;
                        return;
                    }
                    self.save_states();
                    ta = tc;
                    self.advance(tc, t_end - tc, Part { capture: false, apply: true });
                    self.settle(t_end, h);
                }
                _ => {
                    // Codyn 7: the values the batch fired on, before its sets, are the
                    // reference of the next step (so a condition a `set` makes true fires
                    // at the next step).
                    self.store_refs();
                    self.fire(t_end, h);
                    return;
                }
            }
        }
        self.store_refs();
    }

    /// Finds the crossing of event `e` in `[ta, ta + span]` from the first estimate `f`;
    /// leaves the runner there and returns its time.
    fn locate(&mut self, e: usize, ta: f64, span: f64, f: f64, h: f64) -> f64 {
        let ev = &self.program.events[e];
        let (eps, dist, cond) = (ev.within.unwrap_or(0.0), ev.dist as usize, ev.cond as usize);
        let (mut lo, mut glo) = (0.0, self.ev_ref[e].1);
        let (mut hi, mut ghi) = (1.0, self.slots[dist]);
        let mut f = f;
        for trial in 0..MAX_TRIALS {
            self.restore_states();
            self.advance(ta, f * span, Part { capture: false, apply: false });
            self.settle(ta + f * span, h);
            let g = self.slots[dist];
            if g.abs() <= eps || trial + 1 == MAX_TRIALS {
                break;
            }
            if truth(self.slots[cond]) {
                (hi, ghi) = (f, g);
            } else {
                (lo, glo) = (f, g);
            }
            let secant = lo + (hi - lo) * (glo / (glo - ghi));
            f = if trial % 2 == 1 || !(secant > lo && secant < hi) { 0.5 * (lo + hi) } else { secant };
        }
        ta + f * span
    }

    /// Fires the marked events at time `t`, in order.
    fn fire(&mut self, t: f64, h: f64) {
        for i in 0..self.program.events.len() {
            // An event whose node left its state (an earlier event of the batch switched
            // it) is skipped (Codyn 7: the switch is immediate).
            if !self.ev_fire[i] || !self.armed(i) {
                continue;
            }
            self.run_fire(i);
            let p = std::sync::Arc::clone(&self.program);
            let e = &p.events[i];
            for &(src, dst) in &e.sets {
                self.slots[dst as usize] = self.slots[src as usize];
            }
            match e.to {
                EventTarget::Stay => {}
                EventTarget::State(s) => self.machine[e.machine as usize] = s,
                EventTarget::Terminate => self.terminated = true,
            }
            self.set_gates();
            self.settle(t, h);
        }
    }

    pub(super) fn save_states(&mut self) {
        let l = &self.program.layout;
        let s = l.states as usize;
        self.y_save.copy_from_slice(&self.slots[s..s + l.n_states as usize]);
    }

    pub(super) fn restore_states(&mut self) {
        let l = &self.program.layout;
        let s = l.states as usize;
        self.slots[s..s + l.n_states as usize].copy_from_slice(&self.y_save);
        self.cache = None;
    }
}

/// The linear estimate of where a signed distance crosses 0 inside the step, as a fraction of
/// it, from its value `g0` at the start (before) to `g1` at the end (after); None when it
/// did not rise or is not finite.
fn crossing(g0: f64, g1: f64) -> Option<f64> {
    (g0 < g1 && g0.is_finite() && g1.is_finite()).then(|| g0 / (g0 - g1))
}
