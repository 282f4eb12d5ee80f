//! syntax: `.cdn` text to the syntax tree, and expression text to [`ast::ExprAst`].
//!
//! Owns: the pest grammar binding (`grammar/cdn.pest`), the conversion of pest pairs into the
//! data-only AST, doc-comment attachment, and syntax errors (codes E1xx):
//! E101 syntax error, E102 nesting too deep, E103 bad number, E104 matrix or index syntax not
//! supported yet, E105 construct not supported yet. (A file that is not UTF-8 is E004, from
//! `source`, which reads every file.)
//! It does not expand generators or resolve names (that is `model`).

pub mod ast;
mod columns;
mod convert;
mod exprs;
mod select;

use crate::diagnostic::Diagnostic;
use crate::source::{FileId, SourceMap, Span};
use pest::Parser as _;

mod parser {
    #![allow(missing_docs)]
    /// The pest parser generated from `grammar/cdn.pest`.
    #[derive(pest_derive::Parser)]
    #[grammar = "../grammar/cdn.pest"]
    pub(crate) struct CdnParser;
}
use parser::{CdnParser, Rule};

/// Deepest bracket nesting accepted in text as written (pest recurses per level).
pub const MAX_NESTING: usize = 200;

/// Deepest bracket nesting accepted in text that macros or the model made (a polynomial's
/// pieces become a `?:` chain nested one level per piece).
pub const MAX_GENERATED_NESTING: usize = 5000;

/// Parses a whole file already added to `map`.
pub fn parse_file(map: &SourceMap, file: FileId) -> Result<ast::File, Vec<Diagnostic>> {
    let text = &map.file(file).expect("file id comes from this map").text;
    let depth = check_nesting(text, file, 0, MAX_NESTING)?;
    let pairs = parse_with_room(Rule::file, text, depth).map_err(|e| vec![pest_error_in(e, file, 0, text)])?;
    convert::file(pairs, file, text)
}

/// Parses the text of one expression. `base` is where `text` starts in `file` when the text
/// is exactly the source (no macro changed it); otherwise spans fall back to `whole`.
pub fn parse_expr(text: &str, base: Option<usize>, whole: Span) -> Result<ast::ExprAst, Diagnostic> {
    let file = whole.file;
    let offset = base.unwrap_or(0);
    let fix = |d: Diagnostic| if base.is_some() { d } else { relocate(d, whole) };
    let limit = if base.is_some() { MAX_NESTING } else { MAX_GENERATED_NESTING };
    let depth = check_nesting(text, file, offset, limit).map_err(|mut v| fix(v.remove(0)))?;
    let text = &*columns::matrix_commas(text);
    let pairs =
        parse_with_room(Rule::expression, text, depth).map_err(|e| fix(pest_error_in(e, file, offset, text)))?;
    let pos = exprs::Pos { file, offset, whole: if base.is_some() { None } else { Some(whole) } };
    exprs::expression(pairs, &pos).map_err(fix)
}

/// Stack pest may need per byte of input: it recurses once per level of `?:`, `^` and
/// brackets, at most about 150 bytes of stack per byte of `1^1^1...` (measured in release).
const PARSE_STACK_PER_BYTE: usize = 512;

/// Stack pest needs besides (it stops with an error when less than 64 KB are left).
const PARSE_STACK_BASE: usize = 256 * 1024;

/// Stack pest may need per level of bracket nesting (a `(` goes down a dozen rules, from
/// `expression` to `primary`).
const PARSE_STACK_PER_LEVEL: usize = 32 * 1024;

/// The most stack a parse gets (the `tensile` binary once ran on a thread this large).
const PARSE_STACK_MAX: usize = 512 * 1024 * 1024;

/// Runs pest with the stack its recursion may need for `text` nested `depth` levels deep, so
/// whether a text parses does not depend on the calling thread's stack.
fn parse_with_room(
    rule: Rule,
    text: &str,
    depth: usize,
) -> Result<pest::iterators::Pairs<'_, Rule>, pest::error::Error<Rule>> {
    let room = text
        .len()
        .saturating_mul(PARSE_STACK_PER_BYTE)
        .saturating_add(depth.saturating_mul(PARSE_STACK_PER_LEVEL))
        .saturating_add(PARSE_STACK_BASE);
    crate::ir::stack::with_room(room.min(PARSE_STACK_MAX), || CdnParser::parse(rule, text))
}

