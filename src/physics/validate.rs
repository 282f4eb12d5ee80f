//! physics/validate: semantic checks of a parsed model file.
//!
//! Owns: the rules a model file must satisfy beyond its types (counts, node indices,
//! positive lengths and masses, consistent strut lengths, bounds, numerical stability of the
//! explicit strings). Returns located-by-path [`Issue`]s; `physics::load` turns them into
//! diagnostics with spans.

use super::model_file::ModelFile;

/// One violated rule, located by key path.
#[derive(Clone, Debug, PartialEq)]
pub struct Issue {
    /// Diagnostic code (E504 index, E505 value out of range, E506 count, E509 stability, E510 geometry).
    pub code: &'static str,
    /// Key path such as `struts.pairs[2][1]`.
    pub path: String,
    /// What is wrong.
    pub message: String,
    /// Text under the caret.
    pub label: String,
    /// How to fix it.
    pub hint: Option<String>,
}

/// Largest magnitude accepted for any number (the physics runs in f32).
pub const LIMIT: f64 = 1e6;
/// Largest distance from the origin of anything placed in the world, m.
pub const POSITION_LIMIT: f64 = 1e4;

/// Number of nodes of the icosahedron.
pub const NODES: usize = 12;

struct Checker {
    issues: Vec<Issue>,
}

impl Checker {
    /// Records an issue; only the first one per key path is kept.
    fn push(
        &mut self,
        code: &'static str,
        path: impl Into<String>,
        message: impl Into<String>,
        label: &str,
        hint: Option<String>,
    ) {
        let path = path.into();
        if self.issues.iter().any(|i| i.path == path) {
            return;
        }
        self.issues.push(Issue { code, path, message: message.into(), label: label.into(), hint });
    }
    fn positive(&mut self, path: &str, v: f64, unit: &str) {
        if v.is_finite() && v > LIMIT {
            self.too_large(path, v);
        } else if !(v.is_finite() && v > 0.0) {
            self.push(
                "E505",
                path,
                format!("must be positive, found {}", num(v)),
                "not > 0",
                Some(format!("give a positive value in {unit}")),
            );
        }
    }
    fn non_negative(&mut self, path: &str, v: f64, unit: &str) {
        if v.is_finite() && v > LIMIT {
            self.too_large(path, v);
        } else if !(v.is_finite() && v >= 0.0) {
            self.push(
                "E505",
                path,
                format!("must be zero or positive, found {}", num(v)),
                "negative",
                Some(format!("give a value >= 0 in {unit}")),
            );
        }
    }
    fn finite(&mut self, path: &str, v: f64) {
        if !v.is_finite() {
            self.push("E505", path, format!("must be finite, found {}", num(v)), "not finite", None);
        } else if v.abs() > LIMIT {
            self.too_large(path, v);
        }
    }
    /// A length or position: finite and within `POSITION_LIMIT` m of the origin.
    fn place(&mut self, path: &str, v: f64) {
        if !v.is_finite() || v.abs() > POSITION_LIMIT {
            self.push(
                "E505",
                path,
                format!("must be a finite distance below {POSITION_LIMIT} m, found {}", num(v)),
                "out of range",
                Some("the physics runs in f32: keep the world within 10 km".into()),
            );
        }
    }
    fn too_large(&mut self, path: &str, v: f64) {
        self.push(
            "E505",
            path,
            format!("{} is absurdly large (limit {LIMIT:e})", num(v)),
            "too large",
            Some("check the unit (SI: m, kg, s, N)".into()),
        );
    }
    fn count(&mut self, path: &str, n: usize, want: usize, what: &str) {
        if n != want {
            self.push(
                "E506",
                path,
                format!("needs exactly {want} {what}, found {n}"),
                "wrong count",
                Some(format!("list {want} {what}")),
            );
        }
    }
    fn node(&mut self, path: String, i: i64) -> bool {
        let ok = (0..NODES as i64).contains(&i);
        if !ok {
            self.push(
                "E504",
                path,
                format!("node index {i} out of range"),
                "no such node",
                Some(format!("nodes are numbered 0 to {}", NODES - 1)),
            );
        }
        ok
    }
}

