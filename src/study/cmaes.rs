//! study/cmaes: the covariance matrix adaptation evolution strategy, ask and tell.
//!
//! Owns: the state of CMA-ES with weighted recombination, cumulative step-size adaptation
//! and rank-one plus rank-μ covariance updates, in the standard parameter setting (Hansen,
//! "The CMA Evolution Strategy: A Tutorial", 2016: λ = 4 + ⌊3 ln n⌋, μ = ⌊λ/2⌋, log
//! weights, c_σ, d_σ, c_c, c_1, c_μ as there), sampling a generation from a given [`Rng`]
//! (one stream per generation, so a resumed optimisation draws what the uninterrupted one
//! would have), and the update from the generation's points and losses. The state is plain
//! data (serde), so it can be checkpointed and resumed bit for bit. It minimises; bounds
//! are the caller's (the study optimiser repairs points into the unit cube before it tells).

use super::space::Rng;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// The state of one CMA-ES run (vectors and matrices as plain `Vec`s, row-major).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cmaes {
    /// Dimension.
    pub n: usize,
    /// Population size λ.
    pub lambda: usize,
    /// The mean.
    pub mean: Vec<f64>,
    /// The step size σ.
    pub sigma: f64,
    /// The covariance matrix C (n × n).
    pub cov: Vec<f64>,
    /// Evolution path of C.
    pub pc: Vec<f64>,
    /// Evolution path of σ.
    pub ps: Vec<f64>,
    /// Generations told.
    pub generation: u64,
}

struct Params {
    mu: usize,
    weights: Vec<f64>,
    mueff: f64,
    cc: f64,
    cs: f64,
    c1: f64,
    cmu: f64,
    damps: f64,
    chi_n: f64,
}

impl Cmaes {
    /// A run from `mean` with step `sigma` and `lambda` points per generation (None: the default).
    pub fn new(mean: Vec<f64>, sigma: f64, lambda: Option<usize>) -> Cmaes {
        let n = mean.len();
        let lambda = lambda.unwrap_or(4 + (3.0 * (n as f64).ln()).floor() as usize).max(2);
        let mut cov = vec![0.0; n * n];
        for i in 0..n {
            cov[i * n + i] = 1.0;
        }
        Cmaes { n, lambda, mean, sigma, cov, pc: vec![0.0; n], ps: vec![0.0; n], generation: 0 }
    }

    fn params(&self) -> Params {
        let (n, lambda) = (self.n as f64, self.lambda);
        let mu = lambda / 2;
        let raw: Vec<f64> = (0..mu).map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - ((i + 1) as f64).ln()).collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mueff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let cc = (4.0 + mueff / n) / (n + 4.0 + 2.0 * mueff / n);
        let cs = (mueff + 2.0) / (n + mueff + 5.0);
        let c1 = 2.0 / ((n + 1.3).powi(2) + mueff);
        let cmu = (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((n + 2.0).powi(2) + mueff));
        let damps = 1.0 + 2.0 * (((mueff - 1.0) / (n + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let chi_n = n.sqrt() * (1.0 - 1.0 / (4.0 * n) + 1.0 / (21.0 * n * n));
        Params { mu, weights, mueff, cc, cs, c1, cmu, damps, chi_n }
    }

    fn cov_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.n, self.n, &self.cov)
    }

    /// B and D of C = B D² Bᵀ (eigenvalues floored at a tiny positive value).
    fn eigen(&self) -> (DMatrix<f64>, DVector<f64>) {
        let e = self.cov_matrix().symmetric_eigen();
        let d = e.eigenvalues.map(|v| v.max(1e-300).sqrt());
        (e.eigenvectors, d)
    }

    /// The generation's λ points, drawn from `rng`.
    pub fn ask(&self, rng: &mut Rng) -> Vec<Vec<f64>> {
        let (b, d) = self.eigen();
        let m = DVector::from_column_slice(&self.mean);
        (0..self.lambda)
            .map(|_| {
                let z = DVector::from_fn(self.n, |_, _| rng.normal());
                let y = &b * d.component_mul(&z);
                (&m + y * self.sigma).iter().copied().collect()
            })
            .collect()
    }

