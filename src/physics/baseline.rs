//! physics/baseline: the reference loop the plant is benchmarked against: the same rapier
//! scene with hand-coded f32 string forces and the 12 height rays only, nothing else (no
//! ports, no motors, no sensors beyond the rays). The timing is the CLI's (`tensile bench plant`).

use super::geometry::{self, Anchor};
use super::model_file::ModelFile;
use super::rapier as rp;
use super::terrain::Terrain;
use rapier3d::prelude::*;

/// The minimal loop: same world, strings as (anchor, anchor, rest length), forces in f32.
pub struct Direct {
    world: PhysicsWorld,
    anchors: Vec<(RigidBodyHandle, Vector)>,
    strings: Vec<(usize, usize, f32)>,
    bodies: Vec<RigidBodyHandle>,
    k: f32,
    c: f32,
    substeps: u32,
    dt: f64,
}

impl Direct {
    /// The loop for a model, at rest on its terrain.
    pub fn new(m: &ModelFile) -> Direct {
        let terrain = Terrain::new(&m.terrain, m.start.position);
        let (nodes, centre) = geometry::initial_pose(m, &terrain);
        let rp::Built { world, struts, payload, node_of } = rp::build(m, &terrain, &nodes, centre);
        // Anchor points 0-11 are the nodes, 12 the payload centre; each has its body.
        let mut anchors: Vec<(RigidBodyHandle, Vector)> =
            node_of.iter().map(|&(si, y)| (struts[si], Vector::new(0.0, y, 0.0))).collect();
        anchors.push((payload, Vector::ZERO));
        let end = |a: Anchor| match a {
            Anchor::Node(n) => n,
            Anchor::Payload(_) => 12,
        };
        let strings = geometry::strings(m).iter().map(|s| (end(s.a), end(s.b), s.rest as f32)).collect();
        let bodies = struts.iter().copied().chain([payload]).collect();
        let (k, c) = (m.strings.k as f32, m.strings.damping as f32);
        Direct { world, anchors, strings, bodies, k, c, substeps: m.world.substeps, dt: m.world.controller_dt }
    }

    /// The controller step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Runs `steps` controller steps; returns the last node heights above ground.
    pub fn run(&mut self, steps: usize) -> [f32; 12] {
        let (mut pos, mut vel) = (vec![Vector::ZERO; 13], vec![Vector::ZERO; 13]);
        let mut heights = [0.0f32; 12];
        let world = &mut self.world;
        for _ in 0..steps {
            for _ in 0..self.substeps {
                for &h in &self.bodies {
                    let b = &mut world.bodies[h];
                    b.reset_forces(false);
                    b.reset_torques(false);
                }
                for (i, &(h, local)) in self.anchors.iter().enumerate() {
                    let b = &world.bodies[h];
                    pos[i] = b.position().transform_point(local);
                    vel[i] = b.velocity_at_point(pos[i]);
                }
                for &(a, b, rest) in &self.strings {
                    let d = pos[b] - pos[a];
                    let l = d.length();
                    if l <= rest {
                        continue;
                    }
                    let u = d / l;
                    let rate = (vel[b] - vel[a]).dot(u);
                    let fs = self.k * (l - rest);
                    let f = u * (fs + (self.c * rate).clamp(-fs, fs));
                    world.bodies[self.anchors[a].0].add_force_at_point(f, pos[a], false);
                    world.bodies[self.anchors[b].0].add_force_at_point(-f, pos[b], false);
                }
                world.step();
            }
            for (n, &(h, local)) in self.anchors.iter().take(12).enumerate() {
                let p = world.bodies[h].position().transform_point(local);
                let ray = Ray::new(p, Vector::new(0.0, -1.0, 0.0));
                heights[n] = world.cast_ray(&ray, 10.0, true, QueryFilter::only_fixed()).map(|x| x.1).unwrap_or(10.0);
            }
        }
        heights
    }
}
