//! sim: the plant and a controller, stepped together, and what a run measures.
//!
//! Owns: the passive run (no controller: the inputs keep their defaults, so every motor
//! holds its initial rest length) and its trace columns (every output port that is not a
//! view of another, `time` first), binding a controller to the plant's ports ([`bind`]), the
//! coupled step ([`couple`]), the run's figures ([`summary`]) and the replay page's scene of
//! a run ([`scene`]). `session` builds runs out of these.

pub(crate) mod bind;
pub mod couple;
pub mod scene;
pub mod summary;

use crate::physics::{Direction, Plant, PlantError};
use crate::trace::Trace;

/// What a run did, for the one-line summary.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// Controller steps taken.
    pub steps: usize,
    /// Simulated time at the end, s.
    pub time: f64,
    /// Centre of mass at the start.
    pub com_start: [f64; 3],
    /// Centre of mass at the end.
    pub com_end: [f64; 3],
    /// Largest body speed at the end, m/s.
    pub max_speed_end: f64,
}

impl RunSummary {
    /// Horizontal distance travelled by the centre of mass, m.
    pub fn distance(&self) -> f64 {
        let dx = self.com_end[0] - self.com_start[0];
        let dz = self.com_end[2] - self.com_start[2];
        (dx * dx + dz * dz).sqrt()
    }
}

/// The CSV column names of a plant's trace: every non-view output port's values.
pub fn trace_columns(plant: &Plant) -> Vec<String> {
    plant
        .ports()
        .iter()
        .filter(|p| p.dir == Direction::Output && p.alias_of.is_none())
        .flat_map(|p| p.columns.iter().cloned())
        .collect()
}

/// Steps the plant for `duration` s (rounded to whole controller steps), recording the
/// outputs at t = 0 and after every step.
pub fn run_passive(plant: &mut Plant, duration: f64) -> Result<(Trace, RunSummary), PlantError> {
    run_passive_with(plant, duration, |_, _| {})
}

/// [`run_passive`], calling `each(n, plant)` at t = 0 (n = 0) and after step `n`, e.g. for a
/// progress display or the run's figures.
pub fn run_passive_with(
    plant: &mut Plant,
    duration: f64,
    mut each: impl FnMut(usize, &Plant),
) -> Result<(Trace, RunSummary), PlantError> {
    let steps = (duration / plant.dt()).round().max(0.0) as usize;
    let mut trace = Trace::new(trace_columns(plant));
    let n_out = trace.columns.len();
    let com = plant.bind("com.pos", Direction::Output)?;
    let speed = plant.bind("bodies.max_speed", Direction::Output)?;
    let com_start = vec3(plant.output(com));
    trace.push(&plant.outputs()[..n_out]);
    each(0, plant);
    for n in 1..=steps {
        plant.step()?;
        trace.push(&plant.outputs()[..n_out]);
        each(n, plant);
    }
    let summary = RunSummary {
        steps,
        time: plant.time(),
        com_start,
        com_end: vec3(plant.output(com)),
        max_speed_end: plant.output(speed)[0],
    };
    Ok((trace, summary))
}

fn vec3(v: &[f64]) -> [f64; 3] {
    [v[0], v[1], v[2]]
}
