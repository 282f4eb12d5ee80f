//! The build-time macro layer of embedded strings (reference 1.8-1.9).
//!
//! Owns: `@name` define references, `@1`/`@@2` expansion groups, `$(...)` build-time
//! arithmetic, and brace generators `{a,b}`, `{1:3}`, `{0:2:10}`, `{1:+3}` with cartesian
//! products. Backslash escapes make `@ $ { } , |` literal. Output order is deterministic:
//! the leftmost generator varies slowest, as in bash.

use crate::diagnostic::{did_you_mean, Diagnostic};
use crate::ir::number::format_number;
use crate::ir::stack::deep;
use crate::source::Span;
use crate::syntax::ast::{ExprAst, ExprKind, Text};

/// Most names one generator may produce.
pub const MAX_EXPANSION: usize = 100_000;

/// Most bytes the names of one expansion may hold together (their texts and groups), so a
/// generator in a long text cannot exhaust memory before its names are counted.
pub const MAX_EXPANSION_BYTES: usize = 64 << 20;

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

/// The bytes a piece holds.
fn piece_bytes(p: &Piece) -> usize {
    p.0.len() + p.1.iter().map(String::len).sum::<usize>() + 8 * p.2.len()
}

/// One result of expanding a text.
#[derive(Clone, Debug, PartialEq)]
pub struct Expansion {
    /// The text.
    pub text: String,
    /// Group 0 is the whole text, group k the item chosen by the k-th generator.
    pub groups: Vec<String>,
    /// Whether the text is the raw source unchanged (so expression offsets map 1:1).
    pub verbatim: bool,
    /// The index of each group (`@k[!]`): group 0 the product position, group k the item's
    /// position in its generator.
    pub index: Vec<usize>,
}

/// What `@` references can see.
pub trait Scope {
    /// The value of a define.
    fn define(&self, name: &str) -> Option<String>;
    /// All define names, for hints.
    fn define_names(&self) -> Vec<String>;
    /// Groups of the expansion `up` levels out (0 = innermost).
    fn groups(&self, up: usize) -> Option<&[String]>;
    /// The index of group `k` of the expansion `up` levels out (`@k[!]`).
    fn group_index(&self, up: usize, k: usize) -> Option<usize> {
        self.groups(up).and_then(|g| (k < g.len()).then_some(0))
    }
    /// `@x[+k]`: the define's integer value (0 if undefined), then adds k to it.
    fn bump(&self, _name: &str, _k: i64) -> Option<i64> {
        None
    }
}

const LBRACE: char = '\u{E000}';
const RBRACE: char = '\u{E001}';
const COMMA: char = '\u{E002}';
const COLON: char = '\u{E003}';

/// Expands a text into one or more results.
pub fn expand(t: &Text, scope: &dyn Scope) -> Result<Vec<Expansion>, Diagnostic> {
    let special = |c: char| matches!(c, '@' | '$' | '{' | '}' | '\\');
    if !t.raw.contains(special) {
        return Ok(vec![Expansion {
            text: t.raw.clone(),
            groups: vec![t.raw.clone()],
            verbatim: true,
            index: vec![0],
        }]);
    }
    let substituted = substitute(&t.raw, scope, t.span)?;
    let mut out = Vec::new();
    for (k, (text, groups, idx)) in braces(&substituted, t.span)?.into_iter().enumerate() {
        let text = unprotect(&text);
        let mut gs = vec![text.clone()];
        gs.extend(groups.iter().map(|g| unprotect(g)));
        let mut index = vec![k];
        index.extend(idx);
        out.push(Expansion { text, groups: gs, verbatim: false, index });
    }
    Ok(out)
}

/// Expands a text that must give exactly one result (a value, a file name in a message).
pub fn expand_one(t: &Text, scope: &dyn Scope) -> Result<Expansion, Diagnostic> {
    let mut v = expand(t, scope)?;
    if v.len() == 1 {
        Ok(v.remove(0))
    } else {
        Err(Diagnostic::error("E205", format!("this generator gives {} values where one is expected", v.len()), t.span)
            .label("expands to several values")
            .hint("use a multi-value `[a, b]` or generate the names instead"))
    }
}

