//! trace/plot/standard: the figures made from a trace: the two standard plots of a `tensile sim`
//! run and the free column plot of `tensile plot`.
//!
//! - `trajectory`: the centre of mass seen from above (x to the right, z downward, as seen
//!   looking down the y axis), equal scale, the learning phase (t < t_learn) blue and the CPG
//!   phase red as thesis Figure 38, start and end marked.
//! - `columns`: chosen columns against one, many series grouped (a few coloured, the rest
//!   grey under one legend entry) so that the legend fits.
//!
//! (`outputs.svg`, the controller's commands, is `outputs.rs`.)
//!
//! The learning and CPG phases split the rows: a row with time < t_learn is learning, so the
//! two polylines together have one point per row.

use super::outputs::HIGHLIGHT;
use super::{axis_label, Figure, Marker, Panel, PlotError, Series, Shape, CPG, LEARNING, PALETTE};
use crate::trace::Trace;

pub(super) fn need<'a>(t: &'a Trace, name: &str) -> Result<&'a [f64], PlotError> {
    t.column(name).ok_or_else(|| PlotError::MissingColumn(name.to_string()))
}

/// The first row at or after `t_switch` (the rows count), or `None` when there is no switch.
pub(super) fn split_row(time: &[f64], phase_at: Option<f64>) -> Option<usize> {
    let t = phase_at.filter(|t| t.is_finite())?;
    Some(time.iter().position(|&v| v >= t).unwrap_or(time.len()))
}

/// The top view of the centre of mass.
pub fn trajectory(t: &Trace, phase_at: Option<f64>) -> Result<Figure, PlotError> {
    let (time, x, z) = (need(t, "time")?, need(t, "com.x")?, need(t, "com.z")?);
    let n = x.len();
    let mut series = Vec::new();
    match split_row(time, phase_at) {
        Some(k) if k > 0 && k < n => {
            let tl = phase_at.unwrap_or(0.0);
            series.push(Series::new(
                format!("learning, t < {} s", num(tl)),
                x[..k].to_vec(),
                z[..k].to_vec(),
                LEARNING,
            ));
            series.push(Series::new(format!("CPG, t ≥ {} s", num(tl)), x[k..].to_vec(), z[k..].to_vec(), CPG));
        }
        Some(k) if k >= n => series.push(Series::new("learning (whole run)", x.to_vec(), z.to_vec(), LEARNING)),
        Some(_) => series.push(Series::new("CPG (whole run)", x.to_vec(), z.to_vec(), CPG)),
        None => series.push(Series::new("centre of mass", x.to_vec(), z.to_vec(), LEARNING)),
    }
    for s in &mut series {
        s.width = 2.0;
    }
    let markers = vec![
        Marker {
            label: format!("start, t = {} s", num(time[0])),
            x: x[0],
            y: z[0],
            shape: Shape::Circle,
            color: "#2ca02c".into(),
        },
        Marker {
            label: format!("end, t = {} s", num(time[n - 1])),
            x: x[n - 1],
            y: z[n - 1],
            shape: Shape::Square,
            color: "#000000".into(),
        },
    ];
    let panel = Panel {
        x_label: "x (m)".into(),
        y_label: "z (m)".into(),
        series,
        markers,
        equal_aspect: true,
        y_down: true,
        ..Panel::default()
    };
    Ok(Figure { title: "Centre of mass, seen from above".into(), width: 900, height: 640, panels: vec![panel] })
}

/// How `tensile plot` draws chosen columns.
#[derive(Debug, Clone, Default)]
pub struct ColumnPlot {
    /// The horizontal column.
    pub x: usize,
    /// The vertical columns.
    pub ys: Vec<usize>,
    /// Figure title (default: the trace's columns).
    pub title: Option<String>,
    /// Split at this time: a dashed line when x is time, otherwise each series changes from its
    /// colour (blue for a single series) to red at the first row with time ≥ T.
    pub phase_at: Option<f64>,
    /// Equal scale on both axes.
    pub equal_aspect: bool,
    /// Size in px.
    pub size: (u32, u32),
}

