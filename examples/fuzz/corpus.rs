//! fuzz/corpus: the seed inputs the mutations start from.
//!
//! Every file under `cdn/` (networks, controllers, lib, scenarios, studies, golden traces),
//! `tests/ui*/`, `tests/codyn/`, `tests/studies/` and `models/*.toml`, each tagged with what
//! kind of input it is (which decides the commands it is fed to), plus a `tensile sim` output
//! folder made once at start (trace.csv, scene.json, summary.json) for `tensile view`.

use std::path::{Path, PathBuf};

/// What a seed file is, which decides the command lines it is tried with.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// A network (`check`, `run`, `test`).
    Network,
    /// A robot controller (`check`, `sim`).
    Controller,
    /// A scenario file (`sim`).
    Scenario,
    /// A study file (`sweep`, `optimize`).
    Study,
    /// A robot model file (`ports`, `sim --passive --model`).
    Model,
    /// A golden trace and the network beside it (`test`, `plot`).
    Golden {
        /// The network's text.
        network: Vec<u8>,
        /// Whether that network is a controller (its golden is a coupled run).
        controller: bool,
    },
    /// One file of a sim output folder (`view`, `plot`); `name` is its file name.
    SimFile {
        /// `trace.csv`, `scene.json` or `summary.json`.
        name: String,
    },
}

/// One seed input.
#[derive(Clone, Debug)]
pub struct Seed {
    /// Where it came from, relative to the repository (for the report).
    pub origin: String,
    /// Its bytes.
    pub bytes: Vec<u8>,
    /// What it is.
    pub kind: Kind,
}

/// Every seed, sorted by origin (so a seed number means the same file on every machine).
pub struct Corpus {
    /// The seeds.
    pub seeds: Vec<Seed>,
    /// The whole texts of the sim folder, by file name (the files a mutated one goes with).
    pub sim_dir: Vec<(String, Vec<u8>)>,
    /// Model keys (`world.controller_dt`, `terrain.size`, ...) for `-p` mutations.
    pub model_keys: Vec<String>,
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else { return };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn kind_of(rel: &str, bytes: &[u8], repo: &Path) -> Option<Kind> {
    let text = String::from_utf8_lossy(bytes);
    if rel.ends_with(".golden.csv") {
        let cdn = repo.join(rel.trim_end_matches(".golden.csv").to_string() + ".cdn");
        let network = std::fs::read(&cdn).ok()?;
        let controller = rel.contains("controllers/");
        return Some(Kind::Golden { network, controller });
    }
    if rel.ends_with(".cdn") {
        let controller = rel.starts_with("cdn/controllers/") || rel.contains("ui_bind/") || text.contains("robot.");
        return Some(if controller { Kind::Controller } else { Kind::Network });
    }
    if rel.ends_with(".toml") {
        if rel.starts_with("models/") || rel.contains("ui_model/") {
            return Some(Kind::Model);
        }
        if rel.contains("studies/") || rel.contains("ui_study/") {
            return Some(Kind::Study);
        }
        if rel.contains("scenarios/") || rel.contains("ui_scenario/") {
            return Some(Kind::Scenario);
        }
    }
    None
}

/// Leaf key paths of a TOML table (`world.controller_dt`).
fn leaf_keys(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                leaf_keys(&p, v, out);
            }
        }
        _ => out.push(prefix.to_string()),
    }
}

/// Reads the corpus from the repository at `repo`; `sim_dir` is a finished sim output folder
/// (or None when making one failed).
pub fn load(repo: &Path, sim_dir: Option<&Path>) -> Corpus {
    let mut files = Vec::new();
    for top in ["cdn", "tests/codyn", "tests/studies", "models"] {
        walk(&repo.join(top), &mut files);
    }
    if let Ok(rd) = std::fs::read_dir(repo.join("tests")) {
        for e in rd.flatten() {
            if e.file_name().to_string_lossy().starts_with("ui") && e.path().is_dir() {
                walk(&e.path(), &mut files);
            }
        }
    }
    let mut seeds = Vec::new();
    for f in files {
        let rel = f.strip_prefix(repo).unwrap_or(&f).to_string_lossy().replace('\\', "/");
        let Ok(bytes) = std::fs::read(&f) else { continue };
        if let Some(kind) = kind_of(&rel, &bytes, repo) {
            seeds.push(Seed { origin: rel, bytes, kind });
        }
    }
    let mut dir_files = Vec::new();
    if let Some(d) = sim_dir {
        for name in ["trace.csv", "scene.json", "summary.json"] {
            if let Ok(bytes) = std::fs::read(d.join(name)) {
                seeds.push(Seed {
                    origin: format!("(sim output)/{name}"),
                    bytes: bytes.clone(),
                    kind: Kind::SimFile { name: name.into() },
                });
                dir_files.push((name.to_string(), bytes));
            }
        }
    }
    seeds.sort_by(|a, b| a.origin.cmp(&b.origin));
    let mut model_keys = Vec::new();
    if let Ok(text) = std::fs::read_to_string(repo.join("models/icosahedron.toml")) {
        if let Ok(v) = text.parse::<toml::Value>() {
            leaf_keys("", &v, &mut model_keys);
        }
    }
    model_keys.sort();
    Corpus { seeds, sim_dir: dir_files, model_keys }
}
