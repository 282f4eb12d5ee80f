//! session/record: what a run records, how often, and where the rows go.
//!
//! Owns: the column sets of `--record` ([`ColumnSet`], [`Record`]), the sampling
//! (`--record-every N`: the rows at steps 0, N, 2N, ... and the last step), the port list of a
//! recording, and [`Rows`]: the recorded rows kept in the session's `Trace`, or written as CSV
//! to a writer while the run goes (`Session::stream_to`), so a long run holds one buffer of
//! rows in memory, not its whole trace. `time` and `com.pos` are in every recording.

use crate::trace::{csv, Trace};
use std::io::Write;

/// A named group of columns for `--record`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnSet {
    /// What the plots and the replay page need (centre of mass, payload, rest lengths,
    /// tensions, node positions, the controller's commands); for the passive robot every
    /// output port.
    Default,
    /// Time and the centre of mass only.
    Summary,
    /// Centre of mass: position, velocity, heading velocity.
    Com,
    /// Payload position, velocity, orientation and angular velocity.
    Payload,
    /// String lengths, rest lengths and tensions.
    Strings,
    /// Node (strut end) positions.
    Nodes,
    /// The controller's commands (its `| out` variables).
    Commands,
    /// Every output port and the commands.
    All,
}

/// The sets by name, with what each holds (for `--help` and errors).
pub const SETS: &[(&str, ColumnSet, &str)] = &[
    ("default", ColumnSet::Default, "what the plots and the replay page need"),
    ("summary", ColumnSet::Summary, "time and com.pos"),
    ("com", ColumnSet::Com, "com.pos, com.vel, com.heading_vel"),
    ("payload", ColumnSet::Payload, "payload.pos, .vel, .quat, .angvel"),
    ("strings", ColumnSet::Strings, "strings.length, .rest, .tension"),
    ("nodes", ColumnSet::Nodes, "nodes.pos"),
    ("commands", ColumnSet::Commands, "the controller's commands"),
    ("all", ColumnSet::All, "every output port and the commands"),
];

/// The ports of the default recording of a controller run, in column order.
const DEFAULT_PORTS: [&str; 5] = ["com.pos", "payload.pos", "strings.rest", "strings.tension", "nodes.pos"];

impl ColumnSet {
    fn ports(self) -> &'static [&'static str] {
        match self {
            ColumnSet::Default => &DEFAULT_PORTS,
            ColumnSet::Summary | ColumnSet::Commands | ColumnSet::All => &["com.pos"],
            ColumnSet::Com => &["com.pos", "com.vel", "com.heading_vel"],
            ColumnSet::Payload => &["payload.pos", "payload.vel", "payload.quat", "payload.angvel"],
            ColumnSet::Strings => &["strings.length", "strings.rest", "strings.tension"],
            ColumnSet::Nodes => &["nodes.pos"],
        }
    }
}

/// What a run records: column sets (none: no trace at all) and every how many steps.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// The column sets, in the order given (none: the run keeps no trace).
    pub sets: Vec<ColumnSet>,
    /// A row every this many controller steps (at least 1); the last step is always recorded.
    pub every: u32,
}

impl Default for Record {
    fn default() -> Self {
        Record { sets: vec![ColumnSet::Default], every: 1 }
    }
}

impl Record {
    /// No trace (a study's runs: only the figures are measured).
    pub fn none() -> Record {
        Record { sets: Vec::new(), every: 1 }
    }

    /// Parses `--record`: comma-separated set names, or `none`.
    pub fn parse_sets(text: &str) -> Result<Vec<ColumnSet>, String> {
        if text.trim() == "none" {
            return Ok(Vec::new());
        }
        let mut sets = Vec::new();
        for name in text.split(',').map(str::trim) {
            match SETS.iter().find(|(n, ..)| *n == name) {
                Some(&(_, set, _)) if !sets.contains(&set) => sets.push(set),
                Some(_) => {}
                None => {
                    let names: Vec<&str> = SETS.iter().map(|(n, ..)| *n).collect();
                    return Err(format!("unknown column set `{name}`: use {} or none", names.join(", ")));
                }
            }
        }
        Ok(sets)
    }

    /// Whether any trace is kept.
    pub fn any(&self) -> bool {
        !self.sets.is_empty()
    }

    /// Whether the passive robot records its plain output rows (every port, in port order).
    pub(super) fn passive_rows(&self) -> bool {
        self.sets.iter().any(|s| matches!(s, ColumnSet::Default | ColumnSet::All))
    }

