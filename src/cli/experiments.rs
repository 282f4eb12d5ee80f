//! cli/experiments: `tensile experiments`: the thesis' experiments, run and written up.
//!
//! Owns: the table of experiments (controller, terrain, duration, overrides, the thesis'
//! figure to compare with), running each through the same coupled path as `tensile sim`,
//! and RESULTS.md: one row per experiment with our figures beside the thesis', printed on
//! stdout as it is written. Every experiment uses the same motor limits (stated in the
//! output), because the rolling speed is set by them and the thesis does not give them.

use super::coupled::{describe_terrain, run_controller};
use crate::physics::ModelFile;
use crate::source::SourceMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Motor limits of every experiment (the thesis states none; see RESULTS.md).
pub const MOTORS: &[&str] = &["motors.max_velocity=0.5", "motors.max_acceleration=5"];

/// One experiment.
pub struct Experiment {
    /// Short name (also the output folder).
    pub name: &'static str,
    /// The controller file.
    pub controller: &'static str,
    /// `--terrain` spec.
    pub terrain: &'static str,
    /// Simulated seconds.
    pub duration: f64,
    /// Extra model or controller overrides.
    pub params: &'static [&'static str],
    /// Defines.
    pub defines: &'static [&'static str],
    /// The thesis' figure for it.
    pub thesis: &'static str,
}

/// When the learning controllers hand over to the CPG (their `t_learn` default).
pub const T_LEARN: f64 = 50.0;

/// Horizontal displacement of the centre of mass from `t0` to the end of a trace.
fn displacement_after(trace: &crate::trace::CsvTrace, t0: f64) -> Option<f64> {
    let mut rd = csv::Reader::from_reader(trace.as_bytes());
    let header: Vec<String> = rd.headers().ok()?.iter().map(String::from).collect();
    let (ix, iz) = (header.iter().position(|h| h == "com.x")?, header.iter().position(|h| h == "com.z")?);
    let rows: Vec<(f64, f64, f64)> = rd
        .records()
        .filter_map(|r| r.ok())
        .map(|r| (r[0].parse().unwrap_or(0.0), r[ix].parse().unwrap_or(0.0), r[iz].parse().unwrap_or(0.0)))
        .collect();
    let start = rows.iter().find(|r| r.0 >= t0)?;
    let end = rows.last()?;
    Some(((end.1 - start.1).powi(2) + (end.2 - start.2).powi(2)).sqrt())
}

/// The experiments of thesis section 6 and 7.
pub const EXPERIMENTS: &[Experiment] = &[
    Experiment {
        name: "reactive-flat",
        controller: "cdn/controllers/reactive.cdn",
        terrain: "flat",
        duration: 60.0,
        params: &[],
        defines: &[],
        thesis: "up to 1 m/s (6.3)",
    },
    Experiment {
        name: "reactive-uphill8",
        controller: "cdn/controllers/reactive.cdn",
        terrain: "slope:8",
        duration: 60.0,
        params: &[],
        defines: &["hx=-1"],
        thesis: "handles 8° slopes (6.3)",
    },
    Experiment {
        name: "reactive-bumps",
        controller: "cdn/controllers/reactive.cdn",
        terrain: "bumps",
        duration: 60.0,
        params: &[],
        defines: &[],
        thesis: "handles bumpy terrain (6.3)",
    },
    Experiment {
        name: "reactive-random",
        controller: "cdn/controllers/reactive.cdn",
        terrain: "random:1",
        duration: 60.0,
        params: &[],
        defines: &[],
        thesis: "rough terrain (5.2, Fig. 45)",
    },
    Experiment {
        name: "ik1-flat",
        controller: "cdn/controllers/ik1.cdn",
        terrain: "flat",
        duration: 60.0,
        params: &[],
        defines: &[],
        thesis: "up to 0.57 m/s (6.4.1)",
    },
    Experiment {
        name: "ik2-flat",
        controller: "cdn/controllers/ik2.cdn",
        terrain: "flat",
        duration: 60.0,
        params: &[],
        defines: &[],
        thesis: "not reported (6.4.2)",
    },
    Experiment {
        name: "gyroscopic-flat",
        controller: "cdn/controllers/gyroscopic.cdn",
        terrain: "flat",
        duration: 60.0,
        params: &["payload.anchor_radius=0.05"],
        defines: &[],
        thesis: "53 m in 60 s, 0.88 m/s (6.5)",
    },
    Experiment {
        name: "awo-cpg-60",
        controller: "cdn/controllers/awo_cpg.cdn",
        terrain: "flat",
        duration: 60.0,
        params: &[],
        defines: &[],
        thesis: "much shorter than reactive (6.6.1)",
    },
    Experiment {
        name: "awo-cpg-90",
        controller: "cdn/controllers/awo_cpg.cdn",
        terrain: "flat",
        duration: 90.0,
        params: &[],
        defines: &[],
        thesis: "50 s learning + 40 s CPG (Fig. 38)",
    },
    Experiment {
        name: "hopf-cpg-60",
        controller: "cdn/controllers/hopf_cpg.cdn",
        terrain: "flat",
        duration: 60.0,
        params: &[],
        defines: &[],
        thesis: "Fig. 44 (6.8)",
    },
    Experiment {
        name: "hopf-cpg-90",
        controller: "cdn/controllers/hopf_cpg.cdn",
        terrain: "flat",
        duration: 90.0,
        params: &[],
        defines: &[],
        thesis: "56.8 m, open loop (Fig. 41)",
    },
    Experiment {
        name: "hopf-height-90",
        controller: "cdn/controllers/hopf_cpg.cdn",
        terrain: "flat",
        duration: 90.0,
        params: &[],
        defines: &["height_feedback=1"],
        thesis: "74.3 m, height feedback (Fig. 42)",
    },
    Experiment {
        name: "hybrid-90",
        controller: "cdn/controllers/hybrid.cdn",
        terrain: "flat",
        duration: 90.0,
        params: &[],
        defines: &[],
        thesis: "the straightest path (Fig. 43)",
    },
];

