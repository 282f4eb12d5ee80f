//! trace: the typed [`Trace`] every run records (named columns of numbers), and files written
//! whole or not at all.
//!
//! Owns: the [`Trace`] value that sim, the session, plots, the replay page, goldens and
//! experiments share; its one CSV writer and one CSV reader ([`csv`]: a header row, `time`
//! first, floats in shortest round-trip form); column selection by name or glob ([`table`]);
//! and the atomic write rule ([`write_atomic`]): data goes to a temporary file beside the
//! target, which is renamed over the target only when complete. `plot` draws traces, `view`
//! turns them into the replay page.

pub mod csv;
pub mod plot;
pub mod table;
pub mod view;

pub use table::TableError;

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Rows of numbers under named columns, stored column by column.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    /// The column names (the header row).
    pub columns: Vec<String>,
    /// `data[c][r]`: the value of column `c` in row `r`.
    pub data: Vec<Vec<f64>>,
}

impl Trace {
    /// An empty trace with these columns.
    pub fn new(columns: Vec<String>) -> Trace {
        let data = vec![Vec::new(); columns.len()];
        Trace { columns, data }
    }

    /// The column names.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Appends one row; `values.len()` must equal the column count (extra values are
    /// dropped, missing ones recorded as NaN).
    pub fn push(&mut self, values: &[f64]) {
        debug_assert_eq!(values.len(), self.columns.len());
        for (c, col) in self.data.iter_mut().enumerate() {
            col.push(values.get(c).copied().unwrap_or(f64::NAN));
        }
    }

    /// The number of rows.
    pub fn rows(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }

    /// Row `r` as values in column order (empty past the end).
    pub fn row(&self, r: usize) -> Vec<f64> {
        if r >= self.rows() {
            return Vec::new();
        }
        self.data.iter().map(|c| c[r]).collect()
    }

    /// The index of the column with exactly this name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The column with exactly this name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.index(name).map(|i| self.data[i].as_slice())
    }

    /// The last value of the column named `name`.
    pub fn last(&self, name: &str) -> Option<f64> {
        self.column(name).and_then(|c| c.last().copied())
    }

    /// The CSV text of the trace (see [`csv::write`]).
    pub fn to_csv(&self) -> Vec<u8> {
        csv::write(self)
    }
}

/// Whether an output may be written at `path`: nothing there, or a regular file (never
/// followed through a symlink). Anything else is an `InvalidInput` error saying what it is.
pub fn check_replaceable(path: &Path) -> io::Result<()> {
    let Ok(meta) = fs::symlink_metadata(path) else { return Ok(()) };
    let t = meta.file_type();
    if t.is_file() {
        return Ok(());
    }
    let kind = if t.is_symlink() {
        "a symbolic link"
    } else if t.is_dir() {
        "a folder"
    } else {
        "not a regular file (a FIFO, a device or a socket)"
    };
    Err(io::Error::new(io::ErrorKind::InvalidInput, format!("it is {kind}; tensile replaces only regular files")))
}

/// Writes `data` to a temporary file beside `path`, then renames it over `path`, so a reader
/// never sees a half-written file.
///
/// Refuses (`InvalidInput`) to replace anything but a regular file: a symlink, a FIFO, a
/// device or a folder at `path` is left as it is (see [`check_replaceable`]).
pub fn write_atomic(path: &Path, data: &[u8]) -> io::Result<()> {
    check_replaceable(path)?;
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    fs::create_dir_all(dir)?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    // Unique per call (process, then a counter), so threads writing the same file never
    // share a temporary file; the last rename wins, each with a complete file.
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp: PathBuf = dir.join(format!(".{name}.{}.{n}.tmp", std::process::id()));
    let written = fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(data)?;
        f.sync_all()
    });
    written.and_then(|_| fs::rename(&tmp, path)).inspect_err(|_| {
        let _ = fs::remove_file(&tmp);
    })
}
