//! session/select/parse: a `-m` selector string in Codyn's pipeline form, read into steps.
//!
//! Owns: the tokens of a selector read from a string as Codyn reads `-m` (codyn-selectors.md
//! 1.5: outside quotes and regexes, spaces, bare numbers and `<` `>` `:` are dropped, so a
//! number argument is written `subset("2")`), the grammar `['|'] item { ('|' | '.') item }`
//! with `.` meaning `| children |` (1.1), pseudo-selector names (known, supported, or a typo
//! of one), a trailing `[r,c]` element pick, and Codyn's regex escapes (`\/ \@ \$ \\`; any
//! other backslash dropped, so `/n\\d/` is PCRE `n\d`; a bare `$` dropped).

use crate::diagnostic::did_you_mean;

/// One step of a pipeline.
#[derive(Clone, Debug)]
pub enum Step {
    /// Keep elements whose name is one of the text's brace expansions (a glob with `*`, `?`).
    Name(String),
    /// Keep elements whose whole name matches; the regex as written, for messages.
    Regex(regex::Regex, String),
    /// A pseudo-selector and its arguments (each a pipeline; empty ones dropped).
    Pseudo(&'static str, Vec<Vec<Step>>),
}

/// The pseudo-selectors `-m` evaluates.
pub const SUPPORTED: &[&str] = &[
    "children",
    "parent",
    "self",
    "root",
    "nodes",
    "variables",
    "objects",
    "first",
    "last",
    "reverse",
    "unique",
    "subset",
    "recurse",
    "if",
    "not",
    "has-flag",
];

/// Codyn's other pseudo-selectors: known, but nothing in a flat network they could select
/// (edges, templates, functions, ...), or needing expansion contexts `-m` does not keep.
const UNSUPPORTED: &[&str] = &[
    "templates-root",
    "applied-templates",
    "edges",
    "templates",
    "name",
    "from-set",
    "type",
    "imports",
    "actions",
    "functions",
    "input",
    "inputs",
    "output",
    "outputs",
    "input-name",
    "output-name",
    "sort",
    "has-template",
    "ifstr",
    "notstr",
    "xor",
    "siblings",
    "debug",
    "append-context",
    "count",
    "reduce",
];

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Str(String),
    Regex(String),
    Word(String),
    Pipe,
    Dot,
    Open,
    Close,
    Comma,
}

/// A parsed selector: its steps and the `[row, col]` element pick, if any.
#[derive(Clone, Debug)]
pub struct Parsed {
    /// The pipeline.
    pub steps: Vec<Step>,
    /// `[r,c]` after the selector.
    pub pick: Option<(u32, u32)>,
}

/// Whether a selector uses the pipeline form (a `|` or a `/regex/` outside quotes); plain
/// paths and globs keep the path matcher.
pub fn is_pipeline(sel: &str) -> bool {
    let mut quoted = false;
    let mut prev = ' ';
    for c in sel.chars() {
        match c {
            '"' if prev != '\\' => quoted = !quoted,
            '|' | '/' if !quoted => return true,
            _ => {}
        }
        prev = c;
    }
    false
}

/// Parses a selector string.
pub fn parse(sel: &str) -> Result<Parsed, String> {
    let (body, pick) = split_pick(sel)?;
    let toks = lex(body)?;
    let mut p = Parser { toks, pos: 0, depth: 0 };
    let steps = p.pipeline()?;
    match p.toks.get(p.pos) {
        None => Ok(Parsed { steps, pick }),
        Some(t) => Err(format!("unexpected {} in selector `{sel}`", show(t))),
    }
}

/// A `[row, col]` element pick.
type Pick = Option<(u32, u32)>;

/// Splits a trailing `[r,c]` element pick off (outside quotes, regexes and parentheses).
fn split_pick(sel: &str) -> Result<(&str, Pick), String> {
    let s = sel.trim_end();
    if !s.ends_with(']') {
        return Ok((s, None));
    }
    let (mut quoted, mut regex, mut depth, mut open) = (false, false, 0i32, None);
    let mut prev = ' ';
    for (i, c) in s.char_indices() {
        match c {
            '"' if prev != '\\' && !regex => quoted = !quoted,
            '/' if prev != '\\' && !quoted => regex = !regex,
            '(' if !quoted && !regex => depth += 1,
            ')' if !quoted && !regex => depth -= 1,
            '[' if !quoted && !regex && depth == 0 => open = Some(i),
            _ => {}
        }
        prev = c;
    }
    let Some(i) = open else { return Ok((s, None)) };
    let inner = &s[i + 1..s.len() - 1];
    let nums: Vec<Option<u32>> = inner.split(',').map(|x| x.trim().parse().ok()).collect();
    match nums.as_slice() {
        [Some(r), Some(c)] => Ok((&s[..i], Some((*r, *c)))),
        _ => Err(format!("bad element pick `[{inner}]`: expected `[row,col]` with 0-based numbers, e.g. `A[1,0]`")),
    }
}

