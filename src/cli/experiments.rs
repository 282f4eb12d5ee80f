//! cli/experiments: `tensile experiments`: the thesis' experiments, run and written up.
//!
//! Owns: running every scenario of `cdn/scenarios/` that has an `[experiment]` table (in its
//! `order`) through the same coupled path as `tensile sim`, each into its own folder with
//! trace.csv, summary.json and manifest.json, and RESULTS.md: one row per experiment with our
//! figures beside the thesis', printed on stdout as it is written; the notes quote the runs'
//! figures through `{NAME.FIELD}` placeholders (`fill`). Every experiment sets the
//! same motor limits [`MOTORS`] in its `[params]` (checked here, stated in the output),
//! because the rolling speed is set by them and the thesis does not give them.

use super::robot::degrees;
use super::{Reported, Reporter};
use crate::session::manifest::describe_terrain;
use crate::session::output::OutputDir;
use crate::session::{data, Manifest, Overlay, Scenario, Session};
use crate::sim::summary::after_switch;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Motor limits of every experiment (the thesis states none; see RESULTS.md).
pub const MOTORS: &[&str] = &["motors.max_velocity=0.5", "motors.max_acceleration=5"];

/// Where the experiments' scenarios are.
pub const SCENARIOS: &str = "cdn/scenarios";

/// When the learning controllers hand over to the CPG (their `t_learn` default).
pub const T_LEARN: f64 = 50.0;

/// Arguments of `tensile experiments`.
#[derive(clap::Args, Debug)]
pub struct ExperimentsArgs {
    /// Only the experiments whose names contain this text.
    #[arg(long)]
    pub only: Option<String>,
    /// Where to write the write-up [default: RESULTS.md] (with `--only`, only when given).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Folder for each experiment's trace.csv and summary.json.
    #[arg(long, default_value = "out/experiments")]
    pub out_dir: PathBuf,
    /// The model file (when given, it replaces the scenarios' `model`) [default: models/icosahedron.toml].
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// The folder of scenario files.
    #[arg(long, default_value = SCENARIOS)]
    pub scenarios: PathBuf,
}

impl ExperimentsArgs {
    fn model(&self) -> PathBuf {
        self.model.clone().unwrap_or_else(|| PathBuf::from(data::DEFAULT_MODEL))
    }
}

/// The shared rule: every experiment sets exactly the motor limits [`MOTORS`].
fn check_motors(s: &Scenario) -> anyhow::Result<()> {
    let key = |p: &str| p.split('=').next().unwrap_or("").trim().to_string();
    for m in MOTORS {
        if !s.params.iter().any(|p| p == m) {
            anyhow::bail!(
                "{}: every experiment sets the shared motor limits ({}); its [params] give {}",
                s.path.display(),
                MOTORS.join(", "),
                s.params
                    .iter()
                    .find(|p| key(p) == key(m))
                    .map_or("none for `".to_string() + &key(m) + "`", |p| format!("`{p}`"))
            );
        }
    }
    Ok(())
}

/// An experiment's figures, for the notes' `{NAME.FIELD}` placeholders.
struct Figures {
    summary: crate::sim::summary::Summary,
    after: Option<(f64, f64)>,
}

