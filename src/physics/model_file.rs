//! physics/model_file: the serde types of a robot model file (`models/*.toml`).
//!
//! Owns: the schema of the model file (every key, its unit and its default) as plain data.
//! Parsing with locations, overrides and validation live in `physics::load` and
//! `physics::validate`; this file only says what a model file may contain.

use serde::{Deserialize, Serialize};

/// A whole model file: the robot and its world.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Gravity, time steps, heading.
    pub world: World,
    /// Contact material of the ground.
    pub ground: Ground,
    /// The six compressive struts.
    pub struts: Struts,
    /// The central payload sphere.
    pub payload: Payload,
    /// The twelve node coordinates.
    pub nodes: Nodes,
    /// The 36 strings.
    pub strings: Strings,
    /// One rest-length motor per string.
    pub motors: Motors,
    /// The initial pose.
    pub start: Start,
    /// The ground shape.
    #[serde(default)]
    pub terrain: Terrain,
}

/// Gravity, controller step, physics substeps, heading.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct World {
    /// Vertical gravity in m/s² (negative: pointing down, along -y).
    pub gravity: f64,
    /// Controller step in s (ports are exchanged once per controller step).
    pub controller_dt: f64,
    /// Physics substeps per controller step (string forces are recomputed each substep).
    pub substeps: u32,
    /// Default heading vector of thesis eq. 6.1 (an input port can change it).
    pub heading: [f64; 3],
    /// Range of the downward height rays in m (reported when nothing is hit).
    pub ray_range: f64,
}

/// Contact material of every ground collider (terrain and boxes).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Ground {
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Restitution coefficient.
    pub restitution: f64,
    /// How a ground contact combines the two colliders' coefficients.
    pub combine: Combine,
}

/// Rapier's coefficient combine rules (the rule of higher priority wins in a pair).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Combine {
    /// Mean of the two coefficients (rapier's default, lowest priority).
    Average,
    /// Smaller of the two.
    Min,
    /// Product of the two (Bullet/NTRT semantics).
    Multiply,
    /// Larger of the two: the pair gets exactly the ground's values when they are larger.
    Max,
}

/// The struts (rigid capsules, node to node).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Struts {
    /// Mass of one strut in kg.
    pub mass: f64,
    /// Node-to-node length in m (the capsule caps are centred on the nodes).
    pub length: f64,
    /// Capsule radius in m.
    pub radius: f64,
    /// Which inertia tensor the struts get.
    pub inertia: StrutInertia,
    /// Friction coefficient of the strut colliders.
    pub friction: f64,
    /// Restitution coefficient of the strut colliders.
    pub restitution: f64,
    /// Rapier linear velocity damping of each strut in 1/s (annex: 0).
    pub linear_damping: f64,
    /// Rapier angular velocity damping of each strut in 1/s (annex: 0).
    pub angular_damping: f64,
    /// The six node pairs joined by a strut.
    pub pairs: Vec<[i64; 2]>,
}

/// Strut inertia choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StrutInertia {
    /// 1/12 m l² about all three axes (the thesis annex' value; avoids axial spinning).
    Thesis,
    /// A solid rod: m(l²/12 + r²/4) transverse, m r²/2 about the axis.
    SolidRod,
}

/// The payload sphere at the centre.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    /// Mass in kg.
    pub mass: f64,
    /// Radius in m (inertia 2/5 m r²).
    pub radius: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Restitution coefficient.
    pub restitution: f64,
    /// Rapier linear velocity damping in 1/s (annex: 0).
    pub linear_damping: f64,
    /// Rapier angular velocity damping in 1/s (annex: 0).
    pub angular_damping: f64,
    /// Distance of the inner strings' anchors from the payload centre in m (0: at the centre).
    pub anchor_radius: f64,
}

/// Node coordinates relative to the structure centre, in the unrotated frame.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Nodes {
    /// Twelve `[x, y, z]` in m.
    pub positions: Vec<[f64; 3]>,
}

/// Strings: inner 0-11 (node i to the payload centre), outer 12-35 (listed pairs, in order).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Strings {
    /// Stiffness in N/m.
    pub k: f64,
    /// Damping coefficient on the length rate in N·s/m.
    pub damping: f64,
    /// Initial rest length of the inner strings in m.
    pub inner_rest: f64,
    /// Initial rest length of the outer strings in m.
    pub outer_rest: f64,
    /// The 24 outer strings as node pairs; the i-th pair is string 12 + i.
    pub outer: Vec<[i64; 2]>,
}

