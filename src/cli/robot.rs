//! cli/robot: the `tensile ports` and `tensile sim` subcommands.
//!
//! Owns: their arguments, turning them into a `session::SimSpec` (a scenario file's, with the
//! options given laid over it), driving the `session::Session` with a progress bar, writing
//! the output folder through `session::OutputDir` (plots and the replay page on request),
//! and the one-line summary on stderr.

use super::Reporter;
use crate::physics::layout;
use crate::session::manifest::describe_terrain;
use crate::session::{data, scenario, Manifest, OutputDir, Overlay, Session, SimSpec};
use std::path::{Path, PathBuf};

/// Arguments of `tensile ports`.
#[derive(clap::Args, Debug)]
pub struct PortsArgs {
    /// The model file.
    #[arg(default_value = data::DEFAULT_MODEL)]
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
    /// Run the passive robot (no controller; the motors hold their rest lengths); with a
    /// scenario, its world without its controller.
    #[arg(long)]
    pub passive: bool,
    /// Override a define of the controller: `-D hx=0 -D hz=1` (repeatable).
    #[arg(short = 'D', long = "define", value_name = "NAME=VALUE")]
    pub defines: Vec<String>,
    /// Also record these controller variables (repeatable): `cpg.x`, `"osc{0:3}".ω`, `*`.
    #[arg(short = 'm', long = "monitor", value_name = "SELECTOR")]
    pub monitor: Vec<String>,
    /// The robot and world model file [default: models/icosahedron.toml].
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Terrain: flat | slope:DEG (descending toward +x) | bumps[:H[:WAVELENGTH]] | random:SEED[:AMPLITUDE[:CORRELATION]],
    /// joined by `+` (e.g. slope:8+random:3). Default: the model file's terrain.
    #[arg(long, value_name = "SPEC")]
    pub terrain: Option<String>,
    /// Simulated duration in seconds [default: 60].
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Override a model key (`-p strings.k=800`) or a controller variable
    /// (`-p reactive.w=4`); keys under a table of the model file go to the model (repeatable).
    #[arg(short = 'p', long = "param", value_name = "KEY=VALUE")]
    pub params: Vec<String>,
    /// Seed of the random terrain (overrides terrain.random.seed) and of the controller's `rand()`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory (receives trace.csv) [default: out].
    #[arg(short = 'o', long = "out")]
    pub out: Option<PathBuf>,
    /// Also write the standard plots (trajectory.svg, outputs.svg) into the output folder.
    #[arg(long)]
    pub plot: bool,
    /// Also write the 3D replay page (view.html) into the output folder.
    #[arg(long)]
    pub view: bool,
    /// Columns of trace.csv, comma-separated sets: default (what the plots and the replay page
    /// need), summary (time, com.pos), com, payload, strings, nodes, commands, all, or none
    /// (no trace). `time`, `com.pos` and the `-m` variables are always in it.
    #[arg(long, value_name = "SETS")]
    pub record: Option<String>,
    /// Record a row every N controller steps (the first and the last step always).
    #[arg(long, value_name = "N")]
    pub record_every: Option<u32>,
    /// The engine.
    #[command(flatten)]
    pub engine: super::EngineOpt,
    /// The loading budgets.
    #[command(flatten)]
    pub limit: super::LimitOpt,
}

/// `tensile ports`.
pub fn ports(args: &PortsArgs, r: &Reporter) -> anyhow::Result<()> {
    let spec = SimSpec { model: args.model.clone(), params: args.params.clone(), ..SimSpec::passive() };
    let model = crate::session::run::load_model(&spec, &args.params).map_err(|f| r.failed(f))?;
    print!("{}", layout::listing(&model));
    Ok(())
}

impl SimArgs {
    /// The options given, as an overlay on a spec.
    pub fn overlay(&self) -> anyhow::Result<Overlay> {
        Ok(Overlay {
            passive: self.passive,
            model: self.model.clone(),
            terrain: self.terrain.clone(),
            seed: self.seed,
            duration: self.duration,
            defines: super::pairs(&self.defines, "-D")?,
            params: self.params.clone(),
            monitor: self.monitor.clone(),
            out: self.out.clone(),
            plot: self.plot,
            view: self.view,
            record: match &self.record {
                Some(text) => Some(
                    crate::session::Record::parse_sets(text)
                        .map_err(|m| super::UsageError::new(format!("--record: {m}")))?,
                ),
                None => None,
            },
            record_every: match self.record_every {
                Some(0) => return Err(super::UsageError::new("--record-every must be at least 1").into()),
                n => n,
            },
            engine: self.engine.engine.as_deref().and_then(crate::integrate::Engine::parse),
            limits: self.limit.overlay()?,
        })
    }

    /// The spec of the run: a scenario's (when the positional argument is one) or the
    /// defaults', with the options given laid over it.
    pub fn spec(&self, r: &Reporter) -> anyhow::Result<SimSpec> {
        if let (true, Some(p)) = (self.passive, &self.controller) {
            if !scenario::is_scenario(p) {
                let msg = format!("--passive runs no controller: give `{}` or --passive, not both", p.display());
                return Err(super::UsageError::new(msg).into());
            }
        }
        let base = match &self.controller {
            Some(p) if scenario::is_scenario(p) => crate::session::Scenario::load(p).map_err(|f| r.failed(f))?.spec(),
            Some(p) => SimSpec::controller(p),
            None => SimSpec::default(),
        };
        let o = Overlay { engine: Some(self.engine.engine(r)), ..self.overlay()? };
        Ok(base.overlay(&o))
    }
}

