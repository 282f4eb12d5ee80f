//! vm: executes compiled instruction lists over a flat `f64` slot array.
//!
//! Owns: the interpreter loop ([`run`]) and the scalar semantics of operators and built-ins
//! ([`ops`]). It knows nothing about states, stages or time; `integrate` decides which block
//! runs when. [`check`] verifies once that every slot index of a program is in range, so the
//! loop never fails at run time; no allocation, hashing or name lookup happens here.

pub mod ops;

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

/// Runs `code` over `s`, bounds-checked: an out-of-range slot panics, so callers that take
/// programs from elsewhere [`check`] them first.
#[inline]
pub fn run(code: &[Instr], s: &mut [f64]) {
    for ins in code {
        exec_checked(ins, s);
    }
}

/// Runs `code` over `s` without bounds checks.
///
/// # Safety
/// Every slot read or written by `code` must be below `s.len()` (as [`check`] verifies
/// for a program against `layout.n_slots`).
#[inline]
pub unsafe fn run_unchecked(code: &[Instr], s: &mut [f64]) {
    for ins in code {
        // SAFETY: forwarded from the caller's contract.
        unsafe { exec_unchecked(ins, s) }
    }
}

macro_rules! exec_fn {
    ($(#[$m:meta])* $name:ident, $($unsafety:ident)?, |$s:ident, $i:ident| $get:expr, |$s2:ident, $j:ident, $val:ident| $set:expr) => {
        $(#[$m])*
        #[inline(always)]
        #[allow(unused_unsafe)]
        $($unsafety)? fn $name(ins: &Instr, s: &mut [f64]) {
            use Instr::*;
            macro_rules! g {
                ($x:expr) => {{
                    let $s: &[f64] = &*s;
                    let $i = $x as usize;
                    $get
                }};
            }
            macro_rules! put {
                ($x:expr, $v:expr) => {{
                    let $val: f64 = $v;
                    let $s2: &mut [f64] = &mut *s;
                    let $j = $x as usize;
                    $set
                }};
            }
            match *ins {
                Copy { dst, a } => put!(dst, g!(a)),
                Neg { dst, a } => put!(dst, -g!(a)),
                Not { dst, a } => put!(dst, ops::not(g!(a))),
                Add { dst, a, b } => put!(dst, g!(a) + g!(b)),
                Sub { dst, a, b } => put!(dst, g!(a) - g!(b)),
                Mul { dst, a, b } => put!(dst, g!(a) * g!(b)),
                Div { dst, a, b } => put!(dst, g!(a) / g!(b)),
                Mod { dst, a, b } => put!(dst, ops::fmod_floored(g!(a), g!(b))),
                Pow { dst, a, b } => put!(dst, libm::pow(g!(a), g!(b))),
                Lt { dst, a, b } => put!(dst, ops::b2f(g!(a) < g!(b))),
                Gt { dst, a, b } => put!(dst, ops::b2f(g!(a) > g!(b))),
                Le { dst, a, b } => put!(dst, ops::b2f(g!(a) <= g!(b))),
                Ge { dst, a, b } => put!(dst, ops::b2f(g!(a) >= g!(b))),
                Eq { dst, a, b } => put!(dst, ops::eq(g!(a), g!(b))),
                Ne { dst, a, b } => put!(dst, ops::ne(g!(a), g!(b))),
                And { dst, a, b } => put!(dst, ops::b2f(ops::truth(g!(a)) && ops::truth(g!(b)))),
                Or { dst, a, b } => put!(dst, ops::b2f(ops::truth(g!(a)) || ops::truth(g!(b)))),
                MulAdd { dst, a, b, c } => put!(dst, { let p = g!(a) * g!(b); p + g!(c) }),
                MulSub { dst, a, b, c } => put!(dst, { let p = g!(a) * g!(b); p - g!(c) }),
                SubMul { dst, a, b, c } => put!(dst, { let p = g!(a) * g!(b); g!(c) - p }),
                Call1 { dst, f, a } => put!(dst, ops::call1(f, g!(a))),
                Call2 { dst, f, a, b } => put!(dst, ops::call2(f, g!(a), g!(b))),
                Call3 { dst, f, a, b, c } => put!(dst, ops::call3(f, g!(a), g!(b), g!(c))),
                Select { dst, c, a, b } => put!(dst, if ops::truth(g!(c)) { g!(a) } else { g!(b) }),
            }
        }
    };
}

exec_fn!(exec_checked, , |s, i| s[i], |s, i, v| s[i] = v);
exec_fn!(
    /// # Safety
    /// Every slot of `ins` is below `s.len()`.
    exec_unchecked, unsafe,
    |s, i| unsafe { *s.get_unchecked(i) },
    |s, i, v| unsafe { *s.get_unchecked_mut(i) = v }
);