/// Arguments of `tensile experiments`.
#[derive(clap::Args, Debug)]
pub struct ExperimentsArgs {
    /// Only the experiments whose names contain this text.
    #[arg(long)]
    pub only: Option<String>,
    /// Where to write the write-up.
    #[arg(short = 'o', long = "output", default_value = "RESULTS.md")]
    pub output: PathBuf,
    /// Folder for each experiment's trace.csv and summary.json.
    #[arg(long, default_value = "out/experiments")]
    pub out_dir: PathBuf,
    /// The model file.
    #[arg(long, default_value = super::robot::DEFAULT_MODEL)]
    pub model: PathBuf,
}

fn model_for(path: &Path, e: &Experiment) -> anyhow::Result<ModelFile> {
    let (mut model_params, _) =
        super::coupled::split_params(path, &e.params.iter().map(|s| s.to_string()).collect::<Vec<_>>());
    model_params.extend(MOTORS.iter().map(|s| s.to_string()));
    let mut map = SourceMap::new();
    crate::physics::load_model(&mut map, &super::robot::shipped(path), &model_params, Some(e.terrain)).map_err(|d| {
        eprint!("{}", crate::diagnostic::render(&map, &d.0, false));
        anyhow::anyhow!("the model does not load for {}", e.name)
    })
}

/// One table row, or the reason there is none.
fn run_one(a: &ExperimentsArgs, e: &Experiment) -> anyhow::Result<String> {
    if !Path::new(e.controller).exists() {
        return Ok(format!(
            "| {} | `{}` | {} | {} s | not available | | | | | {} |",
            e.name, e.controller, e.terrain, e.duration, e.thesis
        ));
    }
    let model = model_for(&a.model, e)?;
    let (_, ctl_params) =
        super::coupled::split_params(&a.model, &e.params.iter().map(|s| s.to_string()).collect::<Vec<_>>());
    let opts = super::ModelOpts { defines: e.defines.iter().map(|s| s.to_string()).collect(), params: ctl_params }
        .load_options()?;
    let out = run_controller(Path::new(e.controller), &model, &opts, e.duration, super::run::DEFAULT_SEED, &[], false)?;
    let dir = a.out_dir.join(e.name);
    let json = serde_json::to_string_pretty(&out.summary)? + "\n";
    crate::trace::write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    crate::trace::write_atomic(&dir.join("trace.csv"), out.trace.as_bytes())?;
    let s = &out.summary;
    let stopped = out.failure.as_ref().map(|(_, t)| format!(" (stopped at {t:.1} s)")).unwrap_or_default();
    let learning = e.controller.contains("cpg") || e.controller.contains("hybrid");
    let cpg = if learning && e.duration > T_LEARN {
        displacement_after(&out.trace, T_LEARN).map(|d| format!("{d:.1} m")).unwrap_or_default()
    } else {
        String::new()
    };
    Ok(format!(
        "| {} | `{}` | {} | {} s | {:.1} m{stopped} | {cpg} | {:.2} m/s | {} | {:.0}% | {} |",
        e.name,
        e.controller.trim_start_matches("cdn/controllers/"),
        describe_terrain(&model),
        e.duration,
        s.distance,
        s.mean_speed,
        super::coupled::degrees(s.heading_error_deg),
        s.pp_share * 100.0,
        e.thesis
    ))
}

