//! study/space: the search space of a study and the designs that sample it.
//!
//! Owns: a [`Dimension`] per searched value (a `-p` parameter or a `-D` define; a range,
//! linear or logarithmic, optionally in integer steps, or a list of choices), the map from
//! the unit cube `[0, 1]^d` to concrete values (every design and the optimiser work in that
//! cube, so all dimensions weigh alike), and the designs of `tensile sweep`: the full grid
//! (leftmost dimension slowest), uniform random points and Latin hypercubes, all drawn from
//! a seeded [`Rng`] so that a design depends on nothing but the study and its seed.

use crate::ir::number::format_number;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What a dimension sets in a run.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Target {
    /// A `-p KEY=VALUE` override (a model key such as `strings.k` or a controller `node.var`).
    Param(String),
    /// A `-D NAME=VALUE` define of the controller.
    Define(String),
}

impl Target {
    /// The key or define name.
    pub fn name(&self) -> &str {
        match self {
            Target::Param(k) | Target::Define(k) => k,
        }
    }
}

/// The values a dimension takes.
#[derive(Clone, Debug, PartialEq)]
pub enum Domain {
    /// `min ..= max`, log-uniform when `log`, snapped to `min + k·step` when `step` is set.
    Range {
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
        /// Logarithmic scale (both bounds > 0).
        log: bool,
        /// Step from `min` (values `min + k·step`, at most `max`).
        step: Option<f64>,
    },
    /// One of these values (as written).
    Choices(Vec<String>),
}

/// One searched value.
#[derive(Clone, Debug, PartialEq)]
pub struct Dimension {
    /// What it sets.
    pub target: Target,
    /// Its values.
    pub domain: Domain,
    /// Grid levels for `design = "grid"` (choices: all of them; a stepped range: at most
    /// its number of steps).
    pub levels: usize,
}

/// Grid levels of a range when a study does not say.
pub const DEFAULT_LEVELS: usize = 5;

impl Dimension {
    /// The numeric value at `u` in `[0, 1]` (clamped), for a range; the choice's index for choices.
    pub fn value(&self, u: f64) -> f64 {
        let u = if u.is_nan() { 0.5 } else { u.clamp(0.0, 1.0) };
        match &self.domain {
            Domain::Range { min, max, log, step } => {
                let raw = if *log { (min.ln() + u * (max.ln() - min.ln())).exp() } else { min + u * (max - min) };
                let raw = raw.clamp(*min, *max);
                match step {
                    Some(s) => {
                        let top = ((max - min) / s + 1e-9).floor();
                        min + ((raw - min) / s).round().clamp(0.0, top) * s
                    }
                    None => raw,
                }
            }
            Domain::Choices(c) => ((u * c.len() as f64).floor() as usize).min(c.len() - 1) as f64,
        }
    }

    /// The value at `u` as the text a run is given (`-p KEY=TEXT`, `-D NAME=TEXT`).
    pub fn text(&self, u: f64) -> String {
        let v = self.value(u);
        match &self.domain {
            Domain::Choices(c) => c[v as usize].clone(),
            Domain::Range { step: Some(_), .. } => format_number(round_step(v)),
            Domain::Range { .. } => format!("{v}"),
        }
    }

    /// The unit coordinate of a value (the inverse of [`Dimension::value`], for start points).
    pub fn unit_of(&self, text: &str) -> Option<f64> {
        match &self.domain {
            Domain::Choices(c) => {
                let i = c.iter().position(|x| x == text)?;
                Some((i as f64 + 0.5) / c.len() as f64)
            }
            Domain::Range { min, max, log, .. } => {
                let v: f64 = text.trim().parse().ok()?;
                if !(*min..=*max).contains(&v) {
                    return None;
                }
                let u = if *log { (v.ln() - min.ln()) / (max.ln() - min.ln()) } else { (v - min) / (max - min) };
                Some(if u.is_finite() { u } else { 0.5 })
            }
        }
    }

    /// The unit coordinates of the grid levels.
    fn grid(&self) -> Vec<f64> {
        let n = match &self.domain {
            Domain::Choices(c) => return (0..c.len()).map(|i| (i as f64 + 0.5) / c.len() as f64).collect(),
            Domain::Range { min, max, step: Some(s), log: false } => {
                self.levels.min(((max - min) / s + 1e-9) as usize + 1)
            }
            Domain::Range { .. } => self.levels,
        };
        if n <= 1 {
            return vec![0.5];
        }
        (0..n).map(|i| i as f64 / (n - 1) as f64).collect()
    }
}

/// Removes the last-bit noise of `min + k·step` (so 0.1 steps print as 0.3, not 0.30000000000000004).
fn round_step(v: f64) -> f64 {
    let r = (v * 1e9).round() / 1e9;
    if (r - v).abs() <= 1e-9 * v.abs().max(1.0) {
        r
    } else {
        v
    }
}

/// Largest number of points a grid may have.
pub const MAX_GRID: usize = 1_000_000;

/// The full grid in unit coordinates, leftmost dimension slowest; None when it would exceed
/// [`MAX_GRID`] points.
pub fn grid(dims: &[Dimension]) -> Option<Vec<Vec<f64>>> {
    let levels: Vec<Vec<f64>> = dims.iter().map(Dimension::grid).collect();
    let total = levels.iter().try_fold(1usize, |acc, l| acc.checked_mul(l.len()).filter(|&n| n <= MAX_GRID))?;
    let mut out = Vec::with_capacity(total);
    for mut k in 0..total {
        let mut point = vec![0.0; dims.len()];
        for (d, l) in levels.iter().enumerate().rev() {
            point[d] = l[k % l.len()];
            k /= l.len();
        }
        out.push(point);
    }
    Some(out)
}

