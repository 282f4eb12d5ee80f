//! Diagnostics: coded, located messages, and their rendering.
//!
//! Owns: the [`Diagnostic`] type every phase reports in, and the one place that turns it into
//! text (through ariadne). Library code never prints; the CLI calls [`render`].
//!
//! Code ranges: E1xx syntax, E2xx model (names, templates, generators, includes), E3xx compile
//! (loops, arity, shapes), E4xx runtime (non-finite values), E5xx plant and model files,
//! E6xx coupling and binding, E7xx golden tests.

use crate::source::{SourceMap, Span};
use std::fmt::Write as _;

/// How bad a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// Stops the run.
    Error,
    /// Reported, the run goes on.
    Warning,
}

/// A labelled place in the source.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    /// Where.
    pub span: Span,
    /// What to say there (may be empty).
    pub message: String,
}

/// One coded message with its places.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// Stable code such as `E201`.
    pub code: &'static str,
    /// Error or warning.
    pub severity: Severity,
    /// One-line summary.
    pub message: String,
    /// The main place (first) and secondary places.
    pub labels: Vec<Label>,
    /// A hint on how to fix it.
    pub hint: Option<String>,
    /// Further notes.
    pub notes: Vec<String>,
}

impl Diagnostic {
    /// An error with a code, a message and its main place.
    pub fn error(code: &'static str, message: impl Into<String>, span: Span) -> Self {
        Diagnostic {
            code,
            severity: Severity::Error,
            message: message.into(),
            labels: vec![Label { span, message: String::new() }],
            hint: None,
            notes: Vec::new(),
        }
    }

    /// Sets the main label's text.
    pub fn label(mut self, text: impl Into<String>) -> Self {
        if let Some(l) = self.labels.first_mut() {
            l.message = text.into();
        }
        self
    }

    /// Adds a secondary place.
    pub fn with_label(mut self, span: Span, text: impl Into<String>) -> Self {
        self.labels.push(Label { span, message: text.into() });
        self
    }

    /// Sets the hint.
    pub fn hint(mut self, text: impl Into<String>) -> Self {
        self.hint = Some(text.into());
        self
    }

    /// Adds a note.
    pub fn note(mut self, text: impl Into<String>) -> Self {
        self.notes.push(text.into());
        self
    }

    /// The main span.
    pub fn span(&self) -> Span {
        self.labels.first().map(|l| l.span).unwrap_or(Span::DUMMY)
    }
}

impl Diagnostic {
    /// A file that could not be read, located at `at` (the `include` that names it, say) or,
    /// for bad UTF-8, at its first invalid byte.
    pub fn read(err: &crate::source::ReadError, at: Span) -> Diagnostic {
        use crate::source::ReadError;
        let d = Diagnostic::error(err.code(), err.to_string(), err.span().unwrap_or(at));
        match err {
            ReadError::NotRegular { .. } => d.hint("tensile reads only regular files (no FIFOs, devices or folders)"),
            ReadError::TooLarge { .. } => d.hint("is this the file you meant?"),
            ReadError::NotUtf8 { .. } => d.label("invalid UTF-8 here").hint("save the file as UTF-8"),
            ReadError::Io { .. } => d,
        }
    }
}

/// A list of diagnostics as an error value.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{} error(s), first: {}", .0.len(), .0.first().map(|d| d.message.as_str()).unwrap_or(""))]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl From<Diagnostic> for Diagnostics {
    fn from(d: Diagnostic) -> Self {
        Diagnostics(vec![d])
    }
}

/// Suggests up to three names from `candidates` close to `name` (Jaro-Winkler), for hints.
pub fn nearest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    let mut scored: Vec<(f64, &str)> =
        candidates.into_iter().map(|c| (strsim::jaro_winkler(name, c), c)).filter(|(s, _)| *s > 0.75).collect();
    scored.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap_or(std::cmp::Ordering::Equal).then(a.1.cmp(b.1)));
    scored.dedup_by(|a, b| a.1 == b.1);
    scored.into_iter().take(3).map(|(_, c)| c.to_string()).collect()
}

/// A hint "did you mean ...?" or None.
pub fn did_you_mean<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<String> {
    let near = nearest(name, candidates);
    if near.is_empty() {
        None
    } else {
        Some(format!("did you mean {}?", near.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")))
    }
}

/// Renders diagnostics as text: `error[E201]: ...`, `--> file:line:col`, the source line with
/// an underline, then hint and notes. `color` turns ANSI colours on.
///
/// At most [`MAX_RENDERED`] are drawn with their source; the rest are counted in one line
/// (a file with thousands of the same mistake would otherwise print gigabytes).
pub fn render(map: &SourceMap, diags: &[Diagnostic], color: bool) -> String {
    let mut out = String::new();
    for d in diags.iter().take(MAX_RENDERED) {
        render_one(map, d, color, &mut out);
    }
    if diags.len() > MAX_RENDERED {
        let _ = writeln!(
            out,
            "note: {} more diagnostic(s) not shown; fix the ones above first",
            diags.len() - MAX_RENDERED
        );
    }
    out
}

/// The most diagnostics [`render`] draws.
pub const MAX_RENDERED: usize = 50;

fn render_one(map: &SourceMap, d: &Diagnostic, color: bool, out: &mut String) {
    use ariadne::{Config, Label as ALabel, Report, ReportKind, Source};
    let kind = match d.severity {
        Severity::Error => ReportKind::Error,
        Severity::Warning => ReportKind::Warning,
    };
    let main = d.span();
    let Some(file) = map.file(main.file) else {
        let _ = writeln!(out, "{}[{}]: {}", kind_word(d.severity), d.code, d.message);
        push_tail(d, out);
        return;
    };
    let name = file.name.clone();
    let text = &file.text;
    let char_span = |s: Span| -> std::ops::Range<usize> {
        let a = byte_to_char(text, s.start as usize);
        let b = byte_to_char(text, (s.end as usize).max(s.start as usize + 1).min(text.len().max(1)));
        a..b.max(a + 1)
    };
    let mut report = Report::build(kind, (name.clone(), char_span(main)))
        .with_code(d.code)
        .with_message(&d.message)
        .with_config(Config::default().with_color(color).with_index_type(ariadne::IndexType::Char));
    for l in d.labels.iter().filter(|l| l.span.file == main.file) {
        report = report.with_label(ALabel::new((name.clone(), char_span(l.span))).with_message(&l.message));
    }
    if let Some(h) = &d.hint {
        report = report.with_help(h);
    }
    for n in &d.notes {
        report = report.with_note(n);
    }
    for l in d.labels.iter().filter(|l| l.span.file != main.file) {
        report = report.with_note(format!("{}: {}", map.location(l.span), l.message));
    }
    let mut buf = Vec::new();
    let _ = report.finish().write((name, Source::from(text.as_str())), &mut buf);
    out.push_str(&String::from_utf8_lossy(&buf));
}

fn kind_word(s: Severity) -> &'static str {
    match s {
        Severity::Error => "error",
        Severity::Warning => "warning",
    }
}

fn push_tail(d: &Diagnostic, out: &mut String) {
    if let Some(h) = &d.hint {
        let _ = writeln!(out, "  help: {h}");
    }
    for n in &d.notes {
        let _ = writeln!(out, "  note: {n}");
    }
}

fn byte_to_char(text: &str, byte: usize) -> usize {
    let b = byte.min(text.len());
    let mut b2 = b;
    while b2 > 0 && !text.is_char_boundary(b2) {
        b2 -= 1;
    }
    text[..b2].chars().count()
}
