//! syntax/text: a source file's bytes to text, with the place of the first byte that is not
//! UTF-8 (E106).
//!
//! Owns [`utf8_error_location`] (1-based line and column, in characters, of the first invalid
//! byte) and [`decode_source`], which adds a file's text to the [`SourceMap`] and, when the
//! bytes are not UTF-8, adds them with the bad bytes replaced (U+FFFD) so the diagnostic can
//! show the line, and returns E106 located at the first bad byte.

use crate::diagnostic::Diagnostic;
use crate::source::{FileId, SourceMap, Span};
use std::path::Path;

/// Line and column (1-based; the column counts characters) of the first byte of `bytes` that
/// is not valid UTF-8, or None when all of it is.
pub fn utf8_error_location(bytes: &[u8]) -> Option<(usize, usize)> {
    let at = std::str::from_utf8(bytes).err()?.valid_up_to();
    let prefix = std::str::from_utf8(&bytes[..at]).expect("valid up to here");
    let line_start = prefix.rfind('\n').map_or(0, |i| i + 1);
    let line = prefix.matches('\n').count() + 1;
    Some((line, prefix[line_start..].chars().count() + 1))
}

/// Adds a file's bytes to `map` under `name`. When they are not UTF-8 the file is added with
/// the bad bytes replaced and the error is E106 at the first bad byte (the valid prefix is the
/// same text, so the place is exact); the id is returned either way.
#[allow(dead_code)] // until `model` reads its files through it
pub fn decode_source(
    map: &mut SourceMap,
    name: impl Into<String>,
    path: &Path,
    bytes: Vec<u8>,
) -> (FileId, Option<Diagnostic>) {
    match String::from_utf8(bytes) {
        Ok(text) => (map.add(name, path, text), None),
        Err(e) => {
            let at = e.utf8_error().valid_up_to();
            let bad = e.utf8_error().error_len().unwrap_or(e.as_bytes().len() - at);
            let shown: Vec<String> = e.as_bytes()[at..at + bad].iter().map(|b| format!("0x{b:02x}")).collect();
            let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
            let id = map.add(name, path, text);
            // U+FFFD is 3 bytes in the lossy text; underline that one character.
            let span = Span::new(id, at, at + '\u{FFFD}'.len_utf8());
            let d = Diagnostic::error("E106", "the file is not UTF-8 text", span)
                .label(format!("byte {} is not UTF-8", shown.join(" ")))
                .hint("save the file as UTF-8 (tensile reads `.cdn` files as UTF-8 only)");
            (id, Some(d))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_bad_byte_is_located() {
        assert_eq!(utf8_error_location(b"node a {}\n"), None);
        assert_eq!(utf8_error_location(b"\xff"), Some((1, 1)));
        assert_eq!(utf8_error_location(b"ab\ncd\xc3\x28"), Some((2, 3)));
        // Characters, not bytes: `φ` is one column.
        assert_eq!(
            utf8_error_location("x\nφ = ".as_bytes().iter().copied().chain([0x80]).collect::<Vec<_>>().as_slice()),
            Some((2, 5))
        );
        // A multi-byte character cut at the end of the file.
        assert_eq!(utf8_error_location(b"a\n\xe2\x82"), Some((2, 1)));
    }

    #[test]
    fn decoding_reports_e106_at_the_place() {
        let mut map = SourceMap::new();
        let (id, d) = decode_source(&mut map, "bad.cdn", Path::new("bad.cdn"), b"node a {\n  x = 1\xff\n}\n".to_vec());
        let d = d.expect("an error");
        assert_eq!(d.code, "E106");
        assert_eq!(map.location(d.span()), "bad.cdn:2:8");
        assert!(d.labels[0].message.contains("0xff"), "{:?}", d.labels);
        assert!(map.file(id).unwrap().text.contains('\u{FFFD}'));
        let (_, ok) = decode_source(&mut map, "good.cdn", Path::new("good.cdn"), b"node a {}\n".to_vec());
        assert!(ok.is_none());
    }
}
