//! Expression lowering: one [`Expr`] tree to register-machine instructions.
//!
//! Owns: constant folding (only whole constant subtrees and constant conditions, computed
//! with the same `ir::scalar` and `ir::builtins` functions the interpreter uses, so nothing is reordered), the
//! constant pool, temporary allocation (a stack discipline: a node's temporaries are free
//! once the node is computed) and instruction selection, including the two-rounding
//! `MulAdd`/`MulSub`/`SubMul` forms. Temporaries and constants are emitted with tagged slot
//! numbers that `lower` relocates once their counts are known.

use crate::ir::builtins::{self, Lowered};
use crate::ir::program::{Instr, Slot};
use crate::ir::scalar as ops;
use crate::ir::stack::deep;
use crate::ir::{BinOp, Expr, UnOp};
use std::collections::BTreeMap;

/// Tag of a temporary slot before relocation (low bits: temp index).
pub const TEMP_TAG: u32 = 0x8000_0000;
/// Tag of a constant slot before relocation (low bits: constant index).
pub const CONST_TAG: u32 = 0x4000_0000;
/// Mask of the index part of a tagged slot.
pub const INDEX_MASK: u32 = 0x3fff_ffff;

/// Folds constant subtrees; drops unary `+`.
pub fn fold(e: &Expr) -> Expr {
    deep(|| fold_here(e))
}

fn fold_here(e: &Expr) -> Expr {
    match e {
        Expr::Const(_)
        | Expr::Var(_)
        | Expr::Deriv(_)
        | Expr::Rand(_)
        | Expr::Delayed(_)
        | Expr::BlockOut(..)
        | Expr::Input(..) => e.clone(),
        Expr::Unary(UnOp::Plus, a) => fold(a),
        Expr::Unary(op, a) => match fold(a) {
            Expr::Const(x) => Expr::Const(ops::unop(*op, x)),
            a => Expr::Unary(*op, Box::new(a)),
        },
        Expr::Binary(op, a, b) => match (fold(a), fold(b)) {
            (Expr::Const(x), Expr::Const(y)) => Expr::Const(ops::binop(*op, x, y)),
            (a, b) => Expr::Binary(*op, Box::new(a), Box::new(b)),
        },
        Expr::Cond(c, a, b) => match fold(c) {
            Expr::Const(x) if ops::truth(x) => fold(a),
            Expr::Const(_) => fold(b),
            c => Expr::Cond(Box::new(c), Box::new(fold(a)), Box::new(fold(b))),
        },
        Expr::Call(f, args) => {
            let args: Vec<Expr> = args.iter().map(fold).collect();
            let consts: Option<Vec<f64>> =
                args.iter().map(|a| if let Expr::Const(x) = a { Some(*x) } else { None }).collect();
            match consts {
                Some(xs) => Expr::Const(builtins::call(*f, &xs)),
                None => Expr::Call(*f, args),
            }
        }
    }
}

/// Lowers expressions, accumulating constants and temporaries across a whole program.
pub struct Emitter<'a> {
    /// Final slot of every variable.
    var_slot: &'a [Slot],
    /// First derivative-sum slot.
    deriv_base: Slot,
    /// First random-draw slot.
    rand_base: Slot,
    /// State index of every variable (for `x'`), u32::MAX if none.
    state_of: &'a [u32],
    /// Slot of each delay's value.
    pub delay_slot: Vec<Slot>,
    /// First result slot of each matrix operation.
    pub mat_out: Vec<Slot>,
    /// Slot of column 0 of each file input.
    pub input_base: Vec<Slot>,
    consts: BTreeMap<u64, u32>,
    /// Constant values by constant index.
    pub const_values: Vec<f64>,
    next_temp: u32,
    /// Number of temporaries used at most.
    pub max_temps: u32,
}

