//! Pest pairs of a document to the AST, one function per grammar rule, and doc attachment.

use super::ast::*;
use super::Rule;
use crate::diagnostic::Diagnostic;
use crate::source::{FileId, Span};
use pest::iterators::{Pair, Pairs};

type Res<T> = Result<T, Vec<Diagnostic>>;

fn tight_end(p: &Pair<Rule>) -> usize {
    match p.clone().into_inner().last() {
        Some(last) => tight_end(&last),
        None => p.as_span().end(),
    }
}

pub(super) struct Cx<'a> {
    file: FileId,
    text: &'a str,
    errors: Vec<Diagnostic>,
    /// Byte offsets of the text's newlines (line lookups by binary search: linear loading).
    newlines: Vec<usize>,
}

impl Cx<'_> {
    /// The span of a pair without the whitespace and comments pest consumed after its last
    /// token (an optional part that did not match still eats them).
    pub(super) fn span(&self, p: &Pair<Rule>) -> Span {
        Span::new(self.file, p.as_span().start(), tight_end(p))
    }

    fn line_of(&self, byte: usize) -> usize {
        self.newlines.partition_point(|&nl| nl < byte.min(self.text.len()))
    }
}

/// Converts the pairs of rule `file`.
pub(super) fn file(mut pairs: Pairs<Rule>, file: FileId, text: &str) -> Res<File> {
    let newlines = text.bytes().enumerate().filter(|&(_, b)| b == b'\n').map(|(i, _)| i).collect();
    let mut cx = Cx { file, text, errors: Vec::new(), newlines };
    let file_pair = pairs.next().expect("file rule");
    let body = file_pair.into_inner().next().expect("body");
    let (items, doc) = body_items(&mut cx, body);
    if cx.errors.is_empty() {
        Ok(File { items, doc })
    } else {
        Err(cx.errors)
    }
}

/// Items of a body, with doc blocks attached; returns the docs left for the enclosing object.
fn body_items(cx: &mut Cx, body: Pair<Rule>) -> (Vec<Item>, Vec<String>) {
    let mut items = Vec::new();
    let mut enclosing = Vec::new();
    let mut pending: Vec<String> = Vec::new();
    let mut last_doc_line = usize::MAX;
    for p in body.into_inner() {
        if p.as_rule() != Rule::item {
            continue;
        }
        let inner = p.into_inner().next().expect("item has one child");
        if inner.as_rule() == Rule::doc {
            let line = cx.line_of(inner.as_span().start());
            if !pending.is_empty() && line != last_doc_line.wrapping_add(1) {
                enclosing.append(&mut pending);
            }
            last_doc_line = line;
            let t = inner.into_inner().next().map(|t| t.as_str()).unwrap_or("");
            pending.push(t.strip_prefix(' ').unwrap_or(t).trim_end().to_string());
            continue;
        }
        let starts = cx.line_of(inner.as_span().start());
        if is_range_block(&pending) && starts > last_doc_line.wrapping_add(1) {
            enclosing.append(&mut pending);
        }
        if let Some(mut item) = item(cx, inner) {
            // Blocks (integrator, defines, templates, include) carry no docs of their own:
            // a doc block before them belongs to the enclosing object (a test range, say).
            if matches!(item.kind, ItemKind::Node(_) | ItemKind::Edge(_) | ItemKind::Var(_) | ItemKind::Event(_)) {
                item.doc = std::mem::take(&mut pending);
            } else {
                enclosing.append(&mut pending);
            }
            items.push(item);
        }
    }
    enclosing.append(&mut pending);
    (items, enclosing)
}

/// A lone `## from:step:to` line: a test range, which belongs to the enclosing object (the
/// network) when a blank line separates it from the next declaration.
fn is_range_block(lines: &[String]) -> bool {
    match lines {
        [one] => {
            let parts: Vec<&str> = one.trim().split(':').collect();
            (2..=3).contains(&parts.len()) && parts.iter().all(|p| p.trim().parse::<f64>().is_ok())
        }
        _ => false,
    }
}

