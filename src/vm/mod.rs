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

/// Runs `code` over `s`. Indexing is bounds-checked (an out-of-range slot panics), so callers
/// [`check`] the program against the slot count once, up front.
#[inline]
pub fn run(code: &[Instr], s: &mut [f64]) {
    for ins in code {
        exec(ins, s);
    }
}

#[inline(always)]
fn exec(ins: &Instr, s: &mut [f64]) {
    use Instr::*;
    macro_rules! bin {
        ($dst:expr, $a:expr, $b:expr, |$x:ident, $y:ident| $e:expr) => {{
            let $x = s[$a as usize];
            let $y = s[$b as usize];
            s[$dst as usize] = $e;
        }};
    }
    match *ins {
        Copy { dst, a } => s[dst as usize] = s[a as usize],
        Neg { dst, a } => s[dst as usize] = -s[a as usize],
        Not { dst, a } => s[dst as usize] = ops::not(s[a as usize]),
        Add { dst, a, b } => bin!(dst, a, b, |x, y| x + y),
        Sub { dst, a, b } => bin!(dst, a, b, |x, y| x - y),
        Mul { dst, a, b } => bin!(dst, a, b, |x, y| x * y),
        Div { dst, a, b } => bin!(dst, a, b, |x, y| x / y),
        Mod { dst, a, b } => bin!(dst, a, b, |x, y| ops::fmod_floored(x, y)),
        Pow { dst, a, b } => bin!(dst, a, b, |x, y| libm::pow(x, y)),
        Lt { dst, a, b } => bin!(dst, a, b, |x, y| ops::b2f(x < y)),
        Gt { dst, a, b } => bin!(dst, a, b, |x, y| ops::b2f(x > y)),
        Le { dst, a, b } => bin!(dst, a, b, |x, y| ops::b2f(x <= y)),
        Ge { dst, a, b } => bin!(dst, a, b, |x, y| ops::b2f(x >= y)),
        Eq { dst, a, b } => bin!(dst, a, b, |x, y| ops::eq(x, y)),
        Ne { dst, a, b } => bin!(dst, a, b, |x, y| ops::ne(x, y)),
        And { dst, a, b } => bin!(dst, a, b, |x, y| ops::b2f(ops::truth(x) && ops::truth(y))),
        Or { dst, a, b } => bin!(dst, a, b, |x, y| ops::b2f(ops::truth(x) || ops::truth(y))),
        MulAdd { dst, a, b, c } => {
            let p = s[a as usize] * s[b as usize];
            s[dst as usize] = p + s[c as usize];
        }
        MulSub { dst, a, b, c } => {
            let p = s[a as usize] * s[b as usize];
            s[dst as usize] = p - s[c as usize];
        }
        SubMul { dst, a, b, c } => {
            let p = s[a as usize] * s[b as usize];
            s[dst as usize] = s[c as usize] - p;
        }
        Call1 { dst, f, a } => s[dst as usize] = ops::call1(f, s[a as usize]),
        Call2 { dst, f, a, b } => bin!(dst, a, b, |x, y| ops::call2(f, x, y)),
        Call3 { dst, f, a, b, c } => {
            let v = ops::call3(f, s[a as usize], s[b as usize], s[c as usize]);
            s[dst as usize] = v;
        }
        Select { dst, c, a, b } => {
            let v = if ops::truth(s[c as usize]) { s[a as usize] } else { s[b as usize] };
            s[dst as usize] = v;
        }
    }
}
