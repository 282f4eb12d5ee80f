//! The disassembler: a stable, human-readable listing of a [`Program`] (for goldens).
//!
//! Owns only formatting. The listing shows the slot layout, then each block with one line
//! per instruction (`index  dst = op operands`) and a `; target` comment at the start of each
//! span-table range. Slots print by name (`h1.x`, `h1.x'`, `tmp0`, constants by value).

use crate::ir::program::{Block, Instr, Program, Target};
use std::fmt::{self, Display, Formatter};

impl Display for Program {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        let l = &self.layout;
        writeln!(
            f,
            "program: {} slots, {} states, {} draws, {} temps, {} constants, method {:?}",
            l.n_slots,
            l.n_states,
            l.n_rands,
            l.n_temps,
            l.const_values.len(),
            self.method
        )?;
        writeln!(f, "slots:")?;
        for (i, n) in l.slot_names.iter().enumerate() {
            writeln!(f, "  s{i:<4} {n}")?;
        }
        for (name, b) in [("init", &self.init), ("stage", &self.stage), ("post", &self.post), ("probe", &self.probe)] {
            writeln!(f, "{name}: {} instructions", b.code.len())?;
            write_block(f, self, b)?;
        }
        for (k, e) in self.events.iter().enumerate() {
            writeln!(
                f,
                "event{k} (machine {}, to {:?}, within {:?}): {} instructions",
                e.machine,
                e.to,
                e.within,
                e.fire.code.len()
            )?;
            write_block(f, self, &e.fire)?;
        }
        Ok(())
    }
}

fn write_block(f: &mut Formatter<'_>, p: &Program, b: &Block) -> fmt::Result {
    let mut spans = b.spans.iter().peekable();
    let mut calls = b.calls.iter().peekable();
    for (i, ins) in b.code.iter().enumerate() {
        while let Some(&(_, m)) = calls.next_if(|c| c.0 as usize <= i) {
            write_call(f, p, m)?;
        }
        while let Some(s) = spans.next_if(|s| s.start as usize <= i) {
            if s.end > s.start {
                writeln!(f, "  ; {}", target_name(p, &s.target))?;
            }
        }
        writeln!(f, "  {i:04}  {}", Listing(p, ins))?;
    }
    for &(_, m) in calls {
        write_call(f, p, m)?;
    }
    Ok(())
}

fn write_call(f: &mut Formatter<'_>, p: &Program, m: u32) -> fmt::Result {
    let mc = &p.mats[m as usize];
    let args: Vec<String> =
        mc.args.iter().map(|&(s, r, c)| format!("{}..+{} ({r}x{c})", p.layout.slot_names[s as usize], r * c)).collect();
    writeln!(f, "        mat{m} = {:?}({}) -> {}x{}", mc.op, args.join(", "), mc.rows, mc.cols)
}

fn target_name(p: &Program, t: &Target) -> String {
    let l = &p.layout;
    match t {
        Target::Value(v) => l.slot_names[l.var_slot[v.0 as usize] as usize].clone(),
        Target::Derivative(v) => format!("{}'", l.slot_names[l.var_slot[v.0 as usize] as usize]),
        Target::Delay(k) => format!("delayed{k}"),
        Target::Mat(m) => format!("mat{m} arguments"),
        Target::Event(e) => format!("event{e}"),
    }
}

struct Listing<'a>(&'a Program, &'a Instr);

impl Display for Listing<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        use Instr::*;
        let n = |s: u32| self.0.layout.slot_names.get(s as usize).cloned().unwrap_or_else(|| format!("s{s}"));
        let (op, dst, args): (String, u32, Vec<u32>) = match *self.1 {
            Copy { dst, a } => ("copy".into(), dst, vec![a]),
            Neg { dst, a } => ("neg".into(), dst, vec![a]),
            Not { dst, a } => ("not".into(), dst, vec![a]),
            Add { dst, a, b } => ("add".into(), dst, vec![a, b]),
            Sub { dst, a, b } => ("sub".into(), dst, vec![a, b]),
            Mul { dst, a, b } => ("mul".into(), dst, vec![a, b]),
            Div { dst, a, b } => ("div".into(), dst, vec![a, b]),
            Mod { dst, a, b } => ("mod".into(), dst, vec![a, b]),
            Pow { dst, a, b } => ("pow".into(), dst, vec![a, b]),
            Lt { dst, a, b } => ("lt".into(), dst, vec![a, b]),
            Gt { dst, a, b } => ("gt".into(), dst, vec![a, b]),
            Le { dst, a, b } => ("le".into(), dst, vec![a, b]),
            Ge { dst, a, b } => ("ge".into(), dst, vec![a, b]),
            Eq { dst, a, b } => ("eq".into(), dst, vec![a, b]),
            Ne { dst, a, b } => ("ne".into(), dst, vec![a, b]),
            And { dst, a, b } => ("and".into(), dst, vec![a, b]),
            Or { dst, a, b } => ("or".into(), dst, vec![a, b]),
            MulAdd { dst, a, b, c } => ("muladd".into(), dst, vec![a, b, c]),
            MulSub { dst, a, b, c } => ("mulsub".into(), dst, vec![a, b, c]),
            SubMul { dst, a, b, c } => ("submul".into(), dst, vec![a, b, c]),
            Call1 { dst, f, a } => (f.name().into(), dst, vec![a]),
            Call2 { dst, f, a, b } => (f.name().into(), dst, vec![a, b]),
            Call3 { dst, f, a, b, c } => (f.name().into(), dst, vec![a, b, c]),
            Select { dst, c, a, b } => ("select".into(), dst, vec![c, a, b]),
        };
        let args: Vec<String> = args.into_iter().map(n).collect();
        write!(f, "{} = {op} {}", n(dst), args.join(", "))
    }
}
