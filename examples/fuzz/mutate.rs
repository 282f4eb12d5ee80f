//! fuzz/mutate: the mutations of a file's bytes.
//!
//! Byte flips, line deletion, duplication and swaps, splices of lines and tokens from other
//! corpus files, and insertions of nasty tokens: huge and special numbers (`1e308`, `nan`,
//! `inf`, `-0`), deep nesting, long generators, unbalanced quotes and braces, `@`/`$(`
//! fragments, invalid UTF-8, NUL bytes and very long lines.

use super::rng::Rng;

/// Nasty tokens, inserted at a token boundary.
const TOKENS: &[&str] = &[
    "1e308",
    "-1e308",
    "1e309",
    "1e-308",
    "5e-324",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "-0",
    "0",
    "-1",
    "0.0",
    "18446744073709551616",
    "9223372036854775807",
    "-9223372036854775808",
    "99999999999999999999999",
    "0x1f",
    "1_000",
    "1e",
    ".",
    "..",
    "1..2",
    "{1:100000}",
    "{1:1000000}",
    "{0:0}",
    "{5:1}",
    "{1:2:}",
    "{a,b,c}",
    "{1:3}{1:3}{1:3}",
    "@",
    "@@",
    "@1",
    "@{",
    "@[",
    "@(",
    "$(",
    "$(1/0)",
    "$(1e308*10)",
    "$()",
    "$$",
    "$(@1)",
    "\"",
    "'",
    "\"\"",
    "\"\\",
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    "{}",
    "()",
    "[]",
    "[[",
    "]]",
    ";",
    ",",
    ":",
    "::",
    "=",
    "==",
    "?=",
    "+=",
    "<=",
    "'",
    "''",
    "^",
    "^^",
    "**",
    "|",
    "||",
    "| in",
    "| out",
    "| once",
    "#",
    "##",
    "## x = 1",
    "//",
    "/*",
    "*/",
    "\\",
    "\n",
    "\r\n",
    "\r",
    "\t",
    "\u{feff}",
    "\u{202e}",
    "φ",
    "μ",
    "∞",
    "💥",
    "x'",
    "x''",
    "'''",
    "t",
    "dt",
    "rand()",
    "delayed(x, 1e308)",
    "integrator { method = \"euler\" }",
    "node n { x = 1 }",
    "edge from a to b {}",
    "include \"x.cdn\"",
    "include \"/dev/zero\"",
    "include \"../../../../../etc/passwd\"",
    "import \"/dev/null\"",
    "defines { n = 1e308 }",
    "defines { n = 100000 }",
    "templates {}",
    "polynomial p { piece = [1,2] in 0:1 }",
    "function f(x) = f(x)",
    "interface {}",
    "layout {}",
    "event e to s when t > 1 { }",
    "state",
    ":=",
    "true",
    "false",
    "[1, 2; 3]",
    "[1,2;3,4]^-1",
    "inv([0,0;0,0])",
    "zeros(100000,100000)",
    "ones(1e9, 1)",
    "eye(65536)",
    "matrix",
    "a.b.c.d.e.f",
    "*",
    "**.*",
    "|>",
    "%",
    "!",
    "~",
];

/// Bytes that are not valid UTF-8 or are control characters.
const BAD_BYTES: &[&[u8]] = &[
    b"\xff",
    b"\xfe",
    b"\xc3\x28",
    b"\x80",
    b"\xe2\x82",
    b"\xf0\x9f\x92",
    b"\xed\xa0\x80",
    b"\xc0\xaf",
    b"\x00",
    b"\x00\x00\x00",
    b"\x1b[31m",
    b"\x7f",
    b"\x0c",
    b"\x0b",
];

/// Interesting single bytes for replacements.
const BYTES: &[u8] = b"\"'{}()[]@$:;,.=+-*/^|#\n\r\t \x00\xff\xc3\\e0123456789";

