//! study/results: the tables a study writes and reads back.
//!
//! Owns: `results.csv` (one row per run: run, candidate, condition, the searched values,
//! seed, status, diagnostic code, score, every summary field, the diagnostic's message), its
//! journal `results.partial.csv` (rows appended as runs finish, each ended by a marker
//! column so a row cut short by a kill is never read back; `--resume` skips the runs it
//! holds), `candidates.csv` (one row per candidate: its values, the aggregated score and
//! its runs' statuses), and merging the folders of a sharded sweep. Numbers are written in
//! the trace's shortest round-trip form, so a row read back is the row written.

use super::eval::{Record, Status};
use super::file::Study;
use super::objective::{Fields, SUMMARY_FIELDS};
use crate::ir::number::write_float;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// The results table of a study.
pub const RESULTS: &str = "results.csv";
/// Its journal while the study runs.
pub const JOURNAL: &str = "results.partial.csv";
/// The candidates table.
pub const CANDIDATES: &str = "candidates.csv";
/// The journal's end-of-row marker.
const END: &str = "end";

/// The header of results.csv.
pub fn header(study: &Study) -> Vec<String> {
    let mut h: Vec<String> = ["run", "candidate", "condition"].iter().map(|s| s.to_string()).collect();
    h.extend(study.dims.iter().map(|d| d.target.name().to_string()));
    h.extend(["seed", "status", "code", "score"].iter().map(|s| s.to_string()));
    h.extend(SUMMARY_FIELDS.iter().map(|s| s.to_string()));
    h.push("message".into());
    h
}

/// A number in the trace's shortest round-trip form.
pub(crate) fn num(v: f64) -> String {
    let mut b = Vec::new();
    write_float(&mut b, v);
    String::from_utf8(b).unwrap_or_default()
}

/// A study folder that cannot be written (E713).
pub(crate) fn bad_folder(out: &Path, e: impl std::fmt::Display) -> crate::session::Failed {
    crate::session::Failed::usage(crate::diagnostic::Diagnostic::error(
        "E713",
        format!("cannot write the study folder `{}`: {e}", out.display()),
        crate::source::Span::DUMMY,
    ))
}

/// `--resume` into a folder of another study (E726); `what` names what must match.
pub(crate) fn another_study(out: &Path, what: &str) -> crate::session::Failed {
    crate::session::Failed::new(
        crate::source::SourceMap::new(),
        vec![crate::diagnostic::Diagnostic::error(
            "E726",
            format!("`{}` holds the results of another {what}; --resume continues only the same one", out.display()),
            crate::source::Span::DUMMY,
        )
        .hint("run without --resume to start over in that folder, or give another -o")],
    )
}

/// Writes `out/manifest.json` whole: the study's common fields, then `fields`.
pub(crate) fn write_manifest(
    study: &Study,
    out: &Path,
    command_line: &[String],
    fields: serde_json::Value,
) -> Result<(), crate::session::Failed> {
    let mut m = serde_json::json!({
        "tensile_version": env!("CARGO_PKG_VERSION"),
        "git_revision": crate::session::manifest::GIT_REVISION,
        "command_line": command_line,
        "study": crate::session::manifest::display_path(&study.path),
        "study_sha256": study.hash,
        "conditions": study.conditions.iter().map(|c| c.name.clone()).collect::<Vec<_>>(),
    });
    if let (Some(m), serde_json::Value::Object(f)) = (m.as_object_mut(), fields) {
        m.extend(f);
    }
    let text = serde_json::to_string_pretty(&m).unwrap_or_default() + "\n";
    crate::trace::write_atomic(&out.join("manifest.json"), text.as_bytes()).map_err(|e| bad_folder(out, e))
}

/// A record as the fields of its row (`conditions` names the condition column).
pub fn row(r: &Record, conditions: &[String]) -> Vec<String> {
    let mut out =
        vec![r.run.to_string(), r.candidate.to_string(), conditions.get(r.condition).cloned().unwrap_or_default()];
    out.extend(r.values.iter().cloned());
    out.extend([r.seed.to_string(), r.status.as_str().to_string(), r.code.clone(), num(r.score)]);
    for f in SUMMARY_FIELDS {
        out.push(r.fields.as_ref().and_then(|m| m.get(*f)).map_or_else(String::new, |v| num(*v)));
    }
    out.push(r.message.clone());
    out
}

/// Reads a row back into a record (None when it is not a whole row of this study).
pub fn parse_row(fields: &[String], study: &Study, conditions: &[String]) -> Option<Record> {
    let nd = study.dims.len();
    if fields.len() != header(study).len() {
        return None;
    }
    let condition = conditions.iter().position(|c| *c == fields[2])?;
    let status = Status::parse(&fields[4 + nd])?;
    let at = 7 + nd;
    let summary: Fields = SUMMARY_FIELDS
        .iter()
        .zip(&fields[at..at + SUMMARY_FIELDS.len()])
        .filter(|(_, v)| !v.is_empty())
        .map(|(k, v)| v.parse::<f64>().ok().map(|x| (k.to_string(), x)))
        .collect::<Option<_>>()?;
    Some(Record {
        run: fields[0].parse().ok()?,
        candidate: fields[1].parse().ok()?,
        condition,
        values: fields[3..3 + nd].to_vec(),
        seed: fields[3 + nd].parse().ok()?,
        status,
        code: fields[5 + nd].clone(),
        message: fields.last()?.clone(),
        fields: (!summary.is_empty()).then_some(summary),
        score: fields[6 + nd].parse().ok()?,
    })
}