fn item(cx: &mut Cx, p: Pair<Rule>) -> Option<Item> {
    let span = cx.span(&p);
    let kind = match p.as_rule() {
        Rule::node_decl => ItemKind::Node(node_decl(cx, p)),
        Rule::edge_decl => ItemKind::Edge(edge_decl(cx, p)),
        Rule::templates_block => {
            let block = p.into_inner().next().expect("block");
            ItemKind::Templates(block_items(cx, block).0)
        }
        Rule::defines_block => ItemKind::Defines(
            p.into_inner().filter(|q| q.as_rule() == Rule::define_item).map(|q| define(cx, q)).collect(),
        ),
        Rule::include_stmt => {
            let mut it = p.into_inner();
            let kw = it.next().expect("keyword");
            ItemKind::Include { once: kw.as_rule() == Rule::require_kw, path: name(cx, it.next().expect("name")) }
        }
        Rule::integrator_block => ItemKind::Integrator(
            p.into_inner()
                .filter(|q| q.as_rule() == Rule::setting)
                .map(|q| {
                    let mut it = q.into_inner();
                    let n = it.next().expect("setting name");
                    let key = Text { raw: n.as_str().to_ascii_lowercase(), quoted: false, span: cx.span(&n) };
                    (key, value(cx, it.next().expect("value")))
                })
                .collect(),
        ),
        Rule::unsupported => {
            let kw = p.into_inner().next().expect("keyword").as_str().to_ascii_lowercase();
            cx.errors.push(
                Diagnostic::error("E105", format!("`{kw}` is not supported by this version of tensile yet"), span)
                    .label("not supported yet")
                    .note(unsupported_why(&kw)),
            );
            ItemKind::Unsupported(kw)
        }
        Rule::var_stmt => ItemKind::Var(var_stmt(cx, p)),
        Rule::initial_state => ItemKind::InitialState(text(cx, p.into_inner().next().expect("state name"))),
        Rule::interface_block => ItemKind::Interface(
            p.into_inner().filter(|q| q.as_rule() == Rule::interface_item).map(|q| interface_item(cx, q)).collect(),
        ),
        Rule::import_stmt => {
            let mut it = p.into_inner();
            let path = name(cx, it.next().expect("file"));
            ItemKind::Import { path, name: name(cx, it.next().expect("as name")) }
        }
        Rule::polynomial_decl => {
            let mut it = p.into_inner();
            let n = name(cx, it.next().expect("name"));
            let pieces = it.filter(|q| q.as_rule() == Rule::piece).map(|q| piece(cx, q)).collect();
            ItemKind::Polynomial { name: n, pieces }
        }
        Rule::input_decl => input_decl(cx, p),
        Rule::set_stmt => set_stmt(cx, p),
        Rule::delete_stmt => ItemKind::Delete(
            p.into_inner().filter(|q| q.as_rule() == Rule::multi_sel).map(|q| super::select::multi(cx, q)).collect(),
        ),
        Rule::event_decl => ItemKind::Event(event_decl(cx, p)),
        Rule::object_decl => ItemKind::Object(node_decl(cx, p)),
        Rule::layout_stmt => ItemKind::Layout(layout(cx, p)),
        Rule::apply_stmt => {
            let mut templates = Vec::new();
            let mut to = None;
            for q in p.into_inner() {
                match q.as_rule() {
                    Rule::template_ref => templates.push(template_ref(cx, q)),
                    Rule::selector => to = Some(super::select::selector(cx, q)),
                    _ => {}
                }
            }
            ItemKind::Apply { templates, to }
        }
        Rule::debug_print => ItemKind::Ignored,
        _ => return None,
    };
    Some(Item { kind, span, doc: Vec::new() })
}

fn block_items(cx: &mut Cx, block: Pair<Rule>) -> (Vec<Item>, Vec<String>) {
    let body = block.into_inner().next().expect("block body");
    body_items(cx, body)
}

/// `layout ITEM` or `layout { ... }`: its items, defines and includes.
fn layout(cx: &mut Cx, p: Pair<Rule>) -> Vec<Item> {
    let mut out = Vec::new();
    let walk = |cx: &mut Cx, q: Pair<Rule>, out: &mut Vec<Item>| {
        let span = cx.span(&q);
        let kind = match q.as_rule() {
            Rule::layout_item => ItemKind::LayoutAt(super::select::layout_item(cx, q)),
            Rule::defines_block => ItemKind::Defines(
                q.into_inner().filter(|r| r.as_rule() == Rule::define_item).map(|r| define(cx, r)).collect(),
            ),
            Rule::include_stmt => {
                let mut it = q.into_inner();
                let kw = it.next().expect("keyword");
                ItemKind::Include { once: kw.as_rule() == Rule::require_kw, path: name(cx, it.next().expect("name")) }
            }
            _ => return,
        };
        out.push(Item { kind, span, doc: vec![] });
    };
    for q in p.into_inner() {
        if q.as_rule() == Rule::layout_block {
            for r in q.into_inner() {
                walk(cx, r, &mut out);
            }
        } else {
            walk(cx, q, &mut out);
        }
    }
    out
}

