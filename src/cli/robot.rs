//! cli/robot: the `tensile ports` and `tensile sim` subcommands (owned by the robot work).
//!
//! Owns: their arguments, loading the model with its overrides (rendering located
//! diagnostics on failure), printing the port list, and running the passive plant into
//! `DIR/trace.csv` (and `DIR/scene.json`, `--view`: `DIR/view.html`) with a one-line summary on stderr.

use crate::diagnostic::{render, Diagnostics};
use crate::physics::{self, layout, ModelFile};
use crate::source::SourceMap;
use anyhow::{bail, Context};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Longest `--duration` in s (the trace is kept in memory: ~0.5 MB per simulated second).
pub const MAX_DURATION: f64 = 3600.0;

/// Default model file.
pub const DEFAULT_MODEL: &str = "models/icosahedron.toml";

/// The controller `tensile sim` runs when none is given.
pub const DEFAULT_CONTROLLER: &str = "cdn/controllers/reactive.cdn";

/// A shipped file named relative to the repository (`models/...`, `cdn/...`): as given when
/// it exists from the current folder, else in the source tree tensile was built from, so
/// the defaults work from any folder.
pub fn shipped(path: &Path) -> PathBuf {
    if path.exists() || path.is_absolute() {
        return path.to_path_buf();
    }
    let in_tree = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    if in_tree.exists() {
        in_tree
    } else {
        path.to_path_buf()
    }
}

/// Arguments of `tensile ports`.
#[derive(clap::Args, Debug)]
pub struct PortsArgs {
    /// The model file.
    #[arg(default_value = DEFAULT_MODEL)]
    pub model: PathBuf,
    /// Override a model key, e.g. `-p motors.mode=impedance` (repeatable).
    #[arg(short = 'p', long = "param", value_name = "KEY=VALUE")]
    pub params: Vec<String>,
}

/// Arguments of `tensile sim`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct SimArgs {
    /// The controller network (default: cdn/controllers/reactive.cdn), or a scenario file
    /// (`cdn/scenarios/NAME.toml`; options given here override its values).
    pub controller: Option<PathBuf>,
    /// Run the passive robot (no controller; the motors hold their rest lengths).
    #[arg(long, conflicts_with = "controller")]
    pub passive: bool,
    /// Override a define of the controller: `-D w=4` (repeatable).
    #[arg(short = 'D', long = "define", value_name = "NAME=VALUE")]
    pub defines: Vec<String>,
    /// Also record these controller variables (repeatable): `cpg.x`, `"osc{0:3}".ω`, `*`.
    #[arg(short = 'm', long = "monitor", value_name = "SELECTOR")]
    pub monitor: Vec<String>,
    /// The robot and world model file.
    #[arg(long, default_value = DEFAULT_MODEL)]
    pub model: PathBuf,
    /// Terrain: flat | slope:DEG (descending toward +x) | bumps[:H[:WAVELENGTH]] | random:SEED[:AMPLITUDE[:CORRELATION]],
    /// joined by `+` (e.g. slope:8+random:3). Default: the model file's terrain.
    #[arg(long, value_name = "SPEC")]
    pub terrain: Option<String>,
    /// Simulated duration in seconds.
    #[arg(long, default_value_t = 60.0, allow_negative_numbers = true)]
    pub duration: f64,
    /// Override a model key (`-p strings.k=800`) or a controller variable
    /// (`-p reactive.w=4`); keys under a table of the model file go to the model (repeatable).
    #[arg(short = 'p', long = "param", value_name = "KEY=VALUE")]
    pub params: Vec<String>,
    /// Seed of the random terrain (overrides terrain.random.seed) and of the controller's `rand()`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory (receives trace.csv).
    #[arg(short = 'o', long = "out", default_value = "out")]
    pub out: PathBuf,
    /// Also write the standard plots (trajectory.svg, outputs.svg) into the output folder.
    #[arg(long)]
    pub plot: bool,
    /// Also write the 3D replay page (view.html) into the output folder.
    #[arg(long)]
    pub view: bool,
    /// The scenario file the options came from (set by `sim`, not an option).
    #[arg(skip)]
    pub scenario: Option<PathBuf>,
}

/// Loads a model, printing located diagnostics on stderr when it is invalid.
fn load(path: &Path, params: &[String], terrain: Option<&str>) -> anyhow::Result<ModelFile> {
    let path = &shipped(path);
    let mut map = SourceMap::new();
    match physics::load_model(&mut map, path, params, terrain) {
        Ok(m) => Ok(m),
        Err(Diagnostics(diags)) => {
            let color = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
            eprint!("{}", render(&map, &diags, color));
            bail!("{} error(s) in the model `{}`", diags.len(), path.display())
        }
    }
}

