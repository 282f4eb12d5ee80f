//! cli/bench: `tensile bench`, dispatching to the language and plant benchmarks.
