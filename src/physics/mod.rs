//! physics: the tensegrity plant on rapier3d. The only module that imports rapier.
//!
//! Owns: the robot model file (`model_file` schema, `load` with `-p`/`--terrain` overrides and
//! E50x diagnostics, `validate`, `spans`, `terrain_arg`), the robot's topology and initial pose
//! (`geometry`), terrains (`terrain`), the string / motor / impedance laws (`laws`), the port
//! table (`ports`, `layout`), the rapier world (`rapier`, private) and the steppable
//! [`Plant`] (`plant`), plus the reference rapier loop the plant is benchmarked against
//! (`baseline`; the timing is the CLI's).
//!
//! Use (a controller binds each port once by name, then exchanges values by index):
//!
//! ```text
//! let mut map = SourceMap::new();
//! let model = physics::load_model(&mut map, path, &overrides, terrain)?;   // Diagnostics on error
//! let mut plant = Plant::new(&model)?;
//! let target = plant.bind("outer.target", Direction::Input)?;             // 24x1, m
//! let heights = plant.bind("outer.height", Direction::Output)?;           // 24x1, m
//! loop {
//!     let h = plant.output(heights);          // &[f64], row-major
//!     plant.write_input(target, &rest)?;      // takes effect at the next step
//!     plant.step()?;                          // one controller step (world.controller_dt)
//! }
//! ```
pub mod baseline;
pub mod geometry;
pub mod laws;
pub mod layout;
pub(crate) mod load;
pub mod model_file;
pub mod plant;
pub mod ports;
mod rapier;
pub(crate) mod spans;
pub mod terrain;
pub(crate) mod terrain_arg;
pub(crate) mod validate;

pub use load::{load_model, load_model_str};

/// The rapier3d version the plant is built on (Cargo.toml pins it; a test checks Cargo.lock).
pub const RAPIER_VERSION: &str = "0.36.1";

/// The rapier3d features enabled (its defaults and Cargo.toml's `enhanced-determinism`).
pub const RAPIER_FEATURES: &[&str] = &["dim3", "enhanced-determinism", "f32", "std"];
pub use model_file::ModelFile;
pub use plant::{Plant, PlantError, Saturation};
pub use ports::{Direction, PortError, PortId, PortInfo};
