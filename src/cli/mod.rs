//! cli: the `tensile` command line.
//!
//! Owns: argument parsing (clap), laying the options given over a scenario's
//! (`session::Overlay`), turning diagnostics into text on stderr through one [`Reporter`]
//! (`--color`, `-q`), progress bars, and exit codes: 0 success, 1 model, compile or runtime
//! error (and failed golden tests), 2 usage error. Runs themselves are `session`'s. Data goes
//! to stdout or files; messages go to stderr. anyhow is used here only, never in the library.

mod bench;
mod bench_lang;
mod bench_load;
mod bench_plant;
mod bench_study;
mod bench_trace;
mod check;
mod completions;
mod experiments;
mod golden;
mod plot;
mod progress;
mod robot;
mod run;
mod signal;
mod study;
mod view;

use clap::{Parser, Subcommand};
use std::io::IsTerminal;

/// tensile: Codyn-style dynamical-system networks, integrated by RK4, coupled to a tensegrity robot.
#[derive(Parser, Debug)]
#[command(name = "tensile", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// Colour in diagnostics: auto (a terminal and no NO_COLOR), always, never.
    #[arg(long, global = true, default_value = "auto", value_parser = ["auto", "always", "never"])]
    pub color: String,
    /// Print nothing but errors (no progress bar, no summary lines).
    #[arg(short = 'q', long, global = true)]
    pub quiet: bool,
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Parse, build and compile networks and report every diagnostic (exit 1 on errors).
    #[command(after_help = concat!(
        "Examples:\n",
        "  tensile check cdn/examples/hopf.cdn\n",
        "  tensile check cdn/examples/*.cdn\n",
        "  tensile check cdn/examples/hopf.cdn --display 'oscillator.*'\n",
        "  tensile check cdn/examples/phase_chain.cdn -D n=10",
    ))]
    Check(check::CheckArgs),
    /// Simulate a network and write a CSV trace (Codyn cdn-monitor conventions).
    #[command(after_help = concat!(
        "Examples:\n",
        "  tensile run cdn/examples/hopf.cdn -t 0:0.01:10 -m oscillator.x -o hopf.csv\n",
        "  tensile run cdn/examples/phase_chain.cdn -t 0:0.01:10 -m 'h{1:6}.x'\n",
        "  tensile run cdn/examples/vanderpol.cdn -t 0:0.01:20 --integrator euler -p 'vdp.μ=2'",
    ))]
    Run(run::RunArgs),
    /// Golden-output regression tests: Codyn `##` annotations and sibling `.golden.csv` files.
    #[command(after_help = concat!(
        "Examples:\n",
        "  tensile test                                 # every network under cdn/\n",
        "  tensile test cdn/conformance cdn/examples\n",
        "  tensile test --bless cdn/examples/hopf.cdn   # write or update hopf.golden.csv",
    ))]
    Test(golden::TestArgs),
    /// List the named input and output ports of a robot model.
    #[command(after_help = concat!(
        "Examples:\n",
        "  tensile ports\n",
        "  tensile ports models/icosahedron.toml -p motors.mode=impedance",
    ))]
    Ports(robot::PortsArgs),
    /// Simulate the robot driven by a controller network or a scenario file (`cdn/scenarios/*.toml`);
    /// write trace.csv, summary.json and manifest.json.
    #[command(after_help = concat!(
        "Examples:\n",
        "  tensile sim --duration 20 -o out/reactive\n",
        "  tensile sim cdn/controllers/hopf_cpg.cdn --terrain slope:8 --plot --view -o out/hopf\n",
        "  tensile sim --passive --duration 5 -o out/passive\n",
        "  tensile sim cdn/scenarios/NAME.toml",
    ))]
    Sim(robot::SimArgs),
    /// Run a study's design of candidates under its conditions, in parallel: results.csv,
    /// candidates.csv, manifest.json.
    #[command(after_help = concat!(
        "Examples:\n",
        "  tensile sweep cdn/studies/reactive-gain.toml --jobs 2\n",
        "  tensile sweep cdn/studies/reactive-gain.toml --resume            # after an interruption\n",
        "  tensile sweep cdn/studies/reactive-gain.toml --shard 1/4 -o out/s1\n",
        "  tensile sweep cdn/studies/reactive-gain.toml --merge out/s1 out/s2 out/s3 out/s4 -o out/all",
    ))]
    Sweep(study::SweepArgs),
    /// Optimise a study's parameters with CMA-ES: history.csv, best.toml, convergence.svg.
    #[command(after_help = concat!(
        "Examples:\n",
        "  tensile optimize cdn/studies/sine.toml\n",
        "  tensile optimize cdn/studies/sine.toml --budget 40 --seed 2 -o out/sine\n",
        "  tensile optimize cdn/studies/sine.toml -o out/sine --resume      # from its checkpoint\n",
        "  tensile sim out/sine/best.toml                                    # the best run",
    ))]
    Optimize(study::OptimizeArgs),
    /// Run the thesis' experiments (every controller, the terrains) and write RESULTS.md.
    #[command(after_help = concat!(
        "Examples:\n",
        "  tensile experiments\n",
        "  tensile experiments --only reactive -o /tmp/RESULTS.md",
    ))]
    Experiments(experiments::ExperimentsArgs),
    /// Plot columns of a trace (SVG or PNG): `tensile plot out/trace.csv --y 'com.*'`.
    #[command(after_help = concat!(
        "Examples:\n",
        "  tensile plot out/trace.csv --x time --y 'string*.rest' -o rest.svg\n",
        "  tensile plot out/trace.csv --x com.x --y com.z --equal -o path.png\n",
        "    (z upward; `tensile sim --plot` writes trajectory.svg, the top view with z downward)",
    ))]
    Plot(plot::PlotArgs),
    /// Write a self-contained 3D replay page (view.html) for a `tensile sim` output folder.
    #[command(after_help = concat!(
        "Examples:\n",
        "  tensile view out/reactive            # writes out/reactive/view.html",
    ))]
    View(view::ViewArgs),
    /// Benchmarks: the compiled language against hand-written Rust, the plant against bare rapier.
    #[command(after_help = concat!(
        "Examples:\n",
        "  tensile bench lang\n",
        "  tensile bench all --quick",
    ))]
    Bench(bench::BenchArgs),
    /// Print a shell completion script (bash, zsh, fish, powershell, elvish) on stdout.
    #[command(after_help = concat!(
        "Examples:\n",
        "  tensile completions bash > ~/.local/share/bash-completion/completions/tensile\n",
        "  tensile completions zsh > ~/.zfunc/_tensile\n",
        "  tensile completions fish > ~/.config/fish/completions/tensile.fish",
    ))]
    Completions(completions::CompletionsArgs),
}

