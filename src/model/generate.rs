//! Brace generators of embedded strings (codyn-selectors.md 4.3), after references and
//! `$(...)` have been substituted ([`super::expand`]).
//!
//! Owns: alternatives `{a,b}` and their cartesian products (leftmost slowest), nested groups,
//! Codyn's ranges `{s:e}` / `{s:step:e}` with its quirks (ascending only, a signed end added
//! to the start, the step read without its first character; each quirk that changes what a
//! range gives is warned about, W204), repetition `{N*x}`, the per-item map `{...|t}` and
//! reduce `{...||t}`, and the size budgets of an expansion.

use super::expand::{substitute_deferred, unprotect, Scope, DEFER, DEFER_END};
use super::expand::{MAX_EXPANSION, MAX_EXPANSION_BYTES};
use crate::diagnostic::{Diagnostic, Severity};
use crate::ir::number::format_number;
use crate::source::Span;

/// A generated text, the item chosen by each of its generators, and their positions.
pub(super) type Piece = (String, Vec<String>, Vec<usize>);

/// E204 for an expansion whose names would hold more than [`MAX_EXPANSION_BYTES`].
fn too_large(bytes: usize, span: Span) -> Diagnostic {
    Diagnostic::error(
        "E204",
        format!("generator expands to {bytes} bytes of names (limit {MAX_EXPANSION_BYTES})"),
        span,
    )
    .label("too much text")
    .hint("a generator in a long text repeats the whole text once per name")
}

fn too_many(what: String, span: Span) -> Diagnostic {
    Diagnostic::error("E204", what, span)
        .label("too many names")
        .hint("a generator this large is almost certainly a typo in a range bound")
}

/// The bytes a piece holds.
fn piece_bytes(p: &Piece) -> usize {
    p.0.len() + p.1.iter().map(String::len).sum::<usize>() + 8 * p.2.len()
}

/// Expands live braces: the cartesian product, leftmost generator slowest. `deferred` holds
/// the raw texts of `|t` / `||t` operations that substitution set aside.
pub(super) fn braces(s: &str, deferred: &[String], scope: &dyn Scope, span: Span) -> Result<Vec<Piece>, Diagnostic> {
    let chars: Vec<char> = s.chars().collect();
    let mut results: Vec<Piece> = vec![(String::new(), Vec::new(), Vec::new())];
    let mut i = 0;
    while i < chars.len() {
        if chars[i] == '}' {
            return Err(Diagnostic::error("E203", "unmatched `}` in a name or value", span)
                .label("`}` without `{`")
                .hint("write `\\}` for a literal brace"));
        }
        if chars[i] != '{' {
            let lit_end = chars[i..].iter().position(|&c| c == '{' || c == '}').map_or(chars.len(), |p| i + p);
            let lit: String = chars[i..lit_end].iter().collect();
            let now: usize = results.iter().map(piece_bytes).sum();
            let after = now.saturating_add(results.len().saturating_mul(lit.len()));
            if after > MAX_EXPANSION_BYTES {
                return Err(too_large(after, span));
            }
            results.iter_mut().for_each(|r| r.0.push_str(&lit));
            i = lit_end;
            continue;
        }
        let close = super::expand::closing(&chars, i, ('{', '}')).ok_or_else(|| {
            Diagnostic::error("E203", "unclosed `{` in a name or value", span)
                .label("`{` without `}`")
                .hint("write `\\{` for a literal brace")
        })?;
        let inner: String = chars[i + 1..close].iter().collect();
        let items = brace_items(&inner, deferred, scope, span)?;
        results = product(results, &items, span)?;
        i = close + 1;
    }
    Ok(results)
}

/// Every result followed by every item (the results so far vary slowest).
fn product(results: Vec<Piece>, items: &[String], span: Span) -> Result<Vec<Piece>, Diagnostic> {
    let total = results.len().saturating_mul(items.len());
    if total > MAX_EXPANSION {
        return Err(too_many(format!("generator expands to more than {MAX_EXPANSION} names"), span));
    }
    let now: usize = results.iter().map(piece_bytes).sum();
    let item_bytes: usize = items.iter().map(|s| 2 * s.len() + 8).sum();
    let bytes = now.saturating_mul(items.len()).saturating_add(results.len().saturating_mul(item_bytes));
    if bytes > MAX_EXPANSION_BYTES {
        return Err(too_large(bytes, span));
    }
    let mut next = Vec::with_capacity(total);
    for (text, groups, idx) in &results {
        for (k, item) in items.iter().enumerate() {
            let mut g = groups.clone();
            g.push(item.clone());
            let mut x = idx.clone();
            x.push(k);
            next.push((format!("{text}{item}"), g, x));
        }
    }
    Ok(next)
}

