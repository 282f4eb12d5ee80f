//! Expression lowering: one [`Expr`] tree to register-machine instructions.
//!
//! Owns: constant folding (only whole constant subtrees and constant conditions, computed
//! with the same `ir::scalar` and `ir::builtins` functions the interpreter uses, so nothing is reordered), the
//! constant pool, temporary allocation (a stack discipline: a node's temporaries are free
//! once the node is computed) and instruction selection, including the two-rounding
//! `MulAdd`/`MulSub`/`SubMul` forms. Temporaries and constants are emitted with tagged slot
//! numbers that `lower` relocates once their counts are known.

use crate::ir::builtins::{self, Lowered};
use crate::ir::dag::{post_order, rewrite, IdMap, Memo};
use crate::ir::program::{Instr, Slot};
use crate::ir::scalar as ops;
use crate::ir::stack::deep;
use crate::ir::{BinOp, Expr, Term, UnOp};
use std::collections::BTreeMap;

/// Tag of a temporary slot before relocation (low bits: temp index).
pub const TEMP_TAG: u32 = 0x8000_0000;
/// Tag of a constant slot before relocation (low bits: constant index).
pub const CONST_TAG: u32 = 0x4000_0000;
/// Tag of a pinned temporary before relocation (both tags; low bits: pin index): the value
/// of a node used more than once in an expression, kept until the expression is done.
pub const PIN_TAG: u32 = TEMP_TAG | CONST_TAG;
/// Mask of the index part of a tagged slot.
pub const INDEX_MASK: u32 = 0x3fff_ffff;

/// Folds constant subtrees and drops unary `+`, each shared node once (the memo may serve
/// many expressions).
pub fn fold_with(e: &Expr, memo: &mut Memo) -> Expr {
    rewrite(e, memo, |n, kids| Some(fold_node(n, kids))).expect("folding never stops")
}