/// A figure of columns of a trace.
pub fn columns(t: &Trace, opts: &ColumnPlot) -> Result<Figure, PlotError> {
    let xname = &t.columns[opts.x];
    let xs = &t.data[opts.x];
    let by_time = xname == "time";
    let split = if by_time { None } else { t.column("time").and_then(|time| split_row(time, opts.phase_at)) };
    // Many series: the first few in colour, the others grey under one legend entry.
    let bright = if opts.ys.len() > PALETTE.len() { HIGHLIGHT } else { opts.ys.len() };
    let mut series: Vec<Series> =
        opts.ys[bright..].iter().map(|&c| Series::faint(t.columns[c].clone(), xs.clone(), t.data[c].clone())).collect();
    for (k, &c) in opts.ys[..bright].iter().enumerate() {
        let color = if opts.ys.len() == 1 { LEARNING } else { PALETTE[k % PALETTE.len()] };
        let ys = &t.data[c];
        match split {
            Some(r) if r > 0 && r < xs.len() => {
                series.push(Series::new(t.columns[c].clone(), xs[..r].to_vec(), ys[..r].to_vec(), color));
                let mut after = Series::new(
                    format!("{} (t ≥ {} s)", t.columns[c], num(opts.phase_at.unwrap_or(0.0))),
                    xs[r..].to_vec(),
                    ys[r..].to_vec(),
                    CPG,
                );
                after.in_legend = k == 0 || opts.ys.len() == 1;
                series.push(after);
            }
            _ => {
                let mut one = Series::new(t.columns[c].clone(), xs.clone(), ys.clone(), color);
                // A single line needs no legend: the axis label names it.
                one.in_legend = opts.ys.len() > 1;
                series.push(one);
            }
        }
    }
    let faint_note = (opts.ys.len() > bright).then(|| format!("{} more", opts.ys.len() - bright));
    // The switch is marked only inside the trace's time span (one far outside would stretch
    // the axis past what a float can hold).
    let span =
        t.column("time").map(|c| c.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v))));
    let inside = |p: f64| span.is_some_and(|(a, b)| p >= a && p <= b);
    let vlines = match (by_time, opts.phase_at) {
        (true, Some(p)) if p.is_finite() && inside(p) => vec![(p, format!("t = {} s", num(p)))],
        _ => vec![],
    };
    let y_label = common_label(t, &opts.ys);
    let title = opts.title.clone().unwrap_or_else(|| {
        let names: Vec<&str> = opts.ys.iter().take(4).map(|&c| t.columns[c].as_str()).collect();
        let more = if opts.ys.len() > 4 { format!(" and {} more", opts.ys.len() - 4) } else { String::new() };
        format!("{}{more} against {xname}", names.join(", "))
    });
    let panel = Panel {
        x_label: axis_label(xname),
        y_label,
        series,
        vlines,
        equal_aspect: opts.equal_aspect,
        faint_note,
        ..Panel::default()
    };
    Ok(Figure { title, width: opts.size.0, height: opts.size.1, panels: vec![panel] })
}

/// The y label: the column's name and unit for one column, else the shared unit.
fn common_label(t: &Trace, ys: &[usize]) -> String {
    if ys.len() == 1 {
        return axis_label(&t.columns[ys[0]]);
    }
    let units: Vec<Option<&str>> = ys.iter().map(|&c| super::unit_of(&t.columns[c])).collect();
    match units.first() {
        Some(Some(u)) if units.iter().all(|v| v == &Some(*u)) => format!("value ({u})"),
        _ => "value".into(),
    }
}

/// A number for a label: `50`, `12.5`.
pub fn num(v: f64) -> String {
    let r = (v * 1000.0).round() / 1000.0 + 0.0;
    format!("{r}")
}