/// Runs one experiment into `OUT_DIR/NAME/` and returns its table row and figures.
fn run_one(a: &ExperimentsArgs, s: &Scenario, r: &Reporter) -> anyhow::Result<(String, Figures)> {
    check_motors(s)?;
    let thesis = s.experiment.as_ref().map_or("", |e| e.thesis.as_str());
    let spec = s.spec().overlay(&Overlay { model: a.model.clone(), ..Overlay::default() });
    let controller = match (&spec.controller, &s.controller) {
        (None, _) => "passive".to_string(),
        (Some(_), Some(c)) => c.clone(),
        (Some(_), None) => data::DEFAULT_CONTROLLER.to_string(),
    };
    let duration = spec.duration;
    let mut session = Session::new(&spec).map_err(|f| {
        eprint!("{}", f.render(r.color));
        anyhow::anyhow!("{} does not start", s.name)
    })?;
    super::robot::report_warnings(&session, r);
    session.run();
    super::robot::report_failure(&session, r);
    let manifest = Manifest::of(&session.run_info(), std::env::args().collect())?;
    let model = session.model().clone();
    let title = session.title();
    let out = session.finish();
    let dir = OutputDir::new(a.out_dir.join(&s.name)).map_err(|f| anyhow::anyhow!("{f}"))?;
    let scene = crate::sim::scene::scene(&model, &title, out.com_extent);
    dir.write_run(&out, &manifest, &scene, None, &[])?;
    let m = &out.summary;
    let stopped = out.failure.as_ref().map(|f| format!(" (stopped at {:.1} s)", f.time)).unwrap_or_default();
    let switch = s.experiment.as_ref().and_then(|e| e.switch).filter(|t| duration > *t);
    let after = switch.and_then(|t| after_switch(&out.trace, t));
    let cpg = after.map(|(d, a)| format!("{d:.1} m, {a:.0}°")).unwrap_or_default();
    let row = format!(
        "| {} | `{}` | {} | {} s | {:.1} m{stopped} | {cpg} | {:.2} m/s | {} | {:.0}% | {} |",
        s.name,
        controller.trim_start_matches("cdn/controllers/"),
        describe_terrain(&model),
        duration,
        m.distance,
        m.mean_speed,
        degrees(m.heading_error_deg),
        m.pp_share * 100.0,
        thesis
    );
    Ok((row, Figures { summary: out.summary, after }))
}

/// The table of optimised scenarios against their hand-tuned experiments (empty when none ran).
fn comparison(scenarios: &[Scenario], figures: &std::collections::HashMap<String, Figures>) -> String {
    let mut rows = String::new();
    for s in scenarios {
        let Some(e) = &s.experiment else { continue };
        let (Some(base), Some(f)) = (&e.hand_tuned, figures.get(&s.name)) else { continue };
        let measure = e.measure.as_deref().unwrap_or("distance");
        let value = |f: &Figures| crate::study::objective::summary_fields(&f.summary).get(measure).copied();
        let digits = if unit(measure) == "m/s" { 3 } else { 2 };
        let show = |v: Option<f64>| v.map_or_else(|| "?".to_string(), |v| format!("{v:.digits$} {}", unit(measure)));
        let hand = figures.get(base).and_then(value);
        let thesis = scenarios
            .iter()
            .find(|x| &x.name == base)
            .and_then(|x| x.experiment.as_ref())
            .map_or("", |x| x.thesis.as_str());
        let study = e.study.as_deref().map_or(String::new(), |p| format!("`{p}`"));
        let _ = writeln!(
            rows,
            "| {base} | {measure} | {} | {} | {} ({}) | {study} |",
            if thesis.is_empty() { &e.thesis } else { thesis },
            show(hand),
            show(value(f)),
            s.name
        );
    }
    if rows.is_empty() {
        return rows;
    }
    let mut t = String::from("\n## Hand-tuned and optimised\n\nThe hand-tuned row is the experiment above; the optimised one is the scenario `tensile optimize` wrote for the study named (its best candidate, run here again under the experiment's own condition). How each study was judged on conditions it never saw: docs/studies.md.\n\n| experiment | measure | thesis | hand-tuned | optimised (scenario) | study |\n|---|---|---|---|---|---|\n");
    t.push_str(&rows);
    t
}

fn unit(measure: &str) -> &'static str {
    match measure {
        "mean_speed" => "m/s",
        "pp_share" | "pp_transitions" | "transitions_from_planar" => "",
        "motor_energy_j" => "J",
        "heading_error_deg" => "°",
        _ => "m",
    }
}

