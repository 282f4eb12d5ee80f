//! trace/plot/standard: the figures made from a trace: the two standard plots of a `tensile sim`
//! run and the free column plot of `tensile plot`.
//!
//! - `trajectory`: the centre of mass seen from above (x to the right, z downward, as seen
//!   looking down the y axis), equal scale, the learning phase (t < t_learn) blue and the CPG
//!   phase red as thesis Figure 38, start and end marked.
//! - `outputs`: the controller's commanded rest lengths (`robot.strings.target`) over time, as
//!   thesis Figure 26 shows its feedback signal: inner strings 0-11 and outer strings 12-35 in
//!   two panels, three strings of each highlighted, the rest faint. A controller without
//!   string targets gets its other recorded variables; a passive run (no controller columns)
//!   gets the plant's string rest lengths.
//!
//! The learning and CPG phases split the rows: a row with time < t_learn is learning, so the
//! two polylines together have one point per row.

use super::{axis_label, Figure, Marker, Panel, PlotError, Series, Shape, CPG, LEARNING, PALETTE};
use crate::trace::table::Table;

/// Strings 0-11 join the payload to the nodes (inner), 12-35 are the outer strings.
const INNER: usize = 12;
/// How many series of a group are drawn in colour.
const HIGHLIGHT: usize = 3;

fn need<'a>(t: &'a Table, name: &str) -> Result<&'a [f64], PlotError> {
    t.column(name).ok_or_else(|| PlotError::MissingColumn(name.to_string()))
}

/// The first row at or after `t_switch` (the rows count), or `None` when there is no switch.
fn split_row(time: &[f64], phase_at: Option<f64>) -> Option<usize> {
    let t = phase_at.filter(|t| t.is_finite())?;
    Some(time.iter().position(|&v| v >= t).unwrap_or(time.len()))
}

