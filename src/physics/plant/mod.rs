//! physics/plant: the tensegrity robot as a steppable plant with ports.
//!
//! Owns: the run-time state of the robot (rapier world, motors, time) and its stepping rule:
//! each controller step runs `substeps` physics steps; before each, every string's motor moves
//! its rest length and the string's tension-only force is applied at its two anchors. After
//! the step the sensors (ray casts, body states) refresh the output ports.

use super::geometry::{self, Anchor, StringDef, V3};
use super::laws::{self, ImpedanceParams, Motor, MotorLimits};
use super::layout::{self, Ins, Outs};
use super::model_file::ModelFile;
use super::ports::{Direction, PortError, PortId, PortInfo, PortTable};
use super::rapier::{self as rp, Built};
use super::terrain::Terrain;
use super::validate::validate;
use rapier3d::prelude::*;

mod sensors;

/// Errors of building or stepping a plant.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// The model breaks a rule (see `physics::validate`); load it with `physics::load_model`
    /// to get located diagnostics.
    #[error("invalid model: {0}")]
    Invalid(String),
    /// A body became non-finite (rapier quarantined it).
    #[error("the simulation blew up at t = {time} s ({bodies} bodies became non-finite)")]
    NonFinite {
        /// Simulated time.
        time: f64,
        /// Number of quarantined bodies.
        bodies: usize,
    },
    /// A port problem.
    #[error("{0}")]
    Port(#[from] PortError),
}

impl PlantError {
    /// The error's code: E505 invalid model, E520 non-finite bodies, E521 a port problem.
    pub fn code(&self) -> &'static str {
        match self {
            PlantError::Invalid(_) => "E505",
            PlantError::NonFinite { .. } => "E520",
            PlantError::Port(_) => "E521",
        }
    }

    /// The error as a coded diagnostic without a place (with a hint where one helps).
    pub fn diagnostic(&self) -> crate::diagnostic::Diagnostic {
        let d = crate::diagnostic::Diagnostic::error(self.code(), self.to_string(), crate::source::Span::DUMMY);
        match self {
            PlantError::NonFinite { .. } => d.hint("raise world.substeps or lower strings.k / strings.damping"),
            PlantError::Invalid(_) => d.hint("load the model with `tensile ports FILE` to see located diagnostics"),
            PlantError::Port(_) => d,
        }
    }
}

/// How often the motors could not do what they were told, counted per motor and substep.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Saturation {
    /// Motor substeps counted.
    pub motor_substeps: u64,
    /// Those whose target rest length lay outside the motor's range (clamped into it).
    pub targets_clamped: u64,
    /// Those that ran at the motor's largest speed (`motors.max_velocity`).
    pub speed_limited: u64,
}

impl Saturation {
    fn count(&mut self, target: f64, velocity: f64, lim: &MotorLimits) {
        self.motor_substeps += 1;
        self.targets_clamped += u64::from(target < lim.min_rest || target > lim.max_rest);
        self.speed_limited += u64::from(velocity.abs() >= lim.max_velocity * (1.0 - 1e-9));
    }
}

/// The robot plant.
pub struct Plant {
    world: PhysicsWorld,
    struts: Vec<RigidBodyHandle>,
    payload: RigidBodyHandle,
    node_of: Vec<(usize, f32)>,
    strings: Vec<StringDef>,
    motors: Vec<Motor>,
    limits: MotorLimits,
    saturation: Saturation,
    k: f64,
    c: f64,
    substeps: u32,
    h: f64,
    dt: f64,
    time: f64,
    steps: u64,
    strut_mass: f64,
    payload_mass: f64,
    ray_range: f64,
    max_tension: f64,
    faces: Vec<[usize; 3]>,
    terrain: Terrain,
    table: PortTable,
    outs: Outs,
    ins: Ins,
    out: Vec<f64>,
    inp: Vec<f64>,
    prev_com: Option<V3>,
    /// Inner-string anchors in the payload frame.
    payload_local: Vec<Vector>,
    /// Whether every inner string is anchored at the payload centre.
    payload_centred: bool,
    /// Anchor positions and velocities of the current substep: nodes 0-11, payload anchors
    /// of inner strings 12-23, payload centre 24.
    pts: [[f64; 3]; 25],
    vels: [[f64; 3]; 25],
}

/// Index of the payload centre in the anchor arrays.
const PAYLOAD: usize = 24;

