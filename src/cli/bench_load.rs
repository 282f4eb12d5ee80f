//! cli/bench_load: `tensile bench load`, how loading grows with the size of a network.
//!
//! Three generated networks, each at 1k, 10k and 100k (quick: 1k and 10k): template
//! instances (`node "n{1:N}" : osc {}` with a five-line oscillator template), plain lines
//! (`aK = K`) and one sum of N terms. Each is parsed, built and compiled as `tensile check`
//! does; the report gives the time, the time per element (flat when loading is linear) and
//! the ratio to the size before (about 10x for 10x the size: loading is linear).

use crate::model::LoadOptions;
use crate::source::SourceMap;
use std::time::Instant;

const TEMPLATE: &str =
    "templates {\n  node \"osc\" {\n    x = 1\n    y = 0\n    w = 2\n    x' = \"-w * y\"\n    y' = \"w * x\"\n  }\n}\n";

/// The report of the loading benchmark.
pub fn load_bench(quick: bool) -> anyhow::Result<String> {
    let sizes: &[usize] = if quick { &[1_000, 10_000] } else { &[1_000, 10_000, 100_000] };
    let mut out = String::from("loading benchmark: parse, build and compile (as `tensile check`), one run each\n");
    let kinds: [(&str, fn(usize) -> String); 3] =
        [("template instances", instances), ("lines aK = K", lines), ("terms of one sum", sum)];
    for (name, make) in kinds {
        let mut before: Option<(usize, f64)> = None;
        for &n in sizes {
            let text = make(n);
            let secs = time_load(&text)?;
            let growth =
                before.map_or(String::new(), |(m, t)| format!("   {:5.1}x the time of {}x the size", secs / t, n / m));
            out += &format!("  {name:<20} {n:>7}: {secs:8.3} s  {:7.2} us each{growth}\n", secs * 1e6 / n as f64);
            before = Some((n, secs));
        }
    }
    Ok(out)
}

fn time_load(text: &str) -> anyhow::Result<f64> {
    let start = Instant::now();
    let mut map = SourceMap::new();
    let net = crate::model::load_str(&mut map, "bench.cdn", text, &LoadOptions::default())
        .map_err(|ds| anyhow::anyhow!("the generated network does not load: {}", ds[0].message))?;
    let program = crate::compile::compile(&net).map_err(|ds| anyhow::anyhow!("does not compile: {}", ds[0].message))?;
    std::hint::black_box(program);
    Ok(start.elapsed().as_secs_f64())
}

fn instances(n: usize) -> String {
    format!("{TEMPLATE}node \"n{{1:{n}}}\" : osc {{ }}\n")
}

fn lines(n: usize) -> String {
    (0..n).map(|k| format!("a{k} = {k}\n")).collect()
}

fn sum(n: usize) -> String {
    let terms: Vec<String> = (0..n).map(|k| format!("{k} * t")).collect();
    format!("s = \"{}\"\n", terms.join(" + "))
}
