//! physics/bench: the plant benchmark (plant vs a minimal direct rapier loop).

/// Runs the plant benchmark and returns its printable report.
pub fn plant_bench(_quick: bool) -> String {
    "plant benchmark: not implemented yet\n".to_string()
}