/// One node of [`fold`], its children already folded. `c ? a : b` with a constant
/// condition is the branch it picks.
fn fold_node(e: &Expr, kids: Vec<Expr>) -> Expr {
    let k = |i: usize| kids[i].as_const();
    match e.term() {
        Term::Unary(UnOp::Plus, _) => kids[0].clone(),
        Term::Unary(op, _) => match k(0) {
            Some(x) => Expr::Const(ops::unop(*op, x)),
            None => e.with_children(kids),
        },
        Term::Binary(op, ..) => match (k(0), k(1)) {
            (Some(x), Some(y)) => Expr::Const(ops::binop(*op, x, y)),
            _ => e.with_children(kids),
        },
        Term::Cond(..) => match k(0) {
            Some(x) if ops::truth(x) => kids[1].clone(),
            Some(_) => kids[2].clone(),
            None => e.with_children(kids),
        },
        Term::Call(f, _) => match kids.iter().map(|a| a.as_const()).collect::<Option<Vec<f64>>>() {
            Some(xs) => Expr::Const(builtins::call(*f, &xs)),
            None => e.with_children(kids),
        },
        _ => e.clone(),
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
    next_pin: u32,
    /// Number of pinned temporaries used at most.
    pub max_pins: u32,
    /// Uses of each interior node of the expression being emitted (by node identity).
    uses: IdMap<u32>,
    /// The slot of every shared node of the expression being emitted, once computed.
    done: IdMap<Slot>,
    /// Folded nodes, kept over the whole program (a node shared by many expressions is
    /// folded once).
    folded: Memo,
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
            next_pin: 0,
            max_pins: 0,
            uses: IdMap::default(),
            done: IdMap::default(),
            folded: Memo::new(),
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

    /// `e` with its constant subtrees folded (see [`fold_with`]) and its structurally equal
    /// subtrees merged (`dag::hashcons`), so a subexpression written twice is computed once.
    pub fn fold(&mut self, e: &Expr) -> Expr {
        crate::ir::dag::hashcons(&fold_with(e, &mut self.folded))
    }

    /// Emits code leaving the (folded) value of `e` in `dst`.
    pub fn expr_into(&mut self, e: &Expr, dst: Slot, code: &mut Vec<Instr>) {
        let e = &self.fold(e);
        self.begin(e);
        let s = self.compute(e, Some(dst), code);
        debug_assert_eq!(s, dst);
    }

    /// Emits code for (folded) `e` and returns the slot holding its value (a temporary, or the slot
    /// of a leaf). Temporaries stay reserved until the caller resets them.
    pub fn operand(&mut self, e: &Expr, code: &mut Vec<Instr>) -> Slot {
        let e = &self.fold(e);
        self.begin(e);
        self.compute(e, None, code)
    }

    /// Starts an expression: counts the uses of its interior nodes, so each node used more
    /// than once is computed once into a pinned temporary and read from there after (its
    /// operations and their order are those of the first computation, so values do not
    /// change). Pins are free again at the next expression.
    fn begin(&mut self, e: &Expr) {
        self.uses.clear();
        self.done.clear();
        self.next_pin = 0;
        let uses = &mut self.uses;
        post_order(std::slice::from_ref(e), |n| {
            for k in 0..n.arity() {
                let c = n.child(k).expect("arity");
                if c.arity() > 0 && c.is_shared() {
                    *uses.entry(c.id()).or_insert(0) += 1;
                }
            }
        });
    }

    /// A fresh pinned temporary (free at the next expression).
    fn pin(&mut self) -> Slot {
        let p = self.next_pin;
        self.next_pin += 1;
        self.max_pins = self.max_pins.max(self.next_pin);
        PIN_TAG | p
    }

    /// Frees every temporary (between top-level expressions).
    pub fn reset_temps(&mut self) {
        self.next_temp = 0;
    }

    fn leaf(&mut self, e: &Expr) -> Option<Slot> {
        Some(match e.term() {
            Term::Const(x) => self.konst(*x),
            Term::Var(v) => self.var_slot[v.0 as usize],
            Term::Deriv(v) => self.deriv_base + self.state_of[v.0 as usize],
            Term::Rand(k) => self.rand_base + k,
            Term::Delayed(k) => self.delay_slot[*k as usize],
            Term::BlockOut(b, k) => self.mat_out[*b as usize] + k,
            Term::Input(k, c) => self.input_base[*k as usize] + c,
            _ => return None,
        })
    }

    fn compute(&mut self, e: &Expr, dst: Option<Slot>, code: &mut Vec<Instr>) -> Slot {
        deep(|| self.compute_here(e, dst, code))
    }

    fn compute_here(&mut self, e: &Expr, dst: Option<Slot>, code: &mut Vec<Instr>) -> Slot {
        let done = if e.is_shared() { self.done.get(&e.id()).copied() } else { None };
        if let Some(s) = done.or_else(|| self.leaf(e)) {
            return match dst {
                Some(d) if d != s => {
                    code.push(Instr::Copy { dst: d, a: s });
                    d
                }
                _ => s,
            };
        }
        if let Term::Call(f, args) = e.term() {
            if builtins::lower(*f, args.len()) == Lowered::Identity {
                return self.compute(&args[0], dst, code);
            }
        }
        if let Term::Unary(UnOp::Plus, a) = e.term() {
            return self.compute(a, dst, code);
        }
        let shared = e.is_shared() && self.uses.get(&e.id()).is_some_and(|&n| n > 1);
        let mark = self.next_temp;
        let ins = self.select(e, code);
        self.next_temp = mark;
        let d = if shared { self.pin() } else { dst.unwrap_or_else(|| self.temp()) };
        let mut ins = ins;
        ins.map_slots(&mut |s| if s == PLACEHOLDER { d } else { s });
        code.push(ins);
        if !shared {
            return d;
        }
        self.done.insert(e.id(), d);
        match dst {
            Some(x) => {
                code.push(Instr::Copy { dst: x, a: d });
                x
            }
            None => d,
        }
    }

    /// The instruction computing `e` (an interior node), with its destination left as
    /// [`PLACEHOLDER`]; operands are computed first.
    /// An operand inside the expression being emitted.
    fn sub(&mut self, e: &Expr, code: &mut Vec<Instr>) -> Slot {
        self.compute(e, None, code)
    }

    fn select(&mut self, e: &Expr, code: &mut Vec<Instr>) -> Instr {
        const D: Slot = PLACEHOLDER;
        match e.term() {
            Term::Unary(op, a) => {
                let a = self.sub(a, code);
                match op {
                    UnOp::Not => Instr::Not { dst: D, a },
                    _ => Instr::Neg { dst: D, a },
                }
            }
            Term::Binary(op, a, b) => self.binary(*op, a, b, code),
            Term::Cond(c, a, b) => {
                let c = self.sub(c, code);
                let a = self.sub(a, code);
                let b = self.sub(b, code);
                Instr::Select { dst: D, c, a, b }
            }
            Term::Call(f, args) => {
                let s: Vec<Slot> = args.iter().map(|a| self.sub(a, code)).collect();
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
        let a = self.sub(a, code);
        let b = self.sub(b, code);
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
        // A product read more than once is computed once (into a pin) and added from there:
        // the same two roundings, without computing its operands again.
        let once = |e: &Expr| !e.is_shared() || self.uses.get(&e.id()).is_none_or(|&n| n <= 1);
        let (ma, mb) = (as_mul(a).filter(|_| once(a)), as_mul(b).filter(|_| once(b)));
        let (kind, (x, y), z) = match (op, ma, mb) {
            (BinOp::Add, Some(p), _) => (0, p, b),
            (BinOp::Add, None, Some(p)) => (0, p, a),
            (BinOp::Sub, Some(p), _) => (1, p, b),
            (BinOp::Sub, None, Some(p)) => (2, p, a),
            _ => return None,
        };
        let x = self.sub(x, code);
        let y = self.sub(y, code);
        let z = self.sub(z, code);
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
    match e.term() {
        Term::Binary(BinOp::Mul, x, y) => Some((x, y)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::{Func, VarId};

    fn emitted(e: &Expr) -> Vec<Instr> {
        let (slots, states) = (vec![0, 1, 2], vec![u32::MAX; 3]);
        let mut em = Emitter::new(&slots, &states, 3, 3);
        let mut code = Vec::new();
        em.expr_into(e, 2, &mut code);
        code
    }

    /// A node shared k times is computed once, however often and however deep it is read.
    #[test]
    fn a_shared_node_is_emitted_once() {
        let s = Expr::Call(Func::Sin, vec![Expr::Var(VarId(0))]);
        let k = 5;
        let mut sum = s.clone();
        for _ in 1..k {
            sum = Expr::Binary(BinOp::Add, sum, s.clone());
        }
        let code = emitted(&sum);
        let sines = code.iter().filter(|i| matches!(i, Instr::Call1 { .. })).count();
        assert_eq!((sines, code.len()), (1, k));
        // 2^40 leaves written out; 40 products as a DAG.
        let mut sq = Expr::Var(VarId(0));
        for _ in 0..40 {
            sq = Expr::Binary(BinOp::Mul, sq.clone(), sq);
        }
        assert_eq!(emitted(&sq).len(), 40);
    }

    /// Equal but distinct nodes are merged (hash-consing) and computed once: `sin(x) +
    /// sin(x)` is one sine and one sum; equal-looking constants of other bits stay apart.
    #[test]
    fn distinct_equal_nodes_are_computed_once() {
        let s = || Expr::Call(Func::Sin, vec![Expr::Var(VarId(0))]);
        let code = emitted(&Expr::Binary(BinOp::Add, s(), s()));
        assert_eq!(code.len(), 2, "{code:?}");
        let t = |c: f64| Expr::Call(Func::Sin, vec![Expr::Binary(BinOp::Add, Expr::Var(VarId(0)), Expr::Const(c))]);
        let code = emitted(&Expr::Binary(BinOp::Add, t(0.0), t(-0.0)));
        assert_eq!(code.iter().filter(|i| matches!(i, Instr::Call1 { .. })).count(), 2, "{code:?}");
    }
}