/// `tensile ports`.
pub fn ports(args: &PortsArgs) -> anyhow::Result<()> {
    let model = load(&args.model, &args.params, None)?;
    print!("{}", ports_text(&model));
    Ok(())
}

/// The port listing of a model, one line per port.
pub fn ports_text(model: &ModelFile) -> String {
    let (table, _, _) = layout::declare(model);
    let mut out = format!("{:<6} {:<20} {:>5}  {:<7} meaning\n", "dir", "port", "shape", "unit");
    for p in table.ports() {
        out.push_str(&format!("{p}\n"));
    }
    out
}

/// `tensile sim`: a scenario file is first turned into the options it stands for.
pub fn sim(args: &SimArgs) -> anyhow::Result<()> {
    match &args.controller {
        Some(p) if super::scenario::is_scenario(p) => {
            let mut map = SourceMap::new();
            match super::scenario::load(&mut map, &shipped(p)) {
                Ok(s) => sim_args(&super::scenario::apply(&s, args)),
                Err(ds) => {
                    eprint!("{}", render(&map, &ds, super::use_color("auto")));
                    Err(super::Reported(ds.len()).into())
                }
            }
        }
        _ => sim_args(args),
    }
}

fn sim_args(args: &SimArgs) -> anyhow::Result<()> {
    if !(args.duration.is_finite() && (0.0..=MAX_DURATION).contains(&args.duration)) {
        bail!("--duration must be between 0 and {MAX_DURATION} s, got {}", args.duration);
    }
    if args.out.exists() && !args.out.is_dir() {
        return Err(super::UsageError(format!(
            "the output folder `{}` is a file; give -o a folder (it is created when missing)",
            args.out.display()
        ))
        .into());
    }
    let (mut params, controller_params) = super::coupled::split_params(&shipped(&args.model), &args.params);
    if args.passive && !controller_params.is_empty() {
        bail!("unknown model key(s) for the passive robot: {}", controller_params.join(", "));
    }
    if let Some(seed) = args.seed {
        params.push(format!("terrain.random.seed={seed}"));
    }
    let model = load(&args.model, &params, args.terrain.as_deref())?;
    if !args.passive {
        let controller = shipped(args.controller.as_deref().unwrap_or(Path::new(DEFAULT_CONTROLLER)));
        let color = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
        return super::coupled::sim_controller(args, &controller, &model, controller_params, color);
    }
    let mut plant = physics::Plant::new(&model)?;
    let steps = (args.duration / plant.dt()).round().max(0.0) as usize;
    let mut progress = super::progress::Progress::new("passive", steps, plant.dt());
    let mut tracker = crate::sim::summary::Tracker::new(&plant)?;
    let (trace, s) = crate::sim::run_passive_with(&mut plant, args.duration, |n, p| {
        tracker.observe(p);
        progress.step(n);
    })?;
    drop(progress);
    super::coupled::clear_outputs(&args.out)?;
    let path = args.out.join("trace.csv");
    trace.write_to(&path).with_context(|| format!("cannot write {}", path.display()))?;
    super::coupled::write_summary(&args.out.join("summary.json"), &tracker.summary(&plant))?;
    super::view::write_scene(&args.out, &model, "passive robot", trace.as_bytes())?;
    passive_manifest(args, &model)?;
    super::coupled::finish_outputs(args)?;
    if super::quiet() {
        return Ok(());
    }
    eprintln!(
        "sim: {:.3} s on {} ({} steps), com moved {:.3} m, final max body speed {:.2e} m/s, wrote {}",
        s.time,
        plant.terrain().describe(),
        s.steps,
        s.distance(),
        s.max_speed_end,
        path.display()
    );
    Ok(())
}

fn passive_manifest(args: &SimArgs, model: &ModelFile) -> anyhow::Result<()> {
    let (params, _) = super::coupled::split_params(&shipped(&args.model), &args.params);
    let info = super::manifest::RunInfo {
        model_path: &args.model,
        model,
        controller_files: &[],
        scenario: args.scenario.as_deref(),
        defines: &[],
        params: super::manifest::Params { model: params, controller: Vec::new() },
        seed: args.seed,
        duration: args.duration,
    };
    super::manifest::write(&args.out, &info)
}