/// Motors: the rest length follows a target under velocity and acceleration limits.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Motors {
    /// Position mode (target rest length) or impedance mode (thesis eq. 6.3).
    pub mode: MotorMode,
    /// Largest rest-length speed in m/s.
    pub max_velocity: f64,
    /// Largest rest-length acceleration in m/s².
    pub max_acceleration: f64,
    /// Smallest rest length in m.
    pub min_rest: f64,
    /// Largest rest length in m.
    pub max_rest: f64,
    /// Impedance law parameters (defaults of the impedance input ports).
    #[serde(default)]
    pub impedance: Impedance,
}

/// Motor mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MotorMode {
    /// The input is the target rest length.
    Position,
    /// The input is the control length of an impedance law.
    Impedance,
}

/// Impedance law T = T0 + K (l - l_ctrl) + eta (l_dot - v0), realised by the rest-length motor.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Impedance {
    /// Offset tension T0 in N.
    pub t0: f64,
    /// Stiffness K in N/m.
    pub stiffness: f64,
    /// Viscosity eta in N·s/m.
    pub viscosity: f64,
    /// Reference length rate v0 in m/s.
    pub v0: f64,
    /// Largest commanded tension in N.
    pub max_tension: f64,
}

impl Default for Impedance {
    fn default() -> Self {
        Impedance { t0: 80.0, stiffness: 500.0, viscosity: 10.0, v0: 0.0, max_tension: 400.0 }
    }
}

/// Initial pose.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// Which pose.
    pub pose: StartPose,
    /// Gap between the lowest strut cap and the ground in m.
    pub clearance: f64,
    /// `[x, z]` of the structure centre in m.
    pub position: [f64; 2],
    /// Rotation about the vertical axis in degrees.
    pub yaw_deg: f64,
}

/// Initial pose choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StartPose {
    /// Closed face (0, 4, 10) down, parallel to the ground.
    Face,
    /// The node table as written (struts along the axes; resting on edge 0-2).
    Symmetric,
}

/// The ground: a plane, optionally sloped, plus bumps and random relief, plus boxes.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Terrain {
    /// Incline in degrees; the ground descends toward +x.
    pub slope_deg: f64,
    /// Side of the square heightfield in m (used when bumps or random relief are on).
    pub size: f64,
    /// Heightfield grid spacing in m.
    pub cell: f64,
    /// Regular bumps `height·sin(2πx/λ)·cos(2πz/λ)`.
    pub bumps: Bumps,
    /// Seeded random relief (smooth value noise).
    pub random: RandomRelief,
    /// Box obstacles.
    pub boxes: Vec<BoxObstacle>,
}

impl Default for Terrain {
    fn default() -> Self {
        Terrain {
            slope_deg: 0.0,
            size: 160.0,
            cell: 0.25,
            bumps: Bumps::default(),
            random: RandomRelief::default(),
            boxes: Vec::new(),
        }
    }
}

/// Regular bumps.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Bumps {
    /// Amplitude in m (0 turns bumps off).
    pub height: f64,
    /// Wavelength in m.
    pub wavelength: f64,
}

impl Default for Bumps {
    fn default() -> Self {
        Bumps { height: 0.0, wavelength: 2.5 }
    }
}

/// Random relief: values uniform in [-amplitude, amplitude] on a lattice of spacing
/// `correlation`, smoothly interpolated.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomRelief {
    /// Amplitude in m (0 turns it off).
    pub amplitude: f64,
    /// Correlation length (lattice spacing) in m.
    pub correlation: f64,
    /// Seed of the lattice values.
    pub seed: u64,
}

impl Default for RandomRelief {
    fn default() -> Self {
        RandomRelief { amplitude: 0.0, correlation: 1.0, seed: 1 }
    }
}

/// A fixed box obstacle.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoxObstacle {
    /// Centre `[x, y, z]` in m.
    pub center: [f64; 3],
    /// Half extents `[x, y, z]` in m.
    pub half_extents: [f64; 3],
    /// Rotation about the vertical axis in degrees.
    #[serde(default)]
    pub yaw_deg: f64,
}

impl Terrain {
    /// Whether the ground needs a heightfield (bumps or random relief are on).
    pub fn needs_heightfield(&self) -> bool {
        self.bumps.height != 0.0 || self.random.amplitude != 0.0
    }
}
