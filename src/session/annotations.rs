//! session/annotations: Codyn's `##` test annotations, judged as Codyn's harness does
//! (reference 4.1).
//!
//! Owns: the network's test range `## from:step:to` (a line of the tested file's own text that
//! reads as a range but is not a valid one, or is not the network's annotation, is E718,
//! located at that line), the expected values of annotated variables (one row of numbers per
//! time point, matrices column-major) and their comparison. With a range the file runs from
//! `from` to `to`: a variable with several rows is compared at every time point, one with a
//! single row after the run. Without a range single rows are compared right after compile,
//! with the values at t = 0 (the initial values `tensile check --display` shows); several
//! rows then cannot be placed in time and fail.

use super::golden::{close, Options};
use super::simulate::{simulate, Range, RunWith};
use crate::diagnostic::Diagnostic;
use crate::ir::Program;
use crate::model::network::{Method, Network, VarId};
use crate::source::{FileId, SourceMap, Span};
use std::path::Path;

/// The code of a malformed or misplaced test time range.
pub const E_RANGE: &str = "E718";

/// The network annotation `from:step:to`, if any.
pub fn annotation_range(net: &Network) -> Option<Range> {
    net.doc.iter().find_map(|l| {
        let l = l.trim();
        (l.matches(':').count() == 2 && !l.contains(' ')).then(|| Range::parse(l, 0.001).ok()).flatten()
    })
}

/// Whether the text of a `##` line (after the `##`) reads as a time range, valid or not: one
/// word with a colon and a number among its parts (`0:0.1:1`, `0:0:1`, `0:1`, `0:0.1:x`).
fn looks_like_range(doc: &str) -> bool {
    let w = doc.trim();
    !w.is_empty()
        && !w.contains(char::is_whitespace)
        && w.contains(':')
        && w.split(':').any(|p| parse_num(p).is_some_and(f64::is_finite))
}

/// The `##` lines of a text that read as time ranges: (byte range of the line, its text
/// after `##`, trimmed).
fn range_lines(text: &str) -> Vec<(usize, usize, &str)> {
    let mut out = Vec::new();
    let mut start = 0;
    for line in text.split_inclusive('\n') {
        let body = line.trim_end();
        let lead = body.len() - body.trim_start().len();
        if let Some(rest) = body.trim_start().strip_prefix("##") {
            if looks_like_range(rest) {
                out.push((start + lead, start + body.len(), rest.trim()));
            }
        }
        start += line.len();
    }
    out
}

/// Whether a file's text carries Codyn expectations: a line `##` of numbers or a `##` line
/// that reads as a time range (checked, so a malformed one is reported rather than skipped).
pub fn carries_annotations(text: &str) -> bool {
    text.lines().any(|l| {
        l.trim_start().strip_prefix("##").is_some_and(|r| {
            looks_like_range(r) || (!r.trim().is_empty() && r.split_whitespace().all(|w| parse_num(w).is_some()))
        })
    })
}

/// The test range of the network loaded from `f` (None without one), or E718 at the first
/// `##` line of `f`'s own text that reads as a range but is malformed (`0:0:1`, `0:1`) or is
/// not the network's annotation (it attaches to the declaration right below it).
pub fn test_range(map: &SourceMap, f: &Path, net: &Network) -> Result<Option<Range>, Diagnostic> {
    let file = map.files().iter().position(|s| s.path == f).unwrap_or(0);
    let Some(src) = map.file(FileId(file as u32)) else { return Ok(annotation_range(net)) };
    for (start, end, text) in range_lines(&src.text) {
        let span = Span::new(FileId(file as u32), start, end);
        let parts: Vec<&str> = text.split(':').collect();
        let parsed = match parts.iter().find(|p| p.trim().parse::<f64>().is_err()) {
            _ if parts.len() != 3 => {
                Err(format!("bad time range `{text}`: a test range has three parts, from:step:to"))
            }
            Some(p) => Err(format!("bad time range `{text}`: `{p}` is not a number")),
            None => Range::parse(text, 0.001),
        };
        match parsed {
            Err(why) => {
                return Err(Diagnostic::error(E_RANGE, format!("malformed test time range: {why}"), span)
                    .label("not a test range")
                    .hint(
                        "write the network's annotation as `## from:step:to` with a positive step, e.g. `## 0:0.1:1`",
                    ));
            }
            Ok(_) if !net.doc.iter().any(|d| d.trim() == text) => {
                return Err(Diagnostic::error(
                    E_RANGE,
                    format!("the test time range `{text}` is not the network's annotation"),
                    span,
                )
                .label("this attaches to the declaration right below it")
                .hint(
                    "put a blank line between the range and the next declaration (and keep it outside node bodies)",
                ));
            }
            Ok(_) => {}
        }
    }
    Ok(annotation_range(net))
}

