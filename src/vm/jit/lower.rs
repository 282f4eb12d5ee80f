//! vm/jit/lower: one code segment to a Cranelift function `fn(slots: *mut f64)`.
//!
//! Owns: the translation of every [`Instr`] to Cranelift IR with the interpreter's meaning
//! (`vm/code.rs`, `ir::scalar`): the same f64 operations in the same order, `MulAdd`,
//! `MulSub` and `SubMul` as a multiply then an add (two roundings, never a fused
//! multiply-add), comparisons, truth tests and selects as compares and selects, and calls to
//! [`super::calls`] for `Mod`, `Pow` and the built-ins that are not one instruction.
//!
//! A value read or written is kept in an SSA value for the next [`WINDOW`] instructions and
//! read from the slot array after that, so values live briefly (few registers, no spills, a
//! register allocation linear in the code's length). A write is stored unless the segment
//! writes the slot again later and every read of it in between is within the window (no call
//! made from native code can see the slot array, so such a store is never observed). The
//! slot array after the function returns is the interpreter's, bit for bit.

use super::calls;
use crate::ir::builtins::Func;
use crate::ir::program::Instr;
use crate::ir::scalar::EQ_TOL;
use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{types, AbiParam, Function, InstBuilder, MemFlagsData, SigRef, Signature, Value};
use cranelift_codegen::isa::{CallConv, TargetFrontendConfig};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};

/// Builds the body of `func` (whose signature takes the slot pointer) for `code`, whose
/// slots are all below `need`.
pub fn build(
    func: &mut Function,
    fctx: &mut FunctionBuilderContext,
    code: &[Instr],
    need: usize,
    target: TargetFrontendConfig,
) {
    let cc = target.default_call_conv;
    let ptr_ty = func.signature.params[0].value_type;
    let mut b = FunctionBuilder::new(func, fctx);
    let entry = b.create_block();
    b.append_block_params_for_function_params(entry);
    b.switch_to_block(entry);
    let base = b.block_params(entry)[0];
    let sigs = [1, 2, 3].map(|n| b.import_signature(f64_sig(n, cc)));
    let consts = Consts { one: b.ins().f64const(1.0), zero: b.ins().f64const(0.0), tol: b.ins().f64const(EQ_TOL) };
    let mut l = Lower { b, base, ptr_ty, vals: vec![None; need], at: 0, sigs, consts };
    let keep = live_stores(code, need);
    for (k, (ins, &store)) in code.iter().zip(&keep).enumerate() {
        l.at = k;
        let v = l.instr(ins);
        let dst = ins.dst();
        l.vals[dst as usize] = Some((v, k));
        if store {
            l.b.ins().store(MemFlagsData::trusted(), v, base, offset(dst));
        }
    }
    l.b.ins().return_(&[]);
    l.b.seal_all_blocks();
    l.b.finalize(target);
}

/// How many instructions after its definition (or load) a value is read from its register.
pub const WINDOW: usize = 24;

/// Whether a value defined or loaded by instruction `def` is read from its register by
/// instruction `k`.
fn near(def: usize, k: usize) -> bool {
    k - def <= WINDOW
}

/// Per instruction: whether its result must be stored: its slot is not written again in the
/// segment, or a read before that is beyond the window (and so reads the slot array).
fn live_stores(code: &[Instr], need: usize) -> Vec<bool> {
    let mut last_def: Vec<Option<usize>> = vec![None; need];
    let mut keep = vec![true; code.len()];
    let mut far = vec![false; code.len()];
    for (k, ins) in code.iter().enumerate() {
        ins.for_each_operand(&mut |s| {
            if let Some(i) = last_def[s as usize].filter(|&i| !near(i, k)) {
                far[i] = true;
            }
        });
        let d = ins.dst() as usize;
        if let Some(i) = last_def[d] {
            keep[i] = far[i];
        }
        last_def[d] = Some(k);
    }
    keep
}

/// The byte offset of a slot (the caller checked that every offset fits an `i32`).
fn offset(slot: u32) -> i32 {
    (slot as i64 * 8) as i32
}

/// `fn(f64 × n) -> f64` in the host's C calling convention.
fn f64_sig(n: usize, cc: CallConv) -> Signature {
    let mut s = Signature::new(cc);
    s.params.extend(std::iter::repeat_n(AbiParam::new(types::F64), n));
    s.returns.push(AbiParam::new(types::F64));
    s
}

