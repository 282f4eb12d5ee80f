//! trace/table: choosing columns of a [`Trace`] by name or glob pattern, and the errors of
//! reading a trace back.
//!
//! Owns: [`TableError`] (codes E801-E807: a trace that cannot be read or is not CSV, a cell
//! that is not a number, with line and column; a selector that matches nothing, with close
//! names) and the column selectors of
//! `tensile plot` (`com.*`, `*tension*`, `string[0-3].rest`; an exact name always wins, so
//! `robot.heading[0 0]` names that column and is not a character class).

use super::Trace;
use thiserror::Error;

/// What can be wrong with a trace or a column choice (codes E801-E807, see [`TableError::code`]).
#[derive(Debug, Error, PartialEq)]
pub enum TableError {
    /// The file cannot be read (missing, a folder, not UTF-8).
    #[error("E801: cannot read the trace `{path}`: {message}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
    /// No header row, or no data row.
    #[error("E803: the trace is empty ({0}); a trace has a header row and at least one row of numbers")]
    Empty(&'static str),
    /// A cell that is not a number.
    #[error("E805: line {line}, column {column} (`{name}`): `{}` is not a number", shorten(.cell))]
    NotNumeric {
        /// 1-based line.
        line: u64,
        /// 1-based column (cell number).
        column: usize,
        /// The column's name.
        name: String,
        /// The cell's text.
        cell: String,
    },
    /// A row with the wrong number of cells.
    #[error("E804: line {line}: {found} cells, but the header has {expected}")]
    Ragged {
        /// 1-based line.
        line: u64,
        /// Cells in the row.
        found: usize,
        /// Cells in the header.
        expected: usize,
    },
    /// Not CSV.
    #[error("E802: line {line}: {message}")]
    Csv {
        /// 1-based line.
        line: u64,
        /// The reader's message.
        message: String,
    },
    /// A selector that matches no column.
    #[error("E806: no column matches `{}`{}", shorten(.pattern), suggestion(.close))]
    UnknownColumn {
        /// The selector.
        pattern: String,
        /// Close column names, best first.
        close: Vec<String>,
    },
    /// A bad glob pattern.
    #[error("E807: bad column pattern `{}`: {message}", shorten(.pattern))]
    BadPattern {
        /// The selector.
        pattern: String,
        /// What is wrong.
        message: String,
    },
}

impl TableError {
    /// The error's code: E801 unreadable, E802 not CSV, E803 empty, E804 a row of the wrong
    /// length, E805 a cell that is not a number, E806 no column matches, E807 a bad pattern.
    /// Its text starts with the code too (`E805: line 3, ...`).
    pub fn code(&self) -> &'static str {
        match self {
            TableError::Io { .. } => "E801",
            TableError::Csv { .. } => "E802",
            TableError::Empty(_) => "E803",
            TableError::Ragged { .. } => "E804",
            TableError::NotNumeric { .. } => "E805",
            TableError::UnknownColumn { .. } => "E806",
            TableError::BadPattern { .. } => "E807",
        }
    }
}

/// Text from the input cut to 80 characters, for a message.
fn shorten(s: &str) -> String {
    if s.chars().count() <= 80 {
        s.to_string()
    } else {
        s.chars().take(79).chain(['…']).collect()
    }
}

fn suggestion(close: &[String]) -> String {
    if close.is_empty() {
        "; run with a pattern such as `--y 'com.*'`, or look at the trace's header row".into()
    } else {
        let names: Vec<String> = close.iter().map(|c| format!("`{c}`")).collect();
        format!("; did you mean {}?", names.join(", "))
    }
}

impl Trace {
    /// The columns one selector names: the column of that exact name, or else every column the
    /// glob pattern matches (`*`, `?`, `[a-z]`, `[!x]`), in header order.
    pub fn select(&self, pattern: &str) -> Result<Vec<usize>, TableError> {
        if let Some(i) = self.index(pattern) {
            return Ok(vec![i]);
        }
        let re = glob_regex(pattern)?;
        let found: Vec<usize> = (0..self.columns.len()).filter(|&i| re.is_match(&self.columns[i])).collect();
        if found.is_empty() {
            return Err(TableError::UnknownColumn { pattern: pattern.to_string(), close: self.close_names(pattern) });
        }
        Ok(found)
    }

