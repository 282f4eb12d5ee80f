//! cli/bench: `tensile bench`, dispatching to the language, plant and coupled benchmarks.
//!
//! The coupled benchmark runs the reactive controller on the robot (60 simulated s, flat)
//! against the passive plant alone, interleaved in one process, and reports both times, the
//! controller's share of the coupled run and the real-time factor.

use std::path::Path;
use std::time::Instant;

/// Arguments of `tensile bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Which benchmark: lang, plant, sim (controller + plant) or all.
    #[arg(default_value = "all", value_parser = ["lang", "plant", "sim", "all"])]
    pub which: String,
    /// Fewer steps (a smoke run, numbers less stable).
    #[arg(long)]
    pub quick: bool,
}

/// Runs the selected benchmarks and prints their reports on stdout.
pub fn bench(a: &BenchArgs) -> anyhow::Result<i32> {
    if a.which == "lang" || a.which == "all" {
        print!("{}", super::bench_lang::lang_bench(a.quick));
    }
    if a.which == "plant" || a.which == "all" {
        print!("{}", crate::physics::bench::plant_bench(a.quick));
    }
    if a.which == "sim" || a.which == "all" {
        print!("{}", coupled_bench(a.quick)?);
    }
    Ok(0)
}

/// The reactive controller on the plant against the passive plant alone.
pub fn coupled_bench(quick: bool) -> anyhow::Result<String> {
    let (secs, reps) = if quick { (2.0, 1) } else { (60.0, 7) };
    let mut map = crate::source::SourceMap::new();
    let model = crate::physics::load_model(&mut map, Path::new(super::robot::DEFAULT_MODEL), &[], None)
        .map_err(|_| anyhow::anyhow!("the model does not load"))?;
    let text = std::fs::read_to_string(super::robot::DEFAULT_CONTROLLER)?;
    let mut map = crate::source::SourceMap::new();
    let net = crate::model::load_str(&mut map, super::robot::DEFAULT_CONTROLLER, &text, &Default::default())
        .map_err(|_| anyhow::anyhow!("the controller does not load"))?;
    let (mut passive, mut coupled, mut in_plant) = (f64::INFINITY, f64::INFINITY, 0.0);
    for _ in 0..reps {
        let mut plant = crate::physics::Plant::new(&model)?;
        let steps = (secs / plant.dt()).round() as usize;
        let t0 = Instant::now();
        for _ in 0..steps {
            plant.step()?;
        }
        passive = passive.min(t0.elapsed().as_secs_f64());
        let mut c = crate::sim::couple::Coupled::new(net.clone(), crate::physics::Plant::new(&model)?, 1)?;
        let mut plant_time = std::time::Duration::ZERO;
        let t0 = Instant::now();
        for _ in 0..steps {
            plant_time += c.step_timed()?;
        }
        let total = t0.elapsed().as_secs_f64();
        if total < coupled {
            coupled = total;
            in_plant = plant_time.as_secs_f64();
        }
    }
    Ok(format!(
        "coupled benchmark: reactive controller on the robot, flat, {secs} simulated s, no trace, fastest of {reps} interleaved run(s)\n  \
         passive plant:        {passive:8.3} s   {:7.0}x real time\n  \
         controller + plant:   {coupled:8.3} s   {:7.0}x real time\n  \
         ratio coupled/passive: {:6.2}x   (controller, binding and exchange: {:.1}% of the coupled run; the plant's share {:.1}%)\n",
        secs / passive,
        secs / coupled,
        coupled / passive,
        100.0 * (coupled - in_plant) / coupled,
        100.0 * in_plant / coupled
    ))
}
