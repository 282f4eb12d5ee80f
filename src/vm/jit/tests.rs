//! The JIT against the interpreter: random instruction lists over random slot values, every
//! instruction and every built-in, compared bit for bit.

use super::compile;
use crate::ir::builtins::BUILTINS;
use crate::ir::program::Instr;
use crate::vm::Code;
use proptest::prelude::*;

const SLOTS: u32 = 24;

/// Values where the semantics are subtle: NaNs, infinities, signed zeros, the tolerance's
/// edges, the extremes of the range, plus plain and arbitrary bit patterns.
fn value() -> impl Strategy<Value = f64> {
    let special = prop::sample::select(vec![
        f64::NAN,
        -f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -0.0,
        1.0,
        -1.0,
        0.5,
        -2.5,
        1e-11,
        -1e-11,
        9.999e-12,
        1.0001e-11,
        f64::MAX,
        f64::MIN,
        f64::MIN_POSITIVE,
        5e-324,
        -5e-324,
        1e308,
        std::f64::consts::PI,
        710.0,
    ]);
    prop_oneof![3 => special, 3 => -1e3f64..1e3, 1 => any::<u64>().prop_map(f64::from_bits)]
}

fn slot() -> impl Strategy<Value = u32> {
    0..SLOTS
}

/// Any built-in, also with an argument count it does not take (the VM then gives NaN).
fn func() -> impl Strategy<Value = crate::ir::builtins::Func> {
    (0..BUILTINS.len()).prop_map(|i| BUILTINS[i].func)
}

fn instr() -> impl Strategy<Value = Instr> {
    use Instr::*;
    let s = slot;
    prop_oneof![
        (s(), s()).prop_map(|(dst, a)| Copy { dst, a }),
        (s(), s()).prop_map(|(dst, a)| Neg { dst, a }),
        (s(), s()).prop_map(|(dst, a)| Not { dst, a }),
        (0..14u8, s(), s(), s()).prop_map(|(k, dst, a, b)| binary(k, dst, a, b)),
        (0..3u8, s(), s(), s(), s()).prop_map(|(k, dst, a, b, c)| ternary(k, dst, a, b, c)),
        (s(), func(), s()).prop_map(|(dst, f, a)| Call1 { dst, f, a }),
        (s(), func(), s(), s()).prop_map(|(dst, f, a, b)| Call2 { dst, f, a, b }),
        (s(), func(), s(), s(), s()).prop_map(|(dst, f, a, b, c)| Call3 { dst, f, a, b, c }),
        (s(), s(), s(), s()).prop_map(|(dst, c, a, b)| Select { dst, c, a, b }),
    ]
}

fn binary(k: u8, dst: u32, a: u32, b: u32) -> Instr {
    use Instr::*;
    match k {
        0 => Add { dst, a, b },
        1 => Sub { dst, a, b },
        2 => Mul { dst, a, b },
        3 => Div { dst, a, b },
        4 => Mod { dst, a, b },
        5 => Pow { dst, a, b },
        6 => Lt { dst, a, b },
        7 => Gt { dst, a, b },
        8 => Le { dst, a, b },
        9 => Ge { dst, a, b },
        10 => Eq { dst, a, b },
        11 => Ne { dst, a, b },
        12 => And { dst, a, b },
        _ => Or { dst, a, b },
    }
}

fn ternary(k: u8, dst: u32, a: u32, b: u32, c: u32) -> Instr {
    use Instr::*;
    match k {
        0 => MulAdd { dst, a, b, c },
        1 => MulSub { dst, a, b, c },
        _ => SubMul { dst, a, b, c },
    }
}

/// Both runs of `code` over `init`: (interpreter, JIT).
fn both(code: &[Instr], init: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut vm = init.to_vec();
    Code::new(code).run(&mut vm);
    let mut jit = init.to_vec();
    let f = compile(&[code]).expect("the JIT compiles").pop().flatten();
    if let Some(f) = f {
        f.run(&mut jit);
    }
    (vm, jit)
}