/// The engine option of the commands that run networks.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct EngineOpt {
    /// Engine: jit (native code; the default where tensile was built with it) or vm (the
    /// interpreter, the reference). Both give the same bits.
    #[arg(long, value_name = "ENGINE", value_parser = crate::integrate::Engine::NAMES)]
    pub engine: Option<String>,
}

impl EngineOpt {
    /// The engine given, else the default; a warning when the JIT is asked for but this
    /// machine or build cannot run it (the interpreter runs instead).
    pub fn engine(&self, r: &Reporter) -> crate::integrate::Engine {
        use crate::integrate::Engine;
        let e = self.engine.as_deref().and_then(Engine::parse).unwrap_or_default();
        if let (Engine::Jit, Err(why)) = (e, Engine::jit_available()) {
            r.info(format!("warning: {why}; the interpreter (--engine vm) runs instead"));
        }
        e
    }
}

/// Shared model options: defines and parameter overrides.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ModelOpts {
    /// Override a define: `-D n=8` (wins over the file's `defines`).
    #[arg(short = 'D', long = "define", value_name = "NAME=VALUE")]
    pub defines: Vec<String>,
    /// Override a variable's value: `-p osc.mu=0.5` (an expression, as in the file).
    #[arg(short = 'p', long = "param", value_name = "NODE.VAR=VALUE")]
    pub params: Vec<String>,
    /// The loading budgets.
    #[command(flatten)]
    pub limit: LimitOpt,
}

/// The `--limit` option of the commands that load networks.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct LimitOpt {
    /// Raise or lower a loading budget: `--limit matrix_elements=1e7` (repeatable; the
    /// budgets and their defaults are in docs/cli.md).
    #[arg(long = "limit", value_name = "NAME=VALUE")]
    pub limits: Vec<String>,
}

impl LimitOpt {
    /// The default budgets with the overrides laid over, or a usage error.
    pub fn limits(&self) -> anyhow::Result<crate::model::Limits> {
        limits(&self.limits)
    }

    /// The budgets when any is given (an overlay on a spec's), or a usage error.
    pub fn overlay(&self) -> anyhow::Result<Option<crate::model::Limits>> {
        Ok(if self.limits.is_empty() { None } else { Some(self.limits()?) })
    }
}

impl ModelOpts {
    /// The load options (the shipped library on the include path), or a usage message.
    pub fn load_options(&self) -> anyhow::Result<crate::model::LoadOptions> {
        let defines = pairs(&self.defines, "-D")?;
        let mut opts = crate::session::controller::load_options(&defines, &self.params)
            .map_err(|d| anyhow::Error::new(UsageError::new(d.message)))?;
        opts.defines = defines;
        opts.limits = self.limit.limits()?;
        Ok(opts)
    }
}

/// The default budgets with the `--limit NAME=VALUE` overrides laid over, or a usage error.
pub fn limits(items: &[String]) -> anyhow::Result<crate::model::Limits> {
    let mut l = crate::model::Limits::default();
    for s in items {
        l.set(s).map_err(|why| anyhow::Error::new(UsageError::new(format!("--limit: {why}"))))?;
    }
    Ok(l)
}