/// A number for a message: plain when moderate, in exponent form when huge or tiny.
fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Checks every rule; an empty list means the model is valid.
pub fn validate(m: &ModelFile) -> Vec<Issue> {
    let mut c = Checker { issues: Vec::new() };
    world(&mut c, m);
    bodies(&mut c, m);
    topology(&mut c, m);
    motors(&mut c, m);
    terrain(&mut c, m);
    if c.issues.is_empty() {
        stability(&mut c, m);
        if super::geometry::faces(m).iter().take(1).count() == 0 {
            c.push(
                "E506",
                "strings.outer",
                "the outer strings form no closed triangle",
                "no closed face",
                Some("list the 24 strings of the icosahedron (8 closed triangles)".into()),
            );
        }
    }
    c.issues
}

/// The smallest controller step a model may have, s (bounds a run's steps: 3.6e7 in 3600 s).
pub const MIN_CONTROLLER_DT: f64 = 1e-4;
/// The largest controller step, s.
pub const MAX_CONTROLLER_DT: f64 = 1.0;

fn world(c: &mut Checker, m: &ModelFile) {
    let w = &m.world;
    c.finite("world.gravity", w.gravity);
    c.positive("world.controller_dt", w.controller_dt, "s");
    if w.controller_dt.is_finite()
        && w.controller_dt > 0.0
        && !(MIN_CONTROLLER_DT..=MAX_CONTROLLER_DT).contains(&w.controller_dt)
    {
        c.push(
            "E505",
            "world.controller_dt",
            format!("must be between {MIN_CONTROLLER_DT} and {MAX_CONTROLLER_DT} s, found {}", num(w.controller_dt)),
            "out of range",
            Some("the thesis steps at 1/60 s; a 3600 s run at the smallest step is 36 million steps".into()),
        );
    }
    if w.substeps == 0 || w.substeps > 1000 {
        c.push(
            "E505",
            "world.substeps",
            format!("must be between 1 and 1000, found {}", w.substeps),
            "out of range",
            None,
        );
    }
    let hn = (w.heading[0].powi(2) + w.heading[1].powi(2) + w.heading[2].powi(2)).sqrt();
    if !(hn.is_finite() && hn > 0.0) {
        c.push(
            "E505",
            "world.heading",
            "must be a non-zero vector",
            "zero or not finite",
            Some("e.g. heading = [1.0, 0.0, 0.0]".into()),
        );
    }
    c.positive("world.ray_range", w.ray_range, "m");
    c.non_negative("ground.friction", m.ground.friction, "(dimensionless)");
    c.non_negative("ground.restitution", m.ground.restitution, "(dimensionless)");
}

fn bodies(c: &mut Checker, m: &ModelFile) {
    let s = &m.struts;
    c.positive("struts.mass", s.mass, "kg");
    c.positive("struts.length", s.length, "m");
    c.place("struts.length", s.length);
    c.positive("struts.radius", s.radius, "m");
    c.non_negative("struts.friction", s.friction, "(dimensionless)");
    c.non_negative("struts.restitution", s.restitution, "(dimensionless)");
    c.non_negative("struts.linear_damping", s.linear_damping, "1/s");
    c.non_negative("struts.angular_damping", s.angular_damping, "1/s");
    let p = &m.payload;
    c.positive("payload.mass", p.mass, "kg");
    c.positive("payload.radius", p.radius, "m");
    c.non_negative("payload.friction", p.friction, "(dimensionless)");
    c.non_negative("payload.restitution", p.restitution, "(dimensionless)");
    c.non_negative("payload.linear_damping", p.linear_damping, "1/s");
    c.non_negative("payload.angular_damping", p.angular_damping, "1/s");
    c.non_negative("payload.anchor_radius", p.anchor_radius, "m");
    if p.anchor_radius > p.radius {
        c.push(
            "E505",
            "payload.anchor_radius",
            format!("{} m is outside the payload (radius {} m)", p.anchor_radius, p.radius),
            "beyond the surface",
            Some(format!("use a value between 0 (centre) and {} (surface)", p.radius)),
        );
    }
    c.count("nodes.positions", m.nodes.positions.len(), NODES, "node coordinates");
    for (i, pos) in m.nodes.positions.iter().enumerate() {
        for (j, v) in pos.iter().enumerate() {
            c.place(&format!("nodes.positions[{i}][{j}]"), *v);
        }
    }
}

