//! cli/view: `tensile view` and `tensile sim --view`: the 3D replay page.
//!
//! Owns: reading an output folder's `trace.csv`, `scene.json` (written by the session with
//! the run) and (optional) `summary.json` to write `view.html` atomically, with errors that
//! name the file and what to run.

use super::Reporter;
use crate::trace::view::{self, Frames, Scene};
use crate::trace::write_atomic;
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};

/// Arguments of `tensile view`.
#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// A `tensile sim` output folder (with trace.csv and scene.json).
    pub dir: PathBuf,
}

/// `tensile view`.
pub fn view(args: &ViewArgs, r: &Reporter) -> anyhow::Result<()> {
    write_view(&args.dir, r).map(|_| ())
}

const HINT: &str = "run `tensile sim -o DIR` (or `tensile sim --passive -o DIR`) to make the folder";

fn read(path: &Path) -> anyhow::Result<Vec<u8>> {
    crate::source::read_bytes(path, crate::source::MAX_TRACE_BYTES).with_context(|| HINT)
}

/// Writes `DIR/view.html` from the folder's files; returns its path.
pub fn write_view(dir: &Path, r: &Reporter) -> anyhow::Result<PathBuf> {
    if !dir.is_dir() {
        bail!("{} is not a folder; {HINT}", dir.display());
    }
    let scene_path = dir.join("scene.json");
    let scene: Scene = Scene::from_json(&read(&scene_path)?).map_err(anyhow::Error::msg).with_context(|| {
        format!("{} is not a tensile scene; re-run `tensile sim` to rewrite it", scene_path.display())
    })?;
    let trace_path = dir.join("trace.csv");
    let caption = caption(dir)?;
    let text = String::from_utf8_lossy(&read(&trace_path)?).into_owned();
    let frames = crate::trace::csv::read(&text)
        .map_err(anyhow::Error::new)
        .and_then(|t| Frames::from_trace(&t, scene.nodes, scene.strings.len(), &caption).map_err(anyhow::Error::new))
        .with_context(|| format!("{}: not a tensile sim trace; re-run `tensile sim`", trace_path.display()))?;
    let html = view::page(&scene, &frames);
    let out = dir.join("view.html");
    write_atomic(&out, html.as_bytes()).with_context(|| format!("cannot write {}", out.display()))?;
    r.info(format!(
        "view: {} frames over {:.2} s, {} kB, wrote {}",
        frames.t.len(),
        frames.t.last().copied().unwrap_or(0.0),
        html.len().div_ceil(1000),
        out.display()
    ));
    Ok(out)
}

/// The line under the title: the run's figures from summary.json when there is one.
fn caption(dir: &Path) -> anyhow::Result<String> {
    let path = dir.join("summary.json");
    if !path.exists() {
        return Ok(String::new());
    }
    let v: serde_json::Value = serde_json::from_slice(&read(&path)?)
        .map_err(|e| anyhow::anyhow!("E824: {e}"))
        .with_context(|| format!("{} is not JSON; re-run `tensile sim` to rewrite it", path.display()))?;
    let f = |k: &str| v.get(k).and_then(|x| x.as_f64());
    Ok(match (f("duration"), f("distance"), f("mean_speed")) {
        (Some(t), Some(d), Some(s)) => format!("{:.1} s, {d:.2} m at {s:.3} m/s", t),
        _ => String::new(),
    })
}
