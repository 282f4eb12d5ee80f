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
    let (secs, reps) = if quick { (2.0, 1) } else { (60.0, 5) };
    let mut out = format!("plant benchmark: passive robot, {secs} simulated s, median of {reps} run(s)\n");
    for (label, terrain) in [("flat", "flat"), ("random", "random:1")] {
        let m = match bench_model(terrain) {
            Ok(m) => m,
            Err(e) => return format!("{out}plant benchmark: {e}\n"),
        };
        let plant = median(reps, || time_plant(&m, secs));
        let direct = median(reps, || time_direct(&m, secs));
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

fn median(reps: usize, mut f: impl FnMut() -> f64) -> f64 {
    let mut t: Vec<f64> = (0..reps).map(|_| f()).collect();
    t.sort_by(|a, b| a.total_cmp(b));
    t[t.len() / 2]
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
    let end = |a: Anchor| match a {
        Anchor::Node(n) => (struts[node_of[n].0], Vector::new(0.0, node_of[n].1, 0.0)),
        Anchor::Payload(_) => (payload, Vector::ZERO),
    };
    let strings: Vec<_> = geometry::strings(m).iter().map(|s| (end(s.a), end(s.b), s.rest as f32)).collect();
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
            for &((ha, la), (hb, lb), rest) in &strings {
                let (ba, bb) = (&world.bodies[ha], &world.bodies[hb]);
                let (pa, pb) = (ba.position().transform_point(la), bb.position().transform_point(lb));
                let d = pb - pa;
                let l = d.length();
                if l <= rest {
                    continue;
                }
                let u = d / l;
                let rate = (bb.velocity_at_point(pb) - ba.velocity_at_point(pa)).dot(u);
                let fs = k * (l - rest);
                let f = u * (fs + (c * rate).clamp(-fs, fs));
                world.bodies[ha].add_force_at_point(f, pa, false);
                world.bodies[hb].add_force_at_point(-f, pb, false);
            }
            world.step();
        }
        for (n, &(si, y)) in node_of.iter().enumerate() {
            let p = world.bodies[struts[si]].position().transform_point(Vector::new(0.0, y, 0.0));
            let ray = Ray::new(p, Vector::new(0.0, -1.0, 0.0));
            heights[n] = world.cast_ray(&ray, 10.0, true, QueryFilter::only_fixed()).map(|x| x.1).unwrap_or(10.0);
        }
    }
    std::hint::black_box(heights);
    t0.elapsed().as_secs_f64()
}