fn node_decl(cx: &mut Cx, p: Pair<Rule>) -> NodeDecl {
    let start = p.as_span().start();
    let mut name_t = None;
    let mut sel = None;
    let mut templates = Vec::new();
    let mut body = Vec::new();
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::selector => {
                let s = super::select::selector(cx, q);
                // A selector starting with `|` is non-ambiguous: it only reopens (Codyn 2).
                let piped = cx.text[s.span.start as usize..].trim_start().starts_with('|');
                match s.plain_name().filter(|_| !piped) {
                    Some(t) => name_t = Some(t.clone()),
                    None => {
                        name_t = Some(Text {
                            raw: cx.text[s.span.start as usize..s.span.end as usize].to_string(),
                            quoted: false,
                            span: s.span,
                        });
                        sel = Some(s);
                    }
                }
            }
            Rule::template_list => templates = template_list(cx, q),
            Rule::block => {
                let (items, docs) = block_items(cx, q);
                body = items;
                if !docs.is_empty() {
                    body.push(Item { kind: ItemKind::Doc, span: Span::DUMMY, doc: docs });
                }
            }
            _ => {}
        }
    }
    // `node { }`: an anonymous node, named `object`, `object_1`, ... by the builder (Codyn 2).
    let name = name_t.unwrap_or(Text { raw: String::new(), quoted: false, span: Span::new(cx.file, start, start + 4) });
    NodeDecl { name, sel, templates, body }
}

fn interface_item(cx: &mut Cx, p: Pair<Rule>) -> InterfaceItem {
    let mut it = p.into_inner();
    let alias = name(cx, it.next().expect("alias"));
    let optional = it.next().expect("operator").as_rule() == Rule::default_op;
    let var = name(cx, it.next().expect("variable"));
    InterfaceItem { alias, optional, var, child: name(cx, it.next().expect("child")) }
}

fn piece(cx: &mut Cx, p: Pair<Rule>) -> Piece {
    let mut values: Vec<Text> = p.into_inner().map(|q| single(cx, q)).collect();
    let coeffs = values.split_off(2);
    let to = values.pop().expect("to");
    Piece { from: values.pop().expect("from"), to, coeffs }
}

fn input_decl(cx: &mut Cx, p: Pair<Rule>) -> ItemKind {
    let mut it = p.into_inner();
    let n = name(cx, it.next().expect("name"));
    let kind = name(cx, it.next().expect("type"));
    let mut settings = Vec::new();
    for block in it.filter(|q| q.as_rule() == Rule::settings_block) {
        for q in block.into_inner().filter(|q| q.as_rule() == Rule::setting) {
            let mut kv = q.into_inner();
            let k = kv.next().expect("key");
            let key = Text { raw: k.as_str().to_ascii_lowercase(), quoted: false, span: cx.span(&k) };
            settings.push((key, value(cx, kv.next().expect("value"))));
        }
    }
    ItemKind::Input { name: n, kind, settings }
}

fn set_stmt(cx: &mut Cx, p: Pair<Rule>) -> ItemKind {
    let mut selector = None;
    let mut value_v = None;
    let mut flags = Vec::new();
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::multi_sel => selector = Some(super::select::multi(cx, q)),
            Rule::value => value_v = Some(value(cx, q)),
            Rule::flags => flags = q.into_inner().map(|f| flag(cx, f)).collect(),
            _ => {}
        }
    }
    ItemKind::Set { selector: selector.expect("selector"), value: value_v, flags }
}

fn edge_decl(cx: &mut Cx, p: Pair<Rule>) -> EdgeDecl {
    let mut attrs = Vec::new();
    let mut state = None;
    let mut head = EdgeHead::Named(None);
    let mut templates = Vec::new();
    let mut body = Vec::new();
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::edge_attrs => {
                for a in q.into_inner() {
                    let sp = cx.span(&a);
                    attrs.push((a.into_inner().next().expect("attr").as_str().to_ascii_lowercase(), sp));
                }
            }
            Rule::edge_head => head = edge_head(cx, q),
            Rule::state_tag => state = Some(text(cx, q.into_inner().next().expect("state"))),
            Rule::template_list => templates = template_list(cx, q),
            Rule::block => body = block_items(cx, q).0,
            _ => {}
        }
    }
    EdgeDecl { attrs, head, state, templates, body }
}

