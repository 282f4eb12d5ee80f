//! trace/plot/svg: a `Figure` as SVG text.
//!
//! Layout per panel: the axes (`<rect class="plot-area">`), tick labels (`<text class="xtick">`
//! at the tick's x, `<text class="ytick">` at the tick's y, so a reader can recover the data to
//! pixel map), one `<polyline class="series">` per series with one point per finite (x, y)
//! pair, rounded to 0.1 px, markers, dashed vertical lines, a shaded band (`<rect
//! class="band">` between two `<line class="band-edge">`), and a legend right of the axes that
//! never leaves its panel (labels cut to `LABEL_MAX` characters, surplus rows folded into one).

use super::{Band, Figure, Panel, Series, Shape, FAINT};
use std::fmt::Write;

const TITLE_H: f64 = 34.0;
const PANEL_TITLE_H: f64 = 20.0;
const LEFT: f64 = 74.0;
const BOTTOM: f64 = 46.0;
const TOP: f64 = 10.0;
/// Legend row height, px.
const ROW: f64 = 18.0;
/// Longest legend label, characters (longer ones end in `…`).
const LABEL_MAX: usize = 30;
/// Width of a legend character at 12 px, generous (DejaVu Sans; Ubuntu Light is narrower).
const CHAR_W: f64 = 7.2;
/// Band fill and edge colour.
const BAND: &str = "#2ca02c";

/// The SVG text of a figure (the same figure gives the same bytes).
pub fn to_svg(fig: &Figure) -> String {
    let (w, h) = (fig.width.max(200) as f64, fig.height.max(150) as f64);
    let mut s = String::with_capacity(64 * 1024);
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
         font-family=\"sans-serif\" font-size=\"12\">"
    );
    let _ = writeln!(s, "<rect width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>");
    let mut y0 = 0.0;
    if !fig.title.is_empty() {
        let _ = writeln!(
            s,
            "<text class=\"title\" x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"16\">{}</text>",
            px(w / 2.0),
            esc(&fig.title)
        );
        y0 = TITLE_H;
    }
    let n = fig.panels.len().max(1) as f64;
    let ph = (h - y0) / n;
    // One legend width for all panels, so their time axes line up.
    let legend_w = fig.panels.iter().map(legend_width).fold(0.0, f64::max);
    for (i, p) in fig.panels.iter().enumerate() {
        panel(&mut s, p, i, (y0 + i as f64 * ph, ph), w, legend_w);
    }
    s.push_str("</svg>\n");
    s
}

/// The data-to-pixel map of one panel.
struct Axes {
    ax: f64,
    ay: f64,
    aw: f64,
    ah: f64,
    x: (f64, f64),
    y: (f64, f64),
    y_down: bool,
}

/// Where `v` lies in the range `r`, 0 at its start and 1 at its end. Computed on halves, so a
/// range from -1e308 to 1e308 (whose width overflows) still maps every finite value.
fn fraction(v: f64, r: (f64, f64)) -> f64 {
    (v / 2.0 - r.0 / 2.0) / (r.1 / 2.0 - r.0 / 2.0)
}

/// Half the width of a range (finite for any finite ends).
fn half_width(r: (f64, f64)) -> f64 {
    r.1 / 2.0 - r.0 / 2.0
}

impl Axes {
    fn px_x(&self, v: f64) -> f64 {
        self.ax + fraction(v, self.x) * self.aw
    }
    fn px_y(&self, v: f64) -> f64 {
        let f = fraction(v, self.y);
        if self.y_down {
            self.ay + f * self.ah
        } else {
            self.ay + self.ah - f * self.ah
        }
    }
}