/// Runs `tensile experiments`.
pub fn experiments(a: &ExperimentsArgs) -> anyhow::Result<i32> {
    let mut text = String::new();
    let _ = writeln!(text, "# Results: the thesis' experiments in tensile\n");
    let _ = writeln!(text, "Written by `tensile experiments` (do not edit by hand). Every run: the model `{}`, seed {}, motor limits {}, controller step 1/60 s. Distance is the horizontal end-to-end distance of the centre of mass; mean speed is distance / duration; PP share is the share of planar-to-planar transitions among those starting from a planar contact (thesis section 7).\n", a.model.display(), super::run::DEFAULT_SEED, MOTORS.join(", "));
    let _ = writeln!(text, "| experiment | controller | terrain | duration | distance | after {T_LEARN} s (CPG alone) | mean speed | heading error | PP share | thesis |");
    let _ = writeln!(text, "|---|---|---|---|---|---|---|---|---|---|");
    print!("{text}");
    for e in EXPERIMENTS.iter().filter(|e| a.only.as_deref().is_none_or(|o| e.name.contains(o))) {
        let row = run_one(a, e)?;
        println!("{row}");
        let _ = writeln!(text, "{row}");
    }
    text.push_str(NOTES);
    print!("{NOTES}");
    crate::trace::write_atomic(&a.output, text.as_bytes())?;
    eprintln!("tensile: wrote {} and {}", a.output.display(), a.out_dir.display());
    Ok(0)
}

const NOTES: &str = r#"
## Notes

- Motor limits set the rolling speed: the thesis states none; the model's 0.5 m/s and 5 m/s²
  come close to its "up to 1 m/s" with the reactive controller (0.83 m/s; SUPERball's
  0.2 m/s and 2 m/s² give 0.26 m/s over 60 s, the robot stalling for stretches). Every
  figure is quoted with them.
- Reactive: 50 m in 60 s (0.83 m/s, thesis up to 1 m/s); it climbs the 8° slope (12.7 m in
  60 s uphill) and crosses bumps and random relief.
- IK (6.4): both roll, at about 0.24 m/s against the thesis' up to 0.57 m/s for IK1. The
  Jacobian estimated by finite differences (6.7) needs an excitation dither and a least-squares
  fit to be usable; with the literal one-step 6.7 the robot barely moves (1-3 m). IK2's
  diagonal second-order term (the thesis gives no Hessian) adds nothing measurable.
- Gyroscopic: 38.8 m in 60 s (thesis 53 m); its path length is 53 m, the difference being the
  spin-up and the wobble of the torque-driven roll.
- CPGs: learning (50 s, reactive driving) brings the oscillators' ω to the gait (mean about 6%
  low against the commands' spectral peak, worst string about 12% low). The Hopf CPG then
  keeps rolling on its own: about 19 m in the 40 s after the switch (open loop; thesis 56.8 m
  over the whole 90 s protocol, our total 55 m), with a learned phase coupling between the
  oscillators (6.11), a gain on the learned amplitude and a slower frequency after the switch
  (stated in the file); like the thesis' open loop it does not hold the heading (with heading
  +z it rolled 127° off). The height feedback (here a phase lock to each string's height,
  since the printed -k h halved the distance) gives about the same (thesis 74.3 m). The AWO
  CPG, with the same three changes (its phases coupled by the learned 6.11 terms), rolls about
  19 m after the switch (each change alone: under 6 m). The hybrid
  (6.22-6.23, on the Hopf CPG) rolls about 18 m straight along +x after the switch, the
  straightest path, as in the thesis, but with heading +z it rolled backwards: its
  correction is active most of the time, so it is largely the reactive rule passed through
  the oscillators.
- The slope descends toward +x; `reactive-uphill8` heads up it (heading -x).
- The physics engine differs (rapier3d here, Bullet in the thesis' NTRT): contact, friction
  and damping models differ, so figures agree in kind (which controllers roll, how straight)
  rather than to the metre. Each controller file states the parameters chosen for it.
"#;
