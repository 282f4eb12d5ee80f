//! fuzz/cases: a case (the files of a scratch folder and a `tensile` command line) made from a
//! seed by mutating its bytes, its command line's flag values, or both.
//!
//! Files of a case are named `case.*` (or sit in the folder `case/`), so a kept case is renamed
//! by replacing that stem. Simulated durations stay short (0.2 s), so a case that runs out of
//! time is slow for a reason.

use super::corpus::{Corpus, Kind, Seed};
use super::mutate;
use super::rng::Rng;

/// One input: files written into an empty folder, then `tensile ARGS` run there.
#[derive(Clone, Debug)]
pub struct Case {
    /// `(relative path, bytes)`.
    pub files: Vec<(String, Vec<u8>)>,
    /// The arguments after `tensile`.
    pub args: Vec<String>,
    /// Index into `files` of the mutated file (the one minimisation shrinks), if any.
    pub main: Option<usize>,
    /// The seed's origin.
    pub origin: String,
}

/// Number-like values that are hard to get right.
pub const NASTY_NUMBERS: &[&str] = &[
    "nan",
    "NaN",
    "inf",
    "-inf",
    "-0",
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "1e999",
    "18446744073709551616",
    "-9223372036854775809",
    "4294967296",
    "abc",
    "",
    " ",
    "1,5",
    "0x10",
    "+1",
    "٣",
    "1e",
];

const DURATIONS: &[&str] = &["0.05", "0.1", "0", "-0", "-1", "nan", "inf", "1e308", "3601", "1e-9", "1e-300", "x", ""];
const RANGES: &[&str] = &[
    "0:0:1",
    "1:0",
    "0:-0.01:1",
    "nan:1",
    "0:nan:1",
    "0:0.01:nan",
    "0:1e-300:1",
    "1e308",
    "-1",
    "0:0.01",
    "0:0.01:0.1:1",
    "::",
    "",
    "0:inf:1",
    "inf",
    "0:1e308:1e308",
    "1e308:1e308",
    "0:0.3:0.1",
    "0.1:0.01:0",
    "-0:-0",
    "0:0.01:0.2",
    "5e-324:1e-323",
];
const SEEDS: &[&str] = &["0", "-1", "18446744073709551615", "18446744073709551616", "abc", "1e3", ""];
const TERRAINS: &[&str] = &[
    "random:3",
    "random:-1",
    "random:99999999999999999999",
    "random:3:1e308",
    "random:3:0:0",
    "random:3:nan",
    "random:3:1000:1e-300",
    "bumps:1e308",
    "bumps:0:0",
    "bumps:1:1e-300",
    "bumps:100:0.001",
    "slope:89",
    "slope:-60",
    "slope:59.999",
    "slope:nan",
    "slope:1e308",
    "flat+flat",
    "random:3+bumps+slope:5",
    "",
    "+",
    "random",
    "random::",
    "bumps:::",
    "flat:1",
    "FLAT",
];
const RECORDS: &[&str] = &["none", "all", "default,none", "", "nodes,commands", "bogus", "summary,summary", ",", "com"];
const RECORD_EVERY: &[&str] = &["0", "-1", "1", "1000000", "18446744073709551616", "nan", "1e3", ""];
const SELECTORS: &[&str] =
    &["*", "**", "[", "{1:100000}", "a.b", "robot.*", "", "h{1:1e9}.x", "@", "$(", "{", "*.*.*.*", "x[0,0]"];
const DEFINES: &[&str] =
    &["n=1e308", "n=100000", "t_learn=nan", "=", "x", "hx=inf", "n=-1", "n={1:100000}", "a=\"", "n=$(n)", "n=@n"];
const PARAMS: &[&str] =
    &["reactive.w=nan", "x=1e308", "=1", "a.b=", "nope.x=1", "reactive.w=1/0", "reactive.w=\"", "a"];
