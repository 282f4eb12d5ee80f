//! Pest pairs of selectors, multi-selectors and layout items to the AST.
//!
//! Owns: the selector steps (`.` becomes a `children` step, `<name>:` captures, pseudo
//! arguments), `[s1, s2]` lists, and `layout [SEL] at X, Y [of SEL]` items.

use super::ast::*;
use super::convert::Cx;
use super::Rule;
use pest::iterators::Pair;

/// A `selector` pair.
pub(super) fn selector(cx: &mut Cx, p: Pair<Rule>) -> Selector {
    let span = cx.span(&p);
    let mut steps = Vec::new();
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::sel_join if q.as_str() == "." => {
                let sp = cx.span(&q);
                steps.push(SelStep { capture: None, kind: StepKind::Pseudo("children".into(), vec![]), span: sp });
            }
            Rule::sel_item => steps.push(item(cx, q)),
            _ => {}
        }
    }
    Selector { steps, span }
}

/// A `sel_item` pair (also the trailing items of `edge self | first`).
pub(super) fn item(cx: &mut Cx, p: Pair<Rule>) -> SelStep {
    let span = cx.span(&p);
    let mut capture = None;
    let mut kind = StepKind::Pseudo("children".into(), vec![]);
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::sel_capture => capture = Some(q.into_inner().next().expect("capture name").as_str().to_string()),
            Rule::sel_pseudo => {
                let mut it = q.into_inner();
                let name = it.next().expect("pseudo name").as_str().to_ascii_lowercase();
                let args = it
                    .map(|a| {
                        let a = a.into_inner().next().expect("argument");
                        match a.as_rule() {
                            Rule::number => SelArg::Number(super::convert::text(cx, a)),
                            _ => SelArg::Sel(selector(cx, a)),
                        }
                    })
                    .collect();
                kind = StepKind::Pseudo(name, args);
            }
            Rule::regex_sel => kind = StepKind::Regex(super::convert::text(cx, q)),
            _ => kind = StepKind::Name(super::convert::text(cx, q)),
        }
    }
    SelStep { capture, kind, span }
}

/// A `multi_sel` pair.
pub(super) fn multi(cx: &mut Cx, p: Pair<Rule>) -> MultiSel {
    let span = cx.span(&p);
    let list = p.as_str().trim_start().starts_with('[');
    let items = p.into_inner().map(|q| selector(cx, q)).collect();
    MultiSel { items, list, span }
}

/// A `layout_item` pair.
pub(super) fn layout_item(cx: &mut Cx, p: Pair<Rule>) -> LayoutItem {
    let mut sel = None;
    let mut values = Vec::new();
    let mut polar = false;
    let mut of = None;
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::selector if values.is_empty() => sel = Some(selector(cx, q)),
            Rule::selector => of = Some(selector(cx, q)),
            Rule::value => values.push(super::convert::value(cx, q)),
            Rule::layout_sep => polar = q.as_str() == ":",
            _ => {}
        }
    }
    let y = values.pop().expect("y");
    LayoutItem { sel, x: values.pop().expect("x"), y, polar, of }
}
