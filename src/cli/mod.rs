//! cli: the `tensile` command line (in progress).
pub mod bench;
pub mod bench_lang;
pub mod robot;

/// Runs the command line; returns the process exit code.
pub fn main() -> i32 {
    0
}
