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
    /// Records a build-time warning (a Codyn quirk that changes what a text means).
    fn warn(&self, _d: Diagnostic) {}
}

const LBRACE: char = '\u{E000}';
const RBRACE: char = '\u{E001}';
const COMMA: char = '\u{E002}';
const COLON: char = '\u{E003}';
/// Marks where substitution set aside a brace's `|t` operations: `DEFER k DEFER_END`.
pub(super) const DEFER: char = '\u{E004}';
pub(super) const DEFER_END: char = '\u{E005}';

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
    let (substituted, deferred) = substitute_deferred(&t.raw, scope, t.span)?;
    let mut out = Vec::new();
    for (k, (text, groups, idx)) in
        super::generate::braces(&substituted, &deferred, scope, t.span)?.into_iter().enumerate()
    {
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

pub(super) fn unprotect(s: &str) -> String {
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
    substitute_with(raw, scope, span, None)
}

/// [`substitute`], setting aside the raw text of each brace's `|t` / `||t` operations (they
/// are expanded per item later, [`super::generate`]).
pub(super) fn substitute_deferred(
    raw: &str,
    scope: &dyn Scope,
    span: Span,
) -> Result<(String, Vec<String>), Diagnostic> {
    let mut deferred = Vec::new();
    let s = substitute_with(raw, scope, span, Some(&mut deferred))?;
    Ok((s, deferred))
}

/// A piece of a text between substitutions.
enum Seg {
    Lit(String),
    Ref(usize),
    Calc(String),
    Cond(String),
}

/// Splits a text into literal text, references and `$(...)`, then evaluates them right to
/// left, as Codyn does (4.1: `"@c[+] @c[+]"` gives `1 0`).
fn substitute_with(
    raw: &str,
    scope: &dyn Scope,
    span: Span,
    mut defer: Option<&mut Vec<String>>,
) -> Result<String, Diagnostic> {
    let chars: Vec<char> = raw.chars().collect();
    let (mut segs, mut lit, mut open) = (Vec::new(), String::new(), Vec::new());
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied();
        if c == '\\' {
            let (text, used) = escape(next, chars.get(i + 2).copied());
            lit.push_str(&text);
            i += used;
            continue;
        }
        if c == '@' || (c == '$' && (next == Some('(') || (next == Some('$') && chars.get(i + 2) == Some(&'(')))) {
            segs.push(Seg::Lit(std::mem::take(&mut lit)));
            let (seg, end) = special(&chars, i, span)?;
            segs.push(seg);
            i = end;
            continue;
        }
        match c {
            '{' => open.push(i),
            '}' => {
                open.pop();
            }
            '|' => {
                if let (Some(d), Some(&o)) = (defer.as_deref_mut(), open.last()) {
                    if let Some(close) = closing_raw(&chars, o) {
                        d.push(chars[i..close].iter().collect());
                        lit.push(DEFER);
                        lit.push_str(&(d.len() - 1).to_string());
                        lit.push(DEFER_END);
                        i = close;
                        continue;
                    }
                }
            }
            _ => {}
        }
        lit.push(c);
        i += 1;
    }
    segs.push(Seg::Lit(lit));
    let mut texts = vec![String::new(); segs.len()];
    for (k, seg) in segs.iter().enumerate().rev() {
        texts[k] = match seg {
            Seg::Lit(s) => s.clone(),
            Seg::Ref(at) => reference(&chars, *at, scope, span)?.0,
            Seg::Calc(inner) => calc(&unprotect(&substitute(inner, scope, span)?), span)?,
            Seg::Cond(inner) => conditional(&substitute(inner, scope, span)?, span)?,
        };
    }
    Ok(texts.concat())
}

/// The reference or `$(...)` / `$$(...)` starting at `i`, and the index after it.
fn special(chars: &[char], i: usize, span: Span) -> Result<(Seg, usize), Diagnostic> {
    if chars[i] == '@' {
        return Ok((Seg::Ref(i), ref_end(chars, i, span)?));
    }
    let cond = chars[i + 1] == '$';
    let open = i + 1 + usize::from(cond);
    let what = if cond { "$$(" } else { "$(" };
    let close = closing(chars, open, ('(', ')')).ok_or_else(|| {
        Diagnostic::error("E202", format!("unclosed `{what}`"), span).label(format!("`{what}` without `)`"))
    })?;
    let inner: String = chars[open + 1..close].iter().collect();
    Ok((if cond { Seg::Cond(inner) } else { Seg::Calc(inner) }, close + 1))
}