/// Variables whose doc lines are rows of numbers, with the expected value of each row, and
/// the malformed blocks. A matrix's rows list its elements column-major; each element variable
/// takes its own. A block with a row of numbers is an expectation: a row that is not numbers,
/// or that has another count of values than the variable has elements, is reported (once per
/// matrix) rather than read as help text or cut short.
pub fn expectations(net: &Network) -> (Vec<(VarId, Vec<f64>)>, Vec<String>) {
    let (mut out, mut bad) = (Vec::new(), Vec::new());
    for (i, v) in net.variables.iter().enumerate() {
        let (k, n) = v.element.map_or((0, 1), |e| ((e.col * e.rows + e.row) as usize, (e.rows * e.cols) as usize));
        // A matrix's doc lines are on its first element (the k-th element is k places on).
        let doc = match i.checked_sub(k) {
            Some(first) if k > 0 => &net.variables[first].doc,
            _ => &v.doc,
        };
        let parsed: Vec<Option<Vec<f64>>> =
            doc.iter().map(|l| l.split_whitespace().map(parse_num).collect::<Option<Vec<f64>>>()).collect();
        if !parsed.iter().any(|r| r.as_ref().is_some_and(|r| !r.is_empty())) {
            continue;
        }
        let mut rows = Vec::with_capacity(parsed.len());
        for (line, r) in doc.iter().zip(&parsed) {
            match r {
                Some(r) if r.len() == n => rows.push(r[k]),
                _ => {
                    if k == 0 {
                        bad.push(bad_row(&v.path, v.element.is_some(), line.trim(), r.as_ref().map(Vec::len), n));
                    }
                    rows.clear();
                    break;
                }
            }
        }
        if !rows.is_empty() {
            out.push((VarId(i as u32), rows));
        }
    }
    (out, bad)
}

fn bad_row(path: &str, matrix: bool, line: &str, got: Option<usize>, n: usize) -> String {
    let path = if matrix { path.rsplit_once('[').map_or(path, |(p, _)| p) } else { path };
    match got {
        None => format!("`{path}`: the expected row `## {line}` is not a row of numbers"),
        Some(g) => format!("`{path}`: the expected row `## {line}` has {g} values, `{path}` has {n}"),
    }
}

fn parse_num(s: &str) -> Option<f64> {
    match s.trim() {
        "nan" | "NaN" => Some(f64::NAN),
        "inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        s => s.parse().ok(),
    }
}

/// Compares the expectations of a network: over `range` (the file's integrator, Euler when it
/// declares none), or at t = 0 right after compile when there is none. Differences go to
/// `fails`.
pub fn check(
    map: &mut SourceMap,
    f: &Path,
    (net, program): (&Network, &Program),
    range: Option<Range>,
    expected: &[(VarId, Vec<f64>)],
    a: &Options,
    fails: &mut Vec<String>,
) {
    let method = if net.method_declared { net.method } else { Method::Euler };
    // No range: the values right after compile, at t = 0 (no step is taken).
    let run = range.unwrap_or(Range { from: 0.0, step: 1.0, steps: 0 });
    let cols: Vec<VarId> = expected.iter().map(|(v, _)| *v).collect();
    let trace = match simulate(
        net,
        program.clone(),
        RunWith { method, seed: a.seed, engine: a.engine, within: Default::default() },
        run,
        &cols,
    ) {
        Ok(t) => t,
        Err((d, _)) => {
            fails.push(format!("runtime error: {}", crate::diagnostic::render(map, &[d], false).trim_end()));
            return;
        }
    };
    let rows: Vec<Vec<f64>> = (0..trace.rows()).map(|r| trace.row(r)).collect();
    for (c, (v, exp)) in expected.iter().enumerate() {
        let name = &net.var(*v).path;
        if exp.len() != 1 && exp.len() != rows.len() {
            fails.push(match range {
                Some(r) => format!(
                    "{}: `{name}` has {} expected rows, the range {}:{}:{} gives {}{}",
                    f.display(),
                    exp.len(),
                    r.from,
                    r.step,
                    // As written: the end without the float noise of from + n step.
                    ((r.from + r.step * r.steps as f64) * 1e12).round() / 1e12,
                    rows.len(),
                    if rows.len() as u64 > r.steps + 1 {
                        " (a `within` event shortened a step: each shortened step adds a row off the grid)"
                    } else {
                        ""
                    }
                ),
                None => format!(
                    "{}: `{name}` has {} expected rows but the file has no `## from:step:to` time range \
                     (without one, a single row is compared at t=0)",
                    f.display(),
                    exp.len()
                ),
            });
            continue;
        }
        let pick: Vec<usize> = if exp.len() == 1 { vec![rows.len() - 1] } else { (0..rows.len()).collect() };
        for (k, &r) in pick.iter().enumerate() {
            let (e, got) = (exp[k], rows[r][c + 1]);
            if !close(got, e, a) {
                fails.push(format!(
                    "{}: `{name}` at t={}: expected {e}, got {got} (diff {:e})",
                    f.display(),
                    rows[r][0],
                    (got - e).abs()
                ));
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_lines_are_found_with_their_place() {
        let text = "# a\n## 0:0:1\n  ##  0:0.1:1  \n## 4\n## see: the docs\n## http://x\n";
        let lines = range_lines(text);
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert_eq!((lines[0].0, lines[0].1, lines[0].2), (4, 12, "0:0:1"));
        assert_eq!(&text[lines[1].0..lines[1].1], "##  0:0.1:1");
        assert_eq!(lines[1].2, "0:0.1:1");
    }

    #[test]
    fn annotations_are_recognised_from_the_text() {
        assert!(carries_annotations("## 4\na = 4\n"));
        assert!(carries_annotations("## 1 2 nan\n"));
        assert!(carries_annotations("## 0:0:1\n"));
        assert!(!carries_annotations("## help text\nx = 1\n"));
        assert!(!carries_annotations("##\n# 4\n"));
    }
}