const SIZES: &[&str] = &["200x150", "8000x8000", "0x0", "1x1", "axb", "99999999999x1", "-1x-1", "", "x", "900x"];
const COLUMNS: &[&str] = &["time", "com.x", "*", "[", "", "nope", "[!", "com.*", "?", "string*", "node0.x"];
const JOBS: &[&str] = &["0", "1", "2", "1000", "-1"];
const SHARDS: &[&str] = &["1/1", "0/1", "2/1", "1/0", "a/b", "1/18446744073709551616", "1/1000"];

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

/// The flags a command takes, with the values to try for each.
fn flag_table(cmd: &str, corpus: &Corpus) -> Vec<(&'static str, Vec<String>)> {
    let model_p: Vec<String> = {
        let mut v: Vec<String> = corpus
            .model_keys
            .iter()
            .flat_map(|k| NASTY_NUMBERS.iter().take(12).map(move |n| format!("{k}={n}")))
            .collect();
        v.extend(s(&[
            "terrain.size=0.1",
            "world.controller_dt=1e-9",
            "world.substeps=0",
            "world.substeps=1000000",
            "terrain.cell=1e-300",
            "strings.k=1e308",
            "world.controller_dt=nan",
            "terrain.size=0.01",
        ]));
        v
    };
    match cmd {
        "check" => vec![("--display", s(SELECTORS)), ("-D", s(DEFINES)), ("-p", s(PARAMS))],
        "run" => vec![
            ("-t", s(RANGES)),
            ("-m", s(SELECTORS)),
            ("--seed", s(SEEDS)),
            ("--integrator", s(&["euler", "rk4", "", "RK4", "midpoint"])),
            ("--engine", s(&["vm", "jit", "", "x"])),
            ("-D", s(DEFINES)),
            ("-p", s(PARAMS)),
        ],
        "test" => vec![("--rtol", s(NASTY_NUMBERS)), ("--atol", s(NASTY_NUMBERS)), ("--seed", s(SEEDS))],
        "sim" => vec![
            ("--duration", s(DURATIONS)),
            ("--terrain", s(TERRAINS)),
            ("-p", model_p),
            ("--seed", s(SEEDS)),
            ("--record", s(RECORDS)),
            ("--record-every", s(RECORD_EVERY)),
            ("-m", s(SELECTORS)),
            ("-D", s(DEFINES)),
            ("--engine", s(&["vm", "jit"])),
        ],
        "ports" => vec![("-p", model_p)],
        "plot" => vec![
            ("--x", s(COLUMNS)),
            ("--y", s(COLUMNS)),
            ("--size", s(SIZES)),
            ("--phase-at", s(NASTY_NUMBERS)),
            ("--title", vec![String::new(), "x".repeat(100_000), "<script>".into(), "\u{202e}".into()]),
        ],
        "sweep" => vec![("--jobs", s(JOBS)), ("--shard", s(SHARDS))],
        "optimize" => vec![("--budget", s(&["0", "-1", "abc", "18446744073709551616", ""])), ("--seed", s(SEEDS))],
        _ => Vec::new(),
    }
}

/// Mutates the command line: a flag value replaced, a flag added, or an argument dropped.
fn mutate_flags(rng: &mut Rng, args: &mut Vec<String>, corpus: &Corpus) {
    let table = flag_table(&args[0], corpus);
    if table.is_empty() {
        return;
    }
    for _ in 0..1 + rng.below(2) {
        match rng.below(10) {
            0..=3 => {
                // Replace the value of a flag already there.
                let present: Vec<usize> =
                    (1..args.len().saturating_sub(1)).filter(|&i| table.iter().any(|(f, _)| *f == args[i])).collect();
                if let Some(&i) = present.get(rng.below(present.len().max(1))) {
                    let (_, vals) = table.iter().find(|(f, _)| *f == args[i]).expect("present");
                    args[i + 1] = rng.pick(vals).clone();
                    continue;
                }
                let (f, vals) = rng.pick(&table);
                args.push(f.to_string());
                args.push(rng.pick(vals).clone());
            }
            4..=8 => {
                let (f, vals) = rng.pick(&table);
                args.push(f.to_string());
                args.push(rng.pick(vals).clone());
            }
            _ if args.len() > 2 => {
                let i = 1 + rng.below(args.len() - 1);
                args.remove(i);
            }
            _ => {}
        }
    }
    // A flag value past `--terrain random:3` with a tiny terrain: the case the issue started from.
    if args[0] == "sim" && rng.chance(0.05) {
        args.extend(s(&["--terrain", "random:3", "-p", "terrain.size=0.1"]));
    }
}

