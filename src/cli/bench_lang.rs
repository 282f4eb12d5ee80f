//! cli/bench_lang: the language benchmark (compiled network vs hand-written Rust).

/// Runs the language benchmark and returns its printable report.
pub fn lang_bench(_quick: bool) -> String {
    "language benchmark: not implemented yet\n".to_string()
}
