//! model/errors: the diagnostics of one load, each reported once.
//!
//! Owns: collecting the builder's errors as they are found, keyed by code, place and message,
//! so a statement replayed in every instance of a template (or every node of a generated
//! header) is one diagnostic, not one per instance, at linear cost; the places it happened in
//! (the node or edge whose body was being built), listed in a note when there are several
//! ("in 36 places: osc1, osc2, osc3, …, osc36"); and a cap on the distinct errors kept
//! ([`MAX_ERRORS`]), so a file of a million bad tokens costs bounded memory.

use super::tree::Target;
use crate::diagnostic::Diagnostic;
use std::collections::HashMap;

/// Distinct errors kept; further ones are counted in a last note (budget errors are always
/// kept).
pub const MAX_ERRORS: usize = 1000;

/// Places listed in full before the list is elided.
const SHOWN: usize = 3;

/// One distinct error and where it happened.
#[derive(Debug)]
struct Entry {
    diagnostic: Diagnostic,
    /// The first few places, then the last.
    places: Vec<Option<Target>>,
    last: Option<Target>,
    count: usize,
}

/// The errors of one load.
#[derive(Debug, Default)]
pub struct Errors {
    entries: Vec<Entry>,
    index: HashMap<(&'static str, crate::source::Span, String), usize>,
    /// The node and edge bodies being built, innermost last.
    here: Vec<Target>,
    /// Distinct errors dropped past [`MAX_ERRORS`].
    dropped: usize,
}

impl Errors {
    /// Records `d` (once per code, place and message; the place being built is noted).
    pub fn push(&mut self, d: Diagnostic) {
        let at = self.here.last().copied();
        let key = (d.code, d.span(), d.message.clone());
        if self.seen_again(&key, at) {
            return;
        }
        self.add(key, d, at);
    }

    /// Records the error `code` `message` at `span`, made by `make` only when it is new (so
    /// the hint of an error repeated in every instance is worked out once).
    pub fn push_new(
        &mut self,
        code: &'static str,
        message: String,
        span: crate::source::Span,
        make: impl FnOnce(String) -> Diagnostic,
    ) {
        let at = self.here.last().copied();
        let key = (code, span, message);
        if self.seen_again(&key, at) {
            return;
        }
        if self.full(code) {
            // Past the cap it would be dropped: do not work out its hint.
            self.dropped += 1;
            return;
        }
        let d = make(key.2.clone());
        self.add(key, d, at);
    }

    /// Whether `key` was recorded before (then `at` is counted among its places).
    fn seen_again(&mut self, key: &(&'static str, crate::source::Span, String), at: Option<Target>) -> bool {
        let Some(&i) = self.index.get(key) else { return false };
        let e = &mut self.entries[i];
        if e.last != at {
            e.count += 1;
            e.last = at;
            if e.places.len() < SHOWN {
                e.places.push(at);
            }
        }
        true
    }

    /// Whether a new error of `code` would be dropped: the cap is reached and it is not a
    /// budget error (a budget error is always kept: it says why the load stopped short).
    fn full(&self, code: &str) -> bool {
        self.entries.len() >= MAX_ERRORS && !super::limits::NAMES.iter().any(|n| n.1 == code)
    }

    fn add(&mut self, key: (&'static str, crate::source::Span, String), d: Diagnostic, at: Option<Target>) {
        if self.full(d.code) {
            self.dropped += 1;
            return;
        }
        self.index.insert(key, self.entries.len());
        self.entries.push(Entry { diagnostic: d, places: vec![at], last: at, count: 1 });
    }

    /// Records every diagnostic of `ds` (emptied).
    pub fn append(&mut self, ds: &mut Vec<Diagnostic>) {
        for d in ds.drain(..) {
            self.push(d);
        }
    }

    /// The number of distinct errors.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty() && self.dropped == 0
    }

    /// Forgets the errors recorded after the first `n`.
    pub fn truncate(&mut self, n: usize) {
        for e in self.entries.drain(n.min(self.entries.len())..) {
            let d = e.diagnostic;
            self.index.remove(&(d.code, d.span(), d.message));
        }
    }

    /// Statements from here on build `t`'s body (until [`Errors::leave`]).
    pub fn enter(&mut self, t: Target) {
        self.here.push(t);
    }

    /// The body entered last is done.
    pub fn leave(&mut self) {
        self.here.pop();
    }

    /// The diagnostics in the order found, each seen in several places with a note listing
    /// them (named by `name`).
    pub fn into_diagnostics(self, name: impl Fn(Target) -> String) -> Vec<Diagnostic> {
        let label = |t: Option<Target>| t.map(&name).filter(|s| !s.is_empty()).unwrap_or_else(|| "the network".into());
        let mut out: Vec<Diagnostic> = self
            .entries
            .into_iter()
            .map(|e| {
                let mut d = e.diagnostic;
                if e.count > 1 {
                    let mut shown: Vec<String> = e.places.iter().map(|&p| label(p)).collect();
                    if e.count > SHOWN {
                        if e.count > SHOWN + 1 {
                            shown.push("…".into());
                        }
                        shown.push(label(e.last));
                    }
                    d.notes.push(format!("in {} places: {}", e.count, shown.join(", ")));
                }
                d
            })
            .collect();
        if self.dropped > 0 {
            if let Some(d) = out.last_mut() {
                d.notes.push(format!("{} more errors after the first {MAX_ERRORS} are not shown", self.dropped));
            }
        }
        out
    }
}

/// The name of a node or edge body, for the places an error happened in.
pub fn place(tree: &super::tree::Tree, t: Target) -> String {
    match t {
        Target::Node(n) => tree.path(n),
        Target::Edge(e) => {
            let edge = &tree.edges[e];
            let scope = tree.path(edge.scope);
            if scope.is_empty() {
                edge.name.clone()
            } else {
                format!("{scope}.{}", edge.name)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::Span;

    fn err(msg: &str, at: u32) -> Diagnostic {
        Diagnostic::error("E201", msg, Span { file: crate::source::FileId(0), start: at, end: at + 1 })
    }

    #[test]
    fn one_diagnostic_per_place_with_its_instances_listed() {
        let mut e = Errors::default();
        for n in 0..36 {
            e.enter(Target::Node(n));
            e.push(err("bad", 5));
            e.push(err("bad", 5));
            e.leave();
        }
        e.push(err("other", 9));
        let ds = e.into_diagnostics(|t| match t {
            Target::Node(n) => format!("osc{}", n + 1),
            Target::Edge(_) => String::new(),
        });
        assert_eq!(ds.len(), 2);
        assert_eq!(ds[0].notes, ["in 36 places: osc1, osc2, osc3, …, osc36"]);
        assert!(ds[1].notes.is_empty());
    }

    #[test]
    fn distinct_errors_are_capped_and_counted() {
        let mut e = Errors::default();
        for k in 0..(MAX_ERRORS as u32 + 7) {
            e.push(err("bad", k));
        }
        let ds = e.into_diagnostics(|_| String::new());
        assert_eq!(ds.len(), MAX_ERRORS);
        assert_eq!(ds.last().unwrap().notes, ["7 more errors after the first 1000 are not shown"]);
    }

    #[test]
    fn truncate_forgets_the_later_errors() {
        let mut e = Errors::default();
        e.push(err("a", 1));
        let mark = e.len();
        e.push(err("b", 2));
        e.truncate(mark);
        e.push(err("b", 2));
        assert_eq!(e.len(), 2);
        assert!(!e.is_empty() && Errors::default().is_empty());
    }
}