impl<'a> Emitter<'a> {
    /// An emitter for a fixed variable layout.
    pub fn new(var_slot: &'a [Slot], state_of: &'a [u32], deriv_base: Slot, rand_base: Slot) -> Self {
        Emitter {
            var_slot,
            deriv_base,
            rand_base,
            state_of,
            delay_slot: Vec::new(),
            mat_out: Vec::new(),
            input_base: Vec::new(),
            consts: BTreeMap::new(),
            const_values: Vec::new(),
            next_temp: 0,
            max_temps: 0,
        }
    }

    /// The (tagged) slot holding constant `x`, by bit pattern.
    pub fn konst(&mut self, x: f64) -> Slot {
        let n = self.const_values.len() as u32;
        let i = *self.consts.entry(x.to_bits()).or_insert(n);
        if i == n {
            self.const_values.push(x);
        }
        CONST_TAG | i
    }

    /// The slot of variable `v`.
    pub fn var_slot(&self, v: crate::ir::VarId) -> Slot {
        self.var_slot[v.0 as usize]
    }

    /// A fresh temporary (reserved until [`Emitter::reset_temps`]).
    pub fn temp(&mut self) -> Slot {
        let t = self.next_temp;
        self.next_temp += 1;
        self.max_temps = self.max_temps.max(self.next_temp);
        TEMP_TAG | t
    }

    /// Emits code leaving the (folded) value of `e` in `dst`.
    pub fn expr_into(&mut self, e: &Expr, dst: Slot, code: &mut Vec<Instr>) {
        let s = self.compute(e, Some(dst), code);
        debug_assert_eq!(s, dst);
    }

    /// Emits code for `e` and returns the slot holding its value (a temporary, or the slot
    /// of a leaf). Temporaries stay reserved until the caller resets them.
    pub fn operand(&mut self, e: &Expr, code: &mut Vec<Instr>) -> Slot {
        self.compute(e, None, code)
    }

    /// Frees every temporary (between top-level expressions).
    pub fn reset_temps(&mut self) {
        self.next_temp = 0;
    }

    fn leaf(&mut self, e: &Expr) -> Option<Slot> {
        Some(match e {
            Expr::Const(x) => self.konst(*x),
            Expr::Var(v) => self.var_slot[v.0 as usize],
            Expr::Deriv(v) => self.deriv_base + self.state_of[v.0 as usize],
            Expr::Rand(k) => self.rand_base + k,
            Expr::Delayed(k) => self.delay_slot[*k as usize],
            Expr::BlockOut(b, k) => self.mat_out[*b as usize] + k,
            Expr::Input(k, c) => self.input_base[*k as usize] + c,
            _ => return None,
        })
    }

    fn compute(&mut self, e: &Expr, dst: Option<Slot>, code: &mut Vec<Instr>) -> Slot {
        deep(|| self.compute_here(e, dst, code))
    }

    fn compute_here(&mut self, e: &Expr, dst: Option<Slot>, code: &mut Vec<Instr>) -> Slot {
        if let Some(s) = self.leaf(e) {
            return match dst {
                Some(d) if d != s => {
                    code.push(Instr::Copy { dst: d, a: s });
                    d
                }
                _ => s,
            };
        }
        if let Expr::Call(f, args) = e {
            if builtins::lower(*f, args.len()) == Lowered::Identity {
                return self.compute(&args[0], dst, code);
            }
        }
        if let Expr::Unary(UnOp::Plus, a) = e {
            return self.compute(a, dst, code);
        }
        let mark = self.next_temp;
        let ins = self.select(e, code);
        self.next_temp = mark;
        let d = dst.unwrap_or_else(|| self.temp());
        let mut ins = ins;
        ins.map_slots(&mut |s| if s == PLACEHOLDER { d } else { s });
        code.push(ins);
        d
    }