fn topology(c: &mut Checker, m: &ModelFile) {
    let s = &m.strings;
    c.positive("strings.k", s.k, "N/m");
    c.non_negative("strings.damping", s.damping, "N·s/m");
    c.positive("strings.inner_rest", s.inner_rest, "m");
    c.positive("strings.outer_rest", s.outer_rest, "m");
    c.count("struts.pairs", m.struts.pairs.len(), 6, "strut node pairs");
    let mut used = [0usize; NODES];
    for (i, pair) in m.struts.pairs.iter().enumerate() {
        let ok = pair_ok(c, "struts.pairs", i, pair);
        if ok {
            used[pair[0] as usize] += 1;
            used[pair[1] as usize] += 1;
            strut_length(c, m, i, pair);
        }
    }
    if m.struts.pairs.len() == 6 && m.nodes.positions.len() == NODES {
        if let Some(n) = used.iter().position(|&u| u != 1) {
            c.push(
                "E504",
                "struts.pairs",
                format!("node {n} belongs to {} struts", used[n]),
                "here",
                Some("every node ends exactly one strut".into()),
            );
        }
    }
    c.count("strings.outer", s.outer.len(), 24, "outer string node pairs");
    for (i, pair) in s.outer.iter().enumerate() {
        if pair_ok(c, "strings.outer", i, pair) {
            let dup = s.outer[..i]
                .iter()
                .position(|q| (q[0] == pair[0] && q[1] == pair[1]) || (q[0] == pair[1] && q[1] == pair[0]));
            if let Some(j) = dup {
                c.push(
                    "E504",
                    format!("strings.outer[{i}]"),
                    format!("repeats string {} (strings.outer[{j}])", 12 + j),
                    "duplicate",
                    Some("each node pair carries at most one outer string".into()),
                );
            }
        }
    }
}

fn pair_ok(c: &mut Checker, table: &str, i: usize, pair: &[i64; 2]) -> bool {
    let a = c.node(format!("{table}[{i}][0]"), pair[0]);
    let b = c.node(format!("{table}[{i}][1]"), pair[1]);
    if a && b && pair[0] == pair[1] {
        c.push("E504", format!("{table}[{i}]"), format!("joins node {} to itself", pair[0]), "same node twice", None);
        return false;
    }
    a && b
}

fn strut_length(c: &mut Checker, m: &ModelFile, i: usize, pair: &[i64; 2]) {
    let (Some(a), Some(b)) = (m.nodes.positions.get(pair[0] as usize), m.nodes.positions.get(pair[1] as usize)) else {
        return;
    };
    let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    let l = m.struts.length;
    if l > 0.0 && (d - l).abs() > 1e-3 * l {
        c.push(
            "E510",
            format!("struts.pairs[{i}]"),
            format!("nodes {} and {} are {d:.4} m apart but struts.length is {l} m", pair[0], pair[1]),
            "strut length mismatch",
            Some("move the nodes or change struts.length".into()),
        );
    }
}

fn motors(c: &mut Checker, m: &ModelFile) {
    let mo = &m.motors;
    c.positive("motors.max_velocity", mo.max_velocity, "m/s");
    c.positive("motors.max_acceleration", mo.max_acceleration, "m/s²");
    c.positive("motors.min_rest", mo.min_rest, "m");
    c.positive("motors.max_rest", mo.max_rest, "m");
    if mo.min_rest >= mo.max_rest {
        c.push(
            "E505",
            "motors.max_rest",
            format!("must exceed motors.min_rest ({})", mo.min_rest),
            "not above min_rest",
            None,
        );
    }
    for (key, v) in [("strings.inner_rest", m.strings.inner_rest), ("strings.outer_rest", m.strings.outer_rest)] {
        if v > 0.0 && (v < mo.min_rest || v > mo.max_rest) {
            c.push(
                "E505",
                key,
                format!("{v} m is outside the motor bounds [{}, {}]", mo.min_rest, mo.max_rest),
                "out of bounds",
                Some("widen motors.min_rest / motors.max_rest".into()),
            );
        }
    }
    let im = &mo.impedance;
    c.finite("motors.impedance.t0", im.t0);
    c.non_negative("motors.impedance.stiffness", im.stiffness, "N/m");
    c.non_negative("motors.impedance.viscosity", im.viscosity, "N·s/m");
    c.finite("motors.impedance.v0", im.v0);
    c.positive("motors.impedance.max_tension", im.max_tension, "N");
    c.non_negative("start.clearance", m.start.clearance, "m");
    c.place("start.clearance", m.start.clearance);
    c.finite("start.yaw_deg", m.start.yaw_deg);
    c.place("start.position[0]", m.start.position[0]);
    c.place("start.position[1]", m.start.position[1]);
}

