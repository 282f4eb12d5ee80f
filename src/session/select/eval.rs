//! session/select/eval: a parsed `-m` pipeline run over the flat network, as cdn-monitor
//! runs it over a Codyn network (codyn-selectors.md 1.2-1.5).
//!
//! Owns: the objects a selection holds (nodes, and variables: a matrix is one object whose
//! elements are its columns, column-major), children in Codyn's order (child nodes in creation
//! order, then the node's variables), the implicit-children rule (a selector starts from the
//! network's children; pseudo-selector arguments start on the element itself), the supported
//! pseudo-selectors, "network, then the integrator" (a selector that finds no variable among
//! the network's children is run again on the integrator's, `t` and `dt`), what is kept
//! (variables; the `[r,c]` pick of one element) and the hint of a selection that is empty.

use super::parse::{Parsed, Step};
use crate::model::network::{Network, VarId};
use std::collections::{HashMap, HashSet};

/// The most elements a selection may hold after a step.
const MAX_ELEMENTS: usize = 20_000_000;

/// A selected object: a node, or a variable by its first id (element [0,0] of a matrix).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Obj {
    Node(u32),
    Var(u32),
}

/// The network laid out as Codyn's object tree.
struct Tree<'a> {
    net: &'a Network,
    /// Per node: child nodes, then its variables (`t` and `dt` belong to the integrator).
    children: Vec<Vec<Obj>>,
    /// A matrix variable's element ids (column-major), by its first id.
    elements: HashMap<u32, Vec<VarId>>,
}

impl<'a> Tree<'a> {
    fn new(net: &'a Network) -> Tree<'a> {
        let mut children = vec![Vec::new(); net.nodes.len()];
        for (n, node) in net.nodes.iter().enumerate().skip(1) {
            if let Some(p) = node.parent {
                children[p.0 as usize].push(Obj::Node(n as u32));
            }
        }
        let mut elements: HashMap<u32, Vec<VarId>> = HashMap::new();
        let mut first_of: HashMap<(u32, &str), u32> = HashMap::new();
        for (i, v) in net.variables.iter().enumerate().skip(2) {
            let id = i as u32;
            if v.element.is_some() {
                if let Some(&first) = first_of.get(&(v.node.0, v.name.as_str())) {
                    elements.entry(first).or_default().push(VarId(id));
                    continue;
                }
                first_of.insert((v.node.0, v.name.as_str()), id);
                elements.insert(id, vec![VarId(id)]);
            }
            if let Some(c) = children.get_mut(v.node.0 as usize) {
                c.push(Obj::Var(id));
            }
        }
        Tree { net, children, elements }
    }

    fn name(&self, o: Obj) -> &str {
        match o {
            Obj::Node(n) => {
                let p = &self.net.nodes[n as usize].path;
                p.rsplit('.').next().unwrap_or(p)
            }
            Obj::Var(v) => &self.net.variables[v as usize].name,
        }
    }

    fn children(&self, o: Obj) -> &[Obj] {
        match o {
            Obj::Node(n) => &self.children[n as usize],
            Obj::Var(_) => &[],
        }
    }

    fn parent(&self, o: Obj) -> Option<Obj> {
        match o {
            Obj::Node(n) => self.net.nodes[n as usize].parent.map(|p| Obj::Node(p.0)),
            Obj::Var(v) => Some(Obj::Node(self.net.variables[v as usize].node.0)),
        }
    }
}

/// One evaluation: the tree, the first top-level step that emptied the list (for the hint)
/// and how deep in pseudo-selector arguments the evaluation is.
struct Run<'a> {
    tree: Tree<'a>,
    miss: Option<String>,
    depth: usize,
}

