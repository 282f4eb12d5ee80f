//! ir: the data the language phases share, at the bottom of the module order.
//!
//! Owns: the ids ([`ids`]), the resolved expression DAG and its operators ([`expr`]), its memoised walks ([`dag`]), the
//! one table of built-in functions ([`builtins`]: name, arity, instruction, evaluation), the
//! scalar semantics of operators ([`scalar`]), the compiled program and its instruction set
//! ([`program`]), number formatting ([`number`]) and stack room for the recursive walks over
//! deep trees ([`stack`]). Of the crate it imports only `source`, so syntax, model, compile,
//! vm and integrate all read the same definitions without a cycle. Nothing here builds,
//! compiles or runs a network.

pub mod builtins;
pub mod dag;
pub mod expr;
pub mod ids;
pub mod number;
pub mod program;
pub mod scalar;
pub mod stack;

pub use builtins::Func;
pub use expr::{BinOp, Expr, Term, UnOp};
pub use ids::{NodeId, VarId};
pub use program::{BlockOp, EventTarget, Instr, Method, Program, Slot};
