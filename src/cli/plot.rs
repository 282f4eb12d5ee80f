//! cli/plot: `tensile plot` and the standard plots of `tensile sim --plot`.
//!
//! Owns: reading the trace, the run's manifest.json (the learning/CPG switch time, the
//! controller's `t_learn` define; terrain and duration for the title) and scene.json (the
//! motor range `rest_range`, what ran), choosing the output format from the extension, and
//! writing the files atomically. The drawing is `tensile::trace::plot`.

use super::UsageError;
use crate::trace::plot::{self, outputs, standard, Figure};
use crate::trace::table::Table;
use anyhow::Context;
use std::path::{Path, PathBuf};

/// At most this many y columns are plotted without `--y`.
const DEFAULT_Y_MAX: usize = 8;

/// Arguments of `tensile plot`.
#[derive(clap::Args, Debug, Clone)]
pub struct PlotArgs {
    /// The trace (CSV with a header row).
    #[arg(required_unless_present = "y")]
    pub trace: Option<PathBuf>,
    /// The horizontal column.
    #[arg(long, default_value = "time", value_name = "COLUMN")]
    pub x: String,
    /// The vertical columns: names or glob patterns (`com.*`, `*tension*`, `string[0-3].rest`);
    /// default: every other column when there are at most 8.
    #[arg(long, num_args = 1.., value_name = "PATTERN")]
    pub y: Vec<String>,
    /// Output file, `.svg` or `.png` (default: the trace's name with `.svg`, beside it).
    #[arg(short = 'o', long = "out", value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Title of the figure.
    #[arg(long)]
    pub title: Option<String>,
    /// Mark the switch from learning to CPG at this time (s): a dashed line over time, a
    /// change of colour (blue to red) in other plots.
    #[arg(long, value_name = "T")]
    pub phase_at: Option<f64>,
    /// Equal scale on both axes (for x against z positions: `--x com.x --y com.z --equal`
    /// draws z upward; `tensile sim --plot`'s trajectory.svg is the top view, z downward).
    #[arg(long)]
    pub equal: bool,
    /// Size in px, WIDTHxHEIGHT.
    #[arg(long, default_value = "900x600", value_name = "WxH")]
    pub size: String,
}

/// The output format.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Format {
    Svg,
    Png,
}

fn format_of(path: &Path) -> anyhow::Result<Format> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        _ => Err(UsageError(format!("`{}`: the output must end in .svg or .png", path.display())).into()),
    }
}

fn parse_size(s: &str) -> anyhow::Result<(u32, u32)> {
    let bad = || anyhow::Error::new(UsageError(format!("--size expects WIDTHxHEIGHT in px (200-8000), got `{s}`")));
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?);
    if !(200..=8000).contains(&w) || !(150..=8000).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// Reads and parses a trace, naming the file in any error.
pub fn read_table(path: &Path) -> anyhow::Result<Table> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read the trace `{}`", path.display()))?;
    Table::parse(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// The trace and the `--y` patterns. `--y` takes several values, so in `--y com.x run/trace.csv`
/// it swallows the trace: a last `--y` value naming an existing `.csv` file is taken as the trace.
fn trace_and_columns(args: &PlotArgs) -> anyhow::Result<(PathBuf, Vec<String>)> {
    if let Some(t) = &args.trace {
        return Ok((t.clone(), args.y.clone()));
    }
    let mut y = args.y.clone();
    match y.pop() {
        Some(last) if last.ends_with(".csv") && Path::new(&last).is_file() => Ok((PathBuf::from(last), y)),
        _ => Err(UsageError(
            "no trace given: `tensile plot TRACE.csv --y PATTERN...` (put the trace before --y, or end --y with --)"
                .into(),
        )
        .into()),
    }
}

/// `tensile plot`.
pub fn plot(args: &PlotArgs) -> anyhow::Result<()> {
    let (trace, y) = trace_and_columns(args)?;
    let args = &PlotArgs { trace: Some(trace.clone()), y, ..args.clone() };
    let out = args.out.clone().unwrap_or_else(|| trace.with_extension("svg"));
    let format = format_of(&out)?;
    let size = parse_size(&args.size)?;
    let table = read_table(&trace)?;
    let here = |e: crate::trace::table::TableError| UsageError(format!("{}: {e}", trace.display()));
    let x = table.select(&args.x).map_err(here)?;
    if x.len() != 1 {
        let names: Vec<&str> = x.iter().map(|&i| table.columns[i].as_str()).collect();
        return Err(UsageError(format!(
            "--x `{}` matches {} columns ({}); give one",
            args.x,
            x.len(),
            names.join(", ")
        ))
        .into());
    }
    let ys = if args.y.is_empty() { default_y(&table, x[0])? } else { table.select_all(&args.y).map_err(here)? };
    let opts = standard::ColumnPlot {
        x: x[0],
        ys,
        title: args.title.clone(),
        phase_at: args.phase_at,
        equal_aspect: args.equal,
        size,
    };
    let fig = standard::columns(&table, &opts).map_err(|e| anyhow::anyhow!("{}: {e}", trace.display()))?;
    write_figure(&fig, &out, format)
}

fn default_y(t: &Table, x: usize) -> anyhow::Result<Vec<usize>> {
    let ys: Vec<usize> = (0..t.columns.len()).filter(|&i| i != x).collect();
    if ys.is_empty() {
        return Err(UsageError("the trace has one column only: nothing to plot against it".into()).into());
    }
    if ys.len() > DEFAULT_Y_MAX {
        let some: Vec<&str> = ys.iter().take(6).map(|&i| t.columns[i].as_str()).collect();
        return Err(UsageError(format!(
            "the trace has {} columns: choose some with --y (e.g. --y 'com.*' '*tension*'); they start {} …",
            ys.len(),
            some.join(", ")
        ))
        .into());
    }
    Ok(ys)
}

fn write_figure(fig: &Figure, out: &Path, format: Format) -> anyhow::Result<()> {
    let bytes = match format {
        Format::Svg => plot::to_svg(fig).into_bytes(),
        Format::Png => plot::to_png(fig, 1.0)?,
    };
    crate::trace::write_atomic(out, &bytes).with_context(|| format!("cannot write `{}`", out.display()))?;
    if !super::quiet() {
        eprintln!("plot: wrote {}", out.display());
    }
    Ok(())
}

/// A JSON file of the output folder, if it is there and parses.
fn json_in(dir: &Path, name: &str) -> Option<serde_json::Value> {
    serde_json::from_str(&std::fs::read_to_string(dir.join(name)).ok()?).ok()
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
pub fn sim_plots(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let table = read_table(&dir.join("trace.csv"))?;
    let (manifest, scene) = (json_in(dir, "manifest.json"), json_in(dir, "scene.json"));
    let phase = phase_from_manifest(manifest.as_ref());
    let in_dir = |e: plot::PlotError| anyhow::anyhow!("{}: {e}", dir.join("trace.csv").display());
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
        write_figure(fig, &path, Format::Svg)?;
        written.push(path);
    }
    Ok(written)
}