fn panel(s: &mut String, p: &Panel, index: usize, (top, height): (f64, f64), width: f64, legend_w: f64) {
    let title_h = if p.title.is_empty() { 0.0 } else { PANEL_TITLE_H };
    let (ax, ay) = (LEFT, top + TOP + title_h);
    let aw = (width - LEFT - legend_w).max(40.0);
    let ah = (height - TOP - title_h - BOTTOM).max(40.0);
    let (x, y) = ranges(p, aw, ah);
    let a = Axes { ax, ay, aw, ah, x, y, y_down: p.y_down };
    let _ = writeln!(s, "<g class=\"panel\">");
    if !p.title.is_empty() {
        let _ = writeln!(
            s,
            "<text class=\"panel-title\" x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"13\">{}</text>",
            px(ax + aw / 2.0),
            px(top + TOP + 12.0),
            esc(&p.title)
        );
    }
    grid(s, &a, p);
    let _ = writeln!(
        s,
        "<clipPath id=\"area{index}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>",
        px(ax),
        px(ay),
        px(aw),
        px(ah)
    );
    let _ = writeln!(s, "<g clip-path=\"url(#area{index})\">");
    if let Some(b) = &p.band {
        band(s, &a, b);
    }
    for se in &p.series {
        polyline(s, &a, se);
    }
    for (v, label) in p.vlines.iter().filter(|v| v.0.is_finite()) {
        let x = px(a.px_x(*v));
        let _ = writeln!(
            s,
            "<line class=\"vline\" x1=\"{x}\" y1=\"{}\" x2=\"{x}\" y2=\"{}\" stroke=\"#444444\" stroke-width=\"1\" \
             stroke-dasharray=\"5 4\"/>",
            px(ay),
            px(ay + ah)
        );
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" font-size=\"11\" fill=\"#444444\">{}</text>",
            px(a.px_x(*v) + 4.0),
            px(ay + 13.0),
            esc(label)
        );
    }
    s.push_str("</g>\n");
    for m in p.markers.iter().filter(|m| m.x.is_finite() && m.y.is_finite()) {
        marker(s, a.px_x(m.x), a.px_y(m.y), m.shape, &m.color, "marker");
    }
    let _ = writeln!(
        s,
        "<rect class=\"plot-area\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#333333\"/>",
        px(ax),
        px(ay),
        px(aw),
        px(ah)
    );
    legend(s, p, ax + aw + 14.0, ay + 6.0, ah - 6.0);
    s.push_str("</g>\n");
}

/// The band: a light fill and dashed edges at its two values.
fn band(s: &mut String, a: &Axes, b: &Band) {
    let (y_lo, y_hi) = (a.px_y(b.lo), a.px_y(b.hi));
    let _ = writeln!(
        s,
        "<rect class=\"band\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{BAND}\" fill-opacity=\"0.08\"/>",
        px(a.ax),
        px(y_lo.min(y_hi)),
        px(a.aw),
        px((y_lo - y_hi).abs())
    );
    for (v, y) in [(b.lo, y_lo), (b.hi, y_hi)] {
        let _ = writeln!(
            s,
            "<line class=\"band-edge\" data-value=\"{v}\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{BAND}\" \
             stroke-width=\"1.2\" stroke-dasharray=\"6 3\"/>",
            px(a.ax),
            px(y),
            px(a.ax + a.aw),
            px(y)
        );
    }
}

/// The axis ranges: the data padded by 3 %, widened on one axis for an equal aspect.
fn ranges(p: &Panel, aw: f64, ah: f64) -> ((f64, f64), (f64, f64)) {
    let mut xs: Vec<f64> = Vec::new();
    let mut ys: Vec<f64> = Vec::new();
    for se in &p.series {
        for (x, y) in se.xs.iter().zip(&se.ys) {
            if x.is_finite() && y.is_finite() {
                xs.push(*x);
                ys.push(*y);
            }
        }
    }
    for m in &p.markers {
        xs.push(m.x);
        ys.push(m.y);
    }
    xs.extend(p.vlines.iter().map(|v| v.0));
    ys.extend(p.band.iter().flat_map(|b| [b.lo, b.hi]));
    let mut x = padded(&xs);
    let mut y = padded(&ys);
    if p.equal_aspect {
        // Pixels per data unit, and the half widths that give both axes that scale.
        let scale = (aw / half_width(x)).min(ah / half_width(y));
        x = centred(x, aw / scale);
        y = centred(y, ah / scale);
    }
    (x, y)
}

fn padded(vs: &[f64]) -> (f64, f64) {
    let lo = vs.iter().copied().filter(|v| v.is_finite()).fold(f64::INFINITY, f64::min);
    let hi = vs.iter().copied().filter(|v| v.is_finite()).fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * lo.abs().max(1.0) {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return ((lo - d).max(-f64::MAX), (hi + d).min(f64::MAX));
    }
    let pad = half_width((lo, hi)) * 0.06;
    ((lo - pad).max(-f64::MAX), (hi + pad).min(f64::MAX))
}

/// The range of half width `half` around the middle of `r` (kept finite).
fn centred(r: (f64, f64), half: f64) -> (f64, f64) {
    let mid = r.0 / 2.0 + r.1 / 2.0;
    ((mid - half).max(-f64::MAX), (mid + half).min(f64::MAX))
}

