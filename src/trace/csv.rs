//! trace/csv: the one writer and the one reader of the CSV trace format.
//!
//! The format: a header row of column names (quoted when they hold `,`, `"` or a newline),
//! then one row per sample; floats in shortest round-trip form ([`write_float`], the IR's
//! number formatting: an exponent below 1e-5 and from 1e16 on, `nan`, `inf`, `-inf`), so
//! reading a trace back gives the very numbers that were written.

use super::{write_atomic, TableError, Trace};
use std::io::{self, Write};
use std::path::Path;

/// The CSV text of a trace.
pub fn write(t: &Trace) -> Vec<u8> {
    let mut buf = Vec::with_capacity(t.rows() * t.columns.len() * 12 + 64);
    write_header(&mut buf, &t.columns);
    let mut row = Vec::with_capacity(t.columns.len());
    for r in 0..t.rows() {
        row.clear();
        row.extend(t.data.iter().map(|col| col[r]));
        write_row(&mut buf, &row);
    }
    buf
}

/// Appends the header row of `columns`.
pub fn write_header(buf: &mut Vec<u8>, columns: &[String]) {
    let header: Vec<String> = columns.iter().map(|c| field(c)).collect();
    buf.extend_from_slice(header.join(",").as_bytes());
    buf.push(b'\n');
}

/// Appends one row of numbers.
pub fn write_row(buf: &mut Vec<u8>, row: &[f64]) {
    for (i, &v) in row.iter().enumerate() {
        if i > 0 {
            buf.push(b',');
        }
        write_float(buf, v);
    }
    buf.push(b'\n');
}

/// Writes the CSV of a trace to `path` atomically (`-` means stdout; a closed pipe is not an error).
pub fn write_to(t: &Trace, path: &Path) -> io::Result<()> {
    let bytes = write(t);
    if path.as_os_str() == "-" {
        let mut out = io::stdout().lock();
        return match out.write_all(&bytes).and_then(|_| out.flush()) {
            Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(()),
            r => r,
        };
    }
    write_atomic(path, &bytes)
}

pub use crate::ir::number::write_float;

fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Reads and parses a trace file (E801 when it cannot be read: not a regular file, too large,
/// or not UTF-8, with the line and column of its first bad byte).
pub fn read_file(path: &Path) -> Result<Trace, TableError> {
    let text = crate::source::read_text(path, crate::source::MAX_TRACE_BYTES)
        .map_err(|e| TableError::Io { path: path.display().to_string(), message: e.to_string() })?;
    read(&text)
}

/// Parses CSV text with a header row.
pub fn read(text: &str) -> Result<Trace, TableError> {
    let mut rdr = ::csv::ReaderBuilder::new().has_headers(true).flexible(true).from_reader(text.as_bytes());
    let header = rdr.headers().map_err(|e| csv_error(&e))?.clone();
    if header.is_empty() || (header.len() == 1 && header[0].trim().is_empty()) {
        return Err(TableError::Empty("no header row"));
    }
    let columns: Vec<String> = header.iter().map(|h| h.trim().to_string()).collect();
    let mut data = vec![Vec::new(); columns.len()];
    for rec in rdr.records() {
        let rec = rec.map_err(|e| csv_error(&e))?;
        let line = rec.position().map_or(0, |p| p.line());
        if rec.len() == 1 && rec[0].trim().is_empty() {
            continue;
        }
        if rec.len() != columns.len() {
            return Err(TableError::Ragged { line, found: rec.len(), expected: columns.len() });
        }
        for (c, cell) in rec.iter().enumerate() {
            let v = parse_number(cell).ok_or_else(|| TableError::NotNumeric {
                line,
                column: c + 1,
                name: columns[c].clone(),
                cell: cell.to_string(),
            })?;
            data[c].push(v);
        }
    }
    if data[0].is_empty() {
        return Err(TableError::Empty("a header row but no data rows"));
    }
    Ok(Trace { columns, data })
}

fn csv_error(e: &::csv::Error) -> TableError {
    let line = e.position().map_or(0, |p| p.line());
    TableError::Csv { line, message: e.to_string() }
}

/// A trace cell: a float, `nan`, `inf`, `-inf`.
fn parse_number(cell: &str) -> Option<f64> {
    let s = cell.trim();
    match s {
        "nan" | "NaN" => Some(f64::NAN),
        "inf" | "+inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        _ => s.parse::<f64>().ok().filter(|v| v.is_finite()),
    }
}