fn terrain(c: &mut Checker, m: &ModelFile) {
    let t = &m.terrain;
    if !(t.slope_deg.is_finite() && t.slope_deg.abs() < 60.0) {
        c.push(
            "E505",
            "terrain.slope_deg",
            format!("must be between -60 and 60 degrees, found {}", t.slope_deg),
            "out of range",
            None,
        );
    }
    c.positive("terrain.size", t.size, "m");
    c.place("terrain.size", t.size);
    c.place("terrain.bumps.height", t.bumps.height);
    c.place("terrain.random.amplitude", t.random.amplitude);
    c.positive("terrain.cell", t.cell, "m");
    if t.size > 0.0 && t.cell > 0.0 && t.size / t.cell > 2000.0 {
        c.push(
            "E505",
            "terrain.cell",
            format!("{} m cells over {} m make more than 2000 cells a side", t.cell, t.size),
            "too fine",
            Some("use a larger cell or a smaller size".into()),
        );
    }
    // A heightfield needs at least 2 samples a side (parry3d panics on fewer): one cell.
    if t.needs_heightfield() && t.cell > 0.0 && t.size > 0.0 && t.size < t.cell {
        c.push(
            "E505",
            "terrain.size",
            format!(
                "a terrain of {} m is smaller than one cell ({} m): bumps and random relief need a heightfield of at least 2 x 2 samples",
                num(t.size),
                num(t.cell)
            ),
            "smaller than terrain.cell",
            Some(format!("use a size of at least {} m (terrain.cell), or a smaller cell", num(t.cell))),
        );
    }
    c.finite("terrain.bumps.height", t.bumps.height);
    c.positive("terrain.bumps.wavelength", t.bumps.wavelength, "m");
    c.non_negative("terrain.random.amplitude", t.random.amplitude, "m");
    c.positive("terrain.random.correlation", t.random.correlation, "m");
    for (i, b) in t.boxes.iter().enumerate() {
        for j in 0..3 {
            c.place(&format!("terrain.boxes[{i}].center[{j}]"), b.center[j]);
            c.positive(&format!("terrain.boxes[{i}].half_extents[{j}]"), b.half_extents[j], "m");
            c.place(&format!("terrain.boxes[{i}].half_extents[{j}]"), b.half_extents[j]);
        }
        c.finite(&format!("terrain.boxes[{i}].yaw_deg"), b.yaw_deg);
    }
}

/// Explicit strings need `ω h ≤ 1.5` for the stiffest mode `ω ≈ sqrt(20 k / m_strut)` (a
/// strut end has effective mass m/4 and carries 5 strings) and `5 c h / (m/4) < 2` for the
/// explicit damping (symplectic Euler is stable for ω h < 2; we keep a margin).
fn stability(c: &mut Checker, m: &ModelFile) {
    let h = m.world.controller_dt / m.world.substeps as f64;
    let omega = (20.0 * m.strings.k / m.struts.mass).sqrt();
    let need = (omega * m.world.controller_dt / 1.5).ceil();
    if omega * h > 1.5 {
        c.push(
            "E509",
            "world.substeps",
            format!("explicit strings are unstable: the stiffest mode has ω h = {:.2} (> 1.5)", omega * h),
            "too few substeps",
            Some(format!("use at least {need} substeps for k = {} N/m", m.strings.k)),
        );
    }
    let damp = 5.0 * m.strings.damping * h / (m.struts.mass / 4.0);
    if damp >= 2.0 {
        let n = (5.0 * m.strings.damping * m.world.controller_dt / (m.struts.mass / 4.0) / 1.9).ceil();
        c.push(
            "E509",
            "strings.damping",
            format!("explicit damping is unstable: 5 c h / (m/4) = {damp:.2} (>= 2)"),
            "too much damping for this step",
            Some(format!("lower the damping or use at least {n} substeps")),
        );
    }
}
