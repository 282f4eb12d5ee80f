//! sim/summary: what a coupled run achieved, written as `summary.json`.
//!
//! Owns: the run's figures, accumulated row by row from the plant's outputs: end-to-end
//! (horizontal) distance of the centre of mass, path length, mean speed (distance over
//! duration, as the thesis quotes speeds), heading error (angle between the displacement and
//! the heading input), motor energy (the work the motors do on the strings, Σ |T_i · ṙ_i| dt
//! with T the tension and ṙ the rest-length rate), and the gait: the sequence of faces in
//! ground contact and the share of planar-to-planar transitions (thesis section 7, Koizumi's
//! PP gait). A contact on a closed (all-string) triangle counts as planar (P), on an open one
//! as axial (A); a PP transition is P to P through at most one A contact.

use crate::physics::{Direction, Plant, PortError, PortId};

/// Accumulates a run's figures.
pub struct Tracker {
    com: PortId,
    face: PortId,
    closed: PortId,
    tension: PortId,
    rest_rate: PortId,
    heading: PortId,
    start: [f64; 3],
    last: [f64; 3],
    path: f64,
    energy: f64,
    contacts: Vec<(u32, bool)>,
    t0: f64,
    t: f64,
    /// [x min, x max, z min, z max] of the centre of mass over the finite rows.
    extent: [f64; 4],
}

/// The figures of a run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Simulated duration, s.
    pub duration: f64,
    /// Horizontal distance from start to end of the centre of mass, m.
    pub distance: f64,
    /// Horizontal path length of the centre of mass, m.
    pub path_length: f64,
    /// distance / duration, m/s.
    pub mean_speed: f64,
    /// Angle between the horizontal displacement and the heading, degrees (0: straight on;
    /// NaN, written null, when the robot moved less than 1 cm).
    pub heading_error_deg: f64,
    /// Work done by the motors on the strings, J.
    pub motor_energy_j: f64,
    /// Centre of mass at the start and at the end, m (x, y up, z).
    pub com_start: [f64; 3],
    /// Centre of mass at the end, m.
    pub com_end: [f64; 3],
    /// Faces in ground contact, in order, repeats collapsed.
    pub contact_faces: Vec<u32>,
    /// The same as letters: P for a closed face (planar), A for an open one (axial).
    pub contact_kinds: String,
    /// Planar-to-planar transitions (P to P through at most one A).
    pub pp_transitions: usize,
    /// Transitions that start from a planar contact.
    pub transitions_from_planar: usize,
    /// pp_transitions / transitions_from_planar (0 when there is none).
    pub pp_share: f64,
    /// How often the motors were clamped or ran at their speed limit (per motor substep).
    pub motors: crate::physics::Saturation,
}

fn v3(s: &[f64]) -> [f64; 3] {
    [s[0], s[1], s[2]]
}

impl Tracker {
    /// A tracker for a plant, started at its current state.
    pub fn new(plant: &Plant) -> Result<Tracker, PortError> {
        let com = plant.bind("com.pos", Direction::Output)?;
        let start = v3(plant.output(com));
        Ok(Tracker {
            com,
            face: plant.bind("contact.face", Direction::Output)?,
            closed: plant.bind("contact.closed", Direction::Output)?,
            tension: plant.bind("strings.tension", Direction::Output)?,
            rest_rate: plant.bind("strings.rest_rate", Direction::Output)?,
            heading: plant.bind("heading", Direction::Input)?,
            start,
            last: start,
            path: 0.0,
            energy: 0.0,
            contacts: Vec::new(),
            t0: plant.time(),
            t: plant.time(),
            extent: [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY],
        })
    }

    /// The horizontal extent of the centre of mass over the rows taken: [x min, x max, z min,
    /// z max] (zeros when it was never finite).
    pub fn com_extent(&self) -> [f64; 4] {
        let e = self.extent;
        if e[0] > e[1] {
            [0.0; 4]
        } else {
            e
        }
    }

    /// Takes one row (call after every step, and once at the start).
    pub fn observe(&mut self, plant: &Plant) {
        let p = v3(plant.output(self.com));
        if p[0].is_finite() && p[2].is_finite() {
            let e = &mut self.extent;
            *e = [e[0].min(p[0]), e[1].max(p[0]), e[2].min(p[2]), e[3].max(p[2])];
        }
        self.path += ((p[0] - self.last[0]).powi(2) + (p[2] - self.last[2]).powi(2)).sqrt();
        self.last = p;
        let dt = plant.time() - self.t;
        self.t = plant.time();
        let work: f64 =
            plant.output(self.tension).iter().zip(plant.output(self.rest_rate)).map(|(t, r)| (t * r).abs()).sum();
        self.energy += work * dt;
        let face = plant.output(self.face)[0] as u32;
        let closed = plant.output(self.closed)[0] > 0.5;
        if self.contacts.last().map(|c| c.0) != Some(face) {
            self.contacts.push((face, closed));
        }
    }

    /// The figures so far; `plant` gives the heading input.
    pub fn summary(&self, plant: &Plant) -> Summary {
        let h = plant.input(self.heading);
        let d = [self.last[0] - self.start[0], self.last[2] - self.start[2]];
        let distance = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let heading_error_deg = angle_off_deg(d, [h[0], h[2]]);
        let duration = self.t - self.t0;
        let (pp, from_p) = pp_counts(&self.contacts);
        Summary {
            duration,
            distance,
            path_length: self.path,
            mean_speed: if duration > 0.0 { distance / duration } else { 0.0 },
            heading_error_deg,
            motor_energy_j: self.energy,
            com_start: self.start,
            com_end: self.last,
            contact_faces: self.contacts.iter().map(|c| c.0).collect(),
            contact_kinds: self.contacts.iter().map(|c| if c.1 { 'P' } else { 'A' }).collect(),
            pp_transitions: pp,
            transitions_from_planar: from_p,
            pp_share: if from_p > 0 { pp as f64 / from_p as f64 } else { 0.0 },
            motors: plant.saturation(),
        }
    }
}