/// `n` uniform random points.
pub fn random(dims: usize, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Rng::new(seed, 0);
    (0..n).map(|_| (0..dims).map(|_| rng.uniform()).collect()).collect()
}

/// A Latin hypercube of `n` points: in each dimension every one of the `n` equal strata
/// holds exactly one point, placed uniformly within it.
pub fn latin_hypercube(dims: usize, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Rng::new(seed, 0);
    let mut out = vec![vec![0.0; dims]; n];
    for d in 0..dims {
        let mut strata: Vec<usize> = (0..n).collect();
        // Fisher-Yates.
        for i in (1..n).rev() {
            let j = rng.below(i + 1);
            strata.swap(i, j);
        }
        for (point, s) in out.iter_mut().zip(strata) {
            point[d] = (s as f64 + rng.uniform()) / n as f64;
        }
    }
    out
}

/// The random numbers of a study: ChaCha8 seeded from the study's seed and a stream number
/// (the optimiser uses one stream per generation, so a resumed run draws what the
/// uninterrupted one would have).
pub struct Rng(ChaCha8Rng);

impl Rng {
    /// The generator of `stream` under `seed`.
    pub fn new(seed: u64, stream: u64) -> Rng {
        let mut r = ChaCha8Rng::seed_from_u64(seed);
        r.set_stream(stream);
        Rng(r)
    }

    /// Uniform in `[0, 1)`, 53 bits.
    pub fn uniform(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform integer in `0..n` (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.uniform() * n as f64) as usize).min(n - 1)
    }

    /// A standard normal deviate (Box-Muller through `libm`, so it is the same on every platform).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * std::f64::consts::PI * u2)
    }
}

/// Compares names with their runs of digits as numbers.
pub fn natural(a: &str, b: &str) -> std::cmp::Ordering {
    fn split(s: &str) -> Vec<(bool, String)> {
        let mut out: Vec<(bool, String)> = Vec::new();
        for c in s.chars() {
            let d = c.is_ascii_digit();
            match out.last_mut() {
                Some((k, run)) if *k == d => run.push(c),
                _ => out.push((d, c.to_string())),
            }
        }
        out
    }
    let (x, y) = (split(a), split(b));
    for (p, q) in x.iter().zip(&y) {
        let o = match (p, q) {
            ((true, m), (true, n)) => {
                let (m, n) = (m.trim_start_matches('0'), n.trim_start_matches('0'));
                m.len().cmp(&n.len()).then_with(|| m.cmp(n))
            }
            _ => p.1.cmp(&q.1),
        };
        if o.is_ne() {
            return o;
        }
    }
    x.len().cmp(&y.len()).then_with(|| a.cmp(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn range(min: f64, max: f64, log: bool, step: Option<f64>) -> Dimension {
        Dimension { target: Target::Param("a.b".into()), domain: Domain::Range { min, max, log, step }, levels: 3 }
    }

    #[test]
    fn values_map_the_unit_interval() {
        assert_eq!(range(1.0, 3.0, false, None).value(0.5), 2.0);
        let log = range(1.0, 100.0, true, None);
        assert!((log.value(0.5) - 10.0).abs() < 1e-12);
        assert_eq!(range(0.0, 1.0, false, Some(0.1)).text(0.31), "0.3");
        assert_eq!(range(1.0, 10.0, false, Some(1.0)).text(1.0), "10");
        let c = Dimension { domain: Domain::Choices(vec!["a".into(), "b".into()]), ..log.clone() };
        assert_eq!(
            (c.text(0.0), c.text(0.49), c.text(0.5), c.text(1.0)),
            ("a".into(), "a".into(), "b".into(), "b".into())
        );
        assert_eq!(c.unit_of("b"), Some(0.75));
        assert!((log.unit_of("10").unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn grid_is_leftmost_slowest_and_bounded() {
        let dims = [range(0.0, 1.0, false, None), range(0.0, 1.0, false, Some(0.5))];
        let g = grid(&dims).unwrap();
        assert_eq!(g.len(), 9);
        assert_eq!(g[1], vec![0.0, 0.5]);
        assert_eq!(g[3], vec![0.5, 0.0]);
        let big: Vec<Dimension> = (0..20).map(|_| range(0.0, 1.0, false, None)).collect();
        assert!(grid(&big).is_none());
    }

    #[test]
    fn latin_hypercube_fills_every_stratum_once() {
        let n = 17;
        let pts = latin_hypercube(3, n, 7);
        for d in 0..3 {
            let mut seen = vec![false; n];
            for p in &pts {
                let s = (p[d] * n as f64) as usize;
                assert!(!seen[s], "stratum {s} twice");
                seen[s] = true;
            }
        }
        assert_eq!(pts, latin_hypercube(3, n, 7));
        assert_ne!(pts, latin_hypercube(3, n, 8));
    }

    #[test]
    fn normal_deviates_have_unit_variance() {
        let mut r = Rng::new(3, 0);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01 && (var - 1.0).abs() < 0.01, "{mean} {var}");
    }
}
