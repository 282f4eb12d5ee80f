//! physics: the tensegrity plant on rapier3d. The only module that imports rapier.
//!
//! Owns: the robot model file (`model_file`, `load`, `validate`, `spans`, `terrain_arg`), the
//! robot's topology and pose (`geometry`), terrains (`terrain`), the string / motor laws
//! (`laws`), the port table (`ports`, `layout`), the rapier world (`rapier`) and the steppable
//! [`Plant`] (`plant`), plus the plant benchmark (`bench`).
//!
//! Use: [`load_model`] a file (with `-p` overrides and a `--terrain` spec) into a validated
//! [`ModelFile`], build a [`Plant`], bind ports by name, then `write_input` / `step` /
//! `output` by index each controller step.
pub mod bench;
pub mod geometry;
pub mod laws;
pub mod layout;
pub mod load;
pub mod model_file;
pub mod plant;
pub mod ports;
mod rapier;
pub mod spans;
pub mod terrain;
pub mod terrain_arg;
pub mod validate;

pub use load::{load_model, load_model_str};
pub use model_file::ModelFile;
pub use plant::{Plant, PlantError};
pub use ports::{Direction, PortError, PortId, PortInfo};