/// The angle (degrees, 0-180) between a horizontal displacement `d` and a heading `h`, both
/// (x, z). A robot that moved less than a centimetre has no direction, nor has a zero heading:
/// the angle is then NaN (null in summary.json, "n/a" on the summary line).
pub fn angle_off_deg(d: [f64; 2], h: [f64; 2]) -> f64 {
    let distance = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let hn = (h[0] * h[0] + h[1] * h[1]).sqrt();
    if distance > 0.01 && hn > 1e-12 {
        ((d[0] * h[0] + d[1] * h[1]) / (distance * hn)).clamp(-1.0, 1.0).acos().to_degrees()
    } else {
        f64::NAN
    }
}

/// (PP transitions, transitions starting from P) of a collapsed contact sequence.
pub fn pp_counts(contacts: &[(u32, bool)]) -> (usize, usize) {
    let (mut pp, mut from_p) = (0, 0);
    for i in 0..contacts.len() {
        if !contacts[i].1 || i + 1 == contacts.len() {
            continue;
        }
        from_p += 1;
        let next_p = contacts[i + 1..].iter().position(|c| c.1);
        if let Some(k) = next_p {
            if k <= 1 {
                pp += 1;
            }
        }
    }
    (pp, from_p)
}

#[cfg(test)]
mod tests {
    use super::pp_counts;

    #[test]
    fn planar_to_planar_counts() {
        // P A P P A A P: P->A->P yes, P->P yes, P->A->A->P no.
        let seq = [(0, true), (9, false), (1, true), (2, true), (10, false), (11, false), (3, true)];
        assert_eq!(pp_counts(&seq), (2, 3));
        assert_eq!(pp_counts(&[]), (0, 0));
    }
}

/// Horizontal displacement of the centre of mass from `t0` to the end of a trace.
pub fn displacement_after(trace: &crate::trace::Trace, t0: f64) -> Option<f64> {
    after_switch(trace, t0).map(|(d, _)| d)
}

/// From `t0` to the end of a trace: the centre of mass' horizontal displacement and its angle
/// (degrees, 0-180) from the heading the controller commanded at `t0` (`robot.heading`
/// columns; NaN without them or for a displacement under 1 cm).
pub fn after_switch(trace: &crate::trace::Trace, t0: f64) -> Option<(f64, f64)> {
    let (time, x, z) = (trace.data.first()?, trace.column("com.x")?, trace.column("com.z")?);
    let start = time.iter().position(|t| *t >= t0)?;
    let end = time.len().checked_sub(1)?;
    let (dx, dz) = (x[end] - x[start], z[end] - z[start]);
    let angle = match (trace.column("robot.heading[0,0]"), trace.column("robot.heading[0,2]")) {
        (Some(hx), Some(hz)) => angle_off_deg([dx, dz], [hx[start], hz[start]]),
        _ => f64::NAN,
    };
    Some((dx.hypot(dz), angle))
}

/// The names of a run's summary numbers, as studies and summary goldens read them.
pub const FIELDS: &[&str] = &[
    "duration",
    "distance",
    "path_length",
    "mean_speed",
    "heading_error_deg",
    "motor_energy_j",
    "com_start_x",
    "com_start_y",
    "com_start_z",
    "com_end_x",
    "com_end_y",
    "com_end_z",
    "pp_transitions",
    "transitions_from_planar",
    "pp_share",
    "progress",
    "climb",
];

impl Summary {
    /// The summary's numbers by [`FIELDS`] name (`progress` is the distance along the
    /// heading, `climb` the rise of the centre of mass).
    pub fn fields(&self) -> Vec<(&'static str, f64)> {
        let s = self;
        let he = if s.heading_error_deg.is_finite() { s.heading_error_deg } else { 90.0 };
        let vals = [
            s.duration,
            s.distance,
            s.path_length,
            s.mean_speed,
            s.heading_error_deg,
            s.motor_energy_j,
            s.com_start[0],
            s.com_start[1],
            s.com_start[2],
            s.com_end[0],
            s.com_end[1],
            s.com_end[2],
            s.pp_transitions as f64,
            s.transitions_from_planar as f64,
            s.pp_share,
            s.distance * libm::cos(he.to_radians()),
            s.com_end[1] - s.com_start[1],
        ];
        FIELDS.iter().copied().zip(vals).collect()
    }

    /// W602, said once at the end of a run whose commands the motors could not follow: the
    /// share of motor substeps whose target was clamped into the motor's range, and of those
    /// at the speed limit. None when neither happened.
    pub fn saturation_warning(&self) -> Option<String> {
        let m = &self.motors;
        if m.motor_substeps == 0 || (m.targets_clamped == 0 && m.speed_limited == 0) {
            return None;
        }
        let share = |n: u64| 100.0 * n as f64 / m.motor_substeps as f64;
        Some(format!(
            "the motors could not follow every command: {:.1}% of motor substeps had a target outside [motors.min_rest, motors.max_rest] (clamped), {:.1}% ran at motors.max_velocity (summary.json: motors)",
            share(m.targets_clamped),
            share(m.speed_limited)
        ))
    }
}
