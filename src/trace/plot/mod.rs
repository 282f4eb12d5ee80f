//! trace/plot: line plots of trace columns as SVG text or PNG bytes.
//!
//! Owns: the figure description (`Figure` of stacked `Panel`s holding `Series` and `Marker`s),
//! its SVG rendering (`svg.rs`: deterministic text, one `<polyline class="series">` point per
//! finite row, coordinates rounded to 0.1 px), PNG rasterisation of that SVG (`png.rs`: resvg
//! with the Ubuntu Light font from the `epaint_default_fonts` crate, so no system font
//! library is used), the units derived from column names (`unit_of`), the standard plots
//! of a `tensile sim` run (`standard.rs`, `outputs.rs`) and the free column plot. Data in, text or bytes out: no files are read or
//! written here.

pub mod outputs;
#[cfg(feature = "png")]
mod png;
pub mod standard;
mod svg;

#[cfg(feature = "png")]
pub use png::to_png;
pub use svg::to_svg;

use thiserror::Error;

/// What can go wrong making a plot (codes E810-E812; the text starts with the code).
#[derive(Debug, Error, PartialEq)]
pub enum PlotError {
    /// A column the plot needs is not in the trace.
    #[error("E810: the trace has no column `{0}`, which this plot needs")]
    MissingColumn(String),
    /// The trace cannot be plotted as asked.
    #[error("E811: {0}")]
    Invalid(String),
    /// Rasterising the SVG failed.
    #[error("E812: rendering the PNG failed: {0}")]
    Render(String),
}

impl PlotError {
    /// E810 a column the plot needs is missing, E811 the trace cannot be plotted as asked,
    /// E812 the PNG could not be rendered.
    pub fn code(&self) -> &'static str {
        match self {
            PlotError::MissingColumn(_) => "E810",
            PlotError::Invalid(_) => "E811",
            PlotError::Render(_) => "E812",
        }
    }
}

/// One line: x and y values (non-finite points are left out).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text (and the `data-name` attribute of its polyline).
    pub label: String,
    /// Horizontal values.
    pub xs: Vec<f64>,
    /// Vertical values (as many as `xs`).
    pub ys: Vec<f64>,
    /// Stroke colour (`#rrggbb`).
    pub color: String,
    /// Stroke width in px.
    pub width: f64,
    /// Whether the legend lists it.
    pub in_legend: bool,
}

impl Series {
    /// A series in this colour, 1.5 px wide, listed in the legend.
    pub fn new(label: impl Into<String>, xs: Vec<f64>, ys: Vec<f64>, color: &str) -> Self {
        Series { label: label.into(), xs, ys, color: color.to_string(), width: 1.5, in_legend: true }
    }

    /// A thin grey series that the legend leaves out (the background of highlighted ones).
    pub fn faint(label: impl Into<String>, xs: Vec<f64>, ys: Vec<f64>) -> Self {
        Series { label: label.into(), xs, ys, color: FAINT.to_string(), width: 0.7, in_legend: false }
    }
}

/// The shape of a marker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A filled circle.
    Circle,
    /// A filled square.
    Square,
}

/// A labelled point (the start and end of a path).
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Legend text.
    pub label: String,
    /// Position in data units.
    pub x: f64,
    /// Position in data units.
    pub y: f64,
    /// Shape.
    pub shape: Shape,
    /// Fill colour.
    pub color: String,
}

/// One set of axes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Text above the axes (may be empty).
    pub title: String,
    /// Horizontal axis label, with its unit.
    pub x_label: String,
    /// Vertical axis label, with its unit.
    pub y_label: String,
    /// The lines, drawn in order (so put faint ones first).
    pub series: Vec<Series>,
    /// Points drawn over the lines.
    pub markers: Vec<Marker>,
    /// Vertical dashed lines at these x values, with a label each.
    pub vlines: Vec<(f64, String)>,
    /// One data unit is as long on both axes (a top view stays true to shape).
    pub equal_aspect: bool,
    /// The vertical axis grows downward (a top view of x, z with y up, seen from above).
    pub y_down: bool,
    /// Legend lines for groups of faint series (text only, grey sample).
    pub faint_note: Option<String>,
    /// A shaded horizontal band with dashed edges (the motor range), listed in the legend.
    pub band: Option<Band>,
}

/// A range of y values drawn as a shaded band with dashed edges (always inside the axes).
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Lower edge in data units.
    pub lo: f64,
    /// Upper edge in data units.
    pub hi: f64,
    /// Legend text.
    pub label: String,
}

/// A picture: a title and panels stacked top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Text at the top.
    pub title: String,
    /// Width in px.
    pub width: u32,
    /// Height in px.
    pub height: u32,
    /// The panels, top to bottom, sharing the height equally.
    pub panels: Vec<Panel>,
}

/// Colours of highlighted series, in order of use.
pub const PALETTE: [&str; 8] = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"];
/// The learning phase (blue, as thesis Figure 38).
pub const LEARNING: &str = "#1f77b4";
/// The CPG phase (red, as thesis Figure 38).
pub const CPG: &str = "#d62728";
/// Series in the background.
pub const FAINT: &str = "#b8b8b8";

/// The unit of a trace column, from its name: `time` s; positions of `com.`, `payload.`, nodes m;
/// velocities m/s; rest lengths, lengths and motor targets m; tensions N; torques N·m.
pub fn unit_of(column: &str) -> Option<&'static str> {
    let base = column.split('[').next().unwrap_or(column).trim();
    let last = base.rsplit('.').next().unwrap_or(base);
    let lower = base.to_lowercase();
    if base == "time" || base == "t" {
        Some("s")
    } else if lower.contains("torque") {
        Some("N·m")
    } else if last == "tension" || last.ends_with("tension") || last == "force" {
        Some("N")
    } else if last.contains("vel") || last.contains("speed") {
        Some("m/s")
    } else if matches!(last, "rest" | "length" | "target" | "height") || is_position(&lower, last) {
        Some("m")
    } else {
        None
    }
}

/// `com.x`, `payload.z`, `node3.y`: a position coordinate.
fn is_position(lower: &str, last: &str) -> bool {
    (lower.starts_with("com.") || lower.starts_with("payload.") || lower.starts_with("node"))
        && matches!(last, "x" | "y" | "z")
}

/// An axis label: the column name with its unit, `com.x (m)`.
pub fn axis_label(column: &str) -> String {
    match unit_of(column) {
        Some(u) => format!("{column} ({u})"),
        None => column.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_from_names() {
        assert_eq!(unit_of("time"), Some("s"));
        assert_eq!(unit_of("com.x"), Some("m"));
        assert_eq!(unit_of("payload.z"), Some("m"));
        assert_eq!(unit_of("node3.y"), Some("m"));
        assert_eq!(unit_of("string7.rest"), Some("m"));
        assert_eq!(unit_of("string35.tension"), Some("N"));
        assert_eq!(unit_of("robot.strings.target[3 0]"), Some("m"));
        assert_eq!(unit_of("robot.inner.length[0 0]"), Some("m"));
        assert_eq!(unit_of("robot.com.heading_vel"), Some("m/s"));
        assert_eq!(unit_of("motor.torque"), Some("N·m"));
        assert_eq!(unit_of("reactive.d[0 0]"), None);
        assert_eq!(unit_of("cpg.ω[1 0]"), None);
        assert_eq!(axis_label("com.z"), "com.z (m)");
        assert_eq!(axis_label("robot.heading[0 0]"), "robot.heading[0 0]");
    }
}