impl Plant {
    /// Builds the plant of a valid model (resting pose from `start`, ground from `terrain`).
    pub fn new(m: &ModelFile) -> Result<Plant, PlantError> {
        let issues = validate(m);
        if let Some(i) = issues.first() {
            return Err(PlantError::Invalid(format!("{}: {}", i.path, i.message)));
        }
        let terrain = Terrain::new(&m.terrain, m.start.position);
        let (nodes, centre) = geometry::initial_pose(m, &terrain);
        let Built { world, struts, payload, node_of } = rp::build(m, &terrain, &nodes, centre);
        let strings = geometry::strings(m);
        let motors = strings.iter().map(|s| Motor { rest: s.rest, velocity: 0.0 }).collect();
        let (table, outs, ins) = layout::declare(m);
        let mut plant = Plant {
            world,
            struts,
            payload,
            node_of,
            motors,
            limits: MotorLimits {
                max_velocity: m.motors.max_velocity,
                max_acceleration: m.motors.max_acceleration,
                min_rest: m.motors.min_rest,
                max_rest: m.motors.max_rest,
            },
            saturation: Saturation::default(),
            k: m.strings.k,
            c: m.strings.damping,
            substeps: m.world.substeps,
            h: m.world.controller_dt / m.world.substeps as f64,
            dt: m.world.controller_dt,
            time: 0.0,
            steps: 0,
            strut_mass: m.struts.mass,
            payload_mass: m.payload.mass,
            ray_range: m.world.ray_range,
            max_tension: m.motors.impedance.max_tension,
            faces: geometry::faces(m),
            terrain,
            out: vec![0.0; table.output_len()],
            inp: vec![0.0; table.input_len()],
            table,
            outs,
            ins,
            prev_com: None,
            payload_local: nodes
                .iter()
                .map(|n| {
                    let d = geometry::sub(*n, centre);
                    let len = geometry::norm(d);
                    rp::v32(if len > 0.0 { geometry::scale(d, m.payload.anchor_radius / len) } else { [0.0; 3] })
                })
                .collect(),
            payload_centred: m.payload.anchor_radius == 0.0,
            pts: [[0.0; 3]; 25],
            vels: [[0.0; 3]; 25],
            strings,
        };
        plant.default_inputs(m);
        plant.refresh_outputs();
        Ok(plant)
    }

    fn default_inputs(&mut self, m: &ModelFile) {
        for (i, s) in self.strings.iter().enumerate() {
            self.inp[self.ins.target.offset + i] = s.rest;
        }
        self.inp[self.ins.heading.range()].copy_from_slice(&m.world.heading);
        if let Some(ids) = self.ins.impedance {
            let im = &m.motors.impedance;
            for (id, v) in ids.iter().zip([im.t0, im.stiffness, im.viscosity, im.v0]) {
                self.inp[id.range()].fill(v);
            }
        }
    }

    /// Every port (outputs then inputs) with shape, unit and meaning.
    pub fn ports(&self) -> &[PortInfo] {
        self.table.ports()
    }

    /// The port table.
    pub fn port_table(&self) -> &PortTable {
        &self.table
    }

    /// Binds a port by name, once; exchange values through the returned id.
    pub fn bind(&self, name: &str, dir: Direction) -> Result<PortId, PortError> {
        self.table.bind(name, dir)
    }

    /// All output values (flat; each port is a range of it).
    pub fn outputs(&self) -> &[f64] {
        &self.out
    }

    /// The values of one output port.
    pub fn output(&self, id: PortId) -> &[f64] {
        &self.out[id.range()]
    }

    /// Copies one output port into `out` (which must have the port's length).
    pub fn read(&self, id: PortId, out: &mut [f64]) -> Result<(), PortError> {
        check_len(&self.table, id, out.len())?;
        out.copy_from_slice(&self.out[id.range()]);
        Ok(())
    }

    /// The values of one input port (as last written).
    pub fn input(&self, id: PortId) -> &[f64] {
        &self.inp[id.range()]
    }

    /// Writes one input port; it takes effect from the next [`Plant::step`].
    pub fn write_input(&mut self, id: PortId, values: &[f64]) -> Result<(), PortError> {
        if id.dir != Direction::Input {
            return Err(PortError::NotInput);
        }
        check_len(&self.table, id, values.len())?;
        self.inp[id.range()].copy_from_slice(values);
        Ok(())
    }

    /// How often the motors were clamped or ran at their speed limit so far.
    pub fn saturation(&self) -> Saturation {
        self.saturation
    }

    /// The controller step in s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Simulated time in s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The terrain of this run.
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// Advances one controller step (`substeps` physics steps), then refreshes the outputs.
    pub fn step(&mut self) -> Result<(), PlantError> {
        for _ in 0..self.substeps {
            self.substep();
        }
        self.steps += 1;
        self.time = self.steps as f64 * self.dt;
        let q = self.world.quarantine();
        if !q.is_empty() {
            return Err(PlantError::NonFinite { time: self.time, bodies: q.bodies().len() });
        }
        self.refresh_outputs();
        Ok(())
    }