fn edge_head(cx: &mut Cx, p: Pair<Rule>) -> EdgeHead {
    let Some(q) = p.into_inner().next() else { return EdgeHead::Named(None) };
    match q.as_rule() {
        Rule::edge_self => EdgeHead::SelfEdge,
        Rule::edge_sel => EdgeHead::Select(super::select::selector(cx, q.into_inner().next().expect("selector"))),
        Rule::edge_on | Rule::edge_all => {
            let all = q.as_rule() == Rule::edge_all;
            let (mut id, mut sel) = (None, None);
            for r in q.into_inner() {
                match r.as_rule() {
                    Rule::name => id = Some(name(cx, r)),
                    Rule::multi_sel => sel = Some(super::select::multi(cx, r)),
                    _ => {}
                }
            }
            let sel = sel.expect("selector");
            if all {
                EdgeHead::All(id, sel)
            } else {
                EdgeHead::On(id, sel)
            }
        }
        Rule::edge_from_to => {
            let (mut id, mut sels) = (None, Vec::new());
            for r in q.into_inner() {
                match r.as_rule() {
                    Rule::name => id = Some(name(cx, r)),
                    Rule::multi_sel => sels.push(super::select::multi(cx, r)),
                    _ => {}
                }
            }
            let to = sels.pop().expect("to");
            let from = sels.pop().expect("from");
            EdgeHead::FromTo { name: id, from, to }
        }
        _ => EdgeHead::Named(Some(name(cx, q))),
    }
}

fn template_list(cx: &mut Cx, p: Pair<Rule>) -> Vec<TemplateRef> {
    p.into_inner().map(|r| template_ref(cx, r)).collect()
}

fn template_ref(cx: &mut Cx, p: Pair<Rule>) -> TemplateRef {
    let inner = p.into_inner().next().expect("a path or a list");
    let path = |cx: &mut Cx, q: Pair<Rule>| q.into_inner().map(|part| text(cx, part)).collect();
    match inner.as_rule() {
        Rule::template_multi => TemplateRef(inner.into_inner().map(|q| path(cx, q)).collect()),
        _ => TemplateRef(vec![path(cx, inner)]),
    }
}

fn define(cx: &mut Cx, p: Pair<Rule>) -> Define {
    let mut it = p.into_inner();
    let n = name(cx, it.next().expect("name"));
    let op = match it.next().expect("op").as_str() {
        "?=" => DefineOp::Default,
        "$=" => DefineOp::Env,
        "?$=" => DefineOp::EnvDefault,
        _ => DefineOp::Set,
    };
    let v = it.next().expect("value");
    if v.as_rule() == Rule::selector {
        let s = super::select::selector(cx, v);
        let raw = Text { raw: String::new(), quoted: true, span: s.span };
        return Define { name: n, op, value: Value::Single(raw), sel: Some(s) };
    }
    Define { name: n, op, value: value(cx, v), sel: None }
}

fn var_stmt(cx: &mut Cx, p: Pair<Rule>) -> VarStmt {
    let mut it = p.into_inner().peekable();
    let target = it.next().expect("target");
    let mut target_t = None;
    let mut order = 0u8;
    let mut index = None;
    let mut params = Vec::new();
    for q in target.into_inner() {
        match q.as_rule() {
            Rule::name => target_t = Some(name(cx, q)),
            Rule::prime => order += 1,
            Rule::target_index => index = Some(inner_text(cx, &q)),
            Rule::fn_params => params.push(inner_text(cx, &q)),
            _ => {}
        }
    }
    let mut target_t = target_t.expect("target name");
    order += strip_dots(&mut target_t);
    let mut stmt = VarStmt {
        target: target_t,
        index,
        params,
        constraint: None,
        state: None,
        order,
        assign: None,
        flags: Vec::new(),
    };
    while let Some(q) = it.next() {
        match q.as_rule() {
            Rule::assign_op => {
                let op = match q.as_str() {
                    "?=" => AssignOp::Default,
                    "+=" => AssignOp::AddAssign,
                    "<=" => AssignOp::Transmit,
                    _ => AssignOp::Set,
                };
                let v = value(cx, it.next().expect("value"));
                stmt.assign = Some((op, v));
            }
            Rule::flags => stmt.flags = q.into_inner().map(|f| flag(cx, f)).collect(),
            Rule::constraint => stmt.constraint = Some(constraint(cx, q)),
            Rule::state_tag => stmt.state = Some(text(cx, q.into_inner().next().expect("state name"))),
            _ => {}
        }
    }
    stmt
}

/// The text between the brackets of `[...]` or `(...)`, with its span.
fn inner_text(cx: &Cx, p: &Pair<Rule>) -> Text {
    let s = p.as_str();
    let span = p.as_span();
    Text {
        raw: s[1..s.len() - 1].to_string(),
        quoted: false,
        span: Span::new(cx.file, span.start() + 1, span.end() - 1),
    }
}

