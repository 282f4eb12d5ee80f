//! cli: the `tensile` command line.
//!
//! Owns: argument parsing (clap), reading files, turning diagnostics into text on stderr, and
//! exit codes: 0 success, 1 model, compile or runtime error (and failed golden tests),
//! 2 usage error. Data goes to stdout or files; messages go to stderr. anyhow is used here
//! only, never in the library.

pub mod bench;
pub mod bench_lang;
mod check;
pub mod completions;
pub mod coupled;
pub mod experiments;
mod golden;
pub mod manifest;
pub mod plot;
pub mod progress;
pub mod robot;
pub mod run;
pub mod scenario;
mod select;
pub mod view;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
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

/// Shared model options: defines and parameter overrides.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ModelOpts {
    /// Override a define: `-D n=8` (wins over the file's `defines`).
    #[arg(short = 'D', long = "define", value_name = "NAME=VALUE")]
    pub defines: Vec<String>,
    /// Override a variable's value: `-p osc.mu=0.5` (an expression, as in the file).
    #[arg(short = 'p', long = "param", value_name = "NODE.VAR=VALUE")]
    pub params: Vec<String>,
}

impl ModelOpts {
    /// The load options, or a usage message.
    pub fn load_options(&self) -> anyhow::Result<crate::model::LoadOptions> {
        Ok(crate::model::LoadOptions { defines: pairs(&self.defines, "-D")?, params: pairs(&self.params, "-p")? })
    }
}

fn pairs(items: &[String], flag: &str) -> anyhow::Result<Vec<(String, String)>> {
    items
        .iter()
        .map(|s| match s.split_once('=') {
            Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.to_string())),
            _ => Err(anyhow::Error::new(UsageError(format!("{flag} expects NAME=VALUE, got `{s}`")))),
        })
        .collect()
}

/// A command-line usage problem (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Errors already printed as diagnostics (exit code 1, nothing more to say).
#[derive(Debug, thiserror::Error)]
#[error("{0} error(s) reported")]
pub struct Reported(pub usize);

/// Warns on stderr about each `-D` that the network neither declares nor uses (a likely
/// typo that would silently run the defaults), suggesting the nearest define.
pub fn warn_unused_defines(net: &crate::model::network::Network) {
    for name in &net.unused_defines {
        let known = net.defines.iter().map(|(n, _)| n.as_str()).filter(|n| !net.unused_defines.iter().any(|u| u == n));
        let hint = crate::diagnostic::did_you_mean(name, known).map(|h| format!("; {h}")).unwrap_or_default();
        eprintln!("warning: -D {name} is not a define of this network (nothing declares or uses it){hint}");
    }
}

/// Whether diagnostics on stderr get colours.
pub fn use_color(flag: &str) -> bool {
    match flag {
        "always" => true,
        "never" => false,
        _ => std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none(),
    }
}

static QUIET: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether `-q/--quiet` was given: print nothing but errors.
pub fn quiet() -> bool {
    QUIET.load(std::sync::atomic::Ordering::Relaxed)
}

static MATCHES: std::sync::OnceLock<clap::ArgMatches> = std::sync::OnceLock::new();

/// Whether the subcommand's option `id` (its field name) was given on the command line, as
/// opposed to left at its default (a scenario's value then applies).
pub fn explicit(id: &str) -> bool {
    let sub = MATCHES.get().and_then(|m| m.subcommand()).map(|(_, m)| m);
    sub.and_then(|m| m.try_get_raw(id).ok().flatten().and(m.value_source(id)))
        == Some(clap::parser::ValueSource::CommandLine)
}

/// Runs the command line; returns the process exit code.
pub fn main() -> i32 {
    let parsed = Cli::command().try_get_matches().and_then(|m| Cli::from_arg_matches(&m).map(|c| (c, m)));
    let cli = match parsed {
        Ok((c, m)) => {
            let _ = MATCHES.set(m);
            c
        }
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let color = use_color(&cli.color);
    QUIET.store(cli.quiet, std::sync::atomic::Ordering::Relaxed);
    let result = match &cli.command {
        Command::Check(a) => check::check(a, color),
        Command::Run(a) => run::run(a, color),
        Command::Test(a) => golden::test(a, color),
        Command::Ports(a) => robot::ports(a).map(|_| 0),
        Command::Sim(a) => robot::sim(a).map(|_| 0),
        Command::Bench(a) => bench::bench(a),
        Command::Experiments(a) => experiments::experiments(a),
        Command::Plot(a) => plot::plot(a).map(|_| 0),
        Command::View(a) => view::view(a).map(|_| 0),
        Command::Completions(a) => completions::completions(a).map(|_| 0),
    };
    match result {
        Ok(code) => code,
        Err(e) if e.is::<Reported>() => 1,
        Err(e) if e.is::<UsageError>() => {
            eprintln!("error: {e:#}");
            2
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            1
        }
    }
}
