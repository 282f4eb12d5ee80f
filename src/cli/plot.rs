//! cli/plot: `tensile plot` and the standard plots of `tensile sim --plot`.
//!
//! Owns: the arguments of `tensile plot`, choosing the columns and the output format from the
//! extension, and writing the file atomically. The drawing is `tensile::trace::plot`; the
//! standard plots of an output folder are `session::plots`'.

use super::{Reporter, UsageError};
use crate::trace::plot::{self, standard, Figure};
use crate::trace::Trace;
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
        _ => Err(UsageError::new(format!("`{}`: the output must end in .svg or .png", path.display())).into()),
    }
}

fn parse_size(s: &str) -> anyhow::Result<(u32, u32)> {
    let bad =
        || anyhow::Error::new(UsageError::new(format!("--size expects WIDTHxHEIGHT in px (200-8000), got `{s}`")));
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?);
    if !(200..=8000).contains(&w) || !(150..=8000).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// Reads and parses a trace, naming the file in any error.
pub fn read_table(path: &Path) -> anyhow::Result<Trace> {
    crate::session::plots::read_trace(path).map_err(anyhow::Error::msg)
}

/// The standard plots of a `tensile sim` output folder (see `session::plots::sim_plots`),
/// each reported on stderr.
pub fn sim_plots(dir: &Path, r: &Reporter) -> anyhow::Result<()> {
    for p in crate::session::plots::sim_plots(dir).map_err(anyhow::Error::msg)? {
        r.info(format!("plot: wrote {}", p.display()));
    }
    Ok(())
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
        _ => Err(UsageError::new(
            "no trace given: `tensile plot TRACE.csv --y PATTERN...` (put the trace before --y, or end --y with --)",
        )
        .into()),
    }
}

/// `tensile plot`.
pub fn plot(args: &PlotArgs, r: &Reporter) -> anyhow::Result<()> {
    let (trace, y) = trace_and_columns(args)?;
    let args = &PlotArgs { trace: Some(trace.clone()), y, ..args.clone() };
    let out = args.out.clone().unwrap_or_else(|| trace.with_extension("svg"));
    let format = format_of(&out)?;
    let size = parse_size(&args.size)?;
    let table = read_table(&trace)?;
    let here = |e: crate::trace::table::TableError| UsageError::new(format!("{}: {e}", trace.display()));
    let x = table.select(&args.x).map_err(here)?;
    if x.len() != 1 {
        let names: Vec<&str> = x.iter().map(|&i| table.columns[i].as_str()).collect();
        return Err(UsageError::new(format!(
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
    write_figure(&fig, &out, format, r)
}

fn default_y(t: &Trace, x: usize) -> anyhow::Result<Vec<usize>> {
    let ys: Vec<usize> = (0..t.columns.len()).filter(|&i| i != x).collect();
    if ys.is_empty() {
        return Err(UsageError::new("the trace has one column only: nothing to plot against it").into());
    }
    if ys.len() > DEFAULT_Y_MAX {
        let some: Vec<&str> = ys.iter().take(6).map(|&i| t.columns[i].as_str()).collect();
        return Err(UsageError::new(format!(
            "the trace has {} columns: choose some with --y (e.g. --y 'com.*' '*tension*'); they start {} …",
            ys.len(),
            some.join(", ")
        ))
        .into());
    }
    Ok(ys)
}

fn write_figure(fig: &Figure, out: &Path, format: Format, r: &Reporter) -> anyhow::Result<()> {
    let bytes = match format {
        Format::Svg => plot::to_svg(fig).into_bytes(),
        Format::Png => plot::to_png(fig, 1.0)?,
    };
    crate::trace::write_atomic(out, &bytes).with_context(|| format!("cannot write `{}`", out.display()))?;
    r.info(format!("plot: wrote {}", out.display()));
    Ok(())
}