/// The items of one brace: alternatives `a,b{c,d}`, a numeric range or a repetition, then
/// any `|t` / `||t` operations on them.
fn brace_items(inner: &str, deferred: &[String], scope: &dyn Scope, span: Span) -> Result<Vec<String>, Diagnostic> {
    if let Some(at) = inner.find(DEFER) {
        let rest = &inner[at + DEFER.len_utf8()..];
        let k: usize = rest.split(DEFER_END).next().and_then(|d| d.parse().ok()).unwrap_or(usize::MAX);
        let ops = deferred.get(k).ok_or_else(|| Diagnostic::error("E204", "bad `|` in a generator", span))?;
        let items = brace_items(&inner[..at], deferred, scope, span)?;
        return apply_ops(items, ops, scope, span);
    }
    let alts = split_top(inner);
    if alts.len() == 1 {
        if let Some(r) = range(inner, scope, span)? {
            return Ok(r);
        }
        if let Some(r) = repeat(inner, deferred, scope, span)? {
            return Ok(r);
        }
    }
    let mut out = Vec::new();
    for a in alts {
        for (text, _, _) in braces(&a, deferred, scope, span)? {
            out.push(text);
        }
        if out.len() > MAX_EXPANSION {
            return Err(too_many(format!("generator expands to more than {MAX_EXPANSION} names"), span));
        }
    }
    Ok(out)
}

fn split_top(s: &str) -> Vec<String> {
    let mut parts = vec![String::new()];
    let mut depth = 0;
    for c in s.chars() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(String::new());
                continue;
            }
            _ => {}
        }
        parts.last_mut().expect("non-empty").push(c);
    }
    parts
}

/// `N*x`: Codyn's repetition, the items of `x` N times over; None when the text is not one.
fn repeat(s: &str, deferred: &[String], scope: &dyn Scope, span: Span) -> Result<Option<Vec<String>>, Diagnostic> {
    let Some((n, item)) = s.split_once('*') else { return Ok(None) };
    let Ok(n) = n.trim().parse::<usize>() else { return Ok(None) };
    let once: Vec<String> = braces(item, deferred, scope, span)?.into_iter().map(|(text, _, _)| text).collect();
    if n.saturating_mul(once.len()) > MAX_EXPANSION {
        return Err(too_many(format!("repetition {{{s}}} expands to more than {MAX_EXPANSION} names"), span));
    }
    Ok(Some((0..n).flat_map(|_| once.iter().cloned()).collect()))
}

/// `s:e` or `s:step:e` as Codyn reads them; None when the text is not a range.
/// Codyn's quirks (4.3): ranges only ascend (`{3:1}` is empty), an end with a sign is added
/// to the start whatever the sign (`{5:-2}` is 5 6 7), and the step is read without its first
/// character (`{1:2:9}` is empty, `{1:12:30}` steps by 2). Each quirk that changes what a
/// range gives from its plain reading is warned about (W204).
fn range(s: &str, scope: &dyn Scope, span: Span) -> Result<Option<Vec<String>>, Diagnostic> {
    let parts: Vec<&str> = s.split(':').map(str::trim).collect();
    if parts.len() < 2 || parts.len() > 3 {
        return Ok(None);
    }
    let num = |p: &str| p.parse::<f64>().ok().filter(|v| v.is_finite());
    let end_text = parts[parts.len() - 1];
    let signed = end_text.starts_with(['+', '-']);
    let (Some(a), Some(e)) = (num(parts[0]), num(end_text)) else { return Ok(None) };
    if parts.len() == 3 && num(parts[1]).is_none() {
        return Err(bad_range(s, span));
    }
    let b = if signed { a + e.abs() } else { e };
    let step = match parts.get(1).filter(|_| parts.len() == 3) {
        Some(st) => st.get(1..).and_then(num).unwrap_or(0.0),
        None => 1.0,
    };
    let items = if step <= 0.0 || b < a { Vec::new() } else { range_items(s, a, b, step, span)? };
    if let Some(w) = quirk(s, &parts, a, e, signed, step, &items) {
        scope.warn(w.with_span(span));
    }
    Ok(Some(items))
}

fn range_items(s: &str, a: f64, b: f64, step: f64, span: Span) -> Result<Vec<String>, Diagnostic> {
    let count = ((b - a) / step + 1e-9).floor() + 1.0;
    if count > MAX_EXPANSION as f64 {
        return Err(too_many(format!("range {{{s}}} has {count} items (limit {MAX_EXPANSION})"), span));
    }
    Ok((0..count as usize).map(|k| format_number(a + step * k as f64)).collect())
}