/// Substitutes references and `$(...)` but keeps brace generators as text (escapes are kept
/// as escapes), for define values such as `names = "{a,b,c}"` that generate at their use.
pub fn substitute_keep(t: &Text, scope: &dyn Scope) -> Result<String, Diagnostic> {
    let s = substitute(&t.raw, scope, t.span)?;
    Ok(s.chars()
        .map(|c| match c {
            LBRACE => "\\{".to_string(),
            RBRACE => "\\}".to_string(),
            COMMA => "\\,".to_string(),
            COLON => "\\:".to_string(),
            c => c.to_string(),
        })
        .collect())
}

fn unprotect(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            LBRACE => '{',
            RBRACE => '}',
            COMMA => ',',
            COLON => ':',
            c => c,
        })
        .collect()
}

/// Replaces escapes, `@` references and `$(...)` by text; live braces stay.
fn substitute(raw: &str, scope: &dyn Scope, span: Span) -> Result<String, Diagnostic> {
    let chars: Vec<char> = raw.chars().collect();
    let mut out = String::new();
    let mut i = 0;
    while i < chars.len() {
        match chars[i] {
            '\\' if i + 1 < chars.len() => {
                out.push(protect(chars[i + 1]));
                i += 2;
            }
            '@' => {
                let (text, next) = reference(&chars, i, scope, span)?;
                out.push_str(&text);
                i = next;
            }
            '$' if chars.get(i + 1) == Some(&'$') && chars.get(i + 2) == Some(&'(') => {
                let close = closing(&chars, i + 2, ('(', ')'))
                    .ok_or_else(|| Diagnostic::error("E202", "unclosed `$$(`", span).label("`$$(` without `)`"))?;
                let inner: String = chars[i + 3..close].iter().collect();
                let inner = substitute(&inner, scope, span)?;
                out.push_str(&conditional(&inner, span)?);
                i = close + 1;
            }
            '$' if chars.get(i + 1) == Some(&'(') => {
                let close = closing(&chars, i + 1, ('(', ')'))
                    .ok_or_else(|| Diagnostic::error("E202", "unclosed `$(`", span).label("`$(` without `)`"))?;
                let inner: String = chars[i + 2..close].iter().collect();
                let inner = substitute(&inner, scope, span)?;
                out.push_str(&calc(&unprotect(&inner), span)?);
                i = close + 1;
            }
            c => {
                out.push(c);
                i += 1;
            }
        }
    }
    Ok(out)
}

fn protect(c: char) -> char {
    match c {
        '{' => LBRACE,
        '}' => RBRACE,
        ',' => COMMA,
        ':' => COLON,
        c => c,
    }
}

/// The index of the bracket closing the one at `open` (`(`/`)` or `{`/`}`).
fn closing(chars: &[char], open: usize, pair: (char, char)) -> Option<usize> {
    let mut depth = 0;
    for (j, &c) in chars.iter().enumerate().skip(open) {
        if c == pair.0 {
            depth += 1;
        } else if c == pair.1 {
            depth -= 1;
            if depth == 0 {
                return Some(j);
            }
        }
    }
    None
}

