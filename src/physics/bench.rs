//! physics/bench: the plant benchmark (plant vs a minimal direct rapier loop).
//!
//! Owns: timing the passive robot for 60 simulated seconds on flat and on random terrain,
//! once through the [`Plant`] (ports, f64 laws, all sensors) and once as a minimal loop over
//! the same rapier scene with hand-coded f32 string forces and the 12 height rays only.
//! Speed is measured here, never in tests.

use super::geometry::{self, Anchor};
use super::load::load_model;
use super::model_file::ModelFile;
use super::rapier as rp;
use super::terrain::Terrain;
use super::Plant;
use crate::source::SourceMap;
use rapier3d::prelude::*;
use std::fmt::Write as _;
use std::time::Instant;

/// Runs the plant benchmark and returns its printable report.
pub fn plant_bench(quick: bool) -> String {
    let (secs, reps) = if quick { (2.0, 1) } else { (60.0, 9) };
    let mut out = format!("plant benchmark: passive robot, {secs} simulated s, fastest of {reps} interleaved run(s)\n");
    for (label, terrain) in [("flat", "flat"), ("random", "random:1")] {
        let m = match bench_model(terrain) {
            Ok(m) => m,
            Err(e) => return format!("{out}plant benchmark: {e}\n"),
        };
        // Interleaved, so a load change on the machine hits both alike.
        let (mut tp, mut td) = (Vec::new(), Vec::new());
        for _ in 0..reps {
            tp.push(time_plant(&m, secs));
            td.push(time_direct(&m, secs));
        }
        // The fastest run is the least disturbed by other work on the machine.
        let (plant, direct) = (fastest(tp), fastest(td));
        let _ = writeln!(
            out,
            "  {label:<7} plant {:>8.1} ms ({:>5.0}x real time, {:>5.1} us/step)   direct {:>8.1} ms ({:>5.0}x)   ratio {:.3}",
            plant * 1e3,
            secs / plant,
            plant * 1e6 / (secs * 60.0),
            direct * 1e3,
            secs / direct,
            plant / direct
        );
    }
    out
}

fn bench_model(terrain: &str) -> Result<ModelFile, String> {
    let mut map = SourceMap::new();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/icosahedron.toml");
    load_model(&mut map, path.as_ref(), &[], Some(terrain)).map_err(|d| d.to_string())
}

fn fastest(t: Vec<f64>) -> f64 {
    t.into_iter().fold(f64::INFINITY, f64::min)
}

fn time_plant(m: &ModelFile, secs: f64) -> f64 {
    let mut p = match Plant::new(m) {
        Ok(p) => p,
        Err(_) => return f64::NAN,
    };
    let steps = (secs / p.dt()).round() as usize;
    let t0 = Instant::now();
    for _ in 0..steps {
        if p.step().is_err() {
            return f64::NAN;
        }
    }
    std::hint::black_box(p.outputs());
    t0.elapsed().as_secs_f64()
}

/// The minimal loop: same world, strings as (body, local point) pairs, forces in f32.
fn time_direct(m: &ModelFile, secs: f64) -> f64 {
    let terrain = Terrain::new(&m.terrain, m.start.position);
    let (nodes, centre) = geometry::initial_pose(m, &terrain);
    let rp::Built { mut world, struts, payload, node_of } = rp::build(m, &terrain, &nodes, centre);
    // Anchor points 0-11 are the nodes, 12 the payload centre; each has its body.
    let mut anchors: Vec<(RigidBodyHandle, Vector)> =
        node_of.iter().map(|&(si, y)| (struts[si], Vector::new(0.0, y, 0.0))).collect();
    anchors.push((payload, Vector::ZERO));
    let end = |a: Anchor| match a {
        Anchor::Node(n) => n,
        Anchor::Payload(_) => 12,
    };
    let strings: Vec<_> = geometry::strings(m).iter().map(|s| (end(s.a), end(s.b), s.rest as f32)).collect();
    let (mut pos, mut vel) = (vec![Vector::ZERO; 13], vec![Vector::ZERO; 13]);
    let bodies: Vec<RigidBodyHandle> = struts.iter().copied().chain([payload]).collect();
    let (k, c) = (m.strings.k as f32, m.strings.damping as f32);
    let steps = (secs / m.world.controller_dt).round() as usize;
    let mut heights = [0.0f32; 12];
    let t0 = Instant::now();
    for _ in 0..steps {
        for _ in 0..m.world.substeps {
            for &h in &bodies {
                let b = &mut world.bodies[h];
                b.reset_forces(false);
                b.reset_torques(false);
            }
            for (i, &(h, local)) in anchors.iter().enumerate() {
                let b = &world.bodies[h];
                pos[i] = b.position().transform_point(local);
                vel[i] = b.velocity_at_point(pos[i]);
            }
            for &(a, b, rest) in &strings {
                let d = pos[b] - pos[a];
                let l = d.length();
                if l <= rest {
                    continue;
                }
                let u = d / l;
                let rate = (vel[b] - vel[a]).dot(u);
                let fs = k * (l - rest);
                let f = u * (fs + (c * rate).clamp(-fs, fs));
                world.bodies[anchors[a].0].add_force_at_point(f, pos[a], false);
                world.bodies[anchors[b].0].add_force_at_point(-f, pos[b], false);
            }
            world.step();
        }
        for (n, &(h, local)) in anchors.iter().take(12).enumerate() {
            let p = world.bodies[h].position().transform_point(local);
            let ray = Ray::new(p, Vector::new(0.0, -1.0, 0.0));
            heights[n] = world.cast_ray(&ray, 10.0, true, QueryFilter::only_fixed()).map(|x| x.1).unwrap_or(10.0);
        }
    }
    std::hint::black_box(heights);
    t0.elapsed().as_secs_f64()
}