/// The variables a pipeline selects, in selection order, each once.
pub fn select(net: &Network, sel: &str, parsed: &Parsed) -> Result<Vec<VarId>, String> {
    let mut run = Run { tree: Tree::new(net), miss: None, depth: 0 };
    let mut got = run.steps(&parsed.steps, run.tree.children[0].clone())?;
    if !got.iter().any(|o| matches!(o, Obj::Var(_))) {
        // Network, then the integrator: `t` and `dt`.
        let again = run.steps(&parsed.steps, vec![Obj::Var(Network::TIME.0), Obj::Var(Network::DT.0)])?;
        if again.iter().any(|o| matches!(o, Obj::Var(_))) {
            got = again;
        }
    }
    let mut out = Vec::new();
    let mut seen = HashSet::new();
    let mut nodes = 0;
    for o in got {
        let Obj::Var(v) = o else {
            nodes += 1;
            continue;
        };
        let all = run.tree.elements.get(&v).cloned().unwrap_or_else(|| vec![VarId(v)]);
        let ids = match parsed.pick {
            None => all,
            Some((r, c)) => vec![pick(net, &all, r, c)?],
        };
        out.extend(ids.into_iter().filter(|id| seen.insert(*id)));
    }
    if out.is_empty() {
        let hint = if nodes > 0 {
            format!(" (it selects {nodes} node(s); add `. x` or `| children | variables` for their variables)")
        } else {
            run.miss.map(|m| format!(" ({m})")).unwrap_or_default()
        };
        return Err(format!("`{sel}` matches no variable{hint}"));
    }
    Ok(out)
}

/// Element (r, c) of a selected variable (a scalar has only [0,0]).
fn pick(net: &Network, all: &[VarId], r: u32, c: u32) -> Result<VarId, String> {
    let first = net.var(all[0]);
    match first.element {
        None if (r, c) == (0, 0) => Ok(all[0]),
        None => Err(format!("`{}` is a scalar: no element [{r},{c}]", first.path)),
        Some(e) => {
            all.iter().copied().find(|&id| net.var(id).element.is_some_and(|x| (x.row, x.col) == (r, c))).ok_or_else(
                || {
                    let name = first.path.split('[').next().unwrap_or(&first.path);
                    format!("`{name}` is {}x{}: no element [{r},{c}]", e.rows, e.cols)
                },
            )
        }
    }
}