/// `@name`, `@1`, `@@2`, `@[...]`, with an optional `[...]` suffix (`@1[!]`, `@x[2]`,
/// `@x[~]`, `@x[+]`, ...): returns the text and the index after the reference.
fn reference(chars: &[char], at: usize, scope: &dyn Scope, span: Span) -> Result<(String, usize), Diagnostic> {
    let mut i = at;
    let mut ats = 0;
    while i < chars.len() && chars[i] == '@' {
        ats += 1;
        i += 1;
    }
    let start = i;
    // The reference text: digits, a name, or `[...]` (nested references expanded first).
    let name: String = if chars.get(i) == Some(&'[') {
        let close = closing(chars, i, ('[', ']'))
            .ok_or_else(|| Diagnostic::error("E201", "unclosed `@[`", span).label("`@[` without `]`"))?;
        let inner: String = chars[i + 1..close].iter().collect();
        i = close + 1;
        unprotect(&substitute(&inner, scope, span)?)
    } else if i < chars.len() && chars[i].is_ascii_digit() {
        while i < chars.len() && chars[i].is_ascii_digit() {
            i += 1;
        }
        chars[start..i].iter().collect()
    } else {
        while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
            i += 1;
        }
        chars[start..i].iter().collect()
    };
    let mut suffix = None;
    if chars.get(i) == Some(&'[') {
        if let Some(close) = closing(chars, i, ('[', ']')) {
            let inner: String = chars[i + 1..close].iter().collect();
            suffix = Some(unprotect(&substitute(&inner, scope, span)?));
            i = close + 1;
        }
    }
    if name.is_empty() {
        return Err(Diagnostic::error("E201", "`@` must be followed by a define name or a group number", span)
            .label("here")
            .hint("write `\\@` for a literal `@`"));
    }
    if let Ok(k) = name.parse::<usize>() {
        let up = ats - 1;
        let Some(groups) = scope.groups(up) else { return Ok((String::new(), i)) };
        let missing = || {
            Diagnostic::error("E201", format!("no expansion group {}{k} here", "@".repeat(ats)), span)
                .label("unknown expansion group")
                .hint("@k refers to the k-th generator of the enclosing name (@0 is the whole name); @@k looks one level further out")
        };
        let text = match suffix.as_deref() {
            Some("!") => scope.group_index(up, k).ok_or_else(missing)?.to_string(),
            Some("~") => groups.len().to_string(),
            Some("?") => u8::from(groups.get(k).is_some_and(|g| !g.is_empty())).to_string(),
            _ => groups.get(k).cloned().ok_or_else(missing)?,
        };
        return Ok((text, i));
    }
    let Some(value) = lookup(scope, &name, suffix.as_deref()) else {
        let names = scope.define_names();
        let mut d = Diagnostic::error("E201", format!("unknown define `@{name}`"), span).label("not defined");
        d.hint = did_you_mean(&name, names.iter().map(|s| s.as_str()))
            .or_else(|| Some(format!("define it in a `defines {{ {name} = ... }}` block or with `-D {name}=VALUE`")));
        return Err(d);
    };
    Ok((value, i))
}

/// A define reference with its optional `[...]` suffix (codyn-selectors.md 4.1).
fn lookup(scope: &dyn Scope, name: &str, suffix: Option<&str>) -> Option<String> {
    let Some(sfx) = suffix else {
        return scope.define(name).or_else(|| indexed_name(scope, name));
    };
    if let Some(k) = sfx.strip_prefix('+') {
        let k = if k.is_empty() {
            1
        } else if k == "+" {
            2
        } else {
            k.parse().ok()?
        };
        return Some(scope.bump(name, k).unwrap_or(0).to_string());
    }
    let value = scope.define(name);
    let list = |v: &str| -> Vec<String> {
        let mut out = vec![v.to_string()];
        if v.contains('{') {
            if let Ok(items) = braces(v, Span::DUMMY) {
                out.extend(items.into_iter().map(|(t, _, _)| unprotect(&t)));
            }
        }
        out
    };
    match sfx {
        "~" => Some(value.map_or(0, |v| list(&v).len() - 1).to_string()),
        "?" => Some(u8::from(value.is_some_and(|v| !v.is_empty())).to_string()),
        "," => Some(value.map(|v| list(&v)[1..].join(",")).unwrap_or_default()),
        "-" => value,
        s if s.starts_with('!') => {
            let l = list(&value?);
            Some(l.iter().position(|x| *x == s[1..]).map_or(-1, |p| p as i64).to_string())
        }
        s => {
            let k: i64 = s.trim().parse().ok()?;
            // A `<name>:` capture stores its groups as `name[k]`.
            if let Some(v) = scope.define(&format!("{name}[{k}]")) {
                return Some(v);
            }
            let l = list(&value?);
            let idx = if k < 0 { l.len() as i64 + k } else { k };
            l.get(usize::try_from(idx).ok()?).cloned()
        }
    }
}

/// `@xK` without a define `xK`: element K of the list define `x`.
fn indexed_name(scope: &dyn Scope, name: &str) -> Option<String> {
    let digits = name.len() - name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    if digits == 0 || digits == name.len() {
        return None;
    }
    let (base, k) = name.split_at(name.len() - digits);
    lookup(scope, base, Some(k))
}

