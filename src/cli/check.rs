//! `tensile check`: diagnostics only, and `--display` of resolved equations and values.

use super::{ModelOpts, Reported, Reporter};
use crate::compile;
use crate::diagnostic::Diagnostic;
use crate::integrate::Runner;
use crate::model::network::{ActionKind, Network, VarId};
use crate::source::SourceMap;
use std::path::PathBuf;
use std::sync::Arc;

/// Arguments of `tensile check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// The networks to check.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Print the resolved equations and initial values of the selected variables.
    #[arg(short = 'd', long = "display", value_name = "SELECTOR")]
    pub display: Vec<String>,
    /// Defines and parameters.
    #[command(flatten)]
    pub model: ModelOpts,
}

/// Loads and compiles a network, printing its diagnostics and warnings; None when it has errors.
pub fn load_and_compile(
    map: &mut SourceMap,
    file: &std::path::Path,
    opts: &ModelOpts,
    r: &Reporter,
) -> anyhow::Result<Option<(Network, crate::ir::Program)>> {
    let lo = opts.load_options()?;
    let net = match crate::model::load_file(map, &crate::session::data::locate(file), &lo) {
        Ok(n) => n,
        Err(ds) => return report(map, &ds, r),
    };
    r.diagnostics(map, &crate::session::controller::unused_defines(&net));
    match compile::compile(&net) {
        Ok(p) => Ok(Some((net, p))),
        Err(ds) => report(map, &ds, r),
    }
}

fn report<T>(map: &SourceMap, ds: &[Diagnostic], r: &Reporter) -> anyhow::Result<Option<T>> {
    r.diagnostics(map, ds);
    let n = ds.len();
    eprintln!("error: {n} error{} found", if n == 1 { "" } else { "s" });
    Ok(None)
}

/// Runs `tensile check`.
pub fn check(a: &CheckArgs, r: &Reporter) -> anyhow::Result<i32> {
    let mut failed = 0;
    for f in &a.files {
        let mut map = SourceMap::new();
        let Some((net, program)) = load_and_compile(&mut map, f, &a.model, r)? else {
            failed += 1;
            continue;
        };
        r.info(format!("{}: ok ({})", f.display(), summary(&net)));
        if !a.display.is_empty() {
            display(&net, program, &a.display)?;
        }
    }
    if failed > 0 {
        return Err(Reported(failed).into());
    }
    Ok(0)
}

/// "3 nodes, 7 variables (2 states), 4 actions, RK4".
pub fn summary(net: &Network) -> String {
    let states = crate::session::select::states(net).len();
    let method = match net.method {
        crate::model::network::Method::RungeKutta => "RK4",
        crate::model::network::Method::Euler => "Euler",
    };
    format!(
        "{} nodes, {} variables ({} states), {} actions, {}",
        net.nodes.len() - 1,
        net.variables.len() - 2,
        states,
        net.actions.len(),
        method
    )
}

fn display(net: &Network, program: crate::ir::Program, sels: &[String]) -> anyhow::Result<()> {
    // Only the initial values are shown: the interpreter computes them without compiling.
    let mut runner = Runner::with_engine(Arc::new(program), net.method, 0, crate::integrate::Engine::Vm);
    let values_ok = runner.begin(0.0).is_ok();
    let name = |v: VarId| net.var(v).path.clone();
    let state_set = crate::session::select::states(net);
    let mut out = String::new();
    for sel in sels {
        // `--display layout`: the positions `layout` statements gave (display only).
        if sel == "layout" {
            for (path, x, y) in &net.layout {
                out.push_str(&format!("{} at {x}, {y}\n", if path.is_empty() { "(network)" } else { path }));
            }
            continue;
        }
        let ids =
            crate::session::select::select(net, sel).map_err(|m| super::UsageError::new(format!("--display: {m}")))?;
        for id in ids {
            let v = net.var(id);
            let kind = if state_set.contains(&id) {
                "state"
            } else if net.actions.iter().any(|a| a.target == id) {
                "direct"
            } else {
                "algebraic"
            };
            let value = if values_ok { format!("{}", runner.value(id)) } else { "?".into() };
            out.push_str(&format!("{} = {}    # {kind}, value at t=0: {value}\n", v.path, v.expr.display(&name)));
            for a in net.actions.iter().filter(|a| a.target == id) {
                let op = match a.kind {
                    ActionKind::Derivative => "' +=",
                    ActionKind::Add => " +=",
                    ActionKind::Assign => " <=",
                };
                out.push_str(&format!("  {}{op} {}    # {}\n", v.path, a.expr.display(&name), a.origin));
            }
        }
    }
    print!("{out}");
    Ok(())
}