    /// The instruction computing `e` (an interior node), with its destination left as
    /// [`PLACEHOLDER`]; operands are computed first.
    fn select(&mut self, e: &Expr, code: &mut Vec<Instr>) -> Instr {
        const D: Slot = PLACEHOLDER;
        match e {
            Expr::Unary(op, a) => {
                let a = self.operand(a, code);
                match op {
                    UnOp::Not => Instr::Not { dst: D, a },
                    _ => Instr::Neg { dst: D, a },
                }
            }
            Expr::Binary(op, a, b) => self.binary(*op, a, b, code),
            Expr::Cond(c, a, b) => {
                let c = self.operand(c, code);
                let a = self.operand(a, code);
                let b = self.operand(b, code);
                Instr::Select { dst: D, c, a, b }
            }
            Expr::Call(f, args) => {
                let s: Vec<Slot> = args.iter().map(|a| self.operand(a, code)).collect();
                match builtins::lower(*f, args.len()) {
                    Lowered::Call1(f) => Instr::Call1 { dst: D, f, a: s[0] },
                    Lowered::Pow => Instr::Pow { dst: D, a: s[0], b: s[1] },
                    Lowered::Call2(f) => Instr::Call2 { dst: D, f, a: s[0], b: s[1] },
                    Lowered::Call3(f) => Instr::Call3 { dst: D, f, a: s[0], b: s[1], c: s[2] },
                    Lowered::Identity => Instr::Copy { dst: D, a: s[0] },
                }
            }
            _ => Instr::Copy { dst: D, a: D },
        }
    }

    fn binary(&mut self, op: BinOp, a: &Expr, b: &Expr, code: &mut Vec<Instr>) -> Instr {
        const D: Slot = PLACEHOLDER;
        if let Some(ins) = self.fused(op, a, b, code) {
            return ins;
        }
        let a = self.operand(a, code);
        let b = self.operand(b, code);
        match op {
            BinOp::Add => Instr::Add { dst: D, a, b },
            BinOp::Sub => Instr::Sub { dst: D, a, b },
            BinOp::Mul => Instr::Mul { dst: D, a, b },
            BinOp::Div => Instr::Div { dst: D, a, b },
            BinOp::Mod => Instr::Mod { dst: D, a, b },
            BinOp::Pow => Instr::Pow { dst: D, a, b },
            BinOp::Lt => Instr::Lt { dst: D, a, b },
            BinOp::Gt => Instr::Gt { dst: D, a, b },
            BinOp::Le => Instr::Le { dst: D, a, b },
            BinOp::Ge => Instr::Ge { dst: D, a, b },
            BinOp::Eq => Instr::Eq { dst: D, a, b },
            BinOp::Ne => Instr::Ne { dst: D, a, b },
            BinOp::And => Instr::And { dst: D, a, b },
            BinOp::Or => Instr::Or { dst: D, a, b },
        }
    }

    /// `x*y + z`, `z + x*y`, `x*y - z`, `z - x*y` as one instruction with the same two
    /// roundings (IEEE addition is commutative, so `z + p` equals `p + z`).
    fn fused(&mut self, op: BinOp, a: &Expr, b: &Expr, code: &mut Vec<Instr>) -> Option<Instr> {
        const D: Slot = PLACEHOLDER;
        let (kind, (x, y), z) = match (op, as_mul(a), as_mul(b)) {
            (BinOp::Add, Some(p), _) => (0, p, b),
            (BinOp::Add, None, Some(p)) => (0, p, a),
            (BinOp::Sub, Some(p), _) => (1, p, b),
            (BinOp::Sub, None, Some(p)) => (2, p, a),
            _ => return None,
        };
        let x = self.operand(x, code);
        let y = self.operand(y, code);
        let z = self.operand(z, code);
        Some(match kind {
            0 => Instr::MulAdd { dst: D, a: x, b: y, c: z },
            1 => Instr::MulSub { dst: D, a: x, b: y, c: z },
            _ => Instr::SubMul { dst: D, a: x, b: y, c: z },
        })
    }
}

/// Destination placeholder inside [`Emitter`] (never a real or tagged slot).
pub const PLACEHOLDER: Slot = u32::MAX;

/// `(x, y)` when `e` is `x * y`.
pub fn as_mul(e: &Expr) -> Option<(&Expr, &Expr)> {
    match e {
        Expr::Binary(BinOp::Mul, x, y) => Some((x, y)),
        _ => None,
    }
}
