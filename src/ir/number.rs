//! Number formatting: the two ways tensile prints an `f64`.
//!
//! Owns [`write_float`], the form of every number in a trace (shortest round-trip, `nan`,
//! `inf`), and [`format_number`], the form of build-time numbers (macro results, generated
//! names, constants in printed expressions: `3`, not `3.0`).

use std::io::Write;

/// Formats a float the way every trace does: shortest round-trip (with an exponent below
/// 1e-5 and from 1e16 on), `nan`, `inf`, `-inf`.
pub fn write_float(buf: &mut Vec<u8>, v: f64) {
    if v.is_nan() {
        buf.extend_from_slice(b"nan");
    } else if v.is_infinite() {
        buf.extend_from_slice(if v > 0.0 { b"inf" } else { b"-inf" });
    } else if v == 0.0 {
        buf.extend_from_slice(if v.is_sign_negative() { b"-0" } else { b"0" });
    } else if !(1e-5..1e16).contains(&v.abs()) {
        // Shortest round-trip digits with an exponent, so a tiny or huge value stays short.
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