    /// Updates the state from the generation's points (as evaluated) and their losses.
    pub fn tell(&mut self, points: &[Vec<f64>], losses: &[f64]) {
        let p = self.params();
        let n = self.n;
        let mut order: Vec<usize> = (0..points.len()).collect();
        order.sort_by(|&a, &b| losses[a].total_cmp(&losses[b]).then(a.cmp(&b)));
        let old = DVector::from_column_slice(&self.mean);
        let ys: Vec<DVector<f64>> =
            order.iter().take(p.mu).map(|&i| (DVector::from_column_slice(&points[i]) - &old) / self.sigma).collect();
        let yw = ys.iter().zip(&p.weights).fold(DVector::zeros(n), |acc, (y, w)| acc + y * *w);
        let mean = &old + &yw * self.sigma;
        let (b, d) = self.eigen();
        let inv_sqrt = &b * DMatrix::from_diagonal(&d.map(|v| 1.0 / v)) * b.transpose();
        let ps = DVector::from_column_slice(&self.ps) * (1.0 - p.cs)
            + (&inv_sqrt * &yw) * (p.cs * (2.0 - p.cs) * p.mueff).sqrt();
        let g = (self.generation + 1) as f64;
        let hsig_norm = ps.norm() / (1.0 - (1.0 - p.cs).powf(2.0 * g)).sqrt() / p.chi_n;
        let hsig = if hsig_norm < 1.4 + 2.0 / (n as f64 + 1.0) { 1.0 } else { 0.0 };
        let pc =
            DVector::from_column_slice(&self.pc) * (1.0 - p.cc) + &yw * (hsig * (p.cc * (2.0 - p.cc) * p.mueff).sqrt());
        let mut c = self.cov_matrix() * (1.0 - p.c1 - p.cmu + (1.0 - hsig) * p.c1 * p.cc * (2.0 - p.cc));
        c += &pc * pc.transpose() * p.c1;
        for (y, w) in ys.iter().zip(&p.weights) {
            c += y * y.transpose() * (p.cmu * w);
        }
        let c = (&c + c.transpose()) * 0.5;
        self.sigma *= ((p.cs / p.damps) * (ps.norm() / p.chi_n - 1.0)).exp();
        self.mean = mean.iter().copied().collect();
        self.ps = ps.iter().copied().collect();
        self.pc = pc.iter().copied().collect();
        self.cov = (0..n * n).map(|k| c[(k / n, k % n)]).collect();
        self.generation += 1;
    }

    /// Whether the search has collapsed (σ times the largest axis below `tol`) or blown up.
    pub fn converged(&self, tol: f64) -> bool {
        let (_, d) = self.eigen();
        let spread = self.sigma * d.max();
        !(spread.is_finite()) || spread < tol
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Evaluations to reach `target` from x0 = 0.5·1 (σ = 0.5), or None within `budget`.
    fn solve(f: impl Fn(&[f64]) -> f64, n: usize, start: f64, target: f64, budget: usize, seed: u64) -> Option<usize> {
        let mut es = Cmaes::new(vec![start; n], 0.5, None);
        let mut evals = 0;
        while evals < budget {
            let mut rng = Rng::new(seed, es.generation + 1);
            let pts = es.ask(&mut rng);
            let ls: Vec<f64> = pts.iter().map(|x| f(x)).collect();
            evals += pts.len();
            if ls.iter().any(|&l| l < target) {
                return Some(evals);
            }
            es.tell(&pts, &ls);
        }
        None
    }

    fn sphere(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }

    fn rosenbrock(x: &[f64]) -> f64 {
        x.windows(2).map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2)).sum()
    }

    // Hansen's tutorial and the CMA-ES benchmark tables: about 1 500 evaluations for the 10-D
    // sphere to 1e-8 from σ = 0.5, about 6 000-7 000 for the 10-D Rosenbrock function.
    #[test]
    fn sphere_10d_reaches_1e8_in_the_reported_evaluations() {
        for seed in 1..=3 {
            let evals = solve(sphere, 10, 1.0, 1e-8, 3000, seed).expect("converges");
            eprintln!("sphere 10-D, seed {seed}: {evals} evaluations to 1e-8");
            assert!(evals < 2200, "seed {seed}: {evals} evaluations");
        }
    }

    #[test]
    fn rosenbrock_10d_reaches_1e8_in_the_reported_evaluations() {
        for seed in 1..=3 {
            let evals = solve(rosenbrock, 10, 0.0, 1e-8, 20_000, seed).expect("converges");
            eprintln!("Rosenbrock 10-D, seed {seed}: {evals} evaluations to 1e-8");
            assert!(evals < 10_000, "seed {seed}: {evals} evaluations");
        }
    }

    #[test]
    fn a_generation_is_reproducible_from_its_stream() {
        let es = Cmaes::new(vec![0.5; 4], 0.3, None);
        assert_eq!(es.lambda, 8);
        let a = es.ask(&mut Rng::new(9, 3));
        assert_eq!(a, es.ask(&mut Rng::new(9, 3)));
        assert_ne!(a, es.ask(&mut Rng::new(9, 4)));
        let json = serde_json::to_string(&es).unwrap();
        assert_eq!(serde_json::from_str::<Cmaes>(&json).unwrap(), es);
    }
}