fn constraint(cx: &mut Cx, p: Pair<Rule>) -> Constraint {
    let mut kind = ConstraintKind::Expr;
    let mut values = Vec::new();
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::constraint_op => kind = if q.as_str() == ":" { ConstraintKind::Cycle } else { ConstraintKind::Clip },
            _ => values.push(single(cx, q)),
        }
    }
    let mut it = values.into_iter();
    Constraint { kind, a: it.next().expect("constraint value"), b: it.next() }
}

fn event_decl(cx: &mut Cx, p: Pair<Rule>) -> EventDecl {
    let mut ev = EventDecl {
        from: None,
        to: EventTo::Stay,
        when: Text { raw: String::new(), quoted: true, span: cx.span(&p) },
        within: None,
        sets: Vec::new(),
    };
    let mut seen_when = false;
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::event_from => {
                let r = q.into_inner().next().expect("from");
                ev.from = (r.as_rule() == Rule::string).then(|| text(cx, r));
            }
            Rule::event_to => {
                let r = q.into_inner().next().expect("to");
                ev.to = if r.as_rule() == Rule::string { EventTo::State(text(cx, r)) } else { EventTo::Terminate };
            }
            Rule::single_value if !seen_when => {
                ev.when = single(cx, q);
                seen_when = true;
            }
            Rule::single_value => ev.within = Some(single(cx, q)),
            Rule::event_set => {
                let mut it = q.into_inner();
                let n = super::select::multi(cx, it.next().expect("set target"));
                ev.sets.push((n, value(cx, it.next().expect("set value"))));
            }
            _ => {}
        }
    }
    ev
}

/// `ẋ` (combining dot U+0307, or a precomposed dotted letter) and `ẍ` (U+0308) count as primes.
fn strip_dots(t: &mut Text) -> u8 {
    let mut order = 0;
    loop {
        if let Some(s) = t.raw.strip_suffix('\u{0307}') {
            t.raw = s.to_string();
            order += 1;
        } else if let Some(s) = t.raw.strip_suffix('\u{0308}') {
            t.raw = s.to_string();
            order += 2;
        } else {
            break;
        }
    }
    if let Some(last) = t.raw.chars().last() {
        let plain = match last {
            'ẋ' => Some(("x", 1)),
            'ẏ' => Some(("y", 1)),
            'ż' => Some(("z", 1)),
            'ẍ' => Some(("x", 2)),
            _ => None,
        };
        if let Some((c, o)) = plain {
            t.raw.truncate(t.raw.len() - last.len_utf8());
            t.raw.push_str(c);
            order += o;
        }
    }
    order
}

fn flag(cx: &mut Cx, p: Pair<Rule>) -> FlagChange {
    let span = cx.span(&p);
    let mut on = true;
    let mut name_s = String::new();
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::flag_sign => on = q.as_str() == "+",
            _ => name_s = q.as_str().to_ascii_lowercase(),
        }
    }
    FlagChange { name: name_s, on, span }
}

pub(super) fn value(cx: &mut Cx, p: Pair<Rule>) -> Value {
    let q = p.into_inner().next().expect("value child");
    match q.as_rule() {
        Rule::multi_value => Value::Multi(q.into_inner().map(|s| single(cx, s)).collect()),
        _ => Value::Single(single(cx, q)),
    }
}

fn single(cx: &mut Cx, p: Pair<Rule>) -> Text {
    text(cx, p.into_inner().next().expect("single value child"))
}

fn name(cx: &mut Cx, p: Pair<Rule>) -> Text {
    text(cx, p.into_inner().next().expect("name child"))
}

/// A string, calc, reference, number or identifier pair as raw text.
pub(super) fn text(cx: &mut Cx, p: Pair<Rule>) -> Text {
    if p.as_rule() == Rule::string {
        let inner = p.into_inner().next().expect("string inner");
        return Text { raw: inner.as_str().to_string(), quoted: true, span: cx.span(&inner) };
    }
    Text { raw: p.as_str().to_string(), quoted: false, span: cx.span(&p) }
}

/// Why a statement of the full language is left out (docs/language.md, "Not supported").
fn unsupported_why(kw: &str) -> &'static str {
    match kw {
        "unapply" => "removing a template after it was applied would need to know what each copy took from it; build the network without it, or override what it gave in the body",
        "parse" => "`parse \"file\" { defines }` is not supported; write the defines in a `defines { }` block, then `include` the file",
        "link-library" => "native libraries are not loaded: a build must not run foreign code",
        _ => "output and io objects (files, network streams) are not supported: use `tensile run --out` and `-m` for traces",
    }
}
