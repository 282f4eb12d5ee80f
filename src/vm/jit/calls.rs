//! vm/jit/calls: the Rust functions native code calls, one `extern "C"` entry per operation
//! that is not a single machine instruction.
//!
//! Owns: the addresses of `Mod`, `Pow` and every built-in called with one, two or three
//! arguments. Each entry calls exactly the function the interpreter calls
//! (`ir::scalar::fmod_floored`, `libm::pow`, `ir::builtins::call1/2/3` of the same [`Func`]),
//! so a call from native code returns the interpreter's bits.

use crate::ir::builtins::{call1, call2, call3, Func, BUILTINS};
use crate::ir::scalar;

extern "C" fn c1<const F: usize>(a: f64) -> f64 {
    call1(BUILTINS[F].func, a)
}

extern "C" fn c2<const F: usize>(a: f64, b: f64) -> f64 {
    call2(BUILTINS[F].func, a, b)
}

extern "C" fn c3<const F: usize>(a: f64, b: f64, c: f64) -> f64 {
    call3(BUILTINS[F].func, a, b, c)
}

extern "C" fn modulo(a: f64, b: f64) -> f64 {
    scalar::fmod_floored(a, b)
}

extern "C" fn pow(a: f64, b: f64) -> f64 {
    libm::pow(a, b)
}

type F1 = extern "C" fn(f64) -> f64;
type F2 = extern "C" fn(f64, f64) -> f64;
type F3 = extern "C" fn(f64, f64, f64) -> f64;

/// One entry per row of `BUILTINS`, instantiated for indices 0..30.
macro_rules! table {
    ($f:ident, $t:ty) => {
        [
            $f::<0> as $t,
            $f::<1>,
            $f::<2>,
            $f::<3>,
            $f::<4>,
            $f::<5>,
            $f::<6>,
            $f::<7>,
            $f::<8>,
            $f::<9>,
            $f::<10>,
            $f::<11>,
            $f::<12>,
            $f::<13>,
            $f::<14>,
            $f::<15>,
            $f::<16>,
            $f::<17>,
            $f::<18>,
            $f::<19>,
            $f::<20>,
            $f::<21>,
            $f::<22>,
            $f::<23>,
            $f::<24>,
            $f::<25>,
            $f::<26>,
            $f::<27>,
            $f::<28>,
            $f::<29>,
        ]
    };
}

const C1: [F1; 30] = table!(c1, F1);
const C2: [F2; 30] = table!(c2, F2);
const C3: [F3; 30] = table!(c3, F3);

// A new built-in needs its entries here: the tables must cover the whole of `BUILTINS`.
const _: () = assert!(BUILTINS.len() == C1.len());

/// The address of `f` called with one argument.
pub fn call1_addr(f: Func) -> usize {
    C1[f as usize] as usize
}

/// The address of `f` called with two arguments.
pub fn call2_addr(f: Func) -> usize {
    C2[f as usize] as usize
}

/// The address of `f` called with three arguments.
pub fn call3_addr(f: Func) -> usize {
    C3[f as usize] as usize
}

/// The address of floored modulo (`Instr::Mod`).
pub fn mod_addr() -> usize {
    modulo as F2 as usize
}

/// The address of `libm::pow` (`Instr::Pow`).
pub fn pow_addr() -> usize {
    pow as F2 as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_entry_calls_its_own_builtin() {
        for b in &BUILTINS {
            let i = b.func as usize;
            let (x, y, z) = (0.3, -1.7, 2.5);
            assert_eq!(C1[i](x).to_bits(), call1(b.func, x).to_bits(), "{}", b.name);
            assert_eq!(C2[i](x, y).to_bits(), call2(b.func, x, y).to_bits(), "{}", b.name);
            assert_eq!(C3[i](x, y, z).to_bits(), call3(b.func, x, y, z).to_bits(), "{}", b.name);
        }
    }
}
