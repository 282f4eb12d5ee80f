//! session: a run as a library value.
//!
//! Owns everything that makes a robot run or a network run out of the phases below it, with
//! no command line, no printing and no process globals:
//! - [`SimSpec`] (`spec`): what a robot run needs, from explicit values and/or a
//!   [`Scenario`] file (`scenario`), with an [`Overlay`] of explicit values on top;
//! - [`Session`] (`run`): the run itself: `new`, `step`, `run_for`, `value`, `finish` into an
//!   [`Outcome`] (trace, summary, failure); a [`Controller`] (`controller`) loaded and compiled
//!   once serves any number of sessions;
//! - [`OutputDir`] (`output`): an output folder whose tensile files are replaced whole, and
//!   [`Manifest`] (`manifest`): what a folder was made from;
//! - `golden`: golden traces and Codyn `##` annotations (judged in `annotations`); `select`: variable selectors;
//!   `simulate`: plain networks over a time range; `data`: where shipped files are found.
//!
//! Every error is a [`Failed`]: coded diagnostics with the sources to render them against.
//!
//! ```
//! use tensile::session::{Session, SimSpec};
//! // Half a second of the reactive controller on the default robot and flat ground.
//! let spec = SimSpec { duration: 0.5, ..SimSpec::controller("cdn/controllers/reactive.cdn") };
//! let mut session = Session::new(&spec).expect("the controller loads");
//! session.run();
//! assert!(session.value("reactive.w").is_some());
//! let outcome = session.finish();
//! assert_eq!(outcome.trace.rows(), 31); // t = 0 and 30 steps of 1/60 s
//! assert!(outcome.failure.is_none());
//! ```

pub mod annotations;
pub mod controller;
pub mod data;
pub mod golden;
pub mod golden_summary;
pub mod manifest;
pub mod output;
pub mod plots;
pub mod record;
pub mod run;
pub mod scenario;
pub mod select;
pub mod simulate;
pub mod spec;

pub use controller::Controller;
pub use manifest::Manifest;
pub use output::OutputDir;
pub use record::{ColumnSet, Record};
pub use run::{Failure, Outcome, Session};
pub use scenario::Scenario;
pub use spec::{Overlay, SimSpec};

use crate::diagnostic::{render, Diagnostic, Severity};
use crate::source::{SourceMap, Span};

/// Why a run could not start (or a file could not be read): coded diagnostics and the
/// sources they point into.
#[derive(Debug)]
pub struct Failed {
    /// The sources the diagnostics' spans point into.
    pub sources: SourceMap,
    /// What went wrong, errors and warnings.
    pub diagnostics: Vec<Diagnostic>,
    /// Whether it is a usage problem (a bad option value) rather than a bad input file.
    pub usage: bool,
}

impl Failed {
    /// Diagnostics located in `sources`.
    pub fn new(sources: SourceMap, diagnostics: Vec<Diagnostic>) -> Failed {
        Failed { sources, diagnostics, usage: false }
    }

    /// One diagnostic without a place.
    pub fn message(code: &'static str, message: impl Into<String>) -> Failed {
        Failed::new(SourceMap::new(), vec![Diagnostic::error(code, message, Span::DUMMY)])
    }

    /// A usage problem.
    pub fn usage(d: Diagnostic) -> Failed {
        Failed { sources: SourceMap::new(), diagnostics: vec![d], usage: true }
    }

    /// The diagnostics as text.
    pub fn render(&self, color: bool) -> String {
        render(&self.sources, &self.diagnostics, color)
    }

    /// The code of the first error, if any.
    pub fn code(&self) -> Option<&str> {
        self.diagnostics.iter().find(|d| d.severity == Severity::Error).map(|d| &*d.code)
    }

    /// The number of errors (warnings not counted).
    pub fn errors(&self) -> usize {
        self.diagnostics.iter().filter(|d| d.severity == Severity::Error).count()
    }
}

impl std::fmt::Display for Failed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let first = self.diagnostics.first().map_or("", |d| d.message.as_str());
        write!(f, "{} error(s), first: {first}", self.errors())
    }
}

impl std::error::Error for Failed {}

/// A warning without a place.
pub fn warning(code: &'static str, message: impl Into<String>) -> Diagnostic {
    let mut d = Diagnostic::error(code, message, Span::DUMMY);
    d.severity = Severity::Warning;
    d
}
