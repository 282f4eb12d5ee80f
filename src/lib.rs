//! tensile: a Codyn-style modelling language for dynamical systems (`.cdn` networks of nodes,
//! variables, differential equations, edges and templates), integrated by RK4 and coupled step
//! by step to a rapier3d simulation of a six-strut tensegrity icosahedron.
//!
//! The pipeline, one module per phase (see ARCHITECTURE.md):
//! `syntax` (text to AST) → `model` (AST to flat [`model::network::Network`]) → `compile`
//! (network to an instruction list) → `vm` (evaluates it) → `integrate` (RK4 / Euler) →
//! `trace` (the typed trace, its CSV, plots, the replay page) → `physics` (the rapier plant)
//! → `sim` (the coupled step, the run's figures) → `session` (a run as a library value:
//! [`session::SimSpec`], [`session::Session`]) → `cli` (the command line); the language
//! phases all on `ir`, the data they share (ids, expressions, the built-in table, the
//! compiled program).
#![warn(missing_docs)]

#[cfg(feature = "cli")]
pub mod cli;
pub mod compile;
pub mod diagnostic;
pub mod integrate;
pub mod ir;
pub mod model;
pub mod physics;
pub mod session;
pub mod sim;
pub mod source;
pub mod study;
pub(crate) mod syntax;
pub mod trace;
pub(crate) mod vm;
