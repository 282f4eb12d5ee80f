//! The two integration schemes over the contiguous state and derivative slots.
//!
//! Owns: RK4 and Euler updates and their scratch vectors (allocated once per runner).

use super::Runner;

/// Per-runner scratch: the state at the start of the step and the first three slopes.
pub(super) struct Scratch {
    y0: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
}

impl Scratch {
    pub(super) fn new(n: usize) -> Scratch {
        Scratch { y0: vec![0.0; n], k1: vec![0.0; n], k2: vec![0.0; n], k3: vec![0.0; n] }
    }
}

impl Runner {
    /// `(states, derivs)` slices.
    fn split(&mut self) -> (&mut [f64], &mut [f64]) {
        let l = &self.program.layout;
        let (s, n) = (l.states as usize, l.n_states as usize);
        let (a, b) = self.slots[s..s + 2 * n].split_at_mut(n);
        (a, b)
    }

    pub(super) fn euler(&mut self, tn: f64, h: f64) {
        self.stage(tn, h);
        let (y, k) = self.split();
        for (y, k) in y.iter_mut().zip(k.iter()) {
            *y += h * *k;
        }
        self.cache = None;
    }

    pub(super) fn rk4(&mut self, tn: f64, h: f64) {
        let h2 = 0.5 * h;
        let mut sc = std::mem::replace(&mut self.scratch, Scratch::new(0));
        {
            let (y, _) = self.split();
            sc.y0.copy_from_slice(y);
        }
        self.stage(tn, h);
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