    fn substep(&mut self) {
        self.gather();
        for &hdl in self.struts.iter().chain(std::iter::once(&self.payload)) {
            let b = &mut self.world.bodies[hdl];
            b.reset_forces(false);
            b.reset_torques(false);
        }
        for i in 0..self.strings.len() {
            let s = self.strings[i];
            let (l, u, rate) = self.measure(&s);
            let target = self.motor_target(i, l, rate);
            self.motors[i].step(target, &self.limits, self.h);
            self.saturation.count(target, self.motors[i].velocity, &self.limits);
            let f = laws::string_force(self.k, self.c, l, self.motors[i].rest, rate);
            if f > 0.0 {
                self.pull(s.a, geometry::scale(u, f));
                self.pull(s.b, geometry::scale(u, -f));
            }
        }
        let torque = self.payload_torque();
        self.world.bodies[self.payload].add_torque(rp::v32(torque), false);
        self.world.step();
    }

    /// World torque input plus the body-frame torque input turned into the world frame.
    fn payload_torque(&self) -> V3 {
        let read = |id: PortId| [self.inp[id.offset], self.inp[id.offset + 1], self.inp[id.offset + 2]];
        let (world, body) = (read(self.ins.torque), read(self.ins.torque_body));
        if body == [0.0; 3] {
            return world;
        }
        let r = self.world.bodies[self.payload].rotation();
        let q = [r.w as f64, r.x as f64, r.y as f64, r.z as f64];
        geometry::add(world, geometry::rotate(q, body))
    }

    fn motor_target(&self, i: usize, l: f64, rate: f64) -> f64 {
        let control = self.inp[self.ins.target.offset + i];
        match self.ins.impedance {
            None => control,
            Some(ids) => {
                let p = ImpedanceParams {
                    t0: self.inp[ids[0].offset + i],
                    stiffness: self.inp[ids[1].offset + i],
                    viscosity: self.inp[ids[2].offset + i],
                    v0: self.inp[ids[3].offset + i],
                    max_tension: self.max_tension,
                };
                laws::impedance_target(&p, self.k, l, rate, self.motors[i].rest, control)
            }
        }
    }

    /// Length, unit direction (a → b) and length rate of a string from the gathered anchors.
    fn measure(&self, s: &StringDef) -> (f64, V3, f64) {
        let (a, b) = (anchor_index(s.a), anchor_index(s.b));
        let d = geometry::sub(self.pts[b], self.pts[a]);
        let l = geometry::norm(d);
        let u = if l > 0.0 { geometry::scale(d, 1.0 / l) } else { [0.0, 1.0, 0.0] };
        let rate = geometry::dot(geometry::sub(self.vels[b], self.vels[a]), u);
        (l, u, rate)
    }

    /// Applies `force` at an anchor.
    fn pull(&mut self, at: Anchor, force: V3) {
        let i = anchor_index(at);
        let f = rp::v32(force);
        match at {
            Anchor::Payload(_) => self.world.bodies[self.payload].add_force_at_point(f, rp::v32(self.pts[i]), false),
            Anchor::Node(n) => {
                let h = self.struts[self.node_of[n].0];
                self.world.bodies[h].add_force_at_point(f, rp::v32(self.pts[i]), false);
            }
        }
    }

    /// Reads anchor positions and velocities from the bodies.
    fn gather(&mut self) {
        for n in 0..self.node_of.len() {
            let (si, y) = self.node_of[n];
            let b = &self.world.bodies[self.struts[si]];
            let p = b.position().transform_point(Vector::new(0.0, y, 0.0));
            self.pts[n] = v64(p);
            self.vels[n] = v64(b.velocity_at_point(p));
        }
        let b = &self.world.bodies[self.payload];
        let (c, v) = (v64(b.translation()), v64(b.linvel()));
        self.pts[PAYLOAD] = c;
        self.vels[PAYLOAD] = v;
        for (i, local) in self.payload_local.iter().enumerate() {
            if self.payload_centred {
                self.pts[12 + i] = c;
                self.vels[12 + i] = v;
            } else {
                let p = b.position().transform_point(*local);
                self.pts[12 + i] = v64(p);
                self.vels[12 + i] = v64(b.velocity_at_point(p));
            }
        }
    }
}

fn check_len(t: &PortTable, id: PortId, got: usize) -> Result<(), PortError> {
    if got != id.len {
        let name = t.ports().iter().find(|p| p.id() == id).map(|p| p.name.clone()).unwrap_or_default();
        return Err(PortError::Size { name, want: id.len, got });
    }
    Ok(())
}

fn anchor_index(a: Anchor) -> usize {
    match a {
        Anchor::Node(n) => n,
        Anchor::Payload(i) => 12 + i,
    }
}

/// rapier vector to f64 array.
pub(crate) fn v64(v: Vector) -> V3 {
    [v.x as f64, v.y as f64, v.z as f64]
}