/// `tensile sim`.
pub fn sim(args: &SimArgs, r: &Reporter) -> anyhow::Result<()> {
    let spec = args.spec(r)?;
    let out =
        OutputDir::new(spec.outputs.dir.clone().unwrap_or_else(|| PathBuf::from("out"))).map_err(|f| r.failed(f))?;
    check_record(&spec)?;
    let mut session = Session::new(&spec).map_err(|f| r.failed(f))?;
    session.stop_when(super::signal::interrupt_flag());
    report_warnings(&session, r);
    // The trace goes to disk while the run goes (bounded memory whatever the duration).
    let streamed = match spec.record.any() {
        true => {
            let (file, tmp) = out.trace_stream()?;
            session.stream_to(Box::new(file));
            Some(tmp)
        }
        false => None,
    };
    let label = session.controller().map_or_else(|| "passive".to_string(), |c| c.file_name());
    let (_, steps) = session.progress();
    let mut progress = r.progress(label, steps, session.dt());
    session.run_with(|n, _| progress.step(n));
    drop(progress);
    let manifest = Manifest::of(&session.run_info(), std::env::args().collect())?;
    let title = session.title();
    let model = session.model().clone();
    let controller = session.controller().map(|c| crate::session::manifest::display_path(&c.path));
    report_failure(&session, r);
    let outcome = session.finish();
    let scene = crate::sim::scene::scene(&model, &title, outcome.com_extent);
    if let Some(w) = outcome.summary.saturation_warning() {
        r.diagnostics(&crate::source::SourceMap::new(), &[crate::session::warning("W602", w)]);
    }
    let trace_path = out.write_run(&outcome, &manifest, &scene, streamed.as_deref(), &planned_outputs(&spec))?;
    if let Some(t) = outcome.interrupted {
        return Err(super::signal::Interrupted::at(t, out.path()).into());
    }
    if let Some(f) = &outcome.failure {
        eprintln!("note: the rows up to the failure are in {}", trace_path.display());
        return Err(anyhow::anyhow!("{}", f.error).context(format!("the simulation stopped at t = {:.3} s", f.time)));
    }
    finish_outputs(out.path(), &spec, r)?;
    let s = &outcome.summary;
    let line = match controller {
        None => format!(
            "sim: {:.3} s on {} ({} steps), com moved {:.3} m, final max body speed {:.2e} m/s, wrote {}",
            outcome.end.time,
            describe_terrain(&model),
            outcome.end.steps,
            outcome.end.distance(),
            outcome.end.max_speed_end,
            trace_path.display()
        ),
        Some(c) => format!(
            "sim: {c} on {}: {:.1} s, {:.2} m at {:.3} m/s (heading error {}, path {:.2} m, PP share {:.0}%), motors {:.0} J, wrote {}",
            describe_terrain(&model),
            s.duration,
            s.distance,
            s.mean_speed,
            degrees(s.heading_error_deg),
            s.path_length,
            s.pp_share * 100.0,
            s.motor_energy_j,
            out.path().display()
        ),
    };
    r.info(line);
    Ok(())
}

/// Prints the diagnostic of a controller that failed at run time (located in its sources).
pub fn report_failure(session: &Session, r: &Reporter) {
    if let (Some(f), Some(map)) = (session.failure(), session.sources()) {
        if matches!(f.error, crate::sim::couple::SimError::Controller(_)) {
            r.diagnostics(map, &[f.diagnostic()]);
        }
    }
}

/// Prints a session's warnings (not under `-q`).
pub fn report_warnings(session: &Session, r: &Reporter) {
    let empty = crate::source::SourceMap::new();
    r.diagnostics(session.sources().unwrap_or(&empty), session.warnings());
}

/// `--plot` and `--view` read the trace: refuse a recording they cannot draw before the run.
fn check_record(spec: &SimSpec) -> anyhow::Result<()> {
    use crate::session::ColumnSet as C;
    let has = |want: &[C]| spec.record.sets.iter().any(|s| want.contains(s));
    if (spec.outputs.plot || spec.outputs.view) && !spec.record.any() {
        return Err(super::UsageError::new("--plot and --view need a trace: drop --record none").into());
    }
    if spec.outputs.plot && !has(&[C::Default, C::All, C::Commands, C::Strings]) {
        let msg = "--plot needs the commands or the rest lengths: --record default, all, commands or strings";
        return Err(super::UsageError::new(msg).into());
    }
    if spec.outputs.view && !has(&[C::Default, C::All]) && !(has(&[C::Nodes]) && has(&[C::Payload])) {
        let msg = "--view needs the node and payload positions: --record default, all, or nodes,payload";
        return Err(super::UsageError::new(msg).into());
    }
    Ok(())
}

/// The files `finish_outputs` will write (listed in the manifest as the run's).
pub fn planned_outputs(spec: &SimSpec) -> Vec<&'static str> {
    let mut names = Vec::new();
    if spec.outputs.plot {
        names.extend(["trajectory.svg", "outputs.svg"]);
    }
    if spec.outputs.view {
        names.push("view.html");
    }
    names
}

/// The optional outputs of a complete run, made from the files in the output folder.
pub fn finish_outputs(dir: &Path, spec: &SimSpec, r: &Reporter) -> anyhow::Result<()> {
    if spec.outputs.plot {
        super::plot::sim_plots(dir, r)?;
    }
    if spec.outputs.view {
        super::view::write_view(dir, r)?;
    }
    Ok(())
}

/// `7.3°`, or `n/a` for NaN.
pub fn degrees(x: f64) -> String {
    if x.is_nan() {
        "n/a".into()
    } else {
        format!("{x:.1}°")
    }
}
