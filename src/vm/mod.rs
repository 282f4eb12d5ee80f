//! vm: executes compiled instruction lists over a flat `f64` slot array.
//!
//! Owns: the interpreter loop ([`run`]) and the scalar semantics of operators and built-ins
//! ([`ops`]), over blocks prepared once into [`Code`]. It knows nothing about states, stages
//! or time; `integrate` decides which block runs when. [`check`] verifies that every slot
//! index of a program is in range; no allocation, hashing or name lookup happens per run.

pub mod code;
pub mod ops;

pub use code::Code;

use crate::compile::program::{Block, Instr, Program};

/// A slot index out of range: the program does not fit its slot array.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("instruction {index} of a block uses slot {slot}, but there are only {n_slots} slots")]
pub struct BadSlot {
    /// The instruction's position.
    pub index: usize,
    /// The offending slot.
    pub slot: u32,
    /// The slot count.
    pub n_slots: u32,
}

/// Checks that every instruction of every block reads and writes slots below `n_slots`.
pub fn check(p: &Program) -> Result<(), BadSlot> {
    let n = p.layout.n_slots;
    for b in [&p.init, &p.stage, &p.post] {
        check_block(b, n)?;
    }
    Ok(())
}

fn check_block(b: &Block, n_slots: u32) -> Result<(), BadSlot> {
    for (index, ins) in b.code.iter().enumerate() {
        let mut bad = None;
        ins.for_each_operand(&mut |s| {
            if s >= n_slots {
                bad = Some(s)
            }
        });
        if ins.dst() >= n_slots {
            bad = Some(ins.dst());
        }
        if let Some(slot) = bad {
            return Err(BadSlot { index, slot, n_slots });
        }
    }
    Ok(())
}

/// Runs `code` over `s` once (prepares it first; for one-off use, not per step: a runner
/// keeps its prepared [`Code`]).
///
/// # Panics
/// If a slot of `code` is outside `s`.
pub fn run(code: &[Instr], s: &mut [f64]) {
    Code::new(code).run(s)
}
