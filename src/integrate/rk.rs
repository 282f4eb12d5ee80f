//! The two integration schemes over the contiguous state and derivative slots.
//!
//! Owns: RK4 and Euler updates of the integrated states and their scratch vectors (allocated
//! once per runner), and the once-per-step update of the discrete states
//! (`x[n+1] = x[n] + Σ actions`, the actions evaluated at the step's first stage).

use super::Runner;

/// Per-runner scratch: the state at the start of the step, the first three slopes, and the
/// discrete updates.
pub(super) struct Scratch {
    y0: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    pub(super) dk: Vec<f64>,
}

impl Scratch {
    pub(super) fn new(n: usize, n_discrete: usize) -> Scratch {
        Scratch { y0: vec![0.0; n], k1: vec![0.0; n], k2: vec![0.0; n], k3: vec![0.0; n], dk: vec![0.0; n_discrete] }
    }
}

/// Which parts of a step an advance does.
#[derive(Clone, Copy)]
pub(super) struct Part {
    /// Take the discrete updates from the first stage (only at the step's start).
    pub capture: bool,
    /// Apply the discrete updates at the end (only when reaching the step's end).
    pub apply: bool,
}

impl Runner {
    /// `(states, derivs)` slices of the integrated (not discrete) states.
    fn split(&mut self) -> (&mut [f64], &mut [f64]) {
        let l = &self.program.layout;
        let (s, n) = (l.states as usize, l.n_states as usize);
        let nc = n - l.n_discrete as usize;
        let (a, b) = self.slots[s..s + 2 * n].split_at_mut(n);
        (&mut a[..nc], &mut b[..nc])
    }

    /// Integrates from `tn` over `h` with the runner's method.
    pub(super) fn advance(&mut self, tn: f64, h: f64, part: Part) {
        match self.method {
            crate::ir::Method::RungeKutta => self.rk4(tn, h, part),
            crate::ir::Method::Euler => self.euler(tn, h, part),
        }
        if part.apply && self.program.layout.n_discrete > 0 {
            let l = &self.program.layout;
            let d0 = (l.states + l.n_states - l.n_discrete) as usize;
            for (x, d) in self.slots[d0..d0 + l.n_discrete as usize].iter_mut().zip(&self.scratch.dk) {
                *x += *d;
            }
        }
    }

    /// Copies the discrete derivative sums (valid after the first stage) into `dk`.
    fn capture(&mut self, part: Part) {
        let l = &self.program.layout;
        if part.capture && l.n_discrete > 0 {
            let d0 = (l.derivs + l.n_states - l.n_discrete) as usize;
            self.scratch.dk.copy_from_slice(&self.slots[d0..d0 + l.n_discrete as usize]);
        }
    }

    fn euler(&mut self, tn: f64, h: f64, part: Part) {
        self.stage(tn, h);
        self.capture(part);
        let (y, k) = self.split();
        for (y, k) in y.iter_mut().zip(k.iter()) {
            *y += h * *k;
        }
        self.cache = None;
    }

    fn rk4(&mut self, tn: f64, h: f64, part: Part) {
        let h2 = 0.5 * h;
        let mut sc = std::mem::replace(&mut self.scratch, Scratch::new(0, 0));
        // Stage 1 first: it projects the stage input through the constraints when it runs.
        self.stage(tn, h);
        {
            let (y, _) = self.split();
            sc.y0.copy_from_slice(y);
        }
        self.scratch = sc;
        self.capture(part);
        let mut sc = std::mem::replace(&mut self.scratch, Scratch::new(0, 0));
        self.take_slope(&mut sc.k1, &sc.y0, h2);
        self.stage(tn + h2, h2);
        self.take_slope(&mut sc.k2, &sc.y0, h2);
        self.stage(tn + h2, h2);
        self.take_slope(&mut sc.k3, &sc.y0, h);
        self.stage(tn + h, h);
        let h6 = h / 6.0;
        let (y, k4) = self.split();
        for i in 0..y.len() {
            y[i] = sc.y0[i] + h6 * (sc.k1[i] + 2.0 * sc.k2[i] + 2.0 * sc.k3[i] + k4[i]);
        }
        self.scratch = sc;
        self.cache = None;
    }

    /// Copies the current derivatives into `k` and sets the states to `y0 + c·k`.
    fn take_slope(&mut self, k: &mut [f64], y0: &[f64], c: f64) {
        let (y, d) = self.split();
        k.copy_from_slice(d);
        for i in 0..y.len() {
            y[i] = y0[i] + c * k[i];
        }
        self.cache = None;
    }
}
