//! vm: executes compiled instruction lists over a flat `f64` slot array.
//!
//! Owns: the interpreter loop ([`Prepared`], [`Code`]), the JIT ([`jit`], the `jit` feature:
//! the same lists as native code, bit-identical), the choice between them ([`Engine`],
//! [`Executable`]: every block of a program prepared for one engine) and the whole-matrix
//! kernels ([`linalg`]); the scalar semantics of operators and built-ins it executes are
//! `ir::scalar` and `ir::builtins`. A block with matrix operations is split into segments
//! at its calls ([`segments`]). It
//! knows nothing about states, stages or time; `integrate` decides which block runs when.
//! [`check`] verifies that every slot index of a program is in range; no allocation, hashing
//! or name lookup happens per run (nalgebra's `pinv`/`qr` decompositions excepted).

pub mod code;
pub mod exec;
#[cfg(feature = "jit")]
pub mod jit;
pub mod linalg;

pub use code::Code;
pub use exec::{Engine, Executable};

use crate::ir::program::{Block, Instr, MatCode, Program};
use linalg::{MatError, MatScratch};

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

/// Checks that every instruction of every block, and every table entry, reads and writes
/// slots below `n_slots`, and that block calls name existing matrix operations.
pub fn check(p: &Program) -> Result<(), BadSlot> {
    let n = p.layout.n_slots;
    let blocks = [&p.init, &p.stage, &p.post, &p.probe].into_iter().chain(p.events.iter().map(|e| &e.fire));
    for b in blocks {
        check_block(b, n, p.mats.len())?;
    }
    let bad = |slot: u32| BadSlot { index: usize::MAX, slot, n_slots: n };
    let mut spans: Vec<(u32, u32)> = Vec::new();
    for m in &p.mats {
        spans.extend(m.args.iter().map(|&(s, r, c)| (s, r * c)));
        spans.push((m.out, m.rows * m.cols));
        if m.args.is_empty() {
            return Err(bad(m.out));
        }
    }
    for e in &p.events {
        spans.extend([(e.cond, 1), (e.dist, 1)]);
        spans.extend(e.sets.iter().flat_map(|&(a, b)| [(a, 1), (b, 1)]));
    }
    spans.extend(p.delays.iter().flat_map(|d| [(d.value, 1), (d.record, 1)]));
    spans.extend(p.inputs.iter().map(|i| (i.base, i.columns.len() as u32)));
    spans.extend(p.gates.iter().map(|g| (g.slot, 1)));
    let l = &p.layout;
    spans.extend([(l.states, 2 * l.n_states), (l.rands, l.n_rands), (l.consts, l.const_values.len() as u32)]);
    match spans.into_iter().find(|&(s, len)| s as u64 + len as u64 > n as u64) {
        Some((s, _)) => Err(bad(s)),
        None => Ok(()),
    }
}

fn check_block(b: &Block, n_slots: u32, n_mats: usize) -> Result<(), BadSlot> {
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
    let mut last = 0;
    for &(at, m) in &b.calls {
        if at < last || at as usize > b.code.len() || m as usize >= n_mats {
            return Err(BadSlot { index: at as usize, slot: m, n_slots });
        }
        last = at;
    }
    Ok(())
}

/// A block's code segments, split at its matrix calls: each segment with the matrix
/// operation that runs after it (the last one has none).
pub fn segments(b: &Block) -> Vec<(&[Instr], Option<u32>)> {
    let mut parts = Vec::with_capacity(b.calls.len() + 1);
    let mut from = 0usize;
    for &(at, m) in &b.calls {
        let at = (at as usize).clamp(from, b.code.len());
        parts.push((&b.code[from..at], Some(m)));
        from = at;
    }
    parts.push((&b.code[from..], None));
    parts
}

/// A prepared code segment: interpreted, or native.
#[derive(Clone, Debug)]
enum Segment {
    Vm(Code),
    #[cfg(feature = "jit")]
    Native(Option<jit::NativeFn>),
}

impl Segment {
    #[inline]
    fn run(&self, s: &mut [f64]) {
        match self {
            Segment::Vm(code) => code.run(s),
            #[cfg(feature = "jit")]
            Segment::Native(Some(f)) => f.run(s),
            #[cfg(feature = "jit")]
            Segment::Native(None) => {}
        }
    }
}

/// A block prepared for running: code segments, each followed by an optional matrix
/// operation.
#[derive(Clone, Debug, Default)]
pub struct Prepared {
    parts: Vec<(Segment, Option<u32>)>,
}

impl Prepared {
    /// Splits `b` at its calls and prepares each segment for the interpreter.
    pub fn new(b: &Block) -> Prepared {
        Prepared { parts: segments(b).into_iter().map(|(code, m)| (Segment::Vm(Code::new(code)), m)).collect() }
    }

    /// The block's segments as native functions (in the order of [`segments`]), each
    /// followed by its matrix call.
    #[cfg(feature = "jit")]
    fn native(b: &Block, fns: impl Iterator<Item = Option<jit::NativeFn>>) -> Prepared {
        Prepared { parts: fns.zip(segments(b)).map(|(f, (_, m))| (Segment::Native(f), m)).collect() }
    }

    /// Runs the block; on a failed matrix operation, stops and returns its index.
    ///
    /// # Panics
    /// If `s` is shorter than a segment needs, or `mats`/`scratch` lack a called operation
    /// (caller bugs; `vm::check` rules them out for a checked program).
    #[inline]
    pub fn run(&self, s: &mut [f64], mats: &[MatCode], scratch: &mut [MatScratch]) -> Result<(), (u32, MatError)> {
        for (code, call) in &self.parts {
            code.run(s);
            if let Some(m) = *call {
                let mu = m as usize;
                linalg::apply(&mats[mu], s, &mut scratch[mu]).map_err(|e| (m, e))?;
            }
        }
        Ok(())
    }
}