/// CSV text of rows.
pub fn csv_text(header: &[String], rows: impl IntoIterator<Item = Vec<String>>) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let _ = w.write_record(header);
    for r in rows {
        let _ = w.write_record(&r);
    }
    w.into_inner().unwrap_or_default()
}

/// The journal of a running study: rows appended as runs finish.
pub struct Journal {
    file: std::fs::File,
}

impl Journal {
    /// Opens the journal in `dir`, continuing it (`resume`) or starting it anew.
    pub fn open(dir: &Path, study: &Study, resume: bool) -> std::io::Result<Journal> {
        let path = dir.join(JOURNAL);
        let fresh = !resume || !path.is_file();
        // A row cut short by a kill is ended, so the next row starts on its own line.
        let cut = !fresh && std::fs::read(&path).is_ok_and(|b| b.last().is_some_and(|&c| c != b'\n'));
        let mut file =
            std::fs::OpenOptions::new().create(true).append(!fresh).write(true).truncate(fresh).open(&path)?;
        if fresh {
            let mut h = header(study);
            h.push(END.into());
            file.write_all(&csv_text(&h, []))?;
        } else if cut {
            file.write_all(b"\n")?;
        }
        Ok(Journal { file })
    }

    /// Appends one finished run (one write, so a kill leaves at most one partial row).
    pub fn append(&mut self, r: &Record, conditions: &[String]) -> std::io::Result<()> {
        let mut fields = row(r, conditions);
        fields.push(END.into());
        let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
        let _ = w.write_record(&fields);
        let bytes = w.into_inner().unwrap_or_default();
        self.file.write_all(&bytes)?;
        self.file.flush()
    }
}

/// The runs in a journal or results file of `study` (whole rows only), by run index.
pub fn read_records(path: &Path, study: &Study, conditions: &[String], journal: bool) -> BTreeMap<usize, Record> {
    let mut out = BTreeMap::new();
    let Ok(text) = std::fs::read(path) else { return out };
    let mut rd = csv::ReaderBuilder::new().flexible(true).has_headers(true).from_reader(text.as_slice());
    for rec in rd.records().flatten() {
        let mut fields: Vec<String> = rec.iter().map(str::to_string).collect();
        if journal {
            if fields.last().map(String::as_str) != Some(END) {
                continue;
            }
            fields.pop();
        }
        if let Some(r) = parse_row(&fields, study, conditions) {
            out.insert(r.run, r);
        }
    }
    out
}

/// One candidate's line of candidates.csv.
pub struct CandidateRow {
    /// Index.
    pub candidate: usize,
    /// Values.
    pub values: Vec<String>,
    /// Aggregated score.
    pub score: f64,
    /// Runs that ran their duration.
    pub ok: usize,
    /// Runs that failed or could not start.
    pub failed: usize,
}

/// Aggregates records (by run index) into candidates, in candidate order.
pub fn candidates(study: &Study, records: &BTreeMap<usize, Record>) -> Vec<CandidateRow> {
    let mut by: BTreeMap<usize, Vec<&Record>> = BTreeMap::new();
    for r in records.values() {
        by.entry(r.candidate).or_default().push(r);
    }
    by.into_iter()
        .map(|(c, rs)| {
            let scores: Vec<f64> = rs.iter().map(|r| r.score).collect();
            CandidateRow {
                candidate: c,
                values: rs[0].values.clone(),
                score: study.objective.aggregate(&scores),
                ok: rs.iter().filter(|r| r.status == Status::Ok).count(),
                failed: rs.iter().filter(|r| r.status != Status::Ok).count(),
            }
        })
        .collect()
}

/// The text of candidates.csv.
pub fn candidates_csv(study: &Study, rows: &[CandidateRow]) -> Vec<u8> {
    let mut h = vec!["candidate".to_string()];
    h.extend(study.dims.iter().map(|d| d.target.name().to_string()));
    h.extend(["score", "runs_ok", "runs_failed"].iter().map(|s| s.to_string()));
    csv_text(
        &h,
        rows.iter().map(|r| {
            let mut f = vec![r.candidate.to_string()];
            f.extend(r.values.iter().cloned());
            f.extend([num(r.score), r.ok.to_string(), r.failed.to_string()]);
            f
        }),
    )
}

/// The best candidate (the earliest of equals).
pub fn best<'r>(study: &Study, rows: &'r [CandidateRow]) -> Option<&'r CandidateRow> {
    rows.iter().fold(None, |b: Option<&CandidateRow>, r| match b {
        Some(b) if !study.objective.better(r.score, b.score) => Some(b),
        _ => Some(r),
    })
}