fn line_ranges(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, &c) in b.iter().enumerate() {
        if c == b'\n' {
            out.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < b.len() {
        out.push((start, b.len()));
    }
    out
}

/// A random position at a token boundary (after a space, a bracket or a line end), else anywhere.
fn boundary(rng: &mut Rng, b: &[u8]) -> usize {
    if b.is_empty() {
        return 0;
    }
    for _ in 0..8 {
        let i = rng.below(b.len() + 1);
        if i == 0 || i == b.len() || matches!(b[i - 1], b' ' | b'\n' | b'(' | b'{' | b'[' | b',' | b'=' | b'\t') {
            return i;
        }
    }
    rng.below(b.len() + 1)
}

/// A random line of a random donor.
fn donor_line<'a>(rng: &mut Rng, donors: &'a [&'a [u8]]) -> &'a [u8] {
    if donors.is_empty() {
        return b"";
    }
    let d = donors[rng.below(donors.len())];
    let lines = line_ranges(d);
    if lines.is_empty() {
        return b"";
    }
    let (a, z) = lines[rng.below(lines.len())];
    &d[a..z]
}

/// A random whitespace-separated token of a random donor.
fn donor_token<'a>(rng: &mut Rng, donors: &'a [&'a [u8]]) -> &'a [u8] {
    let line = donor_line(rng, donors);
    let toks: Vec<&[u8]> = line.split(|c| c.is_ascii_whitespace()).filter(|t| !t.is_empty()).collect();
    if toks.is_empty() {
        line
    } else {
        toks[rng.below(toks.len())]
    }
}

/// Replaces a random number (a run of digits, dots, `e` and signs) by a nasty one.
fn replace_number(rng: &mut Rng, b: &mut Vec<u8>) -> bool {
    let starts: Vec<usize> =
        (0..b.len()).filter(|&i| b[i].is_ascii_digit() && (i == 0 || !b[i - 1].is_ascii_alphanumeric())).collect();
    if starts.is_empty() {
        return false;
    }
    let s = *rng.pick(&starts);
    let mut e = s;
    while e < b.len() && (b[e].is_ascii_digit() || matches!(b[e], b'.' | b'e' | b'E' | b'_')) {
        e += 1;
    }
    let nums = [
        "1e308",
        "-1e308",
        "nan",
        "inf",
        "-inf",
        "-0",
        "0",
        "1e-320",
        "1e999",
        "18446744073709551616",
        "4294967297",
        "-1",
        "100000",
        "1000000000",
        "0.0000001",
        "2147483648",
        "65536",
        "1e16",
        "3.5",
        "NaN",
    ];
    let n = rng.pick(&nums).as_bytes().to_vec();
    b.splice(s..e, n);
    true
}

/// Applies one random mutation.
pub fn mutate_once(rng: &mut Rng, b: &mut Vec<u8>, donors: &[&[u8]]) {
    let lines = line_ranges(b);
    match rng.below(20) {
        0 if !b.is_empty() => {
            let i = rng.below(b.len());
            b[i] ^= 1 << rng.below(8);
        }
        1 if !b.is_empty() => {
            let i = rng.below(b.len());
            b[i] = *rng.pick(BYTES);
        }
        2 | 3 if !lines.is_empty() => {
            let (a, z) = lines[rng.below(lines.len())];
            b.drain(a..z);
        }
        4 if !lines.is_empty() => {
            let (a, z) = lines[rng.below(lines.len())];
            let line = b[a..z].to_vec();
            // At most about 4 MB of copies.
            let cap = ((4usize << 20) / line.len().max(1)).max(1);
            let times = (*rng.pick(&[1usize, 1, 2, 3, 10, 200, 2000])).min(cap);
            let mut ins = Vec::new();
            for _ in 0..times {
                ins.extend_from_slice(&line);
                if !line.ends_with(b"\n") {
                    ins.push(b'\n');
                }
            }
            b.splice(z..z, ins);
        }
        5 if lines.len() > 1 => {
            let (i, j) = (rng.below(lines.len()), rng.below(lines.len()));
            let (i, j) = (i.min(j), i.max(j));
            if i != j {
                let (li, lj) = (lines[i], lines[j]);
                let (x, y) = (b[li.0..li.1].to_vec(), b[lj.0..lj.1].to_vec());
                b.splice(lj.0..lj.1, x);
                b.splice(li.0..li.1, y);
            }
        }
        6..=8 => {
            let at = boundary(rng, b);
            let t = rng.pick(TOKENS).as_bytes().to_vec();
            let mut ins = t;
            if rng.chance(0.5) {
                ins.push(b' ');
            }
            b.splice(at..at, ins);
        }
        9 | 10 => {
            let at = if lines.is_empty() { 0 } else { lines[rng.below(lines.len())].0 };
            let mut l = donor_line(rng, donors).to_vec();
            if !l.ends_with(b"\n") {
                l.push(b'\n');
            }
            b.splice(at..at, l);
        }
        11 => {
            let at = boundary(rng, b);
            let t = donor_token(rng, donors).to_vec();
            b.splice(at..at, t);
        }
        12 => {
            if !replace_number(rng, b) {
                let at = boundary(rng, b);
                b.splice(at..at, b"1e308".iter().copied());
            }
        }
        13 if !b.is_empty() => {
            let at = rng.below(b.len());
            b.truncate(at);
        }
        14 if !b.is_empty() => {
            let a = rng.below(b.len());
            let z = (a + 1 + rng.below(64)).min(b.len());
            b.drain(a..z);
        }
        15 => {
            let depth = *rng.pick(&[50usize, 199, 200, 201, 300, 1000, 20000]);
            let (o, c) = *rng.pick(&[("(", ")"), ("{", "}"), ("[", "]"), ("-(", ")"), ("f(", ")")]);
            let closed = rng.chance(0.7);
            let mut ins = o.repeat(depth);
            ins.push('1');
            if closed {
                ins.push_str(&c.repeat(depth));
            }
            let at = boundary(rng, b);
            b.splice(at..at, ins.into_bytes());
        }
        16 => {
            let (unit, n) = *rng.pick(&[
                ("a", 100_000usize),
                ("1+", 30_000),
                ("x ", 50_000),
                ("1^", 5_000),
                ("-", 10_000),
                ("9", 5000),
            ]);
            let mut ins = unit.repeat(n);
            if unit.ends_with('+') || unit.ends_with('^') {
                ins.push('1');
            }
            let at = boundary(rng, b);
            b.splice(at..at, ins.into_bytes());
        }
        17 => {
            let at = rng.below(b.len() + 1);
            let bad = rng.pick(BAD_BYTES).to_vec();
            b.splice(at..at, bad);
        }
        18 => {
            let at = boundary(rng, b);
            let q = *rng.pick(&["\"", "\"unclosed", "{", "}", "(", ")", "$(", "@{", "'"]);
            b.splice(at..at, q.bytes());
        }
        _ => {
            let at = boundary(rng, b);
            let g = *rng.pick(&[
                "{1:100000}",
                "{1:2000}",
                "{a,b}{1:300}{1:300}",
                "{1:1e308}",
                "{1:-1}",
                "{-5:5}",
                "{1:3:100000}",
                "{0:0.5:1}",
                "{1:nan}",
            ]);
            b.splice(at..at, g.bytes());
        }
    }
}

/// Applies one to four mutations.
pub fn mutate(rng: &mut Rng, b: &mut Vec<u8>, donors: &[&[u8]]) {
    let n = 1 + rng.below(4);
    for _ in 0..n {
        mutate_once(rng, b, donors);
    }
    // Keep a case's files bounded (the long-line mutations can stack).
    b.truncate(4 << 20);
}
