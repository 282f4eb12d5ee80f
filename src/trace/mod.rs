//! trace: writing sampled columns to files, whole or not at all.
//!
//! Owns: the CSV format of every trace tensile writes (a header row, `time` first, floats in
//! shortest round-trip form) and the atomic write rule: data goes to a temporary file beside
//! the target, which is renamed over the target only when complete. `table` reads traces back,
//! `plot` draws them.

pub mod plot;
pub mod table;

pub mod view;

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Collects rows of numbers under named columns and writes them as CSV.
pub struct CsvTrace {
    columns: Vec<String>,
    buf: Vec<u8>,
}

impl CsvTrace {
    /// A trace with these column names (the header row).
    pub fn new(columns: Vec<String>) -> Self {
        let mut buf = Vec::new();
        let header: Vec<String> = columns.iter().map(|c| csv_field(c)).collect();
        let _ = writeln!(buf, "{}", header.join(","));
        CsvTrace { columns, buf }
    }

    /// The column names.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Appends one row; `values.len()` must equal the column count.
    pub fn push(&mut self, values: &[f64]) {
        debug_assert_eq!(values.len(), self.columns.len());
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                self.buf.push(b',');
            }
            write_float(&mut self.buf, *v);
        }
        self.buf.push(b'\n');
    }

    /// The CSV text so far.
    pub fn as_bytes(&self) -> &[u8] {
        &self.buf
    }

    /// Writes the CSV to `path` atomically (`-` means stdout).
    pub fn write_to(&self, path: &Path) -> io::Result<()> {
        if path.as_os_str() == "-" {
            let mut out = io::stdout().lock();
            return match out.write_all(&self.buf).and_then(|_| out.flush()) {
                Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(()),
                r => r,
            };
        }
        write_atomic(path, &self.buf)
    }
}

pub use crate::ir::number::write_float;

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Writes `data` to a temporary file beside `path`, then renames it over `path`, so a reader
/// never sees a half-written file.
pub fn write_atomic(path: &Path, data: &[u8]) -> io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    fs::create_dir_all(dir)?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp: PathBuf = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let written = fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(data)?;
        f.sync_all()
    });
    written.and_then(|_| fs::rename(&tmp, path)).inspect_err(|_| {
        let _ = fs::remove_file(&tmp);
    })
}