/// The top view of the centre of mass.
pub fn trajectory(t: &Table, phase_at: Option<f64>) -> Result<Figure, PlotError> {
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

/// Whether a column comes from the plant rather than from the controller.
pub fn is_plant_column(name: &str) -> bool {
    if name == "time" || name.starts_with("com.") || name.starts_with("payload.") {
        return true;
    }
    let Some(rest) = name.strip_prefix("string") else { return false };
    let digits = rest.chars().take_while(char::is_ascii_digit).count();
    digits > 0 && matches!(&rest[digits..], ".rest" | ".tension")
}

/// The string index of `robot.strings.target[7 0]` or `string7.rest`.
fn string_index(name: &str) -> Option<usize> {
    if let Some(i) = name.strip_prefix("robot.strings.target[") {
        return i.split([',', ' ', ']']).next()?.trim().parse().ok();
    }
    let rest = name.strip_prefix("string")?;
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    digits.parse().ok()
}

/// The controller's outputs over time (see the module doc).
pub fn outputs(t: &Table, phase_at: Option<f64>) -> Result<Figure, PlotError> {
    let time = need(t, "time")?;
    let targets: Vec<usize> =
        (0..t.columns.len()).filter(|&i| t.columns[i].starts_with("robot.strings.target[")).collect();
    let rests: Vec<usize> =
        (0..t.columns.len()).filter(|&i| is_plant_column(&t.columns[i]) && t.columns[i].ends_with(".rest")).collect();
    let others: Vec<usize> = (0..t.columns.len()).filter(|&i| !is_plant_column(&t.columns[i])).collect();
    let vlines = match split_row(time, phase_at) {
        Some(k) if k > 0 && k < time.len() => {
            vec![(phase_at.unwrap_or(0.0), format!("CPG from t = {} s", num(phase_at.unwrap_or(0.0))))]
        }
        _ => vec![],
    };
    let (title, ylabel, cols) = if !targets.is_empty() {
        ("Controller outputs: commanded rest lengths (robot.strings.target)", "commanded rest length (m)", targets)
    } else if !others.is_empty() {
        let panel = group_panel(t, time, &others, "", "value", None, vlines);
        return Ok(Figure { title: "Controller variables".into(), width: 1000, height: 560, panels: vec![panel] });
    } else if !rests.is_empty() {
        ("Passive run (no controller outputs): string rest lengths", "rest length (m)", rests)
    } else {
        return Err(PlotError::Invalid("the trace has neither controller columns nor string rest lengths".into()));
    };
    let by_index = |inner: bool| -> Vec<usize> {
        cols.iter().copied().filter(|&c| string_index(&t.columns[c]).is_some_and(|i| (i < INNER) == inner)).collect()
    };
    let (inner, outer) = (by_index(true), by_index(false));
    let panels = if inner.is_empty() || outer.is_empty() {
        vec![group_panel(t, time, &cols, "", ylabel, Some("strings"), vlines)]
    } else {
        vec![
            group_panel(
                t,
                time,
                &inner,
                &group_title("inner strings", &inner, t),
                ylabel,
                Some("strings"),
                vlines.clone(),
            ),
            group_panel(t, time, &outer, &group_title("outer strings", &outer, t), ylabel, Some("strings"), vlines),
        ]
    };
    Ok(Figure { title: title.into(), width: 1000, height: 760, panels })
}

fn group_title(what: &str, cols: &[usize], t: &Table) -> String {
    let first = cols.first().and_then(|&c| string_index(&t.columns[c])).unwrap_or(0);
    let last = cols.last().and_then(|&c| string_index(&t.columns[c])).unwrap_or(0);
    format!("{what} {first}–{last}")
}

/// One panel over time: the first `HIGHLIGHT` columns in colour, the others faint.
fn group_panel(
    t: &Table,
    time: &[f64],
    cols: &[usize],
    title: &str,
    ylabel: &str,
    strings: Option<&str>,
    vlines: Vec<(f64, String)>,
) -> Panel {
    let label = |c: usize| match (strings, string_index(&t.columns[c])) {
        (Some(_), Some(i)) => format!("string {i}"),
        _ => t.columns[c].clone(),
    };
    let bright = if cols.len() <= PALETTE.len() { cols.len() } else { HIGHLIGHT };
    let mut series: Vec<Series> =
        cols[bright..].iter().map(|&c| Series::faint(label(c), time.to_vec(), t.data[c].clone())).collect();
    for (k, &c) in cols[..bright].iter().enumerate() {
        series.push(Series::new(label(c), time.to_vec(), t.data[c].clone(), PALETTE[k % PALETTE.len()]));
    }
    let faint_note =
        (cols.len() > bright).then(|| match (strings, cols.get(bright).map(|&c| string_index(&t.columns[c]))) {
            (Some(_), Some(Some(first))) => {
                let last = string_index(&t.columns[cols[cols.len() - 1]]).unwrap_or(first);
                format!("strings {first}–{last}")
            }
            _ => format!("{} more", cols.len() - bright),
        });
    Panel {
        title: title.into(),
        x_label: "time (s)".into(),
        y_label: ylabel.into(),
        series,
        vlines,
        faint_note,
        ..Panel::default()
    }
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
pub fn columns(t: &Table, opts: &ColumnPlot) -> Result<Figure, PlotError> {
    let xname = &t.columns[opts.x];
    let xs = &t.data[opts.x];
    let by_time = xname == "time";
    let split = if by_time { None } else { t.column("time").and_then(|time| split_row(time, opts.phase_at)) };
    let mut series = Vec::new();
    for (k, &c) in opts.ys.iter().enumerate() {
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
            _ => series.push(Series::new(t.columns[c].clone(), xs.clone(), ys.clone(), color)),
        }
    }
    if opts.ys.len() > 2 * PALETTE.len() {
        for s in &mut series {
            s.width = 1.0;
        }
    }
    let vlines = match (by_time, opts.phase_at) {
        (true, Some(p)) if p.is_finite() => vec![(p, format!("t = {} s", num(p)))],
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
        ..Panel::default()
    };
    Ok(Figure { title, width: opts.size.0, height: opts.size.1, panels: vec![panel] })
}

/// The y label: the column's name and unit for one column, else the shared unit.
fn common_label(t: &Table, ys: &[usize]) -> String {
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
fn num(v: f64) -> String {
    let r = (v * 1000.0).round() / 1000.0 + 0.0;
    format!("{r}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plant_and_string_columns() {
        assert!(is_plant_column("string3.rest") && is_plant_column("com.x") && is_plant_column("time"));
        assert!(!is_plant_column("robot.strings.target[0 0]") && !is_plant_column("stringy.rest"));
        assert_eq!(string_index("robot.strings.target[13,0]"), Some(13));
        assert_eq!(string_index("string35.tension"), Some(35));
        assert_eq!(split_row(&[0.0, 0.5, 1.0, 1.5], Some(1.0)), Some(2));
        assert_eq!(split_row(&[0.0, 0.5], None), None);
    }
}