    /// The columns several selectors name, each once, in the selectors' order.
    pub fn select_all(&self, patterns: &[String]) -> Result<Vec<usize>, TableError> {
        let mut out = Vec::new();
        for p in patterns {
            for i in self.select(p)? {
                if !out.contains(&i) {
                    out.push(i);
                }
            }
        }
        Ok(out)
    }

    /// Up to three column names close to `name` (best first).
    pub fn close_names(&self, name: &str) -> Vec<String> {
        let mut scored: Vec<(f64, &String)> =
            self.columns.iter().map(|c| (strsim::jaro_winkler(name, c), c)).filter(|(s, _)| *s > 0.7).collect();
        scored.sort_by(|a, b| b.0.total_cmp(&a.0).then_with(|| a.1.cmp(b.1)));
        scored.into_iter().take(3).map(|(_, c)| c.clone()).collect()
    }
}

/// The anchored regex of a glob pattern.
fn glob_regex(pattern: &str) -> Result<regex::Regex, TableError> {
    let bad = |message: &str| TableError::BadPattern { pattern: pattern.to_string(), message: message.to_string() };
    let mut re = String::from("^");
    let mut chars = pattern.chars().peekable();
    while let Some(ch) = chars.next() {
        match ch {
            '*' => re.push_str(".*"),
            '?' => re.push('.'),
            '[' => {
                re.push('[');
                if chars.peek() == Some(&'!') {
                    chars.next();
                    re.push('^');
                }
                let mut closed = false;
                for c in chars.by_ref() {
                    if c == ']' {
                        closed = true;
                        break;
                    }
                    if c == '\\' || c == '[' || c == '^' || c == '&' || c == '~' {
                        re.push('\\');
                    }
                    re.push(c);
                }
                if !closed {
                    return Err(bad("`[` without a closing `]`"));
                }
                re.push(']');
            }
            c => re.push_str(&regex::escape(&c.to_string())),
        }
    }
    re.push('$');
    regex::Regex::new(&re).map_err(|e| bad(&e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Trace {
        super::super::csv::read(
            "time,com.x,com.z,string0.tension,string12.tension,\"robot.heading[0 0]\"\n0,1,2,3,4,5\n",
        )
        .unwrap()
    }

    #[test]
    fn globs_and_exact_names() {
        let t = table();
        assert_eq!(t.select("com.*").unwrap(), vec![1, 2]);
        assert_eq!(t.select("*tension").unwrap(), vec![3, 4]);
        assert_eq!(t.select("string[0-9].tension").unwrap(), vec![3]);
        assert_eq!(t.select("string?.tension").unwrap(), vec![3]);
        assert_eq!(t.select("robot.heading[0 0]").unwrap(), vec![5]);
        assert_eq!(t.select("com.[!x]").unwrap(), vec![2]);
    }

    #[test]
    fn unknown_column_suggests() {
        let e = table().select("com.y").unwrap_err();
        match &e {
            TableError::UnknownColumn { close, .. } => assert!(close.contains(&"com.x".to_string())),
            other => panic!("{other:?}"),
        }
        assert!(e.to_string().contains("did you mean `com."), "{e}");
    }

    #[test]
    fn bad_cells_are_located() {
        let e = super::super::csv::read("time,x\n0,1\n1,abc\n").unwrap_err();
        assert_eq!(e, TableError::NotNumeric { line: 3, column: 2, name: "x".into(), cell: "abc".into() });
        assert!(matches!(super::super::csv::read("time,x\n"), Err(TableError::Empty(_))));
        assert!(matches!(super::super::csv::read(""), Err(TableError::Empty(_))));
        assert!(matches!(super::super::csv::read("time,x\n0\n"), Err(TableError::Ragged { line: 2, .. })));
        assert!(super::super::csv::read("a\n1\nnan\n-inf\n").is_ok());
    }
}