fn show(t: &Tok) -> String {
    match t {
        Tok::Str(s) => format!("\"{s}\""),
        Tok::Regex(s) => format!("/{s}/"),
        Tok::Word(w) => format!("`{w}`"),
        Tok::Pipe => "`|`".into(),
        Tok::Dot => "`.`".into(),
        Tok::Open => "`(`".into(),
        Tok::Close => "`)`".into(),
        Tok::Comma => "`,`".into(),
    }
}

fn lex(s: &str) -> Result<Vec<Tok>, String> {
    let chars: Vec<char> = s.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        match c {
            '"' | '/' => {
                // A quoted string (kept verbatim for the brace expander) or a regex body.
                let mut j = i + 1;
                let mut body = String::new();
                while j < chars.len() && chars[j] != c {
                    if chars[j] == '\\' && j + 1 < chars.len() {
                        body.push(chars[j]);
                        j += 1;
                    }
                    body.push(chars[j]);
                    j += 1;
                }
                if j >= chars.len() {
                    let what = if c == '"' { "string" } else { "regex" };
                    return Err(format!("unterminated {what} `{}` in selector `{s}`", &s[byte(&chars, i)..]));
                }
                out.push(if c == '"' { Tok::Str(body) } else { Tok::Regex(body) });
                i = j + 1;
            }
            '|' => (out.push(Tok::Pipe), i += 1).1,
            '.' => (out.push(Tok::Dot), i += 1).1,
            '(' => (out.push(Tok::Open), i += 1).1,
            ')' => (out.push(Tok::Close), i += 1).1,
            ',' => (out.push(Tok::Comma), i += 1).1,
            // Dropped, as Codyn drops them from selector strings.
            '<' | '>' | ':' => i += 1,
            c if c.is_whitespace() => i += 1,
            c if c.is_ascii_digit()
                || (matches!(c, '-' | '+') && chars.get(i + 1).is_some_and(char::is_ascii_digit)) =>
            {
                // A bare number is dropped (`subset(2)` is `subset()`; write `subset("2")`);
                // digits running into a name (`2x`) are a word.
                let mut j = i + 1;
                while j < chars.len() && (chars[j].is_ascii_digit() || chars[j] == '.') {
                    j += 1;
                }
                if j >= chars.len() || is_separator(chars[j]) {
                    i = j;
                } else {
                    out.push(Tok::Word(word(&chars, &mut i)));
                }
            }
            _ => out.push(Tok::Word(word(&chars, &mut i))),
        }
    }
    Ok(out)
}

fn byte(chars: &[char], i: usize) -> usize {
    chars[..i].iter().map(|c| c.len_utf8()).sum()
}

fn is_separator(c: char) -> bool {
    matches!(c, '"' | '/' | '|' | '.' | '(' | ')' | ',' | '<' | '>' | ':') || c.is_whitespace()
}

/// A bare word; braces keep their contents (`h{1:3}` is one word).
fn word(chars: &[char], i: &mut usize) -> String {
    let mut w = String::new();
    let mut depth = 0;
    while *i < chars.len() {
        let c = chars[*i];
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            c if depth <= 0 && is_separator(c) => break,
            _ => {}
        }
        w.push(c);
        *i += 1;
    }
    w
}

struct Parser {
    toks: Vec<Tok>,
    pos: usize,
    /// Pseudo-selector arguments open (bounded by [`MAX_NESTING`]).
    depth: usize,
}

/// How deep pseudo-selector arguments may nest (`if(if(...))`).
pub const MAX_NESTING: usize = 32;

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos)
    }

    fn pipeline(&mut self) -> Result<Vec<Step>, String> {
        let mut steps = Vec::new();
        let mut after_pipe = false;
        if self.peek() == Some(&Tok::Pipe) {
            self.pos += 1;
            after_pipe = true;
        }
        steps.push(self.item(after_pipe)?);
        loop {
            match self.peek() {
                Some(Tok::Pipe) => {
                    self.pos += 1;
                    steps.push(self.item(true)?);
                }
                Some(Tok::Dot) => {
                    self.pos += 1;
                    steps.push(Step::Pseudo("children", vec![]));
                    steps.push(self.item(false)?);
                }
                _ => return Ok(steps),
            }
        }
    }

    fn item(&mut self, after_pipe: bool) -> Result<Step, String> {
        let Some(t) = self.toks.get(self.pos).cloned() else {
            return Err("a selector ends where a name, /regex/ or pseudo-selector is expected".into());
        };
        self.pos += 1;
        match t {
            Tok::Str(s) => Ok(Step::Name(s)),
            Tok::Regex(body) => {
                let re = regex::Regex::new(&format!("^(?:{})$", crate::model::codyn_regex(&body)))
                    .map_err(|e| format!("bad regular expression `/{body}/`: {}", gist(&e.to_string())))?;
                Ok(Step::Regex(re, body))
            }
            Tok::Word(w) => {
                let call = self.peek() == Some(&Tok::Open);
                if let Some(&name) = SUPPORTED.iter().find(|p| **p == w) {
                    let args = if call { self.args()? } else { vec![] };
                    return Ok(Step::Pseudo(name, args));
                }
                if UNSUPPORTED.contains(&w.as_str()) {
                    return Err(format!(
                        "pseudo-selector `{w}` is not supported in -m (the flat network has nodes and \
                         variables only); supported: {}",
                        SUPPORTED.join(", ")
                    ));
                }
                // After a `|` a bare word very close to a pseudo-selector is taken as its typo
                // (a name filter is quoted: `| "frist"`).
                let close = SUPPORTED.iter().any(|p| strsim::jaro_winkler(&w, p) > 0.92);
                if call || (after_pipe && close) {
                    let hint =
                        did_you_mean(&w, SUPPORTED.iter().copied()).map(|h| format!(" ({h})")).unwrap_or_default();
                    return Err(format!(
                        "unknown pseudo-selector `{w}`{hint}; supported: {}; quote a name: `\"{w}\"`",
                        SUPPORTED.join(", ")
                    ));
                }
                Ok(Step::Name(w))
            }
            other => Err(format!("{} where a name, /regex/ or pseudo-selector is expected", show(&other))),
        }
    }

    /// `( sel {, sel} )`; empty arguments (a dropped number) are left out.
    fn args(&mut self) -> Result<Vec<Vec<Step>>, String> {
        self.pos += 1; // `(`
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(format!("pseudo-selector arguments nest deeper than {MAX_NESTING}"));
        }
        let mut args = Vec::new();
        loop {
            match self.peek() {
                Some(Tok::Close) => {
                    self.pos += 1;
                    self.depth -= 1;
                    return Ok(args);
                }
                Some(Tok::Comma) => self.pos += 1,
                None => return Err("a pseudo-selector's `(` is not closed".into()),
                Some(_) => args.push(self.pipeline()?),
            }
        }
    }
}