/// Round tick values (1, 2 or 5 times a power of ten) inside the range, and their decimals.
fn ticks(lo: f64, hi: f64, pixels: f64) -> (Vec<f64>, usize) {
    let target = (pixels / 80.0).clamp(2.0, 10.0);
    let raw = half_width((lo, hi)) / target * 2.0;
    let mag = libm::pow(10.0, libm::floor(libm::log10(raw)));
    let norm = raw / mag;
    let step = mag
        * if norm < 1.5 {
            1.0
        } else if norm < 3.0 {
            2.0
        } else if norm < 7.0 {
            5.0
        } else {
            10.0
        };
    if !(step.is_finite() && step > 0.0) {
        return (Vec::new(), 0);
    }
    let decimals = (-libm::floor(libm::log10(step) + 1e-9)).max(0.0) as usize;
    let first = libm::ceil(lo / step - 1e-9);
    let mut out = Vec::new();
    let mut k = first;
    while out.len() < 50 {
        let v = k * step;
        // Near ±f64::MAX the next tick can overflow: stop at the last finite one.
        if !(v.is_finite() && v <= hi + step * 1e-9) {
            break;
        }
        out.push(v);
        k += 1.0;
    }
    (out, decimals)
}

fn tick_text(v: f64, decimals: usize) -> String {
    if v.abs() >= 1e15 {
        return format!("{v:e}");
    }
    let t = format!("{:.*}", decimals, v);
    if t.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        t.trim_start_matches('-').to_string()
    } else {
        t
    }
}

fn grid(s: &mut String, a: &Axes, p: &Panel) {
    let (xt, xd) = ticks(a.x.0, a.x.1, a.aw);
    for v in xt {
        let x = px(a.px_x(v));
        let _ = writeln!(
            s,
            "<line x1=\"{x}\" y1=\"{}\" x2=\"{x}\" y2=\"{}\" stroke=\"#e6e6e6\"/>\
             <text class=\"xtick\" x=\"{x}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            px(a.ay),
            px(a.ay + a.ah),
            px(a.ay + a.ah + 16.0),
            tick_text(v, xd)
        );
    }
    let (yt, yd) = ticks(a.y.0, a.y.1, a.ah);
    for v in yt {
        let y = px(a.px_y(v));
        let _ = writeln!(
            s,
            "<line x1=\"{}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"#e6e6e6\"/>\
             <text class=\"ytick\" x=\"{}\" y=\"{y}\" text-anchor=\"end\" dominant-baseline=\"middle\">{}</text>",
            px(a.ax),
            px(a.ax + a.aw),
            px(a.ax - 6.0),
            tick_text(v, yd)
        );
    }
    let _ = writeln!(
        s,
        "<text class=\"xlabel\" x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"13\">{}</text>",
        px(a.ax + a.aw / 2.0),
        px(a.ay + a.ah + 36.0),
        esc(&p.x_label)
    );
    let _ = writeln!(
        s,
        "<text class=\"ylabel\" transform=\"translate(18 {}) rotate(-90)\" text-anchor=\"middle\" \
         font-size=\"13\">{}</text>",
        px(a.ay + a.ah / 2.0),
        esc(&p.y_label)
    );
}

fn polyline(s: &mut String, a: &Axes, se: &Series) {
    let _ = write!(
        s,
        "<polyline class=\"series\" data-name=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" \
         stroke-linejoin=\"round\" points=\"",
        esc(&se.label),
        se.color,
        se.width
    );
    let mut first = true;
    for (x, y) in se.xs.iter().zip(&se.ys) {
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        if !first {
            s.push(' ');
        }
        first = false;
        let _ = write!(s, "{},{}", px(a.px_x(*x)), px(a.px_y(*y)));
    }
    s.push_str("\"/>\n");
}

fn marker(s: &mut String, x: f64, y: f64, shape: Shape, color: &str, class: &str) {
    let _ = match shape {
        Shape::Circle => writeln!(
            s,
            "<circle class=\"{class}\" cx=\"{}\" cy=\"{}\" r=\"5\" fill=\"{color}\" stroke=\"#000000\"/>",
            px(x),
            px(y)
        ),
        Shape::Square => writeln!(
            s,
            "<rect class=\"{class}\" x=\"{}\" y=\"{}\" width=\"9\" height=\"9\" fill=\"{color}\" stroke=\"#000000\"/>",
            px(x - 4.5),
            px(y - 4.5)
        ),
    };
}

/// One legend row.
enum Entry<'a> {
    Line(&'a str, &'a str, f64),
    Band(&'a str),
    Marker(&'a super::Marker),
}

fn legend_entries(p: &Panel) -> Vec<Entry<'_>> {
    let mut out: Vec<Entry> =
        p.series.iter().filter(|s| s.in_legend).map(|s| Entry::Line(&s.label, &s.color, s.width.max(2.0))).collect();
    out.extend(p.faint_note.iter().map(|n| Entry::Line(n, FAINT, 1.5)));
    out.extend(p.band.iter().map(|b| Entry::Band(&b.label)));
    out.extend(p.markers.iter().map(Entry::Marker));
    out
}