impl Run<'_> {
    fn steps(&mut self, steps: &[Step], mut list: Vec<Obj>) -> Result<Vec<Obj>, String> {
        for step in steps {
            let before = list.len();
            let kept: Vec<Obj> = match step {
                Step::Name(text) => {
                    let pats = super::expand_braces(text)?;
                    list.iter().copied().filter(|&o| pats.iter().any(|p| super::glob(p, self.tree.name(o)))).collect()
                }
                Step::Regex(re, _) => list.iter().copied().filter(|&o| re.is_match(self.tree.name(o))).collect(),
                Step::Pseudo(p, args) => self.pseudo(p, args, std::mem::take(&mut list))?,
            };
            if before > 0 && kept.is_empty() && self.miss.is_none() && self.depth == 0 {
                let names = || list.iter().map(|&o| self.tree.name(o));
                self.miss = Some(match step {
                    Step::Name(text) => match crate::diagnostic::did_you_mean(text, names()) {
                        Some(h) => format!("no `{text}` among the {before} element(s) there; {h}"),
                        None => format!("no `{text}` among the {before} element(s) there"),
                    },
                    Step::Regex(_, body) => format!("/{body}/ matches none of the {before} name(s) there"),
                    Step::Pseudo(p, _) => format!("`{p}` leaves nothing of {before} element(s)"),
                });
            }
            list = kept;
        }
        Ok(list)
    }

    /// A pseudo-selector's argument, run on the element itself (no implicit children).
    fn arg(&mut self, a: &[Step], o: Obj) -> Result<Vec<Obj>, String> {
        self.depth += 1;
        let r = self.steps(a, vec![o]);
        self.depth -= 1;
        r
    }

    /// The single text of a value argument (`"2"`, `odd`, `integrated`).
    fn value(p: &str, arg: &[Step]) -> Result<String, String> {
        match arg {
            [Step::Name(t)] => Ok(t.clone()),
            _ => Err(format!("`{p}` takes strings as arguments, e.g. `{p}(\"2\")`")),
        }
    }

    fn pseudo(&mut self, p: &str, args: &[Vec<Step>], list: Vec<Obj>) -> Result<Vec<Obj>, String> {
        let t = &self.tree;
        Ok(match p {
            "children" => {
                // `| self | children` repeated multiplies the list: bounded.
                let n: usize = list.iter().map(|&o| t.children(o).len()).sum();
                if n > MAX_ELEMENTS {
                    return Err(format!("the selection grows past {MAX_ELEMENTS} elements at `children`"));
                }
                list.iter().flat_map(|&o| t.children(o).iter().copied()).collect()
            }
            "parent" => list.iter().filter_map(|&o| t.parent(o)).collect(),
            "self" if list.is_empty() => vec![Obj::Node(0)],
            "self" => vec![Obj::Node(0); list.len()],
            "root" => vec![Obj::Node(0)],
            "nodes" => list.into_iter().filter(|o| matches!(o, Obj::Node(n) if *n != 0)).collect(),
            "objects" => list.into_iter().filter(|o| matches!(o, Obj::Node(_))).collect(),
            "variables" => list.into_iter().filter(|o| matches!(o, Obj::Var(_))).collect(),
            "first" => list.into_iter().take(1).collect(),
            "last" => list.last().copied().into_iter().collect(),
            "reverse" => list.into_iter().rev().collect(),
            "unique" => {
                let mut seen = HashSet::new();
                list.into_iter().filter(|o| seen.insert(*o)).collect()
            }
            "subset" => {
                let vals = args.iter().map(|a| Self::value(p, a)).collect::<Result<Vec<_>, _>>()?;
                let (b, max, step) = positions(&vals);
                let mut out = Vec::new();
                for (i, o) in list.into_iter().enumerate() {
                    let pos = i as i64 + 1;
                    if pos >= b && (pos - b) % step == 0 && out.len() < max {
                        out.push(o);
                    }
                }
                out
            }
            "recurse" => {
                let mut out = Vec::new();
                let mut seen = HashSet::new();
                for o in list {
                    let mut stack = vec![o];
                    while let Some(x) = stack.pop() {
                        if !seen.insert(x) {
                            continue;
                        }
                        let mut next = Vec::new();
                        for a in args {
                            next.extend(self.arg(a, x)?);
                        }
                        next.reverse();
                        out.push(x);
                        stack.extend(next);
                    }
                }
                out
            }
            "if" | "not" => {
                let mut out = Vec::new();
                for o in list {
                    let mut empty = Vec::new();
                    for a in args {
                        empty.push(self.arg(a, o)?.is_empty());
                    }
                    let keep = if p == "if" { empty.iter().any(|e| !e) } else { empty.iter().any(|e| *e) };
                    if keep {
                        out.push(o);
                    }
                }
                out
            }
            "has-flag" => {
                let wants = args.iter().map(|a| Self::value(p, a)).collect::<Result<Vec<_>, _>>()?;
                list.into_iter()
                    .filter(|&o| {
                        let Obj::Var(v) = o else { return false };
                        let f = t.net.variables[v as usize].flags;
                        let has = |w: &str| match w {
                            "integrated" => f.integrated,
                            "in" => f.input,
                            "out" => f.output,
                            "once" => f.once,
                            "discrete" => f.discrete,
                            _ => false,
                        };
                        wants.iter().all(|w| w.split([',', '|', ' ']).any(|x| has(x.trim())))
                    })
                    .collect()
            }
            other => return Err(format!("pseudo-selector `{other}` is not supported in -m")),
        })
    }
}

/// `subset(b[, max[, step]])` or `subset(odd|even[, max])`: positions from 1, p >= b with
/// (p - b) mod step = 0, at most max; no arguments keeps all (codyn-selectors.md 1.4).
fn positions(vals: &[String]) -> (i64, usize, i64) {
    let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite()).map(|v| v as i64);
    let (mut b, mut step) = (0, 1);
    match vals.first().map(|s| s.trim()) {
        Some("odd") => (b, step) = (1, 2),
        Some("even") => (b, step) = (0, 2),
        Some(s) => b = num(s).unwrap_or(0),
        None => {}
    }
    let max = vals.get(1).and_then(|s| num(s)).map_or(usize::MAX, |m| m.max(0) as usize);
    if let Some(s) = vals.get(2).and_then(|s| num(s)) {
        step = s.max(1);
    }
    (b, max, step)
}