fn relocate(mut d: Diagnostic, whole: Span) -> Diagnostic {
    for l in &mut d.labels {
        l.span = whole;
    }
    d
}

/// The deepest bracket nesting of `text`, or E102 past `limit` (in text as written, at the
/// bracket; in made text, `limit` is [`MAX_GENERATED_NESTING`] and the message says so).
fn check_nesting(text: &str, file: FileId, offset: usize, limit: usize) -> Result<usize, Vec<Diagnostic>> {
    let (mut depth, mut deepest) = (0usize, 0usize);
    for (i, c) in text.char_indices() {
        match c {
            '{' | '(' | '[' => depth += 1,
            '}' | ')' | ']' => depth = depth.saturating_sub(1),
            _ => {}
        }
        deepest = deepest.max(depth);
        if depth > limit {
            let span = Span::new(file, offset + i, offset + i + 1);
            let d = if limit == MAX_NESTING {
                Diagnostic::error("E102", format!("nesting deeper than {limit} levels"), span)
                    .label("too deep here")
                    .hint("split the expression or the block into smaller named pieces")
            } else {
                Diagnostic::error(
                    "E102",
                    format!("this value expands to an expression nested deeper than {limit} levels"),
                    span,
                )
                .label("expands too deep")
                .hint("use fewer pieces, generated terms or nested macros in one value")
            };
            return Err(vec![d]);
        }
    }
    Ok(deepest)
}

/// A syntax error; one at the very end of the input points at the last real character
/// instead (a place past the last line cannot be shown) and says which brackets are open.
fn pest_error_in(e: pest::error::Error<Rule>, file: FileId, offset: usize, text: &str) -> Diagnostic {
    let at_end = match e.location {
        pest::error::InputLocation::Pos(p) => p >= text.trim_end().len(),
        pest::error::InputLocation::Span((s, _)) => s >= text.trim_end().len(),
    };
    let unclosed = match e.location {
        pest::error::InputLocation::Pos(p) | pest::error::InputLocation::Span((p, _)) => {
            !text[p.min(text.len())..].chars().skip(1).any(|c| c == '"')
        }
    };
    let pos = match e.location {
        pest::error::InputLocation::Pos(p) | pest::error::InputLocation::Span((p, _)) => p.min(text.len()),
    };
    let mut d = pest_error(e, file, offset);
    if !unclosed {
        d.hint = None;
    }
    if let Some((open, close)) = string_closed_late(text, pos) {
        return unclosed_string(d, text, file, offset, open, close);
    }
    if at_end {
        let last = text.trim_end().len();
        let start = text[..last].char_indices().last().map(|(i, _)| i).unwrap_or(0);
        for l in &mut d.labels {
            l.span = Span::new(file, offset + start, offset + last.max(start + 1));
        }
        d.message = "syntax error: unexpected end of input".into();
        let opens = text.matches(['(', '{', '[']).count();
        let closes = text.matches([')', '}', ']']).count();
        if opens > closes {
            d = d.hint(format!("{} bracket(s) opened here are never closed", opens - closes));
        }
    }
    d
}

/// The string literal that most likely lost its closing quote, when the error at `pos` is on
/// the line where a string spanning several lines ends: the `"` that ended it is then the
/// opening quote of a later string, and the real mistake is at the string's start. Returns
/// the byte offsets of its opening and closing quotes. (Strings may span lines, as a long
/// matrix does; one that closes and is followed by an error on that very line rarely does.)
fn string_closed_late(text: &str, pos: usize) -> Option<(usize, usize)> {
    let b = text.as_bytes();
    let (mut i, mut found) = (0, None);
    while i < b.len() && i < pos {
        match b[i] {
            b'#' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'"' => {
                let open = i;
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                if i >= b.len() {
                    return None;
                }
                if i < pos && text[open..i].contains('\n') && !text[i..pos].contains('\n') {
                    found = Some((open, i));
                }
            }
            _ => {}
        }
        i += 1;
    }
    found
}