/// The notes with every `{NAME.FIELD}` replaced by that experiment's figure (FIELD: distance,
/// speed, path, heading, after, after_angle); `?` for an experiment that did not run.
fn fill(notes: &str, figures: &std::collections::HashMap<String, Figures>) -> String {
    let mut out = String::new();
    let mut rest = notes;
    while let Some(i) = rest.find('{') {
        out.push_str(&rest[..i]);
        let Some(j) = rest[i..].find('}') else { break };
        let key = &rest[i + 1..i + j];
        out.push_str(&figure(key, figures).unwrap_or_else(|| "?".into()));
        rest = &rest[i + j + 1..];
    }
    out.push_str(rest);
    out
}

fn figure(key: &str, figures: &std::collections::HashMap<String, Figures>) -> Option<String> {
    let (name, field) = key.rsplit_once('.')?;
    let f = figures.get(name)?;
    let m = &f.summary;
    Some(match field {
        "distance" => format!("{:.1}", m.distance),
        "speed" => format!("{:.2}", m.mean_speed),
        "path" => format!("{:.1}", m.path_length),
        "heading" => format!("{:.1}", m.heading_error_deg),
        "after" => format!("{:.1}", f.after?.0),
        "after_angle" => format!("{:.0}", f.after?.1),
        _ => return None,
    })
}

/// Runs `tensile experiments`.
pub fn experiments(a: &ExperimentsArgs, r: &Reporter) -> anyhow::Result<i32> {
    let scenarios = crate::session::scenario::experiments(&data::locate(&a.scenarios)).map_err(|f| {
        let n = f.errors();
        r.diagnostics(&f.sources, &f.diagnostics);
        anyhow::Error::new(Reported(n))
    })?;
    let output = a.output.clone().unwrap_or_else(|| PathBuf::from("RESULTS.md"));
    let mut text = String::new();
    let _ = writeln!(text, "# Results: the thesis' experiments in tensile\n");
    let _ = writeln!(text, "Written by `tensile experiments` (do not edit by hand). Every run: the model `{}`, seed {}, motor limits {}, controller step 1/60 s. Distance is the horizontal end-to-end distance of the centre of mass; mean speed is distance / duration; PP share is the share of planar-to-planar transitions among those starting from a planar contact (thesis section 7).\n", a.model().display(), crate::session::spec::DEFAULT_SEED, MOTORS.join(", "));
    let _ = writeln!(text, "| experiment | controller | terrain | duration | distance | after {T_LEARN} s (CPG alone): distance, angle off the heading | mean speed | heading error | PP share | thesis |");
    let _ = writeln!(text, "|---|---|---|---|---|---|---|---|---|---|");
    print!("{text}");
    let mut figures = std::collections::HashMap::new();
    for s in scenarios.iter().filter(|s| a.only.as_deref().is_none_or(|o| s.name.contains(o))) {
        let (row, f) = run_one(a, s, r)?;
        println!("{row}");
        let _ = writeln!(text, "{row}");
        figures.insert(s.name.clone(), f);
    }
    let compared = comparison(&scenarios, &figures);
    print!("{compared}");
    text.push_str(&compared);
    let notes = fill(NOTES, &figures);
    text.push_str(&notes);
    print!("{notes}");
    // A partial run (`--only`) must not replace the whole write-up unless asked to with `-o`.
    let write_up = a.only.is_none() || a.output.is_some();
    if write_up {
        crate::trace::write_atomic(&output, text.as_bytes())?;
    }
    r.info(match write_up {
        true => format!("tensile: wrote {} and {}", output.display(), a.out_dir.display()),
        false => format!(
            "tensile: wrote {} ({} left as it was: `--only` writes a write-up only with `-o FILE`)",
            a.out_dir.display(),
            output.display()
        ),
    });
    Ok(0)
}

const NOTES: &str = r#"
## Notes

Figures in these notes are filled in from the runs above (placeholders in the notes' text
in `src/cli/experiments.rs`); averages over other headings or switch times come from the
controllers' tests and headers.

