//! physics/ports: the plant's named input and output ports.
//!
//! Owns: the port table (name, direction, shape, unit, meaning, place in the flat value
//! buffers, CSV column names). A controller binds a port once by name ([`PortTable::bind`])
//! and then exchanges values by the returned [`PortId`], which is a plain slice range.

use std::fmt;

/// Whether the plant writes or reads a port.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// The plant writes it after each step (a sensor).
    Output,
    /// The controller writes it before each step (a command).
    Input,
}

/// One port.
#[derive(Clone, Debug, PartialEq)]
pub struct PortInfo {
    /// Dotted name such as `strings.tension`.
    pub name: String,
    /// Output or input.
    pub dir: Direction,
    /// Rows (e.g. 36 strings).
    pub rows: usize,
    /// Columns (e.g. 3 for a vector per row); values are row-major.
    pub cols: usize,
    /// Unit, e.g. `m`, `N`, `1`.
    pub unit: &'static str,
    /// What it means.
    pub meaning: String,
    /// First index in the flat buffer of its direction.
    pub offset: usize,
    /// `Some(port)` if this port is a view of part of another port's values.
    pub alias_of: Option<String>,
    /// One readable name per value, for traces (`string12.tension`, `com.x`).
    pub columns: Vec<String>,
}

impl PortInfo {
    /// Number of values.
    pub fn len(&self) -> usize {
        self.rows * self.cols
    }

    /// Whether it has no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The handle to exchange its values.
    pub fn id(&self) -> PortId {
        PortId { dir: self.dir, offset: self.offset, len: self.len() }
    }
}

/// A bound port: a range of the flat output or input buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PortId {
    /// Which buffer.
    pub dir: Direction,
    /// Start index.
    pub offset: usize,
    /// Number of values.
    pub len: usize,
}

impl PortId {
    /// The index range in its buffer.
    pub fn range(&self) -> std::ops::Range<usize> {
        self.offset..self.offset + self.len
    }
}

/// Errors of binding and exchanging port values.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PortError {
    /// No port of that name and direction.
    #[error("no {dir} port `{name}`{}", hint.as_ref().map(|h| format!("; {h}")).unwrap_or_default())]
    Unknown {
        /// The name asked for.
        name: String,
        /// `input` or `output`.
        dir: &'static str,
        /// A "did you mean" hint.
        hint: Option<String>,
    },
    /// Wrong number of values.
    #[error("port `{name}` takes {want} values, got {got}")]
    Size {
        /// The port.
        name: String,
        /// Its size.
        want: usize,
        /// What was given.
        got: usize,
    },
    /// A port id of the wrong direction.
    #[error("port id is an output, not an input")]
    NotInput,
}

/// All ports of a plant, outputs then inputs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PortTable {
    ports: Vec<PortInfo>,
    out_len: usize,
    in_len: usize,
}

/// How the CSV column names of a port are made.
pub enum Cols<'a> {
    /// One column, the port name.
    Scalar,
    /// `prefix{i}.{suffix}` per row, with `.x/.y/.z` (or the given names) per column.
    Rows {
        /// Row name prefix, e.g. `string`.
        prefix: &'a str,
        /// Number of the first row.
        first: usize,
        /// Quantity after the row name, e.g. `tension` (may be empty).
        suffix: &'a str,
        /// Component names when there are several columns.
        comps: &'a [&'a str],
    },
    /// `{base}.{comp}` per column (one row), e.g. `com` + `x` for `com.pos`.
    Comps(&'a str, &'a [&'a str]),
}

impl PortTable {
    /// Appends a port with its own storage.
    #[allow(clippy::too_many_arguments)]
    pub fn add(
        &mut self,
        name: &str,
        dir: Direction,
        rows: usize,
        cols: usize,
        unit: &'static str,
        meaning: &str,
        c: Cols,
    ) -> PortId {
        let len = match dir {
            Direction::Output => &mut self.out_len,
            Direction::Input => &mut self.in_len,
        };
        let offset = *len;
        *len += rows * cols;
        self.push(name, dir, rows, cols, unit, meaning, offset, None, c)
    }

    /// Appends a view of `rows` rows of `of` starting at row `first_row`.
    pub fn alias(&mut self, name: &str, of: &str, first_row: usize, rows: usize, meaning: &str, c: Cols) -> PortId {
        let base = self.ports.iter().find(|p| p.name == of).expect("alias of a known port").clone();
        let offset = base.offset + first_row * base.cols;
        self.push(name, base.dir, rows, base.cols, base.unit, meaning, offset, Some(of.to_string()), c)
    }

    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        name: &str,
        dir: Direction,
        rows: usize,
        cols: usize,
        unit: &'static str,
        meaning: &str,
        offset: usize,
        alias_of: Option<String>,
        c: Cols,
    ) -> PortId {
        let columns = column_names(name, rows, cols, c);
        let info =
            PortInfo { name: name.into(), dir, rows, cols, unit, meaning: meaning.into(), offset, alias_of, columns };
        let id = info.id();
        self.ports.push(info);
        id
    }

    /// Every port, outputs first, in declaration order.
    pub fn ports(&self) -> &[PortInfo] {
        &self.ports
    }

    /// Length of the flat output buffer.
    pub fn output_len(&self) -> usize {
        self.out_len
    }

    /// Length of the flat input buffer.
    pub fn input_len(&self) -> usize {
        self.in_len
    }

    /// The port called `name` in direction `dir`.
    pub fn bind(&self, name: &str, dir: Direction) -> Result<PortId, PortError> {
        if let Some(p) = self.ports.iter().find(|p| p.name == name && p.dir == dir) {
            return Ok(p.id());
        }
        let names = self.ports.iter().filter(|p| p.dir == dir).map(|p| p.name.as_str());
        let hint = crate::diagnostic::did_you_mean(name, names);
        Err(PortError::Unknown { name: name.into(), dir: dir.word(), hint })
    }

    /// The port info of `name` (either direction).
    pub fn info(&self, name: &str) -> Option<&PortInfo> {
        self.ports.iter().find(|p| p.name == name)
    }
}

impl Direction {
    /// `output` or `input`.
    pub fn word(self) -> &'static str {
        match self {
            Direction::Output => "output",
            Direction::Input => "input",
        }
    }
}

impl fmt::Display for PortInfo {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let shape = format!("{}x{}", self.rows, self.cols);
        write!(f, "{:<6} {:<20} {:>5}  {:<7} {}", self.dir.word(), self.name, shape, self.unit, self.meaning)?;
        if let Some(a) = &self.alias_of {
            write!(f, " (view of {a})")?;
        }
        Ok(())
    }
}

fn column_names(name: &str, rows: usize, cols: usize, c: Cols) -> Vec<String> {
    match c {
        Cols::Scalar => vec![name.to_string()],
        Cols::Comps(base, comps) => comps.iter().take(cols).map(|k| format!("{base}.{k}")).collect(),
        Cols::Rows { prefix, first, suffix, comps } => {
            let mut out = Vec::with_capacity(rows * cols);
            for r in 0..rows {
                let base = if suffix.is_empty() {
                    format!("{prefix}{}", first + r)
                } else {
                    format!("{prefix}{}.{suffix}", first + r)
                };
                if cols == 1 {
                    out.push(base);
                } else {
                    out.extend(comps.iter().take(cols).map(|k| format!("{base}.{k}")));
                }
            }
            out
        }
    }
}
