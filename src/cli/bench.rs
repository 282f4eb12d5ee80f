//! cli/bench: `tensile bench`, dispatching to the language and plant benchmarks.

/// Arguments of `tensile bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Which benchmark: lang, plant or all.
    #[arg(default_value = "all", value_parser = ["lang", "plant", "all"])]
    pub which: String,
    /// Fewer steps (a smoke run, numbers less stable).
    #[arg(long)]
    pub quick: bool,
}

/// Runs the selected benchmarks and prints their reports on stdout.
pub fn bench(a: &BenchArgs) -> anyhow::Result<i32> {
    if a.which != "plant" {
        print!("{}", super::bench_lang::lang_bench(a.quick));
    }
    if a.which != "lang" {
        print!("{}", crate::physics::bench::plant_bench(a.quick));
    }
    Ok(0)
}