fn entry_label<'a>(e: &Entry<'a>) -> &'a str {
    match e {
        Entry::Line(l, ..) | Entry::Band(l) => l,
        Entry::Marker(m) => &m.label,
    }
}

/// A label cut to `LABEL_MAX` characters.
fn fit(label: &str) -> String {
    if label.chars().count() <= LABEL_MAX {
        label.to_string()
    } else {
        label.chars().take(LABEL_MAX - 1).chain(['…']).collect()
    }
}

fn legend_width(p: &Panel) -> f64 {
    let entries = legend_entries(p);
    if entries.is_empty() {
        return 24.0;
    }
    let longest = entries.iter().map(|e| entry_label(e).chars().count().min(LABEL_MAX)).max().unwrap_or(0);
    (longest as f64 * CHAR_W + 52.0).clamp(90.0, LABEL_MAX as f64 * CHAR_W + 52.0)
}

/// The legend from (x, y) down, at most `height` px tall: rows that do not fit become one
/// `… and N more` row.
fn legend(s: &mut String, p: &Panel, x: f64, y: f64, height: f64) {
    let entries = legend_entries(p);
    let fits = ((height / ROW).floor() as usize).max(1);
    let shown = if entries.len() > fits { fits - 1 } else { entries.len() };
    let text = |s: &mut String, label: &str, row: usize| {
        let ly = y + row as f64 * ROW;
        let _ = writeln!(
            s,
            "<text class=\"legend\" x=\"{}\" y=\"{}\" dominant-baseline=\"middle\">{}</text>",
            px(x + 30.0),
            px(ly),
            esc(&fit(label))
        );
        ly
    };
    for (row, e) in entries[..shown].iter().enumerate() {
        let ly = text(s, entry_label(e), row);
        match e {
            Entry::Line(_, color, width) => legend_line(s, x, ly, color, *width),
            Entry::Band(_) => {
                let _ = writeln!(
                    s,
                    "<rect x=\"{}\" y=\"{}\" width=\"22\" height=\"10\" fill=\"{BAND}\" fill-opacity=\"0.15\" \
                     stroke=\"{BAND}\" stroke-dasharray=\"4 2\"/>",
                    px(x),
                    px(ly - 5.0)
                );
            }
            Entry::Marker(m) => marker(s, x + 11.0, ly, m.shape, &m.color, "legend-marker"),
        }
    }
    if shown < entries.len() {
        text(s, &format!("… and {} more", entries.len() - shown), shown);
    }
}

fn legend_line(s: &mut String, x: f64, y: f64, color: &str, width: f64) {
    let _ = writeln!(
        s,
        "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{color}\" stroke-width=\"{width}\"/>",
        px(x),
        px(y),
        px(x + 22.0),
        px(y)
    );
}

/// A pixel coordinate rounded to 0.1 px, without a trailing `.0`.
fn px(v: f64) -> String {
    let r = (v * 10.0).round() / 10.0 + 0.0;
    if r.fract() == 0.0 {
        format!("{}", r as i64)
    } else {
        format!("{r:.1}")
    }
}

/// XML text escaping.
fn esc(t: &str) -> String {
    t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round() {
        let (t, d) = ticks(-0.03, 1.03, 400.0);
        assert_eq!(t, vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]);
        assert_eq!(d, 1);
        assert_eq!(tick_text(-0.0001, 1), "0.0");
        assert_eq!(px(12.345), "12.3");
        assert_eq!(px(-0.04), "0");
    }

    #[test]
    fn extreme_values_map_to_finite_pixels() {
        for (lo, hi) in [(-1e308, 1e308), (-f64::MAX, f64::MAX), (1.7e308, 1.7e308), (5e-324, 1e-323), (0.0, 1e308)] {
            for equal_aspect in [false, true] {
                let se = Series::new("y", vec![lo, hi, 0.0], vec![hi, lo, 1.0], "#000000");
                let p = Panel { series: vec![se], equal_aspect, ..Default::default() };
                let (x, y) = ranges(&p, 600.0, 400.0);
                assert!(x.0.is_finite() && x.1.is_finite() && x.0 < x.1, "{lo} {hi}: {x:?}");
                assert!(y.0.is_finite() && y.1.is_finite() && y.0 < y.1, "{lo} {hi}: {y:?}");
                let fig = Figure { title: String::new(), width: 600, height: 400, panels: vec![p] };
                let svg = to_svg(&fig);
                assert!(!svg.contains("NaN") && !svg.contains("inf"), "{lo} {hi}: {svg}");
            }
        }
    }
}
