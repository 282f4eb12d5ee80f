//! physics/terrain: the ground's shape as plain data and its height function.
//!
//! Owns: the terrain height `h(x, z) = -tan(slope) x + bumps(x, z) + random(x, z)` (thesis
//! 5.2: flat, slope, regular bumps, random terrain and combinations), the seeded value noise
//! of the random relief, and the sampled grid a heightfield collider is built from. Portable
//! arithmetic only (libm, integer hashing), so the same seed gives the same ground anywhere.

use super::model_file::{self, BoxObstacle};

/// The terrain of a run, ready to be built and queried.
#[derive(Clone, Debug, PartialEq)]
pub struct Terrain {
    spec: model_file::Terrain,
    /// Centre `[x, z]` of the heightfield (the start position).
    pub centre: [f64; 2],
}

/// Heights sampled on a square grid: `n × n` values, row i along z, column j along x,
/// column-major (`heights[i + j n]`), spanning `size` m centred on `centre`.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightGrid {
    /// Samples per side.
    pub n: usize,
    /// Side length in m.
    pub size: f64,
    /// Centre `[x, z]`.
    pub centre: [f64; 2],
    /// Heights in m, column-major.
    pub heights: Vec<f64>,
}

impl Terrain {
    /// The terrain described by a model file, with the heightfield centred at `centre`.
    pub fn new(spec: &model_file::Terrain, centre: [f64; 2]) -> Terrain {
        Terrain { spec: spec.clone(), centre }
    }

    /// Ground height at `(x, z)` in m (boxes excluded).
    pub fn height(&self, x: f64, z: f64) -> f64 {
        let s = &self.spec;
        let mut h = -libm::tan(s.slope_deg.to_radians()) * x;
        if s.bumps.height != 0.0 {
            let k = 2.0 * std::f64::consts::PI / s.bumps.wavelength;
            h += s.bumps.height * libm::sin(k * x) * libm::cos(k * z);
        }
        if s.random.amplitude != 0.0 {
            h += s.random.amplitude * value_noise(s.random.seed, x / s.random.correlation, z / s.random.correlation);
        }
        h
    }

    /// Slope angle in radians (positive: descending toward +x).
    pub fn slope(&self) -> f64 {
        self.spec.slope_deg.to_radians()
    }

    /// The sampled grid, when the terrain has bumps or random relief.
    pub fn grid(&self) -> Option<HeightGrid> {
        if !self.spec.needs_heightfield() {
            return None;
        }
        // At least 2 samples a side (validation rejects a size below one cell).
        let n = ((self.spec.size / self.spec.cell).round() as usize + 1).max(2);
        let size = (n - 1) as f64 * self.spec.cell;
        let mut heights = vec![0.0; n * n];
        for j in 0..n {
            let x = self.centre[0] - size / 2.0 + j as f64 * self.spec.cell;
            for i in 0..n {
                let z = self.centre[1] - size / 2.0 + i as f64 * self.spec.cell;
                heights[i + j * n] = self.height(x, z);
            }
        }
        Some(HeightGrid { n, size, centre: self.centre, heights })
    }

    /// The box obstacles.
    pub fn boxes(&self) -> &[BoxObstacle] {
        &self.spec.boxes
    }

    /// A one-line description such as `slope 8° + bumps 0.1 m / 2.5 m`.
    pub fn describe(&self) -> String {
        let s = &self.spec;
        let mut parts = Vec::new();
        if s.slope_deg != 0.0 {
            parts.push(format!("slope {}°", s.slope_deg));
        }
        if s.bumps.height != 0.0 {
            parts.push(format!("bumps {} m / {} m", s.bumps.height, s.bumps.wavelength));
        }
        if s.random.amplitude != 0.0 {
            parts.push(format!("random seed {} ({} m, {} m)", s.random.seed, s.random.amplitude, s.random.correlation));
        }
        if !s.boxes.is_empty() {
            parts.push(format!("{} boxes", s.boxes.len()));
        }
        if parts.is_empty() {
            "flat".to_string()
        } else {
            parts.join(" + ")
        }
    }
}

/// Smooth value noise in [-1, 1]: lattice values at integer points, quintic interpolation.
pub fn value_noise(seed: u64, u: f64, v: f64) -> f64 {
    let (i0, j0) = (u.floor(), v.floor());
    let (fu, fv) = (fade(u - i0), fade(v - j0));
    let (i0, j0) = (i0 as i64, j0 as i64);
    let l = |di: i64, dj: i64| lattice(seed, i0 + di, j0 + dj);
    let a = l(0, 0) + (l(1, 0) - l(0, 0)) * fu;
    let b = l(0, 1) + (l(1, 1) - l(0, 1)) * fu;
    a + (b - a) * fv
}

fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

/// A uniform value in [-1, 1] for lattice point (i, j), from a splitmix64 hash.
fn lattice(seed: u64, i: i64, j: i64) -> f64 {
    let mut x = seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^= x >> 31;
    (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}