/// The first slot where the two differ: not the same bits, unless both are NaN (a NaN's
/// payload depends on operand order, which the interpreter's accumulator forms swap for
/// `+` and `*`; no output or test reads a payload).
fn first_difference(vm: &[f64], jit: &[f64]) -> Option<usize> {
    vm.iter().zip(jit).position(|(a, b)| a.to_bits() != b.to_bits() && !(a.is_nan() && b.is_nan()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn jit_equals_the_interpreter_bit_for_bit(
        code in prop::collection::vec(instr(), 1..60),
        init in prop::collection::vec(value(), SLOTS as usize),
    ) {
        let (vm, jit) = both(&code, &init);
        let at = first_difference(&vm, &jit);
        prop_assert!(at.is_none(), "slot {:?}: vm {:?} jit {:?}", at, at.map(|i| vm[i]), at.map(|i| jit[i]));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    /// Long lists: compiled in several chunks, values read far beyond the register window.
    #[test]
    fn long_lists_across_chunks_equal_the_interpreter(
        code in prop::collection::vec(instr(), super::CHUNK..3 * super::CHUNK),
        init in prop::collection::vec(value(), SLOTS as usize),
    ) {
        let (vm, jit) = both(&code, &init);
        let at = first_difference(&vm, &jit);
        prop_assert!(at.is_none(), "slot {:?}: vm {:?} jit {:?}", at, at.map(|i| vm[i]), at.map(|i| jit[i]));
    }
}

#[test]
fn a_value_read_beyond_the_window_is_stored_even_if_rewritten() {
    use Instr::*;
    // Slot 2 is written, read 40 instructions later (beyond the window), then rewritten.
    let mut code = vec![Add { dst: 2, a: 0, b: 1 }];
    code.extend((0..40).map(|_| Mul { dst: 3, a: 3, b: 1 }));
    code.extend([Copy { dst: 4, a: 2 }, Neg { dst: 2, a: 0 }]);
    let (vm, jit) = both(&code, &[1.5, 2.0, 0.0, 1.0, 0.0]);
    assert_eq!(jit[4], 3.5);
    assert_eq!(vm, jit);
}

#[test]
fn every_builtin_at_every_arity_matches_on_special_values() {
    let xs = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, 1e-11, -3.5, 0.25, 1e308, 5e-324];
    for b in &BUILTINS {
        for (i, &x) in xs.iter().enumerate() {
            let (y, z) = (xs[(i + 3) % xs.len()], xs[(i + 7) % xs.len()]);
            let f = b.func;
            let code = [
                Instr::Call1 { dst: 3, f, a: 0 },
                Instr::Call2 { dst: 4, f, a: 0, b: 1 },
                Instr::Call3 { dst: 5, f, a: 0, b: 1, c: 2 },
            ];
            let (vm, jit) = both(&code, &[x, y, z, 0.0, 0.0, 0.0]);
            assert_eq!(first_difference(&vm, &jit), None, "{} at ({x}, {y}, {z}): {vm:?} vs {jit:?}", b.name);
        }
    }
}

#[test]
fn a_rewritten_slot_holds_its_last_value_and_earlier_ones_were_used() {
    use Instr::*;
    // Slot 2 is written three times; its middle value feeds slot 3.
    let code = [Add { dst: 2, a: 0, b: 1 }, Mul { dst: 2, a: 2, b: 2 }, Copy { dst: 3, a: 2 }, Neg { dst: 2, a: 0 }];
    let (vm, jit) = both(&code, &[1.5, 2.0, 0.0, 0.0]);
    assert_eq!(jit, [1.5, 2.0, -1.5, 12.25]);
    assert_eq!(vm, jit);
}

#[test]
#[should_panic(expected = "slot array too short")]
fn a_short_slot_array_is_refused() {
    let code = [Instr::Copy { dst: 9, a: 0 }];
    let f = compile(&[&code]).expect("the JIT compiles").pop().flatten().expect("a function");
    f.run(&mut [0.0; 9]);
}

#[test]
fn an_empty_segment_has_no_function_and_the_host_is_supported() {
    let fns = compile(&[&[], &[Instr::Copy { dst: 1, a: 0 }]]).expect("this machine is one Cranelift supports");
    assert!(fns[0].is_none());
    assert!(fns[1].is_some());
}
