//! model: from the syntax tree to the flat [`network::Network`].
//!
//! Owns: the build-time layer (defines, generators, `@` references, `$(...)`), templates and
//! their override order, includes, node and edge wiring, parameter overrides (`-p`), and name
//! resolution. Errors are E2xx:
//! E201 unknown define/group, E202 bad `$(...)`, E203 unbalanced braces, E204 runaway or bad
//! generator, E205 several values where one is expected, E206 a value that expands to empty text, E207 (retired: every pseudo-selector is supported), E208 an
//! unsupported edge attribute, E209 a constraint on an action or a flag change (never dropped),
//! E210 unknown node in a selector,
//! E211 edge without ends, E212 flags on an unknown variable, E213 unknown flag, E214 bad
//! equation operator, E215 node inside an edge, E216 invalid name, E220 unknown name,
//! E221 wrong arity, E222 unknown function, E223 derivative of an expression, E224 unknown
//! action target, E230 a template reopened as another kind, E231 unknown template, E232 template cycle,
//! E233 unnamed template edge, E234 bad item in templates, E240 include not found,
//! E241 include cycle, E242 includes too deep, E250/E251 integrator settings,
//! E260 unknown parameter, E261 bad define or parameter syntax, E280-E285 loading budgets
//! ([`limits`] lists them).

mod assemble;
pub(crate) mod build;
mod calls;
mod delete;
mod diff;
mod errors;
pub(crate) mod expand;
mod generate;
mod headers;
pub mod limits;
mod lower;
pub(crate) mod matrix;
pub mod network;
mod objects;
mod pseudo;
pub(crate) mod resolve;
pub(crate) mod select;
mod sources;
mod template;
pub(crate) mod tree;
mod vars;

use crate::diagnostic::{did_you_mean, Diagnostic};
use crate::source::{FileId, SourceMap, Span};
pub use limits::Limits;
use network::{Method, Network};
pub(crate) use objects::codyn_regex;
use std::path::Path;

/// What the command line adds to a load.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// `-D name=value`: defines that win over the file's own.
    pub defines: Vec<(String, String)>,
    /// `-p node.var=value`: replaces a variable's value (its expression) after building.
    pub params: Vec<(String, String)>,
    /// Library folders searched last for includes and imports (tensile's shipped `cdn/lib`:
    /// the session layer finds it on its data search path).
    pub library: Vec<std::path::PathBuf>,
    /// The loading budgets (`--limit NAME=VALUE`).
    pub limits: limits::Limits,
}

/// Reads, parses and builds a `.cdn` file.
pub fn load_file(map: &mut SourceMap, path: &Path, opts: &LoadOptions) -> Result<Network, Vec<Diagnostic>> {
    let id = map.read(path, crate::source::MAX_SOURCE_BYTES).map_err(|e| vec![Diagnostic::read(&e, Span::DUMMY)])?;
    load(map, id, opts)
}

/// Parses and builds a `.cdn` text given under `name`.
pub fn load_str(map: &mut SourceMap, name: &str, text: &str, opts: &LoadOptions) -> Result<Network, Vec<Diagnostic>> {
    let id = map.add(name, name, text.to_string());
    load(map, id, opts)
}

