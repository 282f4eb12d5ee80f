//! cli/bench: `tensile bench`, dispatching to the language, plant and coupled benchmarks.
//!
//! The coupled benchmark runs the reactive controller on the robot (60 simulated s, flat)
//! against the plant alone, interleaved in one process: the plant at rest, and the plant
//! replaying the commands the controller sent (the same trajectory bit for bit, so the same
//! physics work without the controller). It reports the times, the controller's share of the
//! coupled run and the real-time factors.

use crate::integrate::Engine;
use crate::sim::couple::Coupled;
use std::path::Path;
use std::time::Instant;

/// Arguments of `tensile bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Which benchmark: lang, plant, sim (controller + plant), study (sweep throughput),
    /// trace (recording and writing the trace), load (loading time against network size) or all.
    #[arg(default_value = "all", value_parser = ["lang", "plant", "sim", "study", "trace", "load", "all"])]
    pub which: String,
    /// Fewer steps (a smoke run, numbers less stable).
    #[arg(long)]
    pub quick: bool,
    /// The engine of the sim and study benchmarks (lang measures both).
    #[command(flatten)]
    pub engine: super::EngineOpt,
}

/// Runs the selected benchmarks and prints their reports on stdout.
pub fn bench(a: &BenchArgs, r: &super::Reporter) -> anyhow::Result<i32> {
    let engine = a.engine.engine(r);
    if a.which == "lang" || a.which == "all" {
        print!("{}", super::bench_lang::lang_bench(a.quick));
    }
    if a.which == "plant" || a.which == "all" {
        print!("{}", super::bench_plant::plant_bench(a.quick));
    }
    if a.which == "sim" || a.which == "all" {
        print!("{}", coupled_bench(a.quick, engine)?);
    }
    if a.which == "study" || a.which == "all" {
        print!("{}", super::bench_study::study_bench(a.quick, engine)?);
    }
    if a.which == "load" || a.which == "all" {
        print!("{}", super::bench_load::load_bench(a.quick)?);
    }
    if a.which == "trace" || a.which == "all" {
        print!("{}", super::bench_trace::trace_bench(a.quick)?);
    }
    Ok(0)
}

/// The controllers benchmarked (name, file, whether the 1.3x goal applies): the reactive one
/// (the goal) and the Hopf CPG (36 oscillators with a learned 36 x 36 coupling: the
/// dearest controller).
const CONTROLLERS: [(&str, &str, bool); 2] =
    [("reactive", crate::session::data::DEFAULT_CONTROLLER, true), ("hopf_cpg", "cdn/controllers/hopf_cpg.cdn", false)];

/// Each controller on the plant against the plant alone: at rest (no inputs) and replaying
/// the commands the controller sent (the same trajectory, bit for bit, without the
/// controller). The goal is stated against the replay, which does the same physics work.
pub fn coupled_bench(quick: bool, engine: Engine) -> anyhow::Result<String> {
    let (secs, reps) = if quick { (2.0, 1) } else { (60.0, 7) };
    let mut out = format!(
        "coupled benchmark: controllers on the robot, flat, {secs} simulated s, no trace, engine {engine}, fastest of {reps} interleaved run(s)\n"
    );
    for (name, path, goal) in CONTROLLERS {
        let (t, same) = bench_one(path, secs, reps, engine)?;
        out += &report(name, goal, secs, &t, same);
        out += &prepare_line(path, engine, t.coupled)?;
    }
    Ok(out)
}

/// The three runs of one controller, interleaved `reps` times; the fastest of each, and
/// whether the replay ended in the coupled run's state.
fn bench_one(path: &str, secs: f64, reps: usize, engine: Engine) -> anyhow::Result<(Times, bool)> {
    let (model, net) = bench_inputs(path)?;
    let steps = (secs / crate::physics::Plant::new(&model)?.dt()).round() as usize;
    let (commands, coupled_end) = record_commands(&net, &model, steps, engine)?;
    let mut t = Times { rest: f64::INFINITY, replay: f64::INFINITY, coupled: f64::INFINITY, in_plant: 0.0 };
    let mut replay_end = Vec::new();
    for _ in 0..reps {
        t.rest = t.rest.min(time_rest(&model, steps)?);
        let (secs, end) = time_replay(&model, &commands)?;
        t.replay = t.replay.min(secs);
        replay_end = end;
        let (total, plant) = time_coupled(&net, &model, steps, engine)?;
        if total < t.coupled {
            (t.coupled, t.in_plant) = (total, plant);
        }
    }
    Ok((t, bits(&coupled_end) == bits(&replay_end)))
}

struct Times {
    rest: f64,
    replay: f64,
    coupled: f64,
    in_plant: f64,
}