fn sv(v: &[&str]) -> Vec<String> {
    s(v)
}

/// The command line of a seed (before any flag mutation) and the name of its main file.
fn command(rng: &mut Rng, seed: &Seed) -> (Vec<String>, String) {
    let sim = |f: &str| sv(&["sim", f, "--duration", "0.2", "-o", "out"]);
    match &seed.kind {
        Kind::Network => {
            let f = "case.cdn";
            let args = match rng.below(20) {
                0..=9 => sv(&["check", f]),
                10..=14 => sv(&["run", f, "-t", "0:0.01:0.2", "-o", "out.csv"]),
                15..=17 => sv(&["test", f]),
                _ => sv(&["check", f, "--display", "*"]),
            };
            (args, f.into())
        }
        Kind::Controller => {
            let f = "case.cdn";
            (if rng.chance(0.5) { sv(&["check", f]) } else { sim(f) }, f.into())
        }
        Kind::Scenario => (sim("case.toml"), "case.toml".into()),
        // The shipped studies run minutes: only their checks (a budget below one generation
        // is refused after the whole file is read); the tests' tiny study runs one candidate.
        Kind::Study if seed.origin.starts_with("cdn/") => {
            (sv(&["optimize", "case.toml", "--budget", "0", "-o", "out"]), "case.toml".into())
        }
        Kind::Study => {
            (sv(&["sweep", "case.toml", "--jobs", "1", "--shard", "1/1000", "-o", "out"]), "case.toml".into())
        }
        Kind::Model => {
            let f = "case.toml";
            if rng.chance(0.4) {
                (sv(&["ports", f]), f.into())
            } else {
                (sv(&["sim", "--passive", "--model", f, "--duration", "0.2", "-o", "out"]), f.into())
            }
        }
        Kind::Golden { .. } => {
            if rng.chance(0.5) {
                (sv(&["test", "case.cdn"]), "case.golden.csv".into())
            } else {
                (sv(&["plot", "case.golden.csv", "-o", "out.svg"]), "case.golden.csv".into())
            }
        }
        Kind::SimFile { name } => {
            let f = format!("case/{name}");
            if name == "trace.csv" && rng.chance(0.4) {
                let y = rng.pick(&["com.*", "*tension*", "string[0-3].rest", "node0.*"]).to_string();
                (vec!["plot".into(), f.clone(), "--y".into(), y, "-o".into(), "out.svg".into()], f)
            } else {
                (sv(&["view", "case"]), f)
            }
        }
    }
}

/// Case number `index` of a run seeded `seed`: a seed file picked and mutated.
pub fn make(corpus: &Corpus, seed: u64, index: u64) -> Case {
    let mut rng = Rng::for_case(seed, index);
    let s = &corpus.seeds[rng.below(corpus.seeds.len())];
    let (mut args, main_name) = command(&mut rng, s);
    let mut files = vec![(main_name.clone(), s.bytes.clone())];
    match &s.kind {
        Kind::Golden { network, .. } => files.push(("case.cdn".into(), network.clone())),
        Kind::SimFile { name } => {
            for (n, b) in &corpus.sim_dir {
                if n != name {
                    files.push((format!("case/{n}"), b.clone()));
                }
            }
        }
        _ => {}
    }
    let what = rng.below(20);
    let (content, flags) = match what {
        0..=13 => (true, false),
        14..=16 => (false, true),
        _ => (true, true),
    };
    if content {
        let donors: Vec<&[u8]> = (0..3).map(|_| corpus.seeds[rng.below(corpus.seeds.len())].bytes.as_slice()).collect();
        mutate::mutate(&mut rng, &mut files[0].1, &donors);
    }
    if flags {
        mutate_flags(&mut rng, &mut args, corpus);
    }
    Case { files, args, main: content.then_some(0), origin: s.origin.clone() }
}