    /// Whether the controller's commands are recorded.
    pub(super) fn commands(&self) -> bool {
        self.sets.iter().any(|s| matches!(s, ColumnSet::Default | ColumnSet::Commands | ColumnSet::All))
    }

    /// The output ports recorded after `time`, in column order: the sets' ports as given
    /// (`all`: every port the plant lists), without repeats.
    pub(super) fn ports<'a>(&self, plant_outputs: &[&'a str]) -> Vec<&'a str> {
        let mut out: Vec<&'a str> = Vec::new();
        let mut add = |name: &str| {
            if let Some(&p) = plant_outputs.iter().find(|p| **p == name) {
                if !out.contains(&p) {
                    out.push(p);
                }
            }
        };
        add("com.pos");
        for set in &self.sets {
            set.ports().iter().for_each(|p| add(p));
            if *set == ColumnSet::All {
                plant_outputs.iter().filter(|p| **p != "time").for_each(|p| add(p));
            }
        }
        out
    }
}

/// Where the recorded rows go.
pub(super) enum Rows {
    /// Kept in memory.
    Keep,
    /// Written as CSV while the run goes.
    Stream(Stream),
}

/// A CSV stream of rows, formatted and written on a thread of its own so the run does not
/// wait for the number writer: rows are handed over in batches through a bounded channel (in
/// order, one writer: the file is the same bytes as the kept trace's CSV). The first write
/// error is kept and ends the writing (the run goes on; `Outcome` reports it).
pub(super) struct Stream {
    batch: Vec<f64>,
    width: usize,
    tx: Option<std::sync::mpsc::SyncSender<Vec<f64>>>,
    writer: Option<std::thread::JoinHandle<Result<(), String>>>,
    pub(super) error: Option<String>,
}

/// Rows per batch handed to the writer thread.
const BATCH_ROWS: usize = 64;

impl Stream {
    /// A stream that starts with the header of `trace` and the rows it holds.
    pub(super) fn start(out: Box<dyn Write + Send>, trace: &Trace) -> Stream {
        let mut head = Vec::new();
        csv::write_header(&mut head, &trace.columns);
        for r in 0..trace.rows() {
            csv::write_row(&mut head, &trace.row(r));
        }
        let width = trace.columns.len();
        let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<f64>>(16);
        let writer = std::thread::Builder::new()
            .name("tensile-trace".into())
            .spawn(move || write_rows(out, head, width, rx))
            .ok();
        let error = writer.is_none().then(|| "cannot start the trace writer thread".to_string());
        Stream { batch: Vec::with_capacity(width * BATCH_ROWS), width, tx: writer.as_ref().map(|_| tx), writer, error }
    }

    /// Appends a row.
    pub(super) fn push(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.width);
        self.batch.extend_from_slice(row);
        if self.batch.len() >= self.width * BATCH_ROWS {
            self.send();
        }
    }

    fn send(&mut self) {
        if self.batch.is_empty() {
            return;
        }
        let full = std::mem::replace(&mut self.batch, Vec::with_capacity(self.width * BATCH_ROWS));
        // A closed channel means the writer stopped at an error, reported by `finish`.
        if let Some(tx) = &self.tx {
            let _ = tx.send(full);
        }
    }

    /// Hands over the last rows and waits until everything is written and flushed.
    pub(super) fn finish(&mut self) {
        self.send();
        self.tx = None;
        if let Some(w) = self.writer.take() {
            let result = w.join().unwrap_or_else(|_| Err("the trace writer thread panicked".into()));
            self.error = self.error.take().or(result.err());
        }
    }
}

impl Drop for Stream {
    fn drop(&mut self) {
        self.finish();
    }
}

/// The writer thread: formats each batch of rows and writes it.
fn write_rows(
    mut out: Box<dyn Write + Send>,
    head: Vec<u8>,
    width: usize,
    rx: std::sync::mpsc::Receiver<Vec<f64>>,
) -> Result<(), String> {
    let text = |e: std::io::Error| e.to_string();
    out.write_all(&head).map_err(text)?;
    let mut buf = Vec::with_capacity(1 << 17);
    for batch in rx {
        buf.clear();
        for row in batch.chunks(width.max(1)) {
            csv::write_row(&mut buf, row);
        }
        out.write_all(&buf).map_err(text)?;
    }
    out.flush().map_err(text)
}
