//! session/golden_summary: summary goldens of coupled controllers, judged with tolerances.
//!
//! Owns the `NAME.summary.toml` file beside a controller: the duration of its coupled run
//! on the model and, per summary field (`sim::summary::FIELDS`), the expected value and an
//! absolute tolerance. A coupled controller is chaotic (contacts, stick-slip), so a trace
//! golden at 1e-9 breaks on any change of the physics engine, while the distance rolled,
//! the heading and the motor energy of a long run move little: this golden pins those.
//! `tensile test --bless` writes the values (a new file gets [`default_tol`]; an existing
//! one keeps its fields and tolerances, so tolerances widened by hand survive).
//!
//! Codes: E830 a summary golden that cannot be read or is not TOML of that form, E831 a
//! field that is not a summary field.

use super::golden::{GoldenError, Options};
use super::SimSpec;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Simulated seconds of a new summary golden: past the CPG controllers' learning phase
/// (`t_learn` = 50 s), so their own gait is pinned, not the reactive teacher's.
pub const SUMMARY_GOLDEN_SECONDS: f64 = 80.0;

/// The fields a new summary golden pins.
pub const DEFAULT_FIELDS: [&str; 4] = ["distance", "progress", "heading_error_deg", "motor_energy_j"];

/// One pinned field.
#[derive(Clone, Debug, PartialEq)]
pub struct Pinned {
    /// A summary field name.
    pub name: String,
    /// The expected value.
    pub value: f64,
    /// The absolute tolerance.
    pub tol: f64,
}

/// A summary golden.
#[derive(Clone, Debug, PartialEq)]
pub struct SummaryGolden {
    /// Simulated seconds.
    pub duration: f64,
    /// The fields, in file order.
    pub fields: Vec<Pinned>,
}

/// The summary golden beside a controller: `x.cdn` → `x.summary.toml`.
pub fn summary_path(f: &Path) -> PathBuf {
    f.with_extension("summary.toml")
}

/// The tolerance a newly pinned field gets: 10 % of the value, at least 5 cm for distances,
/// 10° for the heading error, 0.5 J for energies (and 1e-6 for anything else).
pub fn default_tol(name: &str, value: f64) -> f64 {
    let floor = match name {
        "distance" | "progress" | "path_length" | "climb" => 0.05,
        "heading_error_deg" => return 10.0,
        "motor_energy_j" => 0.5,
        _ => 1e-6,
    };
    (0.1 * value.abs()).max(floor)
}

fn bad(path: &Path, why: impl std::fmt::Display) -> GoldenError {
    GoldenError(format!("E830: {}: {why}", path.display()))
}

/// Reads a summary golden.
pub fn read(path: &Path) -> Result<SummaryGolden, GoldenError> {
    let text = crate::source::read_text(path, crate::source::MAX_SOURCE_BYTES).map_err(|e| bad(path, e))?;
    let doc: toml::Table = text.parse().map_err(|e: toml::de::Error| bad(path, e.message().to_string()))?;
    let duration = doc.get("duration").and_then(toml::Value::as_float);
    let Some(duration) = duration.filter(|d| d.is_finite() && *d > 0.0 && *d <= super::spec::MAX_DURATION) else {
        return Err(bad(path, "needs `duration = SECONDS` (a positive float)"));
    };
    let Some(table) = doc.get("fields").and_then(toml::Value::as_table) else {
        return Err(bad(path, "needs a `[fields]` table, e.g. `distance = { value = 1.2, tol = 0.1 }`"));
    };
    let mut fields = Vec::new();
    for (name, v) in table {
        if !crate::sim::summary::FIELDS.contains(&name.as_str()) {
            let hint = crate::diagnostic::did_you_mean(name, crate::sim::summary::FIELDS.iter().copied());
            let hint = hint.map(|h| format!(" ({h})")).unwrap_or_default();
            return Err(GoldenError(format!("E831: {}: `{name}` is not a summary field{hint}", path.display())));
        }
        let num = |k: &str| v.get(k).and_then(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)));
        match (num("value"), num("tol")) {
            (Some(value), Some(tol)) if value.is_finite() && tol.is_finite() && tol >= 0.0 => {
                fields.push(Pinned { name: name.clone(), value, tol })
            }
            _ => return Err(bad(path, format!("`{name}` needs `{{ value = X, tol = T }}` with T >= 0"))),
        }
    }
    Ok(SummaryGolden { duration, fields })
}

/// The file's text.
pub fn text(f: &Path, g: &SummaryGolden, a: &Options) -> String {
    let name = f.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let mut s = format!(
        "# Summary golden of {name}: its coupled run on {} (seed {}), checked by `tensile test`.\n\
         # Written by `tensile test --bless`, which keeps the fields and tolerances below.\n\
         duration = {:?}\n\n[fields]\n",
        a.model.display(),
        a.seed,
        g.duration
    );
    for p in &g.fields {
        let _ = writeln!(s, "{} = {{ value = {:?}, tol = {:?} }}", p.name, p.value, p.tol);
    }
    s
}

/// Judges (or blesses) the summary golden of controller `f`: a failed field is one line
/// of `fails`, and a pass adds a note.
pub fn check(
    f: &Path,
    a: &Options,
    bless: bool,
    fails: &mut Vec<String>,
    notes: &mut Vec<String>,
) -> Result<(), GoldenError> {
    let path = summary_path(f);
    let existing = if path.exists() { Some(read(&path)?) } else { None };
    if existing.is_none() && !bless {
        return Ok(());
    }
    let duration = existing.as_ref().map_or(SUMMARY_GOLDEN_SECONDS, |g| g.duration);
    let spec = SimSpec { record: super::Record::none(), ..super::golden::coupled_spec(f, a, duration) };
    let out = match super::Session::new(&spec) {
        Ok(mut s) => {
            s.run();
            s.finish()
        }
        Err(e) => {
            fails.push(format!("the summary run does not start: {}", e.render(false).trim_end()));
            return Ok(());
        }
    };
    if let Some(e) = &out.failure {
        fails.push(format!("the summary run stopped at t = {:.3} s: {}", e.time, e.error));
        return Ok(());
    }
    let got = out.summary.fields();
    let value = |n: &str| got.iter().find(|(k, _)| *k == n).map_or(f64::NAN, |(_, v)| *v);
    if bless {
        let fields = match &existing {
            Some(g) => g.fields.iter().map(|p| Pinned { value: value(&p.name), ..p.clone() }).collect(),
            None => DEFAULT_FIELDS
                .iter()
                .map(|n| Pinned { name: n.to_string(), value: value(n), tol: default_tol(n, value(n)) })
                .collect(),
        };
        let g = SummaryGolden { duration, fields };
        crate::trace::write_atomic(&path, text(f, &g, a).as_bytes())
            .map_err(|e| GoldenError(format!("E714: cannot write {}: {e}", path.display())))?;
        notes.push(format!("blessed {} ({} fields)", path.display(), g.fields.len()));
        return Ok(());
    }
    let g = existing.expect("checked above");
    for p in &g.fields {
        let v = value(&p.name);
        if !((v - p.value).abs() <= p.tol) {
            fails.push(format!(
                "summary {}: {} = {v} is outside {} ± {} (off by {:.3e})",
                path.display(),
                p.name,
                p.value,
                p.tol,
                (v - p.value).abs()
            ));
        }
    }
    notes.push(format!("summary golden {} fields over {duration} s", g.fields.len()));
    Ok(())
}
