//! Source files, byte spans and line/column lookup.
//!
//! Owns: the texts of every file a run reads (`.cdn`, includes, model files) and the mapping
//! from byte offsets to `file:line:column`. Every later phase refers to source places through
//! [`Span`] only; no phase keeps its own copy of a text.

use std::path::{Path, PathBuf};

/// Index of a file in a [`SourceMap`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct FileId(pub u32);

/// A half-open byte range `start..end` in one file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Span {
    /// The file the bytes belong to.
    pub file: FileId,
    /// First byte.
    pub start: u32,
    /// One past the last byte.
    pub end: u32,
}

impl Span {
    /// The one span reserved for built-in objects (`t`, `dt`, constants) that have no source.
    pub const DUMMY: Span = Span { file: FileId(u32::MAX), start: 0, end: 0 };

    /// A span in `file` from `start` to `end`.
    pub fn new(file: FileId, start: usize, end: usize) -> Span {
        Span { file, start: start as u32, end: end as u32 }
    }

    /// Whether this is [`Span::DUMMY`].
    pub fn is_dummy(&self) -> bool {
        self.file.0 == u32::MAX
    }

    /// The smallest span covering both (same file assumed; `self` wins otherwise).
    pub fn to(self, other: Span) -> Span {
        if self.file != other.file {
            return self;
        }
        Span { file: self.file, start: self.start.min(other.start), end: self.end.max(other.end) }
    }
}

/// A value with the source place it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Spanned<T> {
    /// The value.
    pub node: T,
    /// Where it was written.
    pub span: Span,
}

impl<T> Spanned<T> {
    /// Wraps `node` with `span`.
    pub fn new(node: T, span: Span) -> Self {
        Spanned { node, span }
    }
}

/// One loaded file.
#[derive(Debug, Clone)]
pub struct SourceFile {
    /// The name shown in diagnostics (the path as given).
    pub name: String,
    /// The path it was read from (may be synthetic for strings).
    pub path: PathBuf,
    /// The whole text.
    pub text: String,
    line_starts: Vec<usize>,
}

/// All files of a run.
#[derive(Debug, Default, Clone)]
pub struct SourceMap {
    files: Vec<SourceFile>,
}

impl SourceMap {
    /// An empty map.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a text under `name`, returning its id.
    pub fn add(&mut self, name: impl Into<String>, path: impl AsRef<Path>, text: String) -> FileId {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        let id = FileId(self.files.len() as u32);
        self.files.push(SourceFile { name: name.into(), path: path.as_ref().to_path_buf(), text, line_starts });
        id
    }

    /// The file with this id.
    pub fn file(&self, id: FileId) -> Option<&SourceFile> {
        self.files.get(id.0 as usize)
    }

    /// All files in load order.
    pub fn files(&self) -> &[SourceFile] {
        &self.files
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, id: FileId, offset: usize) -> Option<(usize, usize)> {
        let f = self.file(id)?;
        let line = f.line_starts.partition_point(|&s| s <= offset).saturating_sub(1);
        let start = f.line_starts[line];
        let end = offset.min(f.text.len());
        let col = f.text.get(start..end).map(|s| s.chars().count()).unwrap_or(0);
        Some((line + 1, col + 1))
    }

    /// `name:line:col` of a span's start, or `<builtin>`.
    pub fn location(&self, span: Span) -> String {
        match (self.file(span.file), self.line_col(span.file, span.start as usize)) {
            (Some(f), Some((l, c))) => format!("{}:{}:{}", f.name, l, c),
            _ => "<builtin>".to_string(),
        }
    }
}

/// The most bytes a source file (`.cdn`, include, model, scenario) may have: 64 MiB.
pub const MAX_SOURCE_BYTES: u64 = 64 << 20;
/// The most bytes a trace read back (plot, golden, view) may have: 4 GiB.
pub const MAX_TRACE_BYTES: u64 = 4 << 30;

/// Why a file could not be read; [`ReadError::code`] is its diagnostic code.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The operating system refused (missing file, permissions, I/O).
    #[error("cannot read `{}`: {error}", path.display())]
    Io {
        /// The path as given.
        path: PathBuf,
        /// What the system said.
        error: std::io::Error,
    },
    /// A FIFO, a device, a socket or a directory: reading it could block or never end.
    #[error("`{}` is {kind}, not a regular file", path.display())]
    NotRegular {
        /// The path as given.
        path: PathBuf,
        /// "a directory", "a FIFO", "a character device", ...
        kind: &'static str,
    },
    /// Larger than the cap.
    #[error("`{}` has {size} bytes, more than the {max} bytes a file may have", path.display())]
    TooLarge {
        /// The path as given.
        path: PathBuf,
        /// Its size (or the bytes read before stopping).
        size: u64,
        /// The cap.
        max: u64,
    },
    /// Not UTF-8. [`SourceMap::read`] adds the file anyway (invalid bytes replaced) and
    /// `span` is its first invalid byte; [`read_text`] leaves `span` [`Span::DUMMY`].
    #[error("`{}` is not valid UTF-8 (line {line}, column {column})", path.display())]
    NotUtf8 {
        /// The path as given.
        path: PathBuf,
        /// 1-based line of the first invalid byte.
        line: usize,
        /// 1-based column (in characters) of the first invalid byte.
        column: usize,
        /// The first invalid byte, when the file is in a map.
        span: Span,
    },
}