/// `$$(cond, a, b)`: a if cond (computed, truncated to an integer) is non-zero, else b.
fn conditional(inner: &str, span: Span) -> Result<String, Diagnostic> {
    let mut parts = vec![String::new()];
    let mut depth = 0i32;
    for c in inner.chars() {
        match c {
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => depth -= 1,
            ',' if depth == 0 && parts.len() < 3 => {
                parts.push(String::new());
                continue;
            }
            _ => {}
        }
        parts.last_mut().expect("non-empty").push(c);
    }
    if parts.len() != 3 {
        return Err(Diagnostic::error("E202", "`$$(...)` takes a condition and two texts", span)
            .label("expected `$$(cond, a, b)`"));
    }
    let c = calc(&unprotect(&parts[0]), span)?;
    let on = c.parse::<f64>().map(|v| v.trunc() != 0.0).unwrap_or(false);
    // The texts are kept verbatim, including spaces after the commas (as Codyn).
    Ok(if on { parts.swap_remove(1) } else { parts.swap_remove(2) })
}

/// Evaluates `$(...)` arithmetic and formats the result (integers without a decimal point).
fn calc(text: &str, span: Span) -> Result<String, Diagnostic> {
    // Codyn 4.2: `$()` (nothing to compute) gives 0.
    if text.trim().is_empty() {
        return Ok("0".into());
    }
    let ast = crate::syntax::parse_expr(text, None, span)?;
    let v = const_eval(&ast).ok_or_else(|| {
        Diagnostic::error("E202", format!("`$({text})` is not build-time arithmetic"), span)
            .label("cannot be computed at build time")
            .hint("only numbers, defines, operators and math functions may appear inside $(...)")
    })?;
    Ok(format_number(v))
}

/// Evaluates an expression made of numbers, constants, operators and math functions.
pub fn const_eval(e: &ExprAst) -> Option<f64> {
    deep(|| const_eval_here(e))
}

fn const_eval_here(e: &ExprAst) -> Option<f64> {
    use crate::ir::{BinOp::*, UnOp};
    Some(match &e.kind {
        ExprKind::Num(v) => *v,
        ExprKind::Name(p) if p.len() == 1 => super::resolve::constant(&p[0])?,
        ExprKind::Name(_)
        | ExprKind::Prime(_)
        | ExprKind::Transpose(_)
        | ExprKind::ElemMul(..)
        | ExprKind::Matrix(_)
        | ExprKind::Index(..)
        | ExprKind::Delayed { .. } => return None,
        ExprKind::Square(a) => {
            let a = const_eval(a)?;
            a * a
        }
        ExprKind::Unary(op, a) => {
            let a = const_eval(a)?;
            match op {
                UnOp::Neg => -a,
                UnOp::Plus => a,
                UnOp::Not => f64::from(a == 0.0),
            }
        }
        ExprKind::Binary(op, a, b) => {
            let (a, b) = (const_eval(a)?, const_eval(b)?);
            match op {
                Pow => libm::pow(a, b),
                Mul => a * b,
                Div => a / b,
                Mod => {
                    let r = libm::fmod(a, b);
                    if r != 0.0 && (r < 0.0) != (b < 0.0) {
                        r + b
                    } else {
                        r
                    }
                }
                Add => a + b,
                Sub => a - b,
                Lt => f64::from(a < b),
                Gt => f64::from(a > b),
                Le => f64::from(a <= b),
                Ge => f64::from(a >= b),
                Eq => f64::from((a - b).abs() < 1e-11),
                Ne => f64::from((a - b).abs() >= 1e-11),
                And => f64::from(a != 0.0 && b != 0.0),
                Or => f64::from(a != 0.0 || b != 0.0),
            }
        }
        ExprKind::Cond(c, a, b) => {
            if const_eval(c)? != 0.0 {
                const_eval(a)?
            } else {
                const_eval(b)?
            }
        }
        ExprKind::Call(f, args) => {
            let v: Option<Vec<f64>> = args.iter().map(const_eval).collect();
            let v = v?;
            match (f.as_str(), v.as_slice()) {
                ("floor", [a]) => libm::floor(*a),
                ("ceil", [a]) => libm::ceil(*a),
                ("round", [a]) => libm::round(*a),
                ("abs", [a]) => a.abs(),
                ("sqrt", [a]) => libm::sqrt(*a),
                ("sin", [a]) => libm::sin(*a),
                ("cos", [a]) => libm::cos(*a),
                ("exp", [a]) => libm::exp(*a),
                ("ln", [a]) => libm::log(*a),
                ("pow", [a, b]) => libm::pow(*a, *b),
                ("min", [a, b]) => a.min(*b),
                ("max", [a, b]) => a.max(*b),
                _ => return None,
            }
        }
    })
}