/// The default model and the controller at `path` (found from any folder).
fn bench_inputs(path: &str) -> anyhow::Result<(crate::physics::ModelFile, crate::model::network::Network)> {
    let mut map = crate::source::SourceMap::new();
    let model_path = crate::session::data::locate(Path::new(crate::session::data::DEFAULT_MODEL));
    let model = crate::physics::load_model(&mut map, &model_path, &[], None)
        .map_err(|_| anyhow::anyhow!("the model does not load"))?;
    let path = crate::session::data::locate(Path::new(path));
    let opts = crate::model::LoadOptions { library: crate::session::controller::library_dirs(), ..Default::default() };
    let net = crate::model::load_file(&mut map, &path, &opts)
        .map_err(|_| anyhow::anyhow!("{} does not load", path.display()))?;
    Ok((model, net))
}

/// One step's plant inputs: (port, values) for every bound command port.
type Commands = Vec<(crate::physics::PortId, Vec<f64>)>;

/// The commands of an untimed coupled run, step 0 (written at setup) to `steps`, and the
/// plant's final outputs.
fn record_commands(
    net: &crate::model::network::Network,
    model: &crate::physics::ModelFile,
    steps: usize,
    engine: Engine,
) -> anyhow::Result<(Vec<Commands>, Vec<f64>)> {
    let mut c = Coupled::with_engine(net.clone(), crate::physics::Plant::new(model)?, 1, engine)?;
    let snapshot = |c: &Coupled| -> Commands {
        let w = &c.bindings.writes;
        w.iter().map(|b| (b.id, b.vars.iter().map(|v| c.runner.value(*v)).collect())).collect()
    };
    let mut out = vec![snapshot(&c)];
    for _ in 0..steps {
        c.step()?;
        out.push(snapshot(&c));
    }
    Ok((out, c.plant.outputs().to_vec()))
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The plant resting on its initial inputs.
fn time_rest(model: &crate::physics::ModelFile, steps: usize) -> anyhow::Result<f64> {
    let mut plant = crate::physics::Plant::new(model)?;
    let t0 = Instant::now();
    for _ in 0..steps {
        plant.step()?;
    }
    Ok(t0.elapsed().as_secs_f64())
}

/// The plant fed the recorded commands, held as in the coupled run; its time and final outputs.
fn time_replay(model: &crate::physics::ModelFile, commands: &[Commands]) -> anyhow::Result<(f64, Vec<f64>)> {
    let mut plant = crate::physics::Plant::new(model)?;
    let t0 = Instant::now();
    for (n, step) in commands.iter().enumerate() {
        if n > 0 {
            plant.step()?;
        }
        for (id, values) in step {
            plant.write_input(*id, values)?;
        }
    }
    Ok((t0.elapsed().as_secs_f64(), plant.outputs().to_vec()))
}

/// The coupled run: its total time and the time spent in the plant's step.
fn time_coupled(
    net: &crate::model::network::Network,
    model: &crate::physics::ModelFile,
    steps: usize,
    engine: Engine,
) -> anyhow::Result<(f64, f64)> {
    let mut c = Coupled::with_engine(net.clone(), crate::physics::Plant::new(model)?, 1, engine)?;
    let mut plant_time = std::time::Duration::ZERO;
    let t0 = Instant::now();
    for _ in 0..steps {
        plant_time += c.step_timed()?;
    }
    Ok((t0.elapsed().as_secs_f64(), plant_time.as_secs_f64()))
}

/// The time the engine takes to prepare the controller's blocks (the JIT's compile time),
/// against the coupled run.
fn prepare_line(path: &str, engine: Engine, coupled: f64) -> anyhow::Result<String> {
    let (_, net) = bench_inputs(path)?;
    let program = crate::compile::compile(&net).map_err(|_| anyhow::anyhow!("{path} does not compile"))?;
    let n: usize = [&program.init, &program.stage, &program.post, &program.probe].iter().map(|b| b.code.len()).sum();
    let t0 = Instant::now();
    let exec = crate::integrate::Executable::new(&program, engine);
    let secs = t0.elapsed().as_secs_f64();
    Ok(format!(
        "  {} preparation:        {:8.1} ms for {n} instructions ({:.1}% of the coupled run)\n",
        exec.engine(),
        secs * 1e3,
        100.0 * secs / coupled
    ))
}

fn report(name: &str, goal: bool, secs: f64, t: &Times, same: bool) -> String {
    let same = if same { "bit-identical to the coupled run" } else { "DIFFERS from the coupled run" };
    let goal = if goal { "goal <= 1.3x; " } else { "" };
    format!(
        "{name}:\n  \
         plant at rest:         {:8.3} s   {:7.0}x real time\n  \
         plant replaying:       {:8.3} s   {:7.0}x real time   (the controller's recorded commands; final state {same})\n  \
         controller + plant:    {:8.3} s   {:7.0}x real time\n  \
         ratio coupled/replay:  {:6.2}x   ({goal}controller, binding and exchange: {:.1}% of the coupled run)\n  \
         ratio coupled/rest:    {:6.2}x   (a rolling plant against a resting one)\n",
        t.rest,
        secs / t.rest,
        t.replay,
        secs / t.replay,
        t.coupled,
        secs / t.coupled,
        t.coupled / t.replay,
        100.0 * (t.coupled - t.in_plant) / t.coupled,
        t.coupled / t.rest,
    )
}
