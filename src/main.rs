//! The `tensile` binary: a thin shell over `tensile::cli`.
//!
//! It runs on the ordinary main thread: the library grows its own stack where it recurses
//! over deep expression trees (`ir::stack`).

fn main() {
    std::process::exit(tensile::cli::main());
}