/// Builds an already added file.
pub fn load(map: &mut SourceMap, id: FileId, opts: &LoadOptions) -> Result<Network, Vec<Diagnostic>> {
    let file = crate::syntax::parse_file(map, id)?;
    let path = map.file(id).expect("added").path.clone();
    let mut b = build::Builder::new(map, opts.defines.clone());
    b.library = opts.library.clone();
    b.limits = opts.limits;
    b.file(&file, &path);
    if b.rebuild && b.errors.is_empty() {
        // A template was edited after it was applied (Codyn 5: the edit reaches every copy
        // the instance did not modify): replay the file once more with the complete group.
        let (templates, names) = (std::mem::take(&mut b.templates), std::mem::take(&mut b.template_names));
        let ctx = std::mem::take(&mut b.template_ctx);
        drop(b);
        b = build::Builder::new(map, opts.defines.clone());
        (b.library, b.limits, b.frozen) = (opts.library.clone(), opts.limits, true);
        (b.templates, b.template_names, b.template_ctx) = (templates, names, ctx);
        b.file(&file, &path);
    }
    let (mut tree, method, doc) = (std::mem::take(&mut b.tree), b.method, std::mem::take(&mut b.net_doc));
    let mut errors = std::mem::take(&mut b.errors).into_diagnostics(|t| errors::place(&tree, t));
    let inputs = std::mem::take(&mut b.inputs);
    let defines: Vec<(String, String)> = std::mem::take(&mut b.resolved).into_iter().collect();
    let unused_defines = unused_defines(&b);
    let warnings = b.warnings.take();
    apply_params(map, &mut tree, &opts.params, &mut errors);
    // The builder reported each error once (`errors`); the overrides' errors are distinct.
    if !errors.is_empty() {
        return Err(errors);
    }
    let layout =
        tree.nodes.iter().enumerate().filter_map(|(i, n)| n.layout.map(|(x, y)| (tree.path(i), x, y))).collect();
    let mut net = resolve::network(&tree, method.unwrap_or(Method::RungeKutta), method.is_some(), doc, opts.limits)?;
    net.layout = layout;
    clear_integrated_by_actions(&mut net);
    net.inputs = inputs;
    net.defines = defines;
    net.unused_defines = unused_defines;
    net.warnings = warnings;
    Ok(net)
}

/// A plain `x += ...` or `x <= ...` action clears the `integrated` flag on its target
/// (codyn-language.md 1.4); a derivative equation still makes it a state (then E303).
fn clear_integrated_by_actions(net: &mut Network) {
    use network::ActionKind;
    let targets: Vec<usize> =
        net.actions.iter().filter(|a| a.kind != ActionKind::Derivative).map(|a| a.target.0 as usize).collect();
    for t in targets {
        net.variables[t].flags.integrated = false;
    }
}

/// The command-line defines that no file declares and nothing refers to (likely typos).
fn unused_defines(b: &build::Builder) -> Vec<String> {
    let used = b.used.borrow();
    let mut names: Vec<String> =
        b.locked.iter().map(|(n, _)| n.clone()).filter(|n| !b.declared.contains(n) && !used.contains(n)).collect();
    names.sort();
    names.dedup();
    names
}

fn apply_params(map: &mut SourceMap, tree: &mut tree::Tree, params: &[(String, String)], errors: &mut Vec<Diagnostic>) {
    for (path, value) in params {
        let text = format!("-p {path}={value}");
        let start = text.len() - value.len();
        let id = map.add("<command line>", "<command line>", text);
        let span = Span::new(id, start, start + value.len());
        let (node_path, var) = path.rsplit_once('.').unwrap_or(("", path.as_str()));
        let node = if node_path.is_empty() { Some(0) } else { tree.find_node(0, node_path) };
        let slot = node.and_then(|n| tree.nodes[n].vars.find_mut(var));
        match slot {
            Some(v) => {
                v.value = Some(tree::ValueText { text: value.clone(), base: Some(start), span });
                v.span = span;
            }
            None => {
                let all = all_paths(tree);
                let mut d =
                    Diagnostic::error("E260", format!("no variable `{path}` to set"), Span::new(id, 3, 3 + path.len()))
                        .label("unknown variable");
                d.hint = did_you_mean(path, all.iter().map(|s| s.as_str()));
                errors.push(d);
            }
        }
    }
}

fn all_paths(tree: &tree::Tree) -> Vec<String> {
    let mut out = Vec::new();
    for (i, n) in tree.nodes.iter().enumerate() {
        let p = tree.path(i);
        for v in &n.vars {
            out.push(if p.is_empty() { v.name.clone() } else { format!("{p}.{}", v.name) });
        }
    }
    out
}