/// `NAME=VALUE` arguments of `flag` as pairs, or a usage error.
pub fn pairs(items: &[String], flag: &str) -> anyhow::Result<Vec<(String, String)>> {
    items
        .iter()
        .map(|s| {
            crate::session::spec::key_value(s)
                .ok_or_else(|| anyhow::Error::new(UsageError::new(format!("{flag} expects NAME=VALUE, got `{s}`"))))
        })
        .collect()
}

/// A command-line usage problem (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String, pub Option<&'static str>);

impl UsageError {
    /// A usage problem without a code of its own (exit code 2).
    pub fn new(message: impl Into<String>) -> UsageError {
        UsageError(message.into(), None)
    }
}

/// Errors already printed as diagnostics (exit code 1, nothing more to say).
#[derive(Debug, thiserror::Error)]
#[error("{0} error(s) reported")]
pub struct Reported(pub usize);

/// How messages reach stderr: with colours or not, and whether anything but errors is shown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reporter {
    /// ANSI colours in diagnostics.
    pub color: bool,
    /// Print nothing but errors (no progress bar, no summary lines, no warnings).
    pub quiet: bool,
}

impl Reporter {
    /// From `--color auto|always|never` and `-q`.
    pub fn new(color: &str, quiet: bool) -> Reporter {
        let color = match color {
            "always" => true,
            "never" => false,
            _ => std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none(),
        };
        Reporter { color, quiet }
    }

    /// Prints diagnostics (warnings only without `-q`).
    pub fn diagnostics(&self, map: &crate::source::SourceMap, ds: &[crate::diagnostic::Diagnostic]) {
        use crate::diagnostic::Severity;
        let shown: Vec<_> = ds.iter().filter(|d| !self.quiet || d.severity == Severity::Error).cloned().collect();
        eprint!("{}", crate::diagnostic::render(map, &shown, self.color));
    }

    /// Prints a failure's diagnostics; the error that ends the command (exit 2 for a usage
    /// problem, else 1).
    pub fn failed(&self, f: crate::session::Failed) -> anyhow::Error {
        if f.usage {
            let text: Vec<String> = f.diagnostics.iter().map(|d| d.message.clone()).collect();
            return UsageError(text.join("; "), f.diagnostics.first().map(|d| d.code)).into();
        }
        self.diagnostics(&f.sources, &f.diagnostics);
        Reported(f.errors().max(1)).into()
    }

    /// A line on stderr, unless quiet.
    pub fn info(&self, line: impl std::fmt::Display) {
        if !self.quiet {
            eprintln!("{line}");
        }
    }

    /// A progress bar for `steps` steps of `dt` (shown on a terminal after a second, unless quiet).
    pub fn progress(&self, label: impl Into<String>, steps: usize, dt: f64) -> progress::Progress {
        progress::Progress::new(label, steps, dt, !self.quiet)
    }
}

/// Runs the command line; returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let r = Reporter::new(&cli.color, cli.quiet);
    let result = match &cli.command {
        Command::Check(a) => check::check(a, &r),
        Command::Run(a) => run::run(a, &r),
        Command::Test(a) => golden::test(a, &r),
        Command::Ports(a) => robot::ports(a, &r).map(|_| 0),
        Command::Sim(a) => robot::sim(a, &r).map(|_| 0),
        Command::Bench(a) => bench::bench(a, &r),
        Command::Sweep(a) => study::sweep(a, &r),
        Command::Optimize(a) => study::optimize(a, &r),
        Command::Experiments(a) => experiments::experiments(a, &r),
        Command::Plot(a) => plot::plot(a, &r).map(|_| 0),
        Command::View(a) => view::view(a, &r).map(|_| 0),
        Command::Completions(a) => completions::completions(a).map(|_| 0),
    };
    match result {
        Ok(code) => code,
        Err(e) if e.is::<Reported>() => 1,
        Err(e) if e.is::<signal::Interrupted>() => {
            eprintln!("error: {e:#}");
            signal::EXIT_INTERRUPTED
        }
        Err(e) if e.is::<UsageError>() => {
            eprintln!("error{}: {e:#}", code_of(&e));
            2
        }
        Err(e) => {
            eprintln!("error{}: {e:#}", code_of(&e));
            1
        }
    }
}

/// `[E714]` for an error whose cause carries a code (an output file, a manifest), else "".
fn code_of(e: &anyhow::Error) -> String {
    let code = e.chain().find_map(|c| {
        if c.is::<crate::session::output::OutputError>() {
            Some(crate::session::output::OutputError::CODE)
        } else if c.is::<crate::session::manifest::ManifestError>() {
            Some("E715")
        } else if let Some(e) = c.downcast_ref::<crate::source::ReadError>() {
            Some(e.code())
        } else {
            c.downcast_ref::<UsageError>().and_then(|u| u.1)
        }
    });
    code.map(|c| format!("[{c}]")).unwrap_or_default()
}