/// A warning when Codyn's reading of a range differs from its plain reading.
fn quirk(s: &str, parts: &[&str], a: f64, e: f64, signed: bool, step: f64, items: &[String]) -> Option<Warning> {
    let shown = items.iter().take(4).cloned().collect::<Vec<_>>().join(" ");
    let gives = if items.is_empty() {
        "nothing".to_string()
    } else if items.len() > 4 {
        format!("{shown} …")
    } else {
        shown
    };
    let plain_step = parts.get(1).filter(|_| parts.len() == 3).and_then(|p| p.parse::<f64>().ok());
    let (why, hint) = if let Some(ps) = plain_step.filter(|&ps| ps != step) {
        (
            format!("Codyn reads the step `{}` without its first character (step {})", parts[1], format_number(step)),
            format!(
                "to step by {} in Codyn and tensile alike, write `{{{}:+{}:{}}}`",
                format_number(ps),
                parts[0],
                parts[1],
                parts[2]
            ),
        )
    } else if step <= 0.0 {
        ("a step of 0 never advances".to_string(), "ranges step by a positive amount, e.g. `{0:+2:10}`".to_string())
    } else if signed && e < 0.0 {
        (
            "Codyn adds a signed end to the start whatever its sign".to_string(),
            format!(
                "for an end below the start, count up and reverse, e.g. `{{{}:{}}}` with `| reverse` in a selector",
                format_number(a + e),
                parts[0]
            ),
        )
    } else if !signed && e < a {
        (
            "Codyn ranges only count up".to_string(),
            format!(
                "write `{{{}:{}}}` to count from {} to {}",
                parts[parts.len() - 1],
                parts[0],
                parts[parts.len() - 1],
                parts[0]
            ),
        )
    } else {
        return None;
    };
    Some(Warning { text: format!("range `{{{s}}}` gives {gives}: {why}"), hint })
}

struct Warning {
    text: String,
    hint: String,
}

impl Warning {
    fn with_span(self, span: Span) -> Diagnostic {
        let mut d = Diagnostic::error("W204", self.text, span).label("Codyn's reading of this range").hint(self.hint);
        d.severity = Severity::Warning;
        d
    }
}

fn bad_range(s: &str, span: Span) -> Diagnostic {
    Diagnostic::error("E204", format!("bad range `{{{s}}}`"), span).label("not a valid range").hint(
        "ranges are {from:to} or {from:step:to}; Codyn reads the step without its first character, so write {0:+2:10}",
    )
}

/// Runs the `|t` (map: `@0` is the item) and `||t` (reduce: `@0` is the accumulator, `@1` the
/// next item) operations of a brace on its items, in order.
fn apply_ops(mut items: Vec<String>, ops: &str, scope: &dyn Scope, span: Span) -> Result<Vec<String>, Diagnostic> {
    for (reduce, text) in split_ops(ops) {
        items = if reduce {
            let mut it = items.into_iter();
            match it.next() {
                None => Vec::new(),
                Some(first) => {
                    let mut acc = first;
                    for next in it {
                        acc = one(&text, vec![acc, next], scope, span)?;
                    }
                    vec![acc]
                }
            }
        } else {
            let mut out = Vec::with_capacity(items.len());
            for item in items {
                out.extend(all(&text, vec![item], scope, span)?);
            }
            out
        };
    }
    Ok(items)
}

/// `|a||b|c` into (reduce?, text) operations; `|` inside brackets belongs to the text.
fn split_ops(ops: &str) -> Vec<(bool, String)> {
    let chars: Vec<char> = ops.chars().collect();
    let (mut out, mut i, mut depth) = (Vec::new(), 0, 0i32);
    let mut cur: Option<(bool, String)> = None;
    while i < chars.len() {
        let c = chars[i];
        if c == '|' && depth == 0 {
            out.extend(cur.take());
            let reduce = chars.get(i + 1) == Some(&'|');
            i += 1 + usize::from(reduce);
            cur = Some((reduce, String::new()));
            continue;
        }
        match c {
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => depth -= 1,
            _ => {}
        }
        if let Some((_, t)) = cur.as_mut() {
            t.push(c);
            if c == '\\' && i + 1 < chars.len() {
                t.push(chars[i + 1]);
                i += 1;
            }
        }
        i += 1;
    }
    out.extend(cur);
    out
}

/// The texts of `text` expanded with `group` as the newest expansion.
fn all(text: &str, group: Vec<String>, scope: &dyn Scope, span: Span) -> Result<Vec<String>, Diagnostic> {
    let inner = Pushed { inner: scope, group };
    let (s, deferred) = substitute_deferred(text, &inner, span)?;
    Ok(braces(&s, &deferred, &inner, span)?.into_iter().map(|(t, _, _)| unprotect(&t)).collect())
}

fn one(text: &str, group: Vec<String>, scope: &dyn Scope, span: Span) -> Result<String, Diagnostic> {
    let mut v = all(text, group, scope, span)?;
    Ok(if v.len() == 1 { v.remove(0) } else { v.join(",") })
}

/// A scope with one more expansion pushed (the item of a `|t` map or the pair of a reduce).
struct Pushed<'a> {
    inner: &'a dyn Scope,
    group: Vec<String>,
}

impl Scope for Pushed<'_> {
    fn define(&self, name: &str) -> Option<String> {
        self.inner.define(name)
    }
    fn define_names(&self) -> Vec<String> {
        self.inner.define_names()
    }
    fn groups(&self, up: usize) -> Option<&[String]> {
        if up == 0 {
            Some(&self.group)
        } else {
            self.inner.groups(up - 1)
        }
    }
    fn group_index(&self, up: usize, k: usize) -> Option<usize> {
        if up == 0 {
            (k < self.group.len()).then_some(k)
        } else {
            self.inner.group_index(up - 1, k)
        }
    }
    fn bump(&self, name: &str, k: i64) -> Option<i64> {
        self.inner.bump(name, k)
    }
    fn warn(&self, d: Diagnostic) {
        self.inner.warn(d);
    }
}
