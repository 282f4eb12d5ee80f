//! trace/plot/outputs: `outputs.svg` of a `tensile sim` run, what the controller commanded over time
//! (as thesis Figure 26 shows its feedback signal).
//!
//! Owns the choice of columns, first that applies:
//! 1. the commanded rest lengths, from whichever string-target port the controller drives
//!    (`robot.strings.target[i 0]` is string i, `robot.inner.target[i 0]` string i,
//!    `robot.outer.target[i 0]` string 12 + i): inner strings 0-11 and outer strings 12-35 in two
//!    panels, three of each highlighted, the rest faint, the motor range shaded when known;
//! 2. the controller's other commands (`robot.*` columns such as `robot.payload.torque`), one
//!    panel per port with its unit;
//! 3. the controller's other recorded variables (`-m`), one panel per variable;
//! 4. a passive run (no controller columns): the plant's rest lengths `stringN.rest` as in 1.
//!
//! Plant columns (`node3.x`, `com.z`, `string5.tension`, ...) are never plotted as commands.

use super::standard::{need, num, split_row};
use super::{unit_of, Band, Figure, Panel, PlotError, Series, PALETTE};
use crate::trace::Trace;

/// Strings 0-11 join the payload to the nodes (inner), 12-35 are the outer strings.
const INNER: usize = 12;
/// Outer strings.
const OUTER: usize = 24;
/// How many series of a group are drawn in colour.
pub const HIGHLIGHT: usize = 3;
/// Most panels of one figure (further ports are named in the title).
const MAX_PANELS: usize = 4;

/// Whether a column comes from the plant (`time`, `com.*`, `payload.*`, `contact.*`, `bodies.*`,
/// `nodeN.*`, `stringN.*`, `strutN.*`) rather than from the controller.
pub fn is_plant_column(name: &str) -> bool {
    if name == "time" {
        return true;
    }
    let root = name.split(['.', '[']).next().unwrap_or(name);
    if matches!(root, "com" | "payload" | "contact" | "bodies") {
        return true;
    }
    ["node", "string", "strut"]
        .iter()
        .any(|p| root.strip_prefix(p).is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit())))
}

/// The element index of a vector column: `[3 0]` or `[3,0]` is 3, `[0 3]` is 3.
fn vector_index(rest: &str) -> Option<usize> {
    let inside = rest.strip_prefix('[')?.strip_suffix(']')?;
    let ij: Vec<usize> =
        inside.split([',', ' ']).filter(|p| !p.is_empty()).map(|p| p.trim().parse().ok()).collect::<Option<_>>()?;
    match ij[..] {
        [i] => Some(i),
        [i, 0] => Some(i),
        [0, j] => Some(j),
        _ => None,
    }
}

/// The string commanded by a string-target column, and the port: `robot.outer.target[2 0]` is
/// string 14 of `robot.outer.target`.
pub fn target_string(name: &str) -> Option<(usize, &'static str)> {
    for (port, first, n) in [
        ("robot.strings.target", 0, INNER + OUTER),
        ("robot.inner.target", 0, INNER),
        ("robot.outer.target", INNER, OUTER),
    ] {
        if let Some(rest) = name.strip_prefix(port) {
            let i = vector_index(rest)?;
            return (i < n).then_some((first + i, port));
        }
    }
    None
}

/// The string of a plant rest-length column `string7.rest`.
fn rest_string(name: &str) -> Option<usize> {
    let digits = name.strip_prefix("string")?.strip_suffix(".rest")?;
    (!digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())).then(|| digits.parse().ok())?
}

/// The port or variable a column belongs to: `robot.payload.torque[0 1]` → `robot.payload.torque`.
fn base(name: &str) -> &str {
    name.split('[').next().unwrap_or(name).trim()
}

/// One line of a panel: its column, legend text and string index.
struct Line {
    col: usize,
    label: String,
    string: Option<usize>,
}

/// The controller's outputs over time (see the module doc). `rest_range` is the motors'
/// `[min_rest, max_rest]`, drawn as a band over rest lengths.
pub fn outputs(t: &Trace, phase_at: Option<f64>, rest_range: Option<(f64, f64)>) -> Result<Figure, PlotError> {
    let time = need(t, "time")?;
    let names = &t.columns;
    let vlines = match split_row(time, phase_at) {
        Some(k) if k > 0 && k < time.len() => {
            let p = phase_at.unwrap_or(0.0);
            vec![(p, format!("CPG from t = {} s", num(p)))]
        }
        _ => vec![],
    };
    let band = rest_range.filter(|r| r.0.is_finite() && r.1.is_finite() && r.0 < r.1).map(|(lo, hi)| Band {
        lo,
        hi,
        label: format!("motor range {}–{} m", num(lo), num(hi)),
    });
    let targets: Vec<(usize, usize, &str)> =
        (0..names.len()).filter_map(|c| target_string(&names[c]).map(|(s, p)| (c, s, p))).collect();
    if !targets.is_empty() {
        let mut ports: Vec<&str> = Vec::new();
        for &(_, _, p) in &targets {
            if !ports.contains(&p) {
                ports.push(p);
            }
        }
        let lines = targets.iter().map(|&(col, s, _)| Line { col, label: format!("string {s}"), string: Some(s) });
        let title = format!("Controller outputs: commanded rest lengths ({})", ports.join(", "));
        return Ok(strings_figure(t, time, lines.collect(), &title, "commanded rest length (m)", vlines, band));
    }
    let controller: Vec<usize> = (0..names.len()).filter(|&c| !is_plant_column(&names[c])).collect();
    let (commands, others): (Vec<usize>, Vec<usize>) =
        controller.iter().partition(|&&c| names[c].starts_with("robot."));
    if !commands.is_empty() {
        // The heading only says which way to go: the actuation comes first.
        let (heading, mut cols): (Vec<usize>, Vec<usize>) =
            commands.iter().partition(|&&c| base(&names[c]) == "robot.heading");
        cols.extend(heading);
        return Ok(by_variable(t, time, &cols, "Controller outputs", vlines));
    }
    if !others.is_empty() {
        return Ok(by_variable(t, time, &others, "Controller variables (no commands recorded)", vlines));
    }
    let rests: Vec<Line> = (0..names.len())
        .filter_map(|col| rest_string(&names[col]).map(|s| Line { col, label: format!("string {s}"), string: Some(s) }))
        .collect();
    if rests.is_empty() {
        return Err(PlotError::Invalid("the trace has neither controller columns nor string rest lengths".into()));
    }
    let title = "Passive run (no controller outputs): string rest lengths";
    Ok(strings_figure(t, time, rests, title, "rest length (m)", vlines, band))
}