- Motor limits set the rolling speed: the thesis states none; the model's 0.5 m/s and 5 m/s²
  come close to its "up to 1 m/s" with the reactive controller ({reactive-flat.speed} m/s; SUPERball's
  0.2 m/s and 2 m/s² give 0.26 m/s over 60 s, the robot stalling for stretches). Every
  figure is quoted with them.
- Reactive: {reactive-flat.distance} m in 60 s ({reactive-flat.speed} m/s, thesis up to 1 m/s); it climbs the 8° slope
  ({reactive-uphill8.distance} m in 60 s uphill) and crosses bumps ({reactive-bumps.distance} m) and random relief
  ({reactive-random.distance} m).
- IK (6.4): IK1 rolls {ik1-flat.distance} m in 60 s ({ik1-flat.speed} m/s; 31.5 m on average over four headings,
  worst 27 m) against the thesis' up to 0.57 m/s; IK2 {ik2-flat.distance} m (26 m on average over the four
  headings), with the same parameters. The Jacobian estimated by finite
  differences (6.7) needs an excitation dither and a least-squares fit to be usable (with the
  literal one-step 6.7 the robot barely moves: 4 m), and IK1's update runs with a leak towards
  the mid-range rest length (a 67 ms filter towards ℓ0 + (α/β) Jᵀ Δp; as a near-pure
  integrator its commands outran the motors and the robot rocked back and forth). IK2's
  diagonal second-order term (the thesis gives no Hessian) adds nothing measurable.
- Gyroscopic: {gyroscopic-flat.distance} m in 60 s (thesis 53 m); its path length is {gyroscopic-flat.path} m, the
  difference being the spin-up and the wobble of the torque-driven roll.
- CPGs: learning (50 s, reactive driving) brings the oscillators' ω to the rolling gait's
  frequency, measured from the motion (the body's rotation about the axis across the direction
  of travel, 20-50 s): every ω within 7% of it for eight headings 45° apart (a consensus term
  keeps the 36 within about 2% of their mean; ω learns only while the robot rolls). The
  commands' own spectrum is too irregular to serve as the reference (its peak jumps between
  1.4 and 2.4 rad/s from one 20 s window to the next). The Hopf CPG then
  keeps rolling on its own: {hopf-cpg-90.after} m in the 40 s after the switch (open loop; thesis 56.8 m
  over the whole 90 s protocol, our total {hopf-cpg-90.distance} m), with a learned phase coupling between
  the oscillators (6.11), a gain on the learned amplitude and a slower frequency after the
  switch (stated in the file); like the thesis' open loop it does not hold the heading: after
  the switch it rolls {hopf-cpg-90.after_angle}° off it ({hopf-cpg-90.heading}° over the whole run, most of which the
  reactive drive steered). The height feedback (here a phase lock to each string's height,
  since the printed -k h halved the distance) gives about the same: {hopf-height-90.after} m after the
  switch, {hopf-height-90.after_angle}° off the heading (thesis 74.3 m in all, ours {hopf-height-90.distance} m). The AWO CPG, with
  the same three changes (its phases coupled by the learned 6.11 terms), rolls
  {awo-cpg-90.after} m after the switch (each change alone: under 6 m). The hybrid (6.22-6.23, on the Hopf
  CPG) rolls {hybrid-90.after} m after the switch, {hybrid-90.after_angle}° off the heading, and {hybrid-90.distance} m in all,
  the straightest and longest CPG path, as in the thesis: a heading coupling of the inner
  oscillators to the reactive rule's heading signal d_i = v · v_i holds any heading (42 of 42
  runs over switch times 45-55 s and six headings kept within 30° of it); the ξ correction
  of 6.23 alone did not (8 of 28).
- The slope descends toward +x; `reactive-uphill8` heads up it (heading -x).
- The physics engine differs (rapier3d here, Bullet in the thesis' NTRT): contact, friction
  and damping models differ, so figures agree in kind (which controllers roll, how straight)
  rather than to the metre. Each controller file states the parameters chosen for it.
"#;
