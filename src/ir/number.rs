//! Number formatting: the two ways tensile prints an `f64`.
//!
//! Owns [`write_float`], the form of every number in a trace (shortest round-trip, `nan`,
//! `inf`), and [`format_number`], the form of build-time numbers (macro results, generated
//! names, constants in printed expressions: `3`, not `3.0`).

use std::io::Write;

/// Formats a float the way every trace does: shortest round-trip (with an exponent below
/// 1e-5 and from 1e16 on), `nan`, `inf`, `-inf`. The digits come from `ryu` (several times
/// faster than `std`'s formatting machinery); the text is exactly `std`'s `{v}` inside that
/// range and `{v:e}` outside it (a test compares them over random bit patterns).
pub fn write_float(buf: &mut Vec<u8>, v: f64) {
    if v.is_nan() {
        buf.extend_from_slice(b"nan");
    } else if v.is_infinite() {
        buf.extend_from_slice(if v > 0.0 { b"inf" } else { b"-inf" });
    } else if v == 0.0 {
        buf.extend_from_slice(if v.is_sign_negative() { b"-0" } else { b"0" });
    } else if v.fract() == 0.0 && v.abs() < 1e15 {
        // A whole number: its digits, as std prints it.
        let mut digits = itoa::Buffer::new();
        buf.extend_from_slice(digits.format(v as i64).as_bytes());
    } else if may_tie(v) {
        // Two shortest forms may be equally near (an exact decimal one digit longer, ending
        // in 5): ryu and std break the tie differently, so take std's.
        write_float_std(buf, v);
    } else {
        let mut digits = ryu::Buffer::new();
        let text = digits.format_finite(v).as_bytes();
        // ryu writes plain decimals exactly for 1e-5 <= |v| < 1e16 (integers as `12.0`) and
        // `d.ddde±x` outside, the same split as ours.
        match text.strip_suffix(b".0") {
            Some(int) => buf.extend_from_slice(int),
            None => buf.extend_from_slice(text),
        }
    }
}

/// Whether `v`'s exact decimal expansion is short enough (at most 18 significant digits)
/// that two shortest round-trip forms could be equally near it. Conservative: it may say
/// yes when there is no tie, never no when there is one.
fn may_tie(v: f64) -> bool {
    let bits = v.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i64;
    let k = if biased == 0 { -1022 } else { biased - 1023 };
    let significand = (bits & ((1 << 52) - 1)) | if biased == 0 { 0 } else { 1 << 52 };
    let frac_bits = 52 - k - significand.trailing_zeros() as i64;
    // Leading zeros after the point are not significant: at most -k·log10(2) + 1 of them.
    let leading = if k < 0 { (-k as f64 * std::f64::consts::LOG10_2) as i64 + 1 } else { 0 };
    frac_bits <= 19 + leading
}

/// The reference form of [`write_float`]: `std`'s formatting (slower; for tests).
pub fn write_float_std(buf: &mut Vec<u8>, v: f64) {
    if !v.is_finite() || v == 0.0 {
        write_float(buf, v);
    } else if !(1e-5..1e16).contains(&v.abs()) {
        let _ = write!(buf, "{v:e}");
    } else {
        let _ = write!(buf, "{v}");
    }
}

/// Formats a build-time number: `3` not `3.0`, otherwise shortest round-trip.
pub fn format_number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn both(v: f64) -> (String, String) {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        write_float(&mut a, v);
        write_float_std(&mut b, v);
        (String::from_utf8(a).unwrap(), String::from_utf8(b).unwrap())
    }

    #[test]
    fn fast_writer_matches_std_formatting() {
        let edges = [
            1.0,
            -1.0,
            0.1,
            1e-5,
            9.999999999999999e-6,
            1e16,
            9999999999999998.0,
            1e15,
            123456.0,
            0.5,
            1e300,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            2.5e-7,
            1.25e20,
            100.0,
            1e-4,
            0.30000000000000004,
        ];
        for v in edges.iter().flat_map(|&v| [v, -v]) {
            let (fast, reference) = both(v);
            assert_eq!(fast, reference, "{v:e}");
        }
        // Random bit patterns (every exponent) and random values in the traces' usual range.
        let mut x = 0x9E37_79B9_7F4A_7C15_u64;
        for i in 0..400_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = if i % 2 == 0 { f64::from_bits(x) } else { (x >> 11) as f64 / (1u64 << 53) as f64 * 100.0 - 50.0 };
            // Every other value has its low bits cleared, to reach the short exact expansions
            // where two shortest forms tie.
            let v = if i % 4 == 1 { f64::from_bits(x & !((1 << (x % 50)) - 1)) } else { v };
            let (fast, reference) = both(v);
            assert_eq!(fast, reference, "bits {:#x}", v.to_bits());
            if v.is_finite() {
                assert_eq!(fast.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{fast} does not round-trip");
            }
        }
    }
}
