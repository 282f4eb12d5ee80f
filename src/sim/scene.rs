//! sim/scene: the replay page's [`Scene`] of a run, built from the robot model.
//!
//! Owns: turning a model file and the run's path into `scene.json`'s data (strut pairs,
//! string ends, radii, gravity, the terrain sampled on a grid around the path, box obstacles,
//! the motors' rest-length range); the data type itself is `trace::view::scene`'s.

use crate::physics::geometry::{self, Anchor};
use crate::physics::terrain::Terrain;
use crate::physics::ModelFile;
use crate::trace::view::scene::{SceneBox, TerrainGrid, FORMAT, MARGIN, MAX_CELLS, PAYLOAD};
use crate::trace::view::Scene;

/// The scene of a run of `title` on `model` whose centre of mass stayed within `path` (see [`bounds`]).
pub fn scene(model: &ModelFile, title: &str, path: [f64; 4]) -> Scene {
    let end = |a: Anchor| match a {
        Anchor::Node(i) => i as i64,
        Anchor::Payload(_) => PAYLOAD,
    };
    Scene {
        format: FORMAT.into(),
        title: title.into(),
        up: "y".into(),
        gravity: model.world.gravity,
        nodes: model.nodes.positions.len(),
        struts: model.struts.pairs.iter().map(|p| [p[0], p[1]]).collect(),
        strings: geometry::strings(model).iter().map(|s| [end(s.a), end(s.b)]).collect(),
        strut_radius: model.struts.radius,
        payload_radius: model.payload.radius,
        anchor_radius: model.payload.anchor_radius,
        terrain: grid(model, path),
        rest_range: Some([model.motors.min_rest, model.motors.max_rest]),
    }
}

/// The terrain sampled around the path, heights rounded to mm.
fn grid(model: &ModelFile, path: [f64; 4]) -> TerrainGrid {
    let terrain = Terrain::new(&model.terrain, [0.0, 0.0]);
    let span = (path[1] - path[0]).max(path[3] - path[2]) + 2.0 * MARGIN;
    let cell = model.terrain.cell.max(span / MAX_CELLS as f64);
    // On multiples of the cell, so the page's 1 m checker falls on grid lines.
    let (x0, z0) = (((path[0] - MARGIN) / cell).floor() * cell, ((path[2] - MARGIN) / cell).floor() * cell);
    let nx = ((path[1] + MARGIN - x0) / cell).ceil() as usize + 1;
    let nz = ((path[3] + MARGIN - z0) / cell).ceil() as usize + 1;
    let mut heights = Vec::with_capacity(nx * nz);
    for i in 0..nz {
        for j in 0..nx {
            let h = terrain.height(x0 + j as f64 * cell, z0 + i as f64 * cell);
            heights.push((h * 1000.0).round() as i64);
        }
    }
    let boxes = terrain
        .boxes()
        .iter()
        .map(|b| SceneBox { center: b.center, half_extents: b.half_extents, yaw_deg: b.yaw_deg })
        .collect();
    TerrainGrid { description: terrain.describe(), x0, z0, cell, nx, nz, heights, boxes }
}