/// The gist of a `regex` error (its last line, without `error: `).
fn gist(s: &str) -> String {
    let last = s.lines().rfind(|l| !l.trim().is_empty()).unwrap_or(s).trim();
    last.strip_prefix("error: ").unwrap_or(last).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(steps: &[Step]) -> Vec<String> {
        steps
            .iter()
            .map(|s| match s {
                Step::Name(n) => format!("name {n}"),
                Step::Regex(_, b) => format!("re {b}"),
                Step::Pseudo(p, a) => format!("{p}/{}", a.len()),
            })
            .collect()
    }

    #[test]
    fn dots_are_children_and_numbers_are_dropped() {
        let p = parse(r#"/state_.*/."{x,y}""#).unwrap();
        assert_eq!(names(&p.steps), ["re state_.*", "children/0", "name {x,y}"]);
        assert_eq!(names(&parse("| nodes . x").unwrap().steps), ["nodes/0", "children/0", "name x"]);
        // `subset(2)` loses its number (Codyn's string selectors), `subset("2")` keeps it.
        assert_eq!(names(&parse("| subset(2)").unwrap().steps), ["subset/0"]);
        assert_eq!(names(&parse("| subset(\"2\", \"1\")").unwrap().steps), ["subset/2"]);
        // `<` `>` `:` are dropped, so a `<k>:` capture leaves two words in a row.
        assert!(parse("|<k>:nodes").unwrap_err().contains("unexpected `nodes`"));
    }

    #[test]
    fn element_picks_and_errors() {
        let p = parse("/m/.A[1,0]").unwrap();
        assert_eq!(p.pick, Some((1, 0)));
        assert!(parse("/m/.A[x]").unwrap_err().contains("bad element pick"));
        assert!(parse("| frist").unwrap_err().contains("unknown pseudo-selector `frist` (did you mean `first`?)"));
        assert!(parse("| bogus(\"a\")").unwrap_err().contains("unknown pseudo-selector `bogus`"));
        assert!(parse("| edges").unwrap_err().contains("`edges` is not supported"));
        assert!(parse("/(/").unwrap_err().contains("bad regular expression `/(/`"));
        assert!(parse("/abc").unwrap_err().contains("unterminated regex"));
        assert!(parse("| nodes |").unwrap_err().contains("ends where"));
        assert!(parse("| subset(\"1\"").unwrap_err().contains("not closed"));
        let deep = format!("| {}x{}", "if(".repeat(40), ")".repeat(40));
        assert!(parse(&deep).unwrap_err().contains("nest deeper than 32"));
        assert!(parse(&format!("| {}x{}", "if(".repeat(32), ")".repeat(32))).is_ok());
    }

    #[test]
    fn the_pipeline_form_is_recognised() {
        assert!(is_pipeline("/x/") && is_pipeline("| nodes") && is_pipeline("\"a\" | first"));
        assert!(!is_pipeline("h*.x") && !is_pipeline("\"h{1:3}\".x") && !is_pipeline("n.A[1,0]"));
        assert!(!is_pipeline("\"a|b\""));
    }

    #[test]
    fn regex_escapes_follow_codyn() {
        assert_eq!(crate::model::codyn_regex(r"n\\d"), r"n\d");
        assert_eq!(crate::model::codyn_regex(r"n\d"), "nd");
        assert_eq!(crate::model::codyn_regex(r"a\/b$"), "a/b");
    }
}
