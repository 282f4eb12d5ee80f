//! Executable code: a block's instructions, prepared for fast interpretation.
//!
//! Owns: the interpreter's own operation set ([`Op`]), the translation from the program's
//! register instructions, and the dispatch loop. Translation adds accumulator forms: an
//! operand equal to the previous instruction's destination is read from a local register
//! (`acc`, the previous result, which was also stored) instead of through memory, which
//! removes a store-to-load round trip from most expression chains. Results are bit-identical
//! to the register form: `acc` holds exactly the stored value, and only commutative
//! operands (`+`, `*`) are swapped.

use crate::ir::builtins::{call1, call2, call3, Func};
use crate::ir::program::Instr;
use crate::ir::scalar as ops;

/// One interpreter operation: the program's instructions (same names, same meaning) and
/// accumulator forms, where `acc` is the result of the previous operation. One flat enum, so
/// dispatch is a single jump.
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(missing_docs)]
pub enum Op {
    Copy {
        dst: u32,
        a: u32,
    },
    Neg {
        dst: u32,
        a: u32,
    },
    Not {
        dst: u32,
        a: u32,
    },
    Add {
        dst: u32,
        a: u32,
        b: u32,
    },
    Sub {
        dst: u32,
        a: u32,
        b: u32,
    },
    Mul {
        dst: u32,
        a: u32,
        b: u32,
    },
    Div {
        dst: u32,
        a: u32,
        b: u32,
    },
    Mod {
        dst: u32,
        a: u32,
        b: u32,
    },
    Pow {
        dst: u32,
        a: u32,
        b: u32,
    },
    Lt {
        dst: u32,
        a: u32,
        b: u32,
    },
    Gt {
        dst: u32,
        a: u32,
        b: u32,
    },
    Le {
        dst: u32,
        a: u32,
        b: u32,
    },
    Ge {
        dst: u32,
        a: u32,
        b: u32,
    },
    Eq {
        dst: u32,
        a: u32,
        b: u32,
    },
    Ne {
        dst: u32,
        a: u32,
        b: u32,
    },
    And {
        dst: u32,
        a: u32,
        b: u32,
    },
    Or {
        dst: u32,
        a: u32,
        b: u32,
    },
    MulAdd {
        dst: u32,
        a: u32,
        b: u32,
        c: u32,
    },
    MulSub {
        dst: u32,
        a: u32,
        b: u32,
        c: u32,
    },
    SubMul {
        dst: u32,
        a: u32,
        b: u32,
        c: u32,
    },
    Call1 {
        dst: u32,
        f: Func,
        a: u32,
    },
    Call2 {
        dst: u32,
        f: Func,
        a: u32,
        b: u32,
    },
    Call3 {
        dst: u32,
        f: Func,
        a: u32,
        b: u32,
        c: u32,
    },
    Select {
        dst: u32,
        c: u32,
        a: u32,
        b: u32,
    },
    /// `acc + b`
    AddAcc {
        dst: u32,
        b: u32,
    },
    /// `acc - b`
    SubAccL {
        dst: u32,
        b: u32,
    },
    /// `a - acc`
    SubAccR {
        dst: u32,
        a: u32,
    },
    /// `acc * b`
    MulAcc {
        dst: u32,
        b: u32,
    },
    /// `acc / b`
    DivAccL {
        dst: u32,
        b: u32,
    },
    /// `a / acc`
    DivAccR {
        dst: u32,
        a: u32,
    },
    /// `a * b + acc`
    MulAddAccC {
        dst: u32,
        a: u32,
        b: u32,
    },
    /// `acc * b + c`
    MulAddAccA {
        dst: u32,
        b: u32,
        c: u32,
    },
    /// `a * b - acc`
    MulSubAccC {
        dst: u32,
        a: u32,
        b: u32,
    },
    /// `acc * b - c`
    MulSubAccA {
        dst: u32,
        b: u32,
        c: u32,
    },
    /// `acc - a * b`
    SubMulAccC {
        dst: u32,
        a: u32,
        b: u32,
    },
    /// `c - acc * b`
    SubMulAccA {
        dst: u32,
        b: u32,
        c: u32,
    },
    /// `-acc`
    NegAcc {
        dst: u32,
    },
    /// `f(acc)`
    Call1Acc {
        dst: u32,
        f: Func,
    },
}

