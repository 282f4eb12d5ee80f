//! What a run records: `--record` column sets, `--record-every`, and the trace streamed to
//! disk while the run goes, each checked against the full in-memory trace of the same run.

use crate::common::{scratch, stderr, tensile};
use std::io::Write;
use std::sync::{Arc, Mutex};
use tensile::session::{ColumnSet, Record, Session, SimSpec};
use tensile::trace::{csv, Trace};

fn spec(duration: f64) -> SimSpec {
    SimSpec { duration, ..SimSpec::default() }
}

fn run(spec: &SimSpec) -> Trace {
    let mut s = Session::new(spec).expect("the default controller loads");
    s.run();
    s.finish().trace
}

/// A writer the test can read back after the session dropped its end.
#[derive(Clone, Default)]
struct Shared(Arc<Mutex<Vec<u8>>>);

impl Write for Shared {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(b);
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_streamed_trace_is_the_kept_trace_byte_for_byte() {
    let spec = spec(3.0);
    let kept = run(&spec).to_csv();
    let mut s = Session::new(&spec).unwrap();
    s.run_for(0.5).unwrap();
    let sink = Shared::default();
    s.stream_to(Box::new(sink.clone()));
    s.run();
    let out = s.finish();
    assert_eq!(out.trace.rows(), 0, "a streamed trace is not also kept");
    assert!(out.trace_error.is_none());
    let streamed = sink.0.lock().unwrap().clone();
    assert!(kept.len() > 100_000, "3 s of the default recording is a large trace");
    assert_eq!(streamed, kept);
}

#[test]
fn record_every_keeps_every_nth_row_and_the_last() {
    let full = run(&spec(2.0));
    let every = SimSpec { record: Record { every: 7, ..Record::default() }, ..spec(2.0) };
    let thin = run(&every);
    let n = full.rows();
    let mut want: Vec<usize> = (0..n).step_by(7).collect();
    if want.last() != Some(&(n - 1)) {
        want.push(n - 1);
    }
    assert_eq!(thin.columns, full.columns);
    assert_eq!(thin.rows(), want.len());
    for (k, &r) in want.iter().enumerate() {
        assert_eq!(thin.row(k), full.row(r), "row {k} is step {r}");
    }
}

#[test]
fn column_sets_pick_their_ports_and_always_time_and_com() {
    let full = run(&SimSpec { record: Record { sets: vec![ColumnSet::All], every: 1 }, ..spec(0.5) });
    let cases: [(&[ColumnSet], &[&str], usize); 4] = [
        (&[ColumnSet::Summary], &["time", "com.x", "com.y", "com.z"], 4),
        (&[ColumnSet::Nodes], &["time", "com.x", "node0.x", "node11.z"], 4 + 36),
        (&[ColumnSet::Strings, ColumnSet::Summary], &["string35.tension", "string0.length"], 4 + 3 * 36),
        (&[ColumnSet::Commands], &["robot.strings.target[0,0]"], 4 + 3 + 36 + 12),
    ];
    for (sets, names, width) in cases {
        let t = run(&SimSpec { record: Record { sets: sets.to_vec(), every: 1 }, ..spec(0.5) });
        assert_eq!(t.columns.len(), width, "{sets:?}: {:?}", t.columns);
        for name in names {
            assert!(t.index(name).is_some(), "{sets:?} lacks {name}");
        }
        // Every column holds the very values of the same column of `all`.
        for (c, col) in t.columns.iter().zip(&t.data) {
            assert_eq!(Some(col.as_slice()), full.column(c), "{c}");
        }
    }
    let none = run(&SimSpec { record: Record::none(), ..spec(0.5) });
    assert!(none.columns.is_empty() && none.rows() == 0);
}

#[test]
fn sim_streams_its_trace_and_checks_the_recording_first() {
    let dir = scratch("record_cli");
    let d = dir.to_str().unwrap();
    let o = tensile(&["sim", "--duration", "1", "-q", "-o", d, "--record", "summary", "--record-every", "6"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let t = csv::read(&text).unwrap();
    assert_eq!(t.columns, ["time", "com.x", "com.y", "com.z"]);
    assert_eq!(t.rows(), 11, "steps 0, 6, ..., 60 of 60");
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "the stream's temporary file is moved into place");
    for (args, what) in [
        (vec!["--record", "bogus"], "unknown column set `bogus`"),
        (vec!["--record", "none", "--plot"], "need a trace"),
        (vec!["--record", "summary", "--view"], "--view needs"),
        (vec!["--record-every", "0"], "at least 1"),
    ] {
        let mut all = vec!["sim", "--duration", "1", "-o", d];
        all.extend(args);
        let o = tensile(&all);
        assert_eq!(o.status.code(), Some(2), "{all:?}");
        assert!(stderr(&o).contains(what), "{all:?}: {}", stderr(&o));
    }
    let o = tensile(&["sim", "--duration", "1", "-q", "-o", d, "--record", "none"]);
    assert!(o.status.success());
    assert!(!dir.join("trace.csv").exists() && dir.join("summary.json").exists());
}