struct Consts {
    one: Value,
    zero: Value,
    tol: Value,
}

struct Lower<'a> {
    b: FunctionBuilder<'a>,
    base: Value,
    ptr_ty: types::Type,
    /// The register of each slot and the instruction that defined or loaded it.
    vals: Vec<Option<(Value, usize)>>,
    /// The instruction being lowered.
    at: usize,
    /// Signatures of the calls with 1, 2 and 3 arguments.
    sigs: [SigRef; 3],
    consts: Consts,
}

impl Lower<'_> {
    /// The value of a slot: its register when defined or loaded within the window, else
    /// loaded (and kept for the window).
    fn get(&mut self, s: u32) -> Value {
        if let Some((v, def)) = self.vals[s as usize] {
            if near(def, self.at) {
                return v;
            }
        }
        let v = self.b.ins().load(types::F64, MemFlagsData::trusted(), self.base, offset(s));
        self.vals[s as usize] = Some((v, self.at));
        v
    }

    /// `1.0` when `c` (an `i8` condition), else `0.0`.
    fn b2f(&mut self, c: Value) -> Value {
        let Consts { one, zero, .. } = self.consts;
        self.b.ins().select(c, one, zero)
    }

    /// `|x| < EQ_TOL` as an `i8` (NaN: false): `x` is tolerantly zero.
    fn falsy(&mut self, x: Value) -> Value {
        let ax = self.b.ins().fabs(x);
        self.b.ins().fcmp(FloatCC::LessThan, ax, self.consts.tol)
    }

    /// `ir::scalar::truth`: `!(|x| < EQ_TOL)`.
    fn truth(&mut self, x: Value) -> Value {
        let ax = self.b.ins().fabs(x);
        self.b.ins().fcmp(FloatCC::UnorderedOrGreaterThanOrEqual, ax, self.consts.tol)
    }

    fn cmp(&mut self, cc: FloatCC, a: u32, b: u32) -> Value {
        let (x, y) = (self.get(a), self.get(b));
        let c = self.b.ins().fcmp(cc, x, y);
        self.b2f(c)
    }

    fn call(&mut self, addr: usize, args: &[Value]) -> Value {
        let callee = self.b.ins().iconst(self.ptr_ty, addr as i64);
        let inst = self.b.ins().call_indirect(self.sigs[args.len() - 1], callee, args);
        self.b.inst_results(inst)[0]
    }

    /// The value `ins` writes.
    fn instr(&mut self, ins: &Instr) -> Value {
        use Instr::*;
        match *ins {
            Copy { a, .. } => self.get(a),
            Neg { a, .. } => {
                let x = self.get(a);
                self.b.ins().fneg(x)
            }
            Not { a, .. } => {
                let x = self.get(a);
                let c = self.falsy(x);
                self.b2f(c)
            }
            Add { a, b, .. } | Sub { a, b, .. } | Mul { a, b, .. } | Div { a, b, .. } => {
                let (x, y) = (self.get(a), self.get(b));
                self.arith(ins, x, y)
            }
            Mod { a, b, .. } => {
                let args = [self.get(a), self.get(b)];
                self.call(calls::mod_addr(), &args)
            }
            Pow { a, b, .. } => {
                let args = [self.get(a), self.get(b)];
                self.call(calls::pow_addr(), &args)
            }
            Lt { a, b, .. } => self.cmp(FloatCC::LessThan, a, b),
            Gt { a, b, .. } => self.cmp(FloatCC::GreaterThan, a, b),
            Le { a, b, .. } => self.cmp(FloatCC::LessThanOrEqual, a, b),
            Ge { a, b, .. } => self.cmp(FloatCC::GreaterThanOrEqual, a, b),
            Eq { a, b, .. } | Ne { a, b, .. } => self.tolerant(ins, a, b),
            And { a, b, .. } | Or { a, b, .. } => self.logic(ins, a, b),
            MulAdd { a, b, c, .. } | MulSub { a, b, c, .. } | SubMul { a, b, c, .. } => self.fused(ins, a, b, c),
            Call1 { f, a, .. } => self.call1(f, a),
            Call2 { f, a, b, .. } => self.call2(f, a, b),
            Call3 { f, a, b, c, .. } => self.call3(f, a, b, c),
            Select { c, a, b, .. } => {
                let x = self.get(c);
                let t = self.truth(x);
                let (x, y) = (self.get(a), self.get(b));
                self.b.ins().select(t, x, y)
            }
        }
    }

    fn arith(&mut self, ins: &Instr, x: Value, y: Value) -> Value {
        match ins {
            Instr::Add { .. } => self.b.ins().fadd(x, y),
            Instr::Sub { .. } => self.b.ins().fsub(x, y),
            Instr::Mul { .. } => self.b.ins().fmul(x, y),
            _ => self.b.ins().fdiv(x, y),
        }
    }

    /// Tolerant `==` / `!=`: `|a - b| < EQ_TOL`.
    fn tolerant(&mut self, ins: &Instr, a: u32, b: u32) -> Value {
        let (x, y) = (self.get(a), self.get(b));
        let d = self.b.ins().fsub(x, y);
        let near = self.falsy(d);
        let Consts { one, zero, .. } = self.consts;
        match ins {
            Instr::Eq { .. } => self.b.ins().select(near, one, zero),
            _ => self.b.ins().select(near, zero, one),
        }
    }

    fn logic(&mut self, ins: &Instr, a: u32, b: u32) -> Value {
        let (x, y) = (self.get(a), self.get(b));
        let (tx, ty) = (self.truth(x), self.truth(y));
        let c = match ins {
            Instr::And { .. } => self.b.ins().band(tx, ty),
            _ => self.b.ins().bor(tx, ty),
        };
        self.b2f(c)
    }

    /// `a * b + c`, `a * b - c`, `c - a * b`: the product rounded, then the sum.
    fn fused(&mut self, ins: &Instr, a: u32, b: u32, c: u32) -> Value {
        let (x, y) = (self.get(a), self.get(b));
        let p = self.b.ins().fmul(x, y);
        let z = self.get(c);
        match ins {
            Instr::MulAdd { .. } => self.b.ins().fadd(p, z),
            Instr::MulSub { .. } => self.b.ins().fsub(p, z),
            _ => self.b.ins().fsub(z, p),
        }
    }

    /// One-argument built-ins: `abs` and `sign` inline (bit operations, as `libm::fabs` and
    /// `scalar::sign`), the rest called.
    fn call1(&mut self, f: Func, a: u32) -> Value {
        let x = self.get(a);
        match f {
            Func::Abs => self.b.ins().fabs(x),
            Func::Sign => self.b.ins().fcopysign(self.consts.one, x),
            _ => self.call(calls::call1_addr(f), &[x]),
        }
    }

    /// Two-argument built-ins: `csign`, `min`, `max` inline, the rest called.
    fn call2(&mut self, f: Func, a: u32, b: u32) -> Value {
        let (x, y) = (self.get(a), self.get(b));
        match f {
            Func::Csign => self.b.ins().fcopysign(x, y),
            Func::Min => {
                let c = self.b.ins().fcmp(FloatCC::LessThan, x, y);
                self.b.ins().select(c, x, y)
            }
            Func::Max => {
                let c = self.b.ins().fcmp(FloatCC::GreaterThan, x, y);
                self.b.ins().select(c, x, y)
            }
            _ => self.call(calls::call2_addr(f), &[x, y]),
        }
    }

    /// Three-argument built-ins: `clip` and `lerp` inline, the rest called.
    fn call3(&mut self, f: Func, a: u32, b: u32, c: u32) -> Value {
        let (x, lo, hi) = (self.get(a), self.get(b), self.get(c));
        match f {
            Func::Clip => {
                let above = self.b.ins().fcmp(FloatCC::GreaterThan, x, hi);
                let upper = self.b.ins().select(above, hi, x);
                let below = self.b.ins().fcmp(FloatCC::LessThan, x, lo);
                self.b.ins().select(below, lo, upper)
            }
            Func::Lerp => {
                let span = self.b.ins().fsub(hi, lo);
                let p = self.b.ins().fmul(span, x);
                self.b.ins().fadd(lo, p)
            }
            _ => self.call(calls::call3_addr(f), &[x, lo, hi]),
        }
    }
}