impl ReadError {
    /// E001 cannot read, E002 not a regular file, E003 too large, E004 not UTF-8.
    pub fn code(&self) -> &'static str {
        match self {
            ReadError::Io { .. } => "E001",
            ReadError::NotRegular { .. } => "E002",
            ReadError::TooLarge { .. } => "E003",
            ReadError::NotUtf8 { .. } => "E004",
        }
    }

    /// Where the error is, when it is inside the file ([`ReadError::NotUtf8`]).
    pub fn span(&self) -> Option<Span> {
        match self {
            ReadError::NotUtf8 { span, .. } => Some(*span),
            _ => None,
        }
    }
}

/// What kind of file system object `meta` describes, when it is not a regular file.
fn irregular_kind(meta: &std::fs::Metadata) -> Option<&'static str> {
    let t = meta.file_type();
    if t.is_file() {
        return None;
    }
    if t.is_dir() {
        return Some("a directory");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if t.is_char_device() {
            return Some("a character device");
        }
        if t.is_block_device() {
            return Some("a block device");
        }
        if t.is_socket() {
            return Some("a socket");
        }
    }
    Some("not a regular file")
}

/// Reads a whole regular file of at most `max` bytes. Never opens a FIFO or a device (which
/// could block or never end) and never reads past the cap.
pub fn read_bytes(path: &Path, max: u64) -> Result<Vec<u8>, ReadError> {
    use std::io::Read;
    let io = |error| ReadError::Io { path: path.to_path_buf(), error };
    let meta = std::fs::metadata(path).map_err(io)?;
    if let Some(kind) = irregular_kind(&meta) {
        return Err(ReadError::NotRegular { path: path.to_path_buf(), kind });
    }
    if meta.len() > max {
        return Err(ReadError::TooLarge { path: path.to_path_buf(), size: meta.len(), max });
    }
    let file = std::fs::File::open(path).map_err(io)?;
    if let Some(kind) = file.metadata().ok().as_ref().and_then(irregular_kind) {
        return Err(ReadError::NotRegular { path: path.to_path_buf(), kind });
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > max {
        return Err(ReadError::TooLarge { path: path.to_path_buf(), size: bytes.len() as u64, max });
    }
    Ok(bytes)
}

/// 1-based line and column of byte `offset` in `bytes`, whose prefix up to it is UTF-8.
fn line_col_of(bytes: &[u8], offset: usize) -> (usize, usize) {
    let before = &bytes[..offset];
    let line_start = before.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let column = std::str::from_utf8(&before[line_start..]).map_or(0, |s| s.chars().count()) + 1;
    (line, column)
}

/// Splits bytes into their text (without a leading UTF-8 byte-order mark, which editors on
/// Windows write), or the error naming the first invalid byte (its offset).
fn utf8(path: &Path, bytes: Vec<u8>) -> Result<String, (ReadError, String, usize)> {
    let bytes = match bytes.strip_prefix("\u{feff}".as_bytes()) {
        Some(rest) => rest.to_vec(),
        None => bytes,
    };
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let (line, column) = line_col_of(e.as_bytes(), offset);
        let lossy = String::from_utf8_lossy(e.as_bytes()).into_owned();
        (ReadError::NotUtf8 { path: path.to_path_buf(), line, column, span: Span::DUMMY }, lossy, offset)
    })
}

/// Reads a regular text file of at most `max` bytes (see [`read_bytes`]).
pub fn read_text(path: &Path, max: u64) -> Result<String, ReadError> {
    utf8(path, read_bytes(path, max)?).map_err(|(e, _, _)| e)
}

impl SourceMap {
    /// Reads a regular source file of at most `max` bytes and adds it under its path. A file
    /// that is not UTF-8 is added with its invalid bytes replaced, so the error can point at
    /// the first of them (the valid prefix keeps its byte offsets).
    pub fn read(&mut self, path: &Path, max: u64) -> Result<FileId, ReadError> {
        match utf8(path, read_bytes(path, max)?) {
            Ok(text) => Ok(self.add(path.display().to_string(), path, text)),
            Err((mut e, lossy, offset)) => {
                let id = self.add(path.display().to_string(), path, lossy);
                if let ReadError::NotUtf8 { span, .. } = &mut e {
                    *span = Span::new(id, offset, offset + '\u{fffd}'.len_utf8());
                }
                Err(e)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str, bytes: &[u8]) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("tensile-source-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    #[test]
    fn refuses_what_is_not_a_regular_file() {
        let e = read_text(Path::new("/dev/zero"), MAX_SOURCE_BYTES).unwrap_err();
        assert_eq!((e.code(), e.to_string().contains("character device")), ("E002", true), "{e}");
        let e = read_text(&std::env::temp_dir(), MAX_SOURCE_BYTES).unwrap_err();
        assert!(e.to_string().contains("a directory"), "{e}");
        let e = read_text(Path::new("/nonexistent/x.cdn"), MAX_SOURCE_BYTES).unwrap_err();
        assert_eq!(e.code(), "E001");
    }

    #[test]
    fn caps_the_size_and_locates_bad_utf8() {
        let p = scratch("big.cdn", &[b'x'; 100]);
        assert_eq!(read_text(&p, 99).unwrap_err().code(), "E003");
        assert_eq!(read_text(&p, 100).unwrap().len(), 100);
        // Line 2, column 3 (after two characters, one of them two bytes long).
        let p = scratch("bad.cdn", b"ab\n\xc3\xa9x\xffy\n");
        let mut map = SourceMap::new();
        match map.read(&p, MAX_SOURCE_BYTES).unwrap_err() {
            ReadError::NotUtf8 { line, column, span, .. } => {
                assert_eq!((line, column), (2, 3));
                assert_eq!(map.line_col(span.file, span.start as usize), Some((2, 3)));
            }
            e => panic!("{e}"),
        }
    }
}