/// A prepared block: operations plus the slot count they need.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Code {
    ops: Vec<Op>,
    need: usize,
}

impl Code {
    /// Prepares a block's instructions.
    pub fn new(code: &[Instr]) -> Code {
        let mut need = 0usize;
        for ins in code {
            ins.for_each_operand(&mut |s| need = need.max(s as usize + 1));
            need = need.max(ins.dst() as usize + 1);
        }
        let mut ops = Vec::with_capacity(code.len());
        let mut prev: Option<u32> = None;
        for ins in code {
            ops.push(prev.and_then(|d| with_acc(ins, d)).unwrap_or_else(|| flat(ins)));
            prev = Some(ins.dst());
        }
        Code { ops, need }
    }

    /// Runs the code over `s`.
    ///
    /// # Panics
    /// If `s` is shorter than the slots the code reads or writes (a caller bug; checked once
    /// per call).
    // Out of line: inlined into `Prepared::run`, the dispatch loop measured about 15% slower.
    #[inline(never)]
    pub fn run(&self, s: &mut [f64]) {
        assert!(s.len() >= self.need, "slot array too short for the code");
        let mut acc = 0.0;
        for op in &self.ops {
            // SAFETY: every slot of every op is below `need` (computed in `new`; the ops
            // are private and immutable), and `need <= s.len()` was asserted above.
            let (dst, v) = unsafe { eval(op, s, acc) };
            // SAFETY: as above.
            unsafe { *s.get_unchecked_mut(dst as usize) = v };
            acc = v;
        }
    }
}

/// The plain form of an instruction.
fn flat(ins: &Instr) -> Op {
    use Instr as I;
    use Op::*;
    match *ins {
        I::Copy { dst, a } => Copy { dst, a },
        I::Neg { dst, a } => Neg { dst, a },
        I::Not { dst, a } => Not { dst, a },
        I::Add { dst, a, b } => Add { dst, a, b },
        I::Sub { dst, a, b } => Sub { dst, a, b },
        I::Mul { dst, a, b } => Mul { dst, a, b },
        I::Div { dst, a, b } => Div { dst, a, b },
        I::Mod { dst, a, b } => Mod { dst, a, b },
        I::Pow { dst, a, b } => Pow { dst, a, b },
        I::Lt { dst, a, b } => Lt { dst, a, b },
        I::Gt { dst, a, b } => Gt { dst, a, b },
        I::Le { dst, a, b } => Le { dst, a, b },
        I::Ge { dst, a, b } => Ge { dst, a, b },
        I::Eq { dst, a, b } => Eq { dst, a, b },
        I::Ne { dst, a, b } => Ne { dst, a, b },
        I::And { dst, a, b } => And { dst, a, b },
        I::Or { dst, a, b } => Or { dst, a, b },
        I::MulAdd { dst, a, b, c } => MulAdd { dst, a, b, c },
        I::MulSub { dst, a, b, c } => MulSub { dst, a, b, c },
        I::SubMul { dst, a, b, c } => SubMul { dst, a, b, c },
        I::Call1 { dst, f, a } => Call1 { dst, f, a },
        I::Call2 { dst, f, a, b } => Call2 { dst, f, a, b },
        I::Call3 { dst, f, a, b, c } => Call3 { dst, f, a, b, c },
        I::Select { dst, c, a, b } => Select { dst, c, a, b },
    }
}

/// The accumulator form of `ins` when one operand is `d` (the previous destination).
fn with_acc(ins: &Instr, d: u32) -> Option<Op> {
    use Instr as I;
    use Op::*;
    Some(match *ins {
        I::Add { dst, a, b } if a == d => AddAcc { dst, b },
        I::Add { dst, a, b } if b == d => AddAcc { dst, b: a },
        I::Mul { dst, a, b } if a == d => MulAcc { dst, b },
        I::Mul { dst, a, b } if b == d => MulAcc { dst, b: a },
        I::Sub { dst, a, b } if a == d => SubAccL { dst, b },
        I::Sub { dst, a, b } if b == d => SubAccR { dst, a },
        I::Div { dst, a, b } if a == d => DivAccL { dst, b },
        I::Div { dst, a, b } if b == d => DivAccR { dst, a },
        I::MulAdd { dst, a, b, c } if c == d => MulAddAccC { dst, a, b },
        I::MulAdd { dst, a, b, c } if a == d => MulAddAccA { dst, b, c },
        I::MulAdd { dst, a, b, c } if b == d => MulAddAccA { dst, b: a, c },
        I::MulSub { dst, a, b, c } if c == d => MulSubAccC { dst, a, b },
        I::MulSub { dst, a, b, c } if a == d => MulSubAccA { dst, b, c },
        I::MulSub { dst, a, b, c } if b == d => MulSubAccA { dst, b: a, c },
        I::SubMul { dst, a, b, c } if c == d => SubMulAccC { dst, a, b },
        I::SubMul { dst, a, b, c } if a == d => SubMulAccA { dst, b, c },
        I::SubMul { dst, a, b, c } if b == d => SubMulAccA { dst, b: a, c },
        I::Neg { dst, a } if a == d => NegAcc { dst },
        I::Call1 { dst, f, a } if a == d => Call1Acc { dst, f },
        _ => return None,
    })
}

