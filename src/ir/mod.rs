//! ir: the data every phase after syntax shares, at the bottom of the module order.
//!
//! Owns: the ids ([`ids`]), the resolved expression tree and its operators ([`expr`]), the
//! one table of built-in functions ([`builtins`]: name, arity, instruction, evaluation), the
//! scalar semantics of operators ([`scalar`]), the compiled program and its instruction set
//! ([`program`]) and number formatting ([`number`]). It imports nothing but `source`, so
//! syntax, model, compile, vm and integrate all read the same definitions without a cycle.
//! Nothing here builds, compiles or runs anything.

pub mod builtins;
pub mod expr;
pub mod ids;
pub mod number;
pub mod program;
pub mod scalar;

pub use builtins::Func;
pub use expr::{BinOp, Expr, UnOp};
pub use ids::{NodeId, VarId};
pub use program::{BlockOp, EventTarget, Instr, Method, Program, Slot};