/// The index after the reference at `at` (its name and optional `[...]` suffix).
fn ref_end(chars: &[char], at: usize, span: Span) -> Result<usize, Diagnostic> {
    let mut i = at;
    while i < chars.len() && chars[i] == '@' {
        i += 1;
    }
    if chars.get(i) == Some(&'[') {
        let close = closing(chars, i, ('[', ']'))
            .ok_or_else(|| Diagnostic::error("E201", "unclosed `@[`", span).label("`@[` without `]`"))?;
        i = close + 1;
    } else if i < chars.len() && chars[i].is_ascii_digit() {
        while i < chars.len() && chars[i].is_ascii_digit() {
            i += 1;
        }
    } else {
        while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
            i += 1;
        }
    }
    if chars.get(i) == Some(&'[') {
        if let Some(close) = closing(chars, i, ('[', ']')) {
            i = close + 1;
        }
    }
    Ok(i)
}

/// The `}` closing the live `{` at `open`, skipping escaped characters.
fn closing_raw(chars: &[char], open: usize) -> Option<usize> {
    let (mut depth, mut j) = (0, open);
    while j < chars.len() {
        match chars[j] {
            '\\' => j += 1,
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    return Some(j);
                }
            }
            _ => {}
        }
        j += 1;
    }
    None
}

/// A backslash as Codyn reads one (codyn-selectors.md 0): it escapes only `" @ $ \ | { }`
/// and any other backslash is dropped (`"{a\,b}"` is the two items a and b); `\\` leaves a
/// backslash for the generator, where it escapes `,` `:` `{` `}` (`"{a\\,b}"` is one item
/// `a,b`). Returns the text and the characters used.
fn escape(next: Option<char>, after: Option<char>) -> (String, usize) {
    match (next, after) {
        (Some('"' | '@' | '$' | '|' | '{' | '}'), _) => (protect(next.expect("some")).to_string(), 2),
        (Some('\\'), Some(c @ (',' | ':' | '{' | '}'))) => (protect(c).to_string(), 3),
        (Some('\\'), _) => ("\\".to_string(), 2),
        (Some(_), _) => (String::new(), 1),
        (None, _) => ("\\".to_string(), 1),
    }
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
pub(super) fn closing(chars: &[char], open: usize, pair: (char, char)) -> Option<usize> {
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
        let mut up = ats - 1;
        let Some(mut groups) = scope.groups(up) else { return Ok((String::new(), i)) };
        // A plain name's expansion has only `@0`; `@1` there (an error in Codyn) reads the
        // enclosing scope's group, as a tensile file written before the push expects.
        if up == 0 && k >= 1 && groups.len() == 1 && suffix.as_deref() != Some("~") {
            if let Some(outer) = scope.groups(1).filter(|g| k < g.len()) {
                (up, groups) = (1, outer);
            }
        }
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
            if let Ok(items) = super::generate::braces(v, &[], scope, Span::DUMMY) {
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
        // Codyn's broken decrement (4.1): `@x[--]` post-decrements a define called `x-`.
        "--" => Some(scope.bump(&format!("{name}-"), -1).unwrap_or(0).to_string()),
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
    use crate::ir::scalar;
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
        ExprKind::Unary(op, a) => scalar::unop(*op, const_eval(a)?),
        ExprKind::Binary(op, a, b) => scalar::binop(*op, const_eval(a)?, const_eval(b)?),
        ExprKind::Cond(c, a, b) => {
            if scalar::truth(const_eval(c)?) {
                const_eval(a)?
            } else {
                const_eval(b)?
            }
        }
        // The built-ins of the language, exactly as a run computes them (no `rand`).
        ExprKind::Call(f, args) => {
            let v: Option<Vec<f64>> = args.iter().map(const_eval).collect();
            let v = v?;
            let (func, lo, hi) = crate::ir::builtins::Func::lookup(f)?;
            if v.len() < lo || v.len() > hi {
                return None;
            }
            crate::ir::builtins::call(func, &v)
        }
    })
}
