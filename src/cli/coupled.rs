//! cli/coupled: `tensile sim CONTROLLER.cdn`: a controller network driving the robot.
//!
//! Owns: splitting `-p` overrides between the model file (keys whose first part is a table
//! of the model, such as `strings.k`) and the controller (`node.var`), the trace columns
//! (time, centre of mass, payload, per-string rest length and tension, node positions, the
//! controller's commands, then any `-m` selection), writing `trace.csv`, `summary.json` and
//! `scene.json` atomically into the output folder, and the one-line summary on stderr.

use super::robot::SimArgs;
use crate::diagnostic::render;
use crate::model::network::VarId;
use crate::physics::{Direction, ModelFile, Plant};
use crate::sim::couple::{Coupled, SimError};
use crate::sim::summary::{Summary, Tracker};
use crate::source::SourceMap;
use crate::trace::{write_atomic, CsvTrace};
use anyhow::Context;
use std::path::Path;

/// Splits `-p` values into (model, controller) overrides by the model's top-level tables.
pub fn split_params(model_path: &Path, params: &[String]) -> (Vec<String>, Vec<String>) {
    let tables: Vec<String> = std::fs::read_to_string(model_path)
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .map(|t| t.keys().cloned().collect())
        .unwrap_or_default();
    params.iter().cloned().partition(|p| {
        let key = p.split('=').next().unwrap_or("");
        tables.iter().any(|t| key == t || key.starts_with(&format!("{t}.")))
    })
}

/// The columns recorded from the plant, and their port ids.
fn plant_columns(plant: &Plant) -> anyhow::Result<(Vec<String>, Vec<crate::physics::PortId>)> {
    let mut names = Vec::new();
    let mut ids = Vec::new();
    for port in ["com.pos", "payload.pos", "strings.rest", "strings.tension", "nodes.pos"] {
        let info = plant
            .ports()
            .iter()
            .find(|p| p.name == port && p.dir == Direction::Output)
            .with_context(|| format!("the plant has no port {port}"))?;
        names.extend(info.columns.iter().cloned());
        ids.push(info.id());
    }
    Ok((names, ids))
}

/// A coupled run's result: the trace, the summary, and the failure if it stopped early.
pub struct Outcome {
    /// The rows recorded.
    pub trace: CsvTrace,
    /// The figures.
    pub summary: Summary,
    /// Why it stopped early, with its time.
    pub failure: Option<(SimError, f64)>,
    /// The controller file then every file it included or imported.
    pub files: Vec<std::path::PathBuf>,
    /// The controller's resolved defines, sorted by name.
    pub defines: Vec<(String, String)>,
}

/// Loads a controller and runs it on the model for `duration` s. Errors before the first
/// step (the controller does not build, bind or compile) are rendered on stderr.
pub fn run_controller(
    controller: &Path,
    model: &ModelFile,
    opts: &crate::model::LoadOptions,
    duration: f64,
    seed: u64,
    monitor: &[String],
    color: bool,
) -> anyhow::Result<Outcome> {
    let mut map = SourceMap::new();
    let net = match crate::model::load_file(&mut map, controller, opts) {
        Ok(n) => n,
        Err(ds) => {
            eprint!("{}", render(&map, &ds, color));
            return Err(super::Reported(ds.len()).into());
        }
    };
    super::warn_unused_defines(&net);
    let monitored = super::run::columns(&net, monitor)?;
    let plant = Plant::new(model)?;
    let mut c = match Coupled::new(net.clone(), plant, seed) {
        Ok(c) => c,
        Err(SimError::Bind(ds) | SimError::Compile(ds)) => {
            eprint!("{}", render(&map, &ds, color));
            return Err(super::Reported(ds.len()).into());
        }
        Err(SimError::Controller(d)) => {
            eprint!("{}", render(&map, &[d], color));
            return Err(super::Reported(1).into());
        }
        Err(e) => return Err(e.into()),
    };
    if c.bindings.writes.is_empty() {
        eprintln!(
            "warning: `{}` drives no plant input (no `robot.*` variable marked `| out`): the robot stays passive",
            controller.display()
        );
    }
    let (mut header, port_ids) = plant_columns(&c.plant)?;
    header.insert(0, "time".into());
    let commands: Vec<VarId> = c.bindings.writes.iter().flat_map(|b| b.vars.iter().copied()).collect();
    let extra: Vec<VarId> = monitored.into_iter().filter(|v| !commands.contains(v)).collect();
    header.extend(commands.iter().chain(&extra).map(|v| net.var(*v).path.clone()));
    let mut trace = CsvTrace::new(header);
    let mut tracker = Tracker::new(&c.plant)?;
    let steps = (duration / c.plant.dt()).round() as usize;
    let mut row = Vec::new();
    let mut failure = None;
    let label = controller.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned());
    let mut progress = super::progress::Progress::new(label, steps, c.plant.dt());
    for n in 0..=steps {
        progress.step(n);
        record(&c, &port_ids, &commands, &extra, &mut row);
        trace.push(&row);
        tracker.observe(&c.plant);
        if n == steps {
            break;
        }
        if let Err(e) = c.step() {
            if let SimError::Controller(d) = &e {
                eprint!("{}", render(&map, std::slice::from_ref(d), color));
            }
            failure = Some((e, c.time()));
            break;
        }
    }
    drop(progress);
    let (files, defines) = (super::manifest::loaded_files(&map), net.defines.clone());
    Ok(Outcome { trace, summary: tracker.summary(&c.plant), failure, files, defines })
}