/// Inner and outer strings in two panels (one when only one kind is there).
fn strings_figure(
    t: &Trace,
    time: &[f64],
    lines: Vec<Line>,
    title: &str,
    ylabel: &str,
    vlines: Vec<(f64, String)>,
    band: Option<Band>,
) -> Figure {
    let (inner, outer): (Vec<Line>, Vec<Line>) = lines.into_iter().partition(|l| l.string.is_some_and(|s| s < INNER));
    let mut panels = Vec::new();
    for (what, group) in [("inner strings", inner), ("outer strings", outer)] {
        if group.is_empty() {
            continue;
        }
        let first = group.iter().filter_map(|l| l.string).min().unwrap_or(0);
        let last = group.iter().filter_map(|l| l.string).max().unwrap_or(0);
        let mut p = group_panel(t, time, &group, &format!("{what} {first}–{last}"), ylabel, vlines.clone());
        p.band = band.clone();
        panels.push(p);
    }
    Figure { title: title.into(), width: 1000, height: 760, panels }
}

/// One panel per port or variable, in order of first appearance, with its unit.
fn by_variable(t: &Trace, time: &[f64], cols: &[usize], what: &str, vlines: Vec<(f64, String)>) -> Figure {
    let mut groups: Vec<(&str, Vec<Line>)> = Vec::new();
    for &col in cols {
        let name = t.columns[col].as_str();
        let line = Line { col, label: name.to_string(), string: None };
        match groups.iter_mut().find(|g| g.0 == base(name)) {
            Some(g) => g.1.push(line),
            None => groups.push((base(name), vec![line])),
        }
    }
    let shown: Vec<&str> = groups.iter().take(MAX_PANELS).map(|g| g.0).collect();
    let mut title = format!("{what}: {}", shown.join(", "));
    if groups.len() > MAX_PANELS {
        title.push_str(&format!(" (and {} more, see trace.csv)", groups.len() - MAX_PANELS));
    }
    let panels: Vec<Panel> = groups
        .iter()
        .take(MAX_PANELS)
        .map(|(name, lines)| {
            let ylabel = unit_of(name).map_or_else(|| "value".to_string(), |u| format!("value ({u})"));
            group_panel(t, time, lines, name, &ylabel, vlines.clone())
        })
        .collect();
    let height = (160 + 300 * panels.len() as u32).min(1360);
    Figure { title, width: 1000, height, panels }
}

/// One panel over time: all lines in colour when they are few, else the first `HIGHLIGHT`
/// in colour and the others faint under one grey legend entry.
fn group_panel(
    t: &Trace,
    time: &[f64],
    lines: &[Line],
    title: &str,
    ylabel: &str,
    vlines: Vec<(f64, String)>,
) -> Panel {
    let bright = if lines.len() <= PALETTE.len() { lines.len() } else { HIGHLIGHT };
    let mut series: Vec<Series> =
        lines[bright..].iter().map(|l| Series::faint(l.label.clone(), time.to_vec(), t.data[l.col].clone())).collect();
    for (k, l) in lines[..bright].iter().enumerate() {
        series.push(Series::new(l.label.clone(), time.to_vec(), t.data[l.col].clone(), PALETTE[k % PALETTE.len()]));
    }
    let faint = &lines[bright..];
    let faint_note = (!faint.is_empty()).then(|| {
        let strings: Option<Vec<usize>> = faint.iter().map(|l| l.string).collect();
        match strings {
            Some(s) if s.windows(2).all(|w| w[1] == w[0] + 1) => format!("strings {}–{}", s[0], s[s.len() - 1]),
            _ => format!("{} more", faint.len()),
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plant_and_command_columns() {
        for plant in ["string3.rest", "com.x", "time", "node11.z", "string4.dir.x", "strut5.wz", "contact.face"] {
            assert!(is_plant_column(plant), "{plant}");
        }
        for ctrl in ["robot.strings.target[0 0]", "stringy.rest", "reactive.d[0 0]", "nodes.x", "gyro.τ[0 1]"] {
            assert!(!is_plant_column(ctrl), "{ctrl}");
        }
        assert_eq!(target_string("robot.strings.target[13,0]"), Some((13, "robot.strings.target")));
        assert_eq!(target_string("robot.inner.target[11 0]"), Some((11, "robot.inner.target")));
        assert_eq!(target_string("robot.outer.target[2 0]"), Some((14, "robot.outer.target")));
        assert_eq!(target_string("robot.outer.target[24 0]"), None);
        assert_eq!(target_string("robot.payload.torque[0 0]"), None);
        assert_eq!(rest_string("string35.rest"), Some(35));
        assert_eq!(rest_string("string35.rest_rate"), None);
        assert_eq!(base("robot.payload.torque[0 1]"), "robot.payload.torque");
    }
}
