//! trace/view: the 3D replay page (`view.html`) of a `tensile sim` output folder.
//!
//! Owns: picking the replay frames from a trace (every k-th row, about [`FPS`] frames per
//! simulated second, at most [`MAX_FRAMES`], plus the last row), rounding them (positions to mm, tensions to 0.1 N),
//! and assembling one self-contained HTML file from `page.html`, `viewer.css` and
//! `viewer.js` (our own canvas-2D renderer with a perspective projection and a painter's
//! sort; no library) with the scene and the frames embedded as JSON.
//!
//! `scene.json` (see [`scene::Scene`]): `{format: "tensile-scene 1", title, up: "y", gravity,
//! nodes: 12, struts: [[a, b]; 6], strings: [[a, b]; 36] (node indices, -1 the payload; inner
//! strings first), strut_radius, payload_radius, anchor_radius, rest_range: [min, max] (m, the
//! motors; optional), terrain: {description, x0, z0,
//! cell, nx, nz, heights (mm, row-major along x), boxes: [{center, half_extents, yaw_deg}]}}`.
//!
//! The embedded frames (`<script type="application/json" id="frames">`): `{t: [s], nodes:
//! [[x, y, z] × nodes, flat, mm], payload: [[x, y, z] mm], com: [[x, y, z] mm], tension: [[N
//! × 10] × strings], rows: [trace row index], caption}`.
//!
//! The page's status, for tests and scripts: `window.tensileStatus = {ready, framesDrawn,
//! frame, frames, time, playing, errors: []}` (`errors` collects `window.onerror`, unhandled
//! rejections and exceptions in drawing), mirrored as JSON into the hidden `<pre
//! id="status">` after every drawn frame, so `chromium --headless --dump-dom` can read it. Query
//! parameters: `autoplay=0|1`, `speed=0.25..4`, `follow=0|1`, `t=SECONDS` (start time).

pub mod scene;

use super::Trace;
pub use scene::Scene;
use serde::Serialize;

/// Replay frames per simulated second (about).
pub const FPS: f64 = 30.0;

/// Why a page cannot be made (E822 a missing column, E823 no rows; the text starts with the
/// code).
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// A column the page needs is missing.
    #[error("E822: no column `{0}` (the page needs time, node*.x/y/z, payload.*, com.* and string*.tension)")]
    MissingColumn(String),
    /// The trace has no rows.
    #[error("E823: the trace has no rows")]
    Empty,
}

/// The replay frames, rounded.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Frames {
    /// Times, s (rounded to µs).
    pub t: Vec<f64>,
    /// Node positions per frame, `[x, y, z]` per node, mm.
    pub nodes: Vec<Vec<i64>>,
    /// Payload centre per frame, mm.
    pub payload: Vec<[i64; 3]>,
    /// Centre of mass per frame, mm.
    pub com: Vec<[i64; 3]>,
    /// String tensions per frame, 0.1 N.
    pub tension: Vec<Vec<i64>>,
    /// The trace row (0-based, after the header) of each frame.
    pub rows: Vec<usize>,
    /// One line under the title.
    pub caption: String,
}

/// Rounds metres to mm.
pub fn mm(x: f64) -> i64 {
    (x * 1000.0).round() as i64
}

/// Rounds newtons to 0.1 N.
pub fn decinewton(x: f64) -> i64 {
    (x * 10.0).round() as i64
}

/// Most frames in a page (10 min at [`FPS`]; longer runs get fewer frames per second).
pub const MAX_FRAMES: usize = 18_000;

/// The indices of the rows shown: every `stride`-th row (about [`FPS`] per second, at most
/// [`MAX_FRAMES`]) and the last.
pub fn frame_rows(times: &[f64]) -> Vec<usize> {
    let dt = if times.len() > 1 { times[1] - times[0] } else { 1.0 };
    let stride = if dt > 0.0 { ((1.0 / FPS) / dt).round().max(1.0) as usize } else { 1 };
    let stride = stride.max(times.len().div_ceil(MAX_FRAMES - 1));
    let mut rows: Vec<usize> = (0..times.len()).step_by(stride).collect();
    if rows.last() != Some(&(times.len() - 1)) && !times.is_empty() {
        rows.push(times.len() - 1);
    }
    rows
}

impl Frames {
    /// The frames of a trace of a robot with `nodes` nodes and `strings` strings.
    pub fn from_trace(trace: &Trace, nodes: usize, strings: usize, caption: &str) -> Result<Frames, ViewError> {
        if trace.rows() == 0 {
            return Err(ViewError::Empty);
        }
        let col = |name: String| trace.index(&name).ok_or(ViewError::MissingColumn(name));
        let xyz = |p: &str| -> Result<[usize; 3], ViewError> {
            Ok([col(format!("{p}.x"))?, col(format!("{p}.y"))?, col(format!("{p}.z"))?])
        };
        let time = col("time".into())?;
        let node_cols: Vec<[usize; 3]> = (0..nodes).map(|i| xyz(&format!("node{i}"))).collect::<Result<_, _>>()?;
        let (payload, com) = (xyz("payload")?, xyz("com")?);
        let tension: Vec<usize> = (0..strings).map(|i| col(format!("string{i}.tension"))).collect::<Result<_, _>>()?;
        let d = &trace.data;
        let picked = frame_rows(&d[time]);
        let at = |r: usize, c: [usize; 3]| [mm(d[c[0]][r]), mm(d[c[1]][r]), mm(d[c[2]][r])];
        let mut f = Frames {
            t: Vec::new(),
            nodes: Vec::new(),
            payload: Vec::new(),
            com: Vec::new(),
            tension: Vec::new(),
            rows: picked.clone(),
            caption: caption.into(),
        };
        for &r in &picked {
            f.t.push((d[time][r] * 1e6).round() / 1e6);
            f.nodes.push(node_cols.iter().flat_map(|&c| at(r, c)).collect());
            f.payload.push(at(r, payload));
            f.com.push(at(r, com));
            f.tension.push(tension.iter().map(|&c| decinewton(d[c][r])).collect());
        }
        Ok(f)
    }
}

/// JSON safe to embed in a `<script>` element (no `<`, `>` or `&` in it).
fn script_json<T: Serialize>(value: &T) -> String {
    let s = serde_json::to_string(value).expect("plain data serializes");
    s.replace('<', "\\u003c").replace('>', "\\u003e").replace('&', "\\u0026")
}

/// Text safe inside HTML.
fn html_text(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

const PAGE: &str = include_str!("page.html");
const CSS: &str = include_str!("viewer.css");
const JS: &str = include_str!("viewer.js");

/// The self-contained page.
pub fn page(scene: &Scene, frames: &Frames) -> String {
    PAGE.replace("{{TITLE}}", &html_text(&scene.title))
        .replacen("/*{{CSS}}*/", CSS, 1)
        .replacen("/*{{JS}}*/", JS, 1)
        .replacen("{{SCENE}}", &script_json(scene), 1)
        .replacen("{{FRAMES}}", &script_json(frames), 1)
}