/// The diagnostic of a string that is not closed on its line: at its opening quote, with the
/// parser's complaint as a second label and a hint.
fn unclosed_string(d: Diagnostic, text: &str, file: FileId, offset: usize, open: usize, close: usize) -> Diagnostic {
    let line_of = |at: usize| text[..at].matches('\n').count() + 1;
    let (open_line, close_line) = (line_of(open), line_of(close));
    let first = d.labels.first().cloned();
    let mut out = Diagnostic::error(
        "E101",
        "syntax error: a string is not closed on its line",
        Span::new(file, offset + open, offset + open + 1),
    )
    .label("this string is never closed on its line");
    if let Some(l) = first {
        out = out.with_label(l.span, format!("so the parser is lost here: {}", l.message));
    }
    out.hint(format!(
        "add the closing `\"` on line {open_line}: as written, the string runs on to the `\"` on line {close_line}"
    ))
}

fn pest_error(e: pest::error::Error<Rule>, file: FileId, offset: usize) -> Diagnostic {
    use pest::error::{ErrorVariant, InputLocation};
    let (a, b) = match e.location {
        InputLocation::Pos(p) => (p, p + 1),
        InputLocation::Span((s, t)) => (s, t.max(s + 1)),
    };
    let span = Span::new(file, offset + a, offset + b);
    let expected = match &e.variant {
        ErrorVariant::ParsingError { positives, .. } => describe(positives),
        ErrorVariant::CustomError { message } => message.clone(),
    };
    let found = e.line().get(e.line_col_pos()).unwrap_or("");
    let found = found.chars().next().map(|c| format!("`{c}`")).unwrap_or_else(|| "end of input".into());
    let d = Diagnostic::error("E101", format!("syntax error: unexpected {found}"), span)
        .label(format!("expected {expected}"));
    if found == "`\"`" {
        return d.hint("this string is never closed: add the closing `\"`");
    }
    d
}

trait LineColPos {
    fn line_col_pos(&self) -> std::ops::RangeFrom<usize>;
}

impl LineColPos for pest::error::Error<Rule> {
    fn line_col_pos(&self) -> std::ops::RangeFrom<usize> {
        let col = match self.line_col {
            pest::error::LineColLocation::Pos((_, c)) | pest::error::LineColLocation::Span((_, c), _) => c,
        };
        let byte = self.line().char_indices().nth(col.saturating_sub(1)).map(|(i, _)| i).unwrap_or(self.line().len());
        byte..
    }
}

fn describe(rules: &[Rule]) -> String {
    let mut words: Vec<&str> = rules.iter().map(|r| rule_word(*r)).collect();
    words.sort();
    words.dedup();
    match words.len() {
        0 => "something else".into(),
        1 => words[0].into(),
        _ => format!("{} or {}", words[..words.len() - 1].join(", "), words[words.len() - 1]),
    }
}

fn rule_word(r: Rule) -> &'static str {
    match r {
        Rule::EOI => "the end of the input",
        Rule::item | Rule::body | Rule::var_stmt | Rule::target => "a statement",
        Rule::block => "`{`",
        Rule::name | Rule::string | Rule::ident => "a name",
        Rule::value | Rule::single_value | Rule::multi_value => "a value",
        Rule::assign_op => "`=`, `?=`, `+=` or `<=`",
        Rule::flags | Rule::flag => "a flag",
        Rule::template_list | Rule::template_ref | Rule::template_path | Rule::template_multi => "a template name",
        Rule::edge_head | Rule::edge_from_to => "an edge header",
        Rule::define_item | Rule::define_op => "a define",
        Rule::setting => "a setting",
        Rule::ternary
        | Rule::or_expr
        | Rule::and_expr
        | Rule::eq_expr
        | Rule::cmp_expr
        | Rule::add_expr
        | Rule::mul_expr
        | Rule::unary
        | Rule::power
        | Rule::postfix
        | Rule::primary => "an expression",
        Rule::eq_op | Rule::cmp_op | Rule::add_op | Rule::mul_op | Rule::pow_op => "an operator",
        Rule::postfix_op | Rule::e_prime | Rule::e_transpose | Rule::e_square => "a postfix operator",
        Rule::call => "a call",
        Rule::e_ident | Rule::e_path => "a name",
        Rule::e_number | Rule::number => "a number",
        _ => "a token",
    }
}