/// Runs a controller on the model and writes the output folder.
pub fn sim_controller(
    args: &SimArgs,
    controller: &Path,
    model: &ModelFile,
    controller_params: Vec<String>,
    color: bool,
) -> anyhow::Result<()> {
    let opts = super::ModelOpts { defines: args.defines.clone(), params: controller_params }.load_options()?;
    let seed = args.seed.unwrap_or(super::run::DEFAULT_SEED);
    let out = run_controller(controller, model, &opts, args.duration, seed, &args.monitor, color)?;
    let summary = &out.summary;
    write_outputs(&args.out, &out.trace, summary, out.failure.is_some())?;
    write_manifest(args, model, &out)?;
    let mut title: String =
        controller.file_name().map_or_else(|| controller.display().to_string(), |n| n.to_string_lossy().into());
    if let Some(stem) = args.scenario.as_ref().and_then(|p| p.file_stem()) {
        title = format!("{} ({title})", stem.to_string_lossy());
    }
    super::view::write_scene(&args.out, model, &title, out.trace.as_bytes())?;
    if let Some((e, t)) = out.failure {
        eprintln!("note: the rows up to the failure are in {}", args.out.join("trace.partial.csv").display());
        return Err(anyhow::Error::new(e).context(format!("the simulation stopped at t = {t:.3} s")));
    }
    finish_outputs(args)?;
    if super::quiet() {
        return Ok(());
    }
    eprintln!(
        "sim: {} on {}: {:.1} s, {:.2} m at {:.3} m/s (heading error {}, path {:.2} m, PP share {:.0}%), motors {:.0} J, wrote {}",
        controller.display(),
        describe_terrain(model),
        summary.duration,
        summary.distance,
        summary.mean_speed,
        degrees(summary.heading_error_deg),
        summary.path_length,
        summary.pp_share * 100.0,
        summary.motor_energy_j,
        args.out.display()
    );
    Ok(())
}

/// The optional outputs of a complete run, made from the files in the output folder.
pub fn finish_outputs(args: &SimArgs) -> anyhow::Result<()> {
    if args.plot {
        super::plot::sim_plots(&args.out)?;
    }
    if args.view {
        super::view::write_view(&args.out)?;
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

/// The terrain's short description.
pub fn describe_terrain(model: &ModelFile) -> String {
    crate::physics::terrain::Terrain::new(&model.terrain, [0.0, 0.0]).describe()
}

fn record(c: &Coupled, ports: &[crate::physics::PortId], commands: &[VarId], extra: &[VarId], row: &mut Vec<f64>) {
    row.clear();
    row.push(c.time());
    for id in ports {
        row.extend_from_slice(c.plant.output(*id));
    }
    row.extend(commands.iter().chain(extra).map(|v| c.runner.value(*v)));
}

/// Every file a `tensile sim` may leave in its output folder.
pub const OUTPUT_FILES: &[&str] = &[
    "trace.csv",
    "trace.partial.csv",
    "summary.json",
    "summary.partial.json",
    "manifest.json",
    "scene.json",
    "trajectory.svg",
    "outputs.svg",
    "view.html",
];

/// Removes the files an earlier run left in `dir`, so that the folder never mixes two runs
/// (called only once the new run's results are ready to be written).
pub fn clear_outputs(dir: &Path) -> anyhow::Result<()> {
    for name in OUTPUT_FILES {
        let path = dir.join(name);
        if path.is_file() {
            std::fs::remove_file(&path).with_context(|| format!("cannot remove the old {}", path.display()))?;
        }
    }
    Ok(())
}

/// Writes a run's figures as pretty JSON, atomically.
pub fn write_summary(path: &Path, summary: &Summary) -> anyhow::Result<()> {
    let json = serde_json::to_string_pretty(summary)? + "\n";
    write_atomic(path, json.as_bytes()).with_context(|| format!("cannot write {}", path.display()))
}

fn write_outputs(dir: &Path, trace: &CsvTrace, summary: &Summary, partial: bool) -> anyhow::Result<()> {
    let (t, s) = if partial { ("trace.partial.csv", "summary.partial.json") } else { ("trace.csv", "summary.json") };
    clear_outputs(dir)?;
    write_atomic(&dir.join(t), trace.as_bytes()).with_context(|| format!("cannot write {}", dir.join(t).display()))?;
    write_summary(&dir.join(s), summary)
}

/// `manifest.json` of a controller run (the `-p` overrides split as the run split them).
fn write_manifest(args: &SimArgs, model: &ModelFile, out: &Outcome) -> anyhow::Result<()> {
    let (model_params, controller) = split_params(&super::robot::shipped(&args.model), &args.params);
    let info = super::manifest::RunInfo {
        model_path: &args.model,
        model,
        controller_files: &out.files,
        scenario: args.scenario.as_deref(),
        defines: &out.defines,
        params: super::manifest::Params { model: model_params, controller },
        seed: Some(args.seed.unwrap_or(super::run::DEFAULT_SEED)),
        duration: args.duration,
    };
    super::manifest::write(&args.out, &info)
}
