//! session/select: selectors of `-m` and `--display`.
//!
//! Two forms. A plain path (no `|` and no `/regex/` outside quotes) is matched here against
//! whole dotted paths: `h1.x` names one variable; `"h{1:5}".x` or `h{1:5}.x` expands braces
//! (quotes are dropped); `*` and `?` glob over whole dotted paths (`h*.x`, `*`); the reserved
//! `t`/`dt` may be named; a matrix's name selects all its elements (`n.A` gives `n.A[0,0]`,
//! `n.A[1,0]`, ..., column-major, as cdn-monitor flattens matrices), and `n.A[1,0]` one of
//! them. A Codyn selector (`/state_.*/."{x,y}"`, `| nodes . "x"`, `"osc{1:3}" | first . x`)
//! is read by `parse` and run over the network's object tree by `eval`, as cdn-monitor does.

mod eval;
mod parse;

use crate::diagnostic::did_you_mean;
use crate::model::network::{ActionKind, Network, VarId};

/// The states of a network (integrated variables and targets of derivative actions), in order.
pub fn states(net: &Network) -> Vec<VarId> {
    let mut state: Vec<bool> = net.variables.iter().map(|v| v.flags.integrated).collect();
    net.actions.iter().filter(|a| a.kind == ActionKind::Derivative).for_each(|a| state[a.target.0 as usize] = true);
    (0..net.variables.len() as u32).map(VarId).filter(|v| state[v.0 as usize]).collect()
}

/// The variables recorded when no `-m` is given: every `| out` variable, or every state when
/// none is marked.
pub fn default_columns(net: &Network) -> Vec<VarId> {
    let outs: Vec<VarId> = (0..net.variables.len() as u32).map(VarId).filter(|&v| net.var(v).flags.output).collect();
    if outs.is_empty() {
        states(net)
    } else {
        outs
    }
}

/// The variables `-m` selectors name, each once, in order (the default set without any).
pub fn columns(net: &Network, sels: &[String]) -> Result<Vec<VarId>, String> {
    if sels.is_empty() {
        return Ok(default_columns(net));
    }
    let mut out = Vec::new();
    let mut seen = vec![false; net.variables.len()];
    for s in sels {
        for id in select(net, s)? {
            if !std::mem::replace(&mut seen[id.0 as usize], true) {
                out.push(id);
            }
        }
    }
    Ok(out)
}

/// The variables a selector names, or an explanation: a plain path's in network order, a
/// Codyn selector's in selection order.
pub fn select(net: &Network, sel: &str) -> Result<Vec<VarId>, String> {
    if parse::is_pipeline(sel) {
        let parsed = parse::parse(sel)?;
        return eval::select(net, sel, &parsed);
    }
    let cleaned: String = sel.chars().filter(|&c| c != '"').collect();
    let patterns = expand_braces(&cleaned)?;
    let mut out = Vec::new();
    let mut seen = vec![false; net.variables.len()];
    for p in &patterns {
        let before = out.len();
        let matrix_prefix = format!("{p}[");
        for (i, v) in net.variables.iter().enumerate() {
            let id = VarId(i as u32);
            // A matrix is selected by its name: `n.A` records every `n.A[r,c]`, column-major.
            let whole = glob(p, &v.path)
                || (v.element.is_some()
                    && (v.path.starts_with(&matrix_prefix) || glob(p, v.path.split('[').next().unwrap_or(""))));
            if whole && !std::mem::replace(&mut seen[i], true) {
                out.push(id);
            }
        }
        if out.len() == before {
            let paths: Vec<&str> = net.variables.iter().map(|v| v.path.as_str()).collect();
            let hint = did_you_mean(p, paths).map(|h| format!(" ({h})")).unwrap_or_default();
            return Err(format!("`{p}` matches no variable{hint}"));
        }
    }
    Ok(out)
}

fn expand_braces(s: &str) -> Result<Vec<String>, String> {
    use crate::model::expand::{expand, Scope};
    struct NoScope;
    impl Scope for NoScope {
        fn define(&self, _: &str) -> Option<String> {
            None
        }
        fn define_names(&self) -> Vec<String> {
            vec![]
        }
        fn groups(&self, _: usize) -> Option<&[String]> {
            None
        }
    }
    let t = crate::syntax::ast::Text { raw: s.to_string(), quoted: true, span: crate::source::Span::DUMMY };
    expand(&t, &NoScope).map(|v| v.into_iter().map(|e| e.text).collect()).map_err(|d| d.message)
}

/// Shell-style glob over a whole string: `*` any run, `?` one character.
pub fn glob(pattern: &str, text: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let t: Vec<char> = text.chars().collect();
    let (mut pi, mut ti, mut star, mut mark) = (0, 0, None, 0);
    while ti < t.len() {
        if pi < p.len() && (p[pi] == '?' || p[pi] == t[ti]) {
            pi += 1;
            ti += 1;
        } else if pi < p.len() && p[pi] == '*' {
            star = Some(pi);
            mark = ti;
            pi += 1;
        } else if let Some(s) = star {
            pi = s + 1;
            mark += 1;
            ti = mark;
        } else {
            return false;
        }
    }
    while pi < p.len() && p[pi] == '*' {
        pi += 1;
    }
    pi == p.len()
}
