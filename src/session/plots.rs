//! session/plots: the standard plots of a `tensile sim` output folder.
//!
//! Owns: reading the folder's trace, its manifest.json (the learning/CPG switch time, the
//! controller's `t_learn` define; terrain and duration for the title) and scene.json (the
//! motor range `rest_range`, what ran), and writing `trajectory.svg` and `outputs.svg`
//! atomically. The drawing is `trace::plot`'s.

use crate::trace::plot::{self, outputs, standard};
use crate::trace::{write_atomic, Trace};
use std::path::{Path, PathBuf};

/// Reads and parses a trace, naming the file in any error.
pub fn read_trace(path: &Path) -> Result<Trace, String> {
    crate::trace::csv::read_file(path).map_err(|e| format!("{}: {e}", path.display()))
}

/// A JSON file of the output folder, if it is there and parses.
fn json_in(dir: &Path, name: &str) -> Option<serde_json::Value> {
    serde_json::from_str(&crate::source::read_text(&dir.join(name), crate::source::MAX_SOURCE_BYTES).ok()?).ok()
}

/// The learning-to-CPG switch time of a run: the `t_learn` define in `DIR/manifest.json`.
fn phase_from_manifest(manifest: Option<&serde_json::Value>) -> Option<f64> {
    match manifest?.get("defines")?.get("t_learn")? {
        serde_json::Value::String(s) => s.trim().parse().ok(),
        serde_json::Value::Number(n) => n.as_f64(),
        _ => None,
    }
}

/// The motors' `[min_rest, max_rest]` from `DIR/scene.json` (`rest_range`).
fn rest_range(scene: Option<&serde_json::Value>) -> Option<(f64, f64)> {
    let r = scene?.get("rest_range")?.as_array()?;
    match r[..] {
        [ref lo, ref hi] => Some((lo.as_f64()?, hi.as_f64()?)),
        _ => None,
    }
}

/// What ran, for the trajectory's title: `reactive.cdn on flat, 10 s` (the parts that are known).
fn run_name(manifest: Option<&serde_json::Value>, scene: Option<&serde_json::Value>) -> Option<String> {
    let what = scene.and_then(|s| s.get("title")?.as_str().map(str::to_string));
    let terrain = manifest.and_then(|m| m.get("terrain")?.as_str().map(|t| format!("on {t}")));
    let duration = manifest.and_then(|m| m.get("duration")?.as_f64()).map(|d| format!("{} s", standard::num(d)));
    let head: Vec<String> = [what, terrain].into_iter().flatten().collect();
    let parts: Vec<String> = [(!head.is_empty()).then(|| head.join(" ")), duration].into_iter().flatten().collect();
    (!parts.is_empty()).then(|| parts.join(", "))
}

/// The standard plots of a `tensile sim` output folder; returns the files written.
///
/// `trajectory.svg`: the centre of mass seen from above; `outputs.svg`: the controller's commands
/// over time (a passive run: the strings' rest lengths), the motor range from scene.json shaded.
/// The learning and CPG phases are split at the controller's `t_learn` when manifest.json has it.
pub fn sim_plots(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let table = read_trace(&dir.join("trace.csv"))?;
    let (manifest, scene) = (json_in(dir, "manifest.json"), json_in(dir, "scene.json"));
    let phase = phase_from_manifest(manifest.as_ref());
    let in_dir = |e: plot::PlotError| format!("{}: {e}", dir.join("trace.csv").display());
    let mut trajectory = standard::trajectory(&table, phase).map_err(in_dir)?;
    if let Some(name) = run_name(manifest.as_ref(), scene.as_ref()) {
        trajectory.title = format!("{}: {name}", trajectory.title);
    }
    let figures = [
        ("trajectory.svg", trajectory),
        ("outputs.svg", outputs::outputs(&table, phase, rest_range(scene.as_ref())).map_err(in_dir)?),
    ];
    let mut written = Vec::new();
    for (name, fig) in &figures {
        let path = dir.join(name);
        let svg = plot::to_svg(fig);
        write_atomic(&path, svg.as_bytes()).map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}