type Piece = (String, Vec<String>, Vec<usize>);

/// Expands live braces: the cartesian product, leftmost generator slowest.
fn braces(s: &str, span: Span) -> Result<Vec<Piece>, Diagnostic> {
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
        let close = closing(&chars, i, ('{', '}')).ok_or_else(|| {
            Diagnostic::error("E203", "unclosed `{` in a name or value", span)
                .label("`{` without `}`")
                .hint("write `\\{` for a literal brace")
        })?;
        let inner: String = chars[i + 1..close].iter().collect();
        let items = brace_items(&inner, span)?;
        let total = results.len().saturating_mul(items.len());
        if total > MAX_EXPANSION {
            return Err(Diagnostic::error(
                "E204",
                format!("generator expands to more than {MAX_EXPANSION} names"),
                span,
            )
            .label("too many names")
            .hint("a generator this large is almost certainly a typo in a range bound"));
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
        results = next;
        i = close + 1;
    }
    Ok(results)
}

/// The items of one brace: alternatives `a,b{c,d}` or a numeric range.
fn brace_items(inner: &str, span: Span) -> Result<Vec<String>, Diagnostic> {
    let alts = split_top(inner);
    if alts.len() == 1 {
        if let Some(r) = range(inner, span)? {
            return Ok(r);
        }
        if let Some(r) = repeat(inner, span)? {
            return Ok(r);
        }
    }
    let mut out = Vec::new();
    for a in alts {
        for (text, _, _) in braces(&a, span)? {
            out.push(text);
        }
        if out.len() > MAX_EXPANSION {
            return Err(Diagnostic::error(
                "E204",
                format!("generator expands to more than {MAX_EXPANSION} names"),
                span,
            )
            .label("too many names"));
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
fn repeat(s: &str, span: Span) -> Result<Option<Vec<String>>, Diagnostic> {
    let Some((n, item)) = s.split_once('*') else { return Ok(None) };
    let Ok(n) = n.trim().parse::<usize>() else { return Ok(None) };
    let once: Vec<String> = braces(item, span)?.into_iter().map(|(text, _, _)| text).collect();
    if n.saturating_mul(once.len()) > MAX_EXPANSION {
        return Err(Diagnostic::error(
            "E204",
            format!("repetition {{{s}}} expands to more than {MAX_EXPANSION} names"),
            span,
        )
        .label("too many names"));
    }
    Ok(Some((0..n).flat_map(|_| once.iter().cloned()).collect()))
}

/// `a:b`, `a:step:b`, `a:+n`: inclusive numeric ranges; None when the text is not a range.
fn range(s: &str, span: Span) -> Result<Option<Vec<String>>, Diagnostic> {
    let parts: Vec<&str> = s.split(':').map(str::trim).collect();
    if parts.len() < 2 || parts.len() > 3 {
        return Ok(None);
    }
    let num = |p: &str| p.parse::<f64>().ok();
    let (first, last_raw) = (parts[0], parts[parts.len() - 1]);
    let (Some(a), Some(bv)) = (num(first), num(last_raw.trim_start_matches('+'))) else { return Ok(None) };
    let b = if last_raw.starts_with('+') { a + bv } else { bv };
    let step = if parts.len() == 3 { num(parts[1]).ok_or_else(|| bad_range(s, span))? } else { 1.0 };
    if step <= 0.0 || !step.is_finite() || !a.is_finite() || !b.is_finite() {
        return Err(bad_range(s, span));
    }
    let count = ((b - a).abs() / step + 1e-9).floor() + 1.0;
    if count > MAX_EXPANSION as f64 {
        return Err(Diagnostic::error(
            "E204",
            format!("range {{{s}}} has {count} items (limit {MAX_EXPANSION})"),
            span,
        )
        .label("too many names"));
    }
    let dir = if b >= a { 1.0 } else { -1.0 };
    Ok(Some((0..count as usize).map(|k| format_number(a + dir * step * k as f64)).collect()))
}

fn bad_range(s: &str, span: Span) -> Diagnostic {
    Diagnostic::error("E204", format!("bad range `{{{s}}}`"), span)
        .label("not a valid range")
        .hint("ranges are {from:to} or {from:step:to} with a positive step, e.g. {0:2:10}")
}
