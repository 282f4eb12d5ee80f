//! study: parameter studies, many runs of one controller as one value.
//!
//! Owns everything `tensile sweep` and `tensile optimize` do, as a library (no command line,
//! no printing): a [`Study`] file (`file`: a scenario extended with a search space, an
//! objective, constraints, conditions and held-out conditions; located E720-E727
//! diagnostics), the space and its designs (`space`), the objective over a run's summary
//! (`objective`), running candidates under conditions on N threads (`eval`: results in run
//! order, so nothing depends on the number of jobs), the tables written and read back
//! (`results`), the sweep with its journal, resume, shards and merge (`sweep`), CMA-ES
//! (`cmaes`) and the optimisation loop with its checkpoint (`optimize`).
//!
//! E720 a study table's unknown key or wrong type, E721 a bad dimension, E722 a bad
//! condition, E723 bad sweep or optimiser settings, E724 a bad objective or constraint,
//! E725 nothing searched, E726 `--resume` into a folder of another study, E727 shards that
//! do not merge.

pub mod cmaes;
pub mod eval;
pub mod file;
pub mod objective;
pub mod optimize;
pub mod results;
pub mod space;
pub mod sweep;

pub use file::Study;
pub use optimize::{optimize, OptimizeOptions, OptimizeReport};
pub use sweep::{merge, sweep, SweepOptions, SweepReport};