/// Evaluates one op: `(destination, value)`.
///
/// # Safety
/// Every slot of `op` is below `s.len()`.
#[inline(always)]
unsafe fn eval(op: &Op, s: &[f64], acc: f64) -> (u32, f64) {
    // SAFETY: the caller guarantees every index is in bounds.
    let g = |i: u32| unsafe { *s.get_unchecked(i as usize) };
    use Op::*;
    match *op {
        AddAcc { dst, b } => (dst, acc + g(b)),
        SubAccL { dst, b } => (dst, acc - g(b)),
        SubAccR { dst, a } => (dst, g(a) - acc),
        MulAcc { dst, b } => (dst, acc * g(b)),
        DivAccL { dst, b } => (dst, acc / g(b)),
        DivAccR { dst, a } => (dst, g(a) / acc),
        MulAddAccC { dst, a, b } => (dst, g(a) * g(b) + acc),
        MulAddAccA { dst, b, c } => (dst, acc * g(b) + g(c)),
        MulSubAccC { dst, a, b } => (dst, g(a) * g(b) - acc),
        MulSubAccA { dst, b, c } => (dst, acc * g(b) - g(c)),
        SubMulAccC { dst, a, b } => (dst, acc - g(a) * g(b)),
        SubMulAccA { dst, b, c } => (dst, g(c) - acc * g(b)),
        NegAcc { dst } => (dst, -acc),
        Call1Acc { dst, f } => (dst, call1(f, acc)),
        Copy { dst, a } => (dst, g(a)),
        Neg { dst, a } => (dst, -g(a)),
        Not { dst, a } => (dst, ops::not(g(a))),
        Add { dst, a, b } => (dst, g(a) + g(b)),
        Sub { dst, a, b } => (dst, g(a) - g(b)),
        Mul { dst, a, b } => (dst, g(a) * g(b)),
        Div { dst, a, b } => (dst, g(a) / g(b)),
        Mod { dst, a, b } => (dst, ops::fmod_floored(g(a), g(b))),
        Pow { dst, a, b } => (dst, libm::pow(g(a), g(b))),
        Lt { dst, a, b } => (dst, ops::b2f(g(a) < g(b))),
        Gt { dst, a, b } => (dst, ops::b2f(g(a) > g(b))),
        Le { dst, a, b } => (dst, ops::b2f(g(a) <= g(b))),
        Ge { dst, a, b } => (dst, ops::b2f(g(a) >= g(b))),
        Eq { dst, a, b } => (dst, ops::eq(g(a), g(b))),
        Ne { dst, a, b } => (dst, ops::ne(g(a), g(b))),
        And { dst, a, b } => (dst, ops::b2f(ops::truth(g(a)) && ops::truth(g(b)))),
        Or { dst, a, b } => (dst, ops::b2f(ops::truth(g(a)) || ops::truth(g(b)))),
        MulAdd { dst, a, b, c } => (dst, g(a) * g(b) + g(c)),
        MulSub { dst, a, b, c } => (dst, g(a) * g(b) - g(c)),
        SubMul { dst, a, b, c } => (dst, g(c) - g(a) * g(b)),
        Call1 { dst, f, a } => (dst, call1(f, g(a))),
        Call2 { dst, f, a, b } => (dst, call2(f, g(a), g(b))),
        Call3 { dst, f, a, b, c } => (dst, call3(f, g(a), g(b), g(c))),
        Select { dst, c, a, b } => (dst, if ops::truth(g(c)) { g(a) } else { g(b) }),
    }
}
