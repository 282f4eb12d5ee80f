//! physics/rapier: building the rapier3d world of a robot model.
//!
//! Owns: every rapier object of the plant: the ground colliders (a half-space, flat or
//! sloped, or a heightfield, plus box obstacles) with their material and combine rules, the six capsule
//! struts with the chosen inertia, the payload ball, and the integration parameters (one
//! solver iteration per manual substep). Conversions f64 → f32 happen here.

use super::geometry::{self, Quat, V3};
use super::model_file::{Combine, ModelFile, StrutInertia};
use super::terrain::Terrain;
use rapier3d::prelude::*;

/// The handles the plant needs after building.
pub(crate) struct Built {
    /// The world, stepped with dt = substep.
    pub world: PhysicsWorld,
    /// Strut bodies in `struts.pairs` order.
    pub struts: Vec<RigidBodyHandle>,
    /// The payload body.
    pub payload: RigidBodyHandle,
    /// For each node: (strut index, local y of the node on the strut axis).
    pub node_of: Vec<(usize, f32)>,
}

/// Builds the world: ground, struts at the initial node positions, payload at `centre`.
pub fn build(m: &ModelFile, terrain: &Terrain, nodes: &[V3], centre: V3) -> Built {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, m.world.gravity as f32, 0.0);
    add_ground(&mut world, m, terrain);
    let mut node_of = vec![(0usize, 0.0f32); nodes.len()];
    let mut struts = Vec::new();
    for (si, pair) in m.struts.pairs.iter().enumerate() {
        let (a, b) = (pair[0] as usize, pair[1] as usize);
        struts.push(add_strut(&mut world, m, nodes[a], nodes[b]));
        let half = (m.struts.length / 2.0) as f32;
        node_of[a] = (si, -half);
        node_of[b] = (si, half);
    }
    let body = RigidBodyBuilder::dynamic()
        .translation(v32(centre))
        .can_sleep(false)
        .linear_damping(m.payload.linear_damping as f32)
        .angular_damping(m.payload.angular_damping as f32);
    let col = ColliderBuilder::ball(m.payload.radius as f32)
        .mass(m.payload.mass as f32)
        .friction(m.payload.friction as f32)
        .restitution(m.payload.restitution as f32);
    let (payload, _) = world.insert(body, col);
    // The torque input may spin the payload fast; rapier would silently cap its rate.
    world.bodies[payload].set_allow_fast_rotation(true);
    world.integration_parameters.num_solver_iterations = 1;
    // One zero-dt step fills the query structures so t = 0 rays see the ground (the
    // rapier-notes trap: never `detect_collisions` before the first step).
    world.integration_parameters.dt = 0.0;
    world.step();
    world.integration_parameters.dt = (m.world.controller_dt / m.world.substeps as f64) as f32;
    Built { world, struts, payload, node_of }
}

/// f64 array to rapier vector.
pub fn v32(v: V3) -> Vector {
    Vector::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

fn rot32(q: Quat) -> Rotation {
    Rotation::from_xyzw(q[1] as f32, q[2] as f32, q[3] as f32, q[0] as f32)
}

fn add_strut(world: &mut PhysicsWorld, m: &ModelFile, a: V3, b: V3) -> RigidBodyHandle {
    let mid = geometry::scale(geometry::add(a, b), 0.5);
    let d = geometry::sub(b, a);
    let dir = geometry::scale(d, 1.0 / geometry::norm(d));
    let q = geometry::rotation_between([0.0, 1.0, 0.0], dir);
    let pose = Pose::from_parts(v32(mid), rot32(q));
    let body = RigidBodyBuilder::dynamic()
        .pose(pose)
        .can_sleep(false)
        .linear_damping(m.struts.linear_damping as f32)
        .angular_damping(m.struts.angular_damping as f32);
    let (mass, l, r) = (m.struts.mass, m.struts.length, m.struts.radius);
    let inertia = match m.struts.inertia {
        StrutInertia::Thesis => [mass * l * l / 12.0; 3],
        StrutInertia::SolidRod => {
            let t = mass * (l * l / 12.0 + r * r / 4.0);
            [t, mass * r * r / 2.0, t]
        }
    };
    let props = MassProperties::new(Vector::ZERO, mass as f32, v32(inertia));
    let col = ColliderBuilder::capsule_y((l / 2.0) as f32, r as f32)
        .mass_properties(props)
        .friction(m.struts.friction as f32)
        .restitution(m.struts.restitution as f32);
    world.insert(body, col).0
}

fn rule(c: Combine) -> CoefficientCombineRule {
    match c {
        Combine::Average => CoefficientCombineRule::Average,
        Combine::Min => CoefficientCombineRule::Min,
        Combine::Multiply => CoefficientCombineRule::Multiply,
        Combine::Max => CoefficientCombineRule::Max,
    }
}

fn ground_material(b: ColliderBuilder, m: &ModelFile) -> ColliderBuilder {
    b.friction(m.ground.friction as f32)
        .restitution(m.ground.restitution as f32)
        .friction_combine_rule(rule(m.ground.combine))
        .restitution_combine_rule(rule(m.ground.combine))
}

fn add_ground(world: &mut PhysicsWorld, m: &ModelFile, terrain: &Terrain) {
    let ground = world.insert_body(RigidBodyBuilder::fixed());
    if let Some(g) = terrain.grid() {
        let heights: Vec<f32> = g.heights.iter().map(|&h| h as f32).collect();
        let hf = ColliderBuilder::heightfield(
            Array2::new(g.n, g.n, heights),
            Vector::new(g.size as f32, 1.0, g.size as f32),
        )
        .translation(Vector::new(g.centre[0] as f32, 0.0, g.centre[1] as f32));
        world.insert_collider(ground_material(hf, m), Some(ground));
    } else {
        // The plane y = -tan(slope) x through the origin as a half-space: exact and unbounded
        // (a large box both ends at its edges and, with f32 contacts against 500 m faces,
        // pumped ~10 mW into the resting struts' spin).
        let th = terrain.slope();
        let normal = v32([libm::sin(th), libm::cos(th), 0.0]);
        let b = ColliderBuilder::halfspace(nalgebra::Unit::new_unchecked(normal));
        world.insert_collider(ground_material(b, m), Some(ground));
    }
    for bx in terrain.boxes() {
        let q = geometry::yaw(bx.yaw_deg);
        let b =
            ColliderBuilder::cuboid(bx.half_extents[0] as f32, bx.half_extents[1] as f32, bx.half_extents[2] as f32)
                .position(Pose::from_parts(v32(bx.center), rot32(q)));
        world.insert_collider(ground_material(b, m), Some(ground));
    }
}
