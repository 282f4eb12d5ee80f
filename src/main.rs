//! The `tensile` binary: a thin shell over `tensile::cli`.
fn main() {
    std::process::exit(tensile::cli::main());
}
