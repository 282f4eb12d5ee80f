//! cli/bench_lang: the language benchmark (compiled network vs hand-written Rust).
