//! trace/view/scene: `scene.json`, the robot's topology and world of a run, as plain data.
//!
//! Owns: the [`Scene`] data (strut pairs, string ends, radii, gravity, the terrain's heights on
//! a grid around the run's path, box obstacles, the motors' rest-length range), its check and
//! its JSON form, which `tensile sim` writes and `tensile view` reads back. Building it from a
//! model file is `sim::scene`'s (this module knows nothing of the plant).

use serde::{Deserialize, Serialize};

/// The format tag of `scene.json`.
pub const FORMAT: &str = "tensile-scene 1";

/// Margin around the run's path covered by the terrain grid, m.
pub const MARGIN: f64 = 4.0;

/// Most grid cells per side of the terrain grid.
pub const MAX_CELLS: usize = 80;

/// A string end in `scene.json`: a node index, or -1 for the payload.
pub const PAYLOAD: i64 = -1;

/// The topology and world of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Always [`FORMAT`].
    pub format: String,
    /// What ran (controller file or `passive`).
    pub title: String,
    /// The up axis (always `y`).
    pub up: String,
    /// Gravity along the up axis, m/s² (negative: down).
    pub gravity: f64,
    /// Number of nodes (strut ends).
    pub nodes: usize,
    /// Node index pairs joined by a strut.
    pub struts: Vec<[i64; 2]>,
    /// String ends `[a, b]` in port order (inner strings first, payload to node): node indices, -1 the payload.
    pub strings: Vec<[i64; 2]>,
    /// Strut radius, m.
    pub strut_radius: f64,
    /// Payload sphere radius, m.
    pub payload_radius: f64,
    /// Distance of the inner strings' payload anchors from the payload centre, m.
    pub anchor_radius: f64,
    /// The ground.
    pub terrain: TerrainGrid,
    /// The motors' rest-length range `[min_rest, max_rest]`, m: the plant clamps string targets
    /// into it (absent from files written before it was added).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rest_range: Option<[f64; 2]>,
}

/// The ground: heights sampled on a regular grid (flat ground is a grid of zeros).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainGrid {
    /// A one-line description (`flat`, `slope 8°`, ...).
    pub description: String,
    /// x of the first column, m.
    pub x0: f64,
    /// z of the first row, m.
    pub z0: f64,
    /// Grid spacing, m.
    pub cell: f64,
    /// Samples along x.
    pub nx: usize,
    /// Samples along z.
    pub nz: usize,
    /// Heights in mm, row-major: `heights[i * nx + j]` at `(x0 + j cell, z0 + i cell)`.
    pub heights: Vec<i64>,
    /// Box obstacles.
    pub boxes: Vec<SceneBox>,
}

/// A box obstacle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneBox {
    /// Centre `[x, y, z]`, m.
    pub center: [f64; 3],
    /// Half extents, m.
    pub half_extents: [f64; 3],
    /// Rotation about the up axis, degrees.
    pub yaw_deg: f64,
}

impl Scene {
    /// The scene of a `scene.json` text, checked (E820 not such JSON, E821 see [`Scene::check`]).
    pub fn from_json(bytes: &[u8]) -> Result<Scene, String> {
        let scene: Scene = serde_json::from_slice(bytes).map_err(|e| format!("E820: {e}"))?;
        scene.check()?;
        Ok(scene)
    }

    /// Checks the indices: every strut and string end names a node (or the payload for a
    /// string), and the terrain grid (E821; the text starts with the code).
    pub fn check(&self) -> Result<(), String> {
        self.check_parts().map_err(|e| format!("E821: {e}"))
    }

    fn check_parts(&self) -> Result<(), String> {
        if self.format != FORMAT {
            return Err(format!(
                "format is `{}`, expected `{FORMAT}`",
                self.format.chars().take(80).collect::<String>()
            ));
        }
        let n = self.nodes as i64;
        if let Some(s) = self.struts.iter().find(|s| s.iter().any(|&i| !(0..n).contains(&i))) {
            return Err(format!("strut {s:?} names a node outside 0..{n}"));
        }
        if let Some(s) = self.strings.iter().find(|s| s.iter().any(|&i| !(PAYLOAD..n).contains(&i))) {
            return Err(format!("string {s:?} names a node outside 0..{n} (or -1, the payload)"));
        }
        let t = &self.terrain;
        if t.nx < 2 || t.nz < 2 || t.heights.len() != t.nx * t.nz || t.cell.is_nan() || t.cell <= 0.0 {
            return Err(format!("the terrain grid is not {} x {} samples with a positive cell", t.nx, t.nz));
        }
        Ok(())
    }
}
