//! Large matrix products are whole-matrix blocks: their values are the hand-computed ones,
//! they are the same bits as the scalarised product (which small products still are) on
//! both engines, and their cost no longer grows with the operands' code per element.

use std::sync::Arc;
use tensile::integrate::{Engine, Runner};
use tensile::model::{load_str, LoadOptions};
use tensile::source::SourceMap;

/// A matrix literal whose element (i, j) is `f(i, j)`, written to round-trip exactly.
fn literal(rows: usize, cols: usize, f: impl Fn(usize, usize) -> f64) -> String {
    let rows: Vec<String> =
        (0..rows).map(|i| (0..cols).map(|j| format!("{:?}", f(i, j))).collect::<Vec<_>>().join(", ")).collect();
    format!("[{}]", rows.join("; "))
}

/// The values of matrix `name` (rows x cols) at t = 0 on `engine`, with the program's
/// whole-matrix block count.
fn values(src: &str, name: &str, (rows, cols): (usize, usize), engine: Engine) -> (Vec<Vec<f64>>, usize) {
    let mut map = SourceMap::new();
    let net = load_str(&mut map, "m.cdn", src, &LoadOptions::default())
        .unwrap_or_else(|ds| panic!("{}", tensile::diagnostic::render(&map, &ds, false)));
    let blocks = net.blocks.len();
    let p = tensile::compile::compile(&net).expect("compiles");
    let mut r = Runner::with_engine(Arc::new(p), net.method, 1, engine);
    r.begin(0.0).expect("begins");
    let v = (0..rows)
        .map(|i| (0..cols).map(|j| r.value(net.find(&format!("{name}[{i},{j}]")).expect("element"))).collect())
        .collect();
    (v, blocks)
}

#[test]
fn a_large_product_is_a_block_with_the_hand_computed_values() {
    // (A B)[i, j] = Σ_k (i + k)(k − j) = i S1 − 20 i j + S2 − j S1 with S1 = Σ k = 190 and
    // S2 = Σ k² = 2470 (k = 0..19): small integers, exact in f64.
    let n = 20;
    let a = literal(n, n, |i, k| (i + k) as f64);
    let b = literal(n, n, |k, j| k as f64 - j as f64);
    let src = format!("A = \"{a}\"\nB = \"{b}\"\nC = \"A * B\" | out\n");
    for engine in [Engine::Vm, Engine::Jit] {
        let (c, blocks) = values(&src, "C", (n, n), engine);
        assert_eq!(blocks, 1, "8 000 multiply-adds make one block");
        for (i, row) in c.iter().enumerate() {
            for (j, &x) in row.iter().enumerate() {
                let (i, j) = (i as f64, j as f64);
                assert_eq!(x, i * 190.0 - 20.0 * i * j + 2470.0 - j * 190.0, "C[{i},{j}] on {engine:?}");
            }
        }
    }
}

#[test]
fn a_block_product_has_the_bits_of_the_scalarised_one() {
    // B is 16 x 16: A * B has 4 096 multiply-adds (a block); B's first 15 columns make a
    // 3 840 one (scalarised). Column for column the results must be identical, also for a
    // long inner dimension summed as a chunked tree (80 terms).
    for (r, k) in [(16, 16), (4, 80)] {
        let c = 4096usize.div_ceil(r * k).max(2);
        let a = literal(r, k, |i, q| ((i * 7 + q * 3) as f64 * 0.37).sin());
        let b = literal(k, c, |q, j| ((q * 5 + j) as f64 * 0.11).cos() / 3.0);
        let narrow = format!(
            "[{}]",
            b.trim_matches(['[', ']'])
                .split("; ")
                .map(|row| {
                    let cells: Vec<&str> = row.split(", ").collect();
                    cells[..c - 1].join(", ")
                })
                .collect::<Vec<_>>()
                .join("; ")
        );
        let whole = format!("A = \"{a}\"\nB = \"{b}\"\nC = \"A * B\" | out\n");
        let split = format!("A = \"{a}\"\nB = \"{narrow}\"\nC = \"A * B\" | out\n");
        for engine in [Engine::Vm, Engine::Jit] {
            let (big, nb) = values(&whole, "C", (r, c), engine);
            let (small, ns) = values(&split, "C", (r, c - 1), engine);
            assert_eq!((nb, ns), (1, 0), "{r}x{k}x{c}: a block, then a scalarised product");
            for i in 0..r {
                for j in 0..c - 1 {
                    assert_eq!(big[i][j].to_bits(), small[i][j].to_bits(), "C[{i},{j}] {r}x{k}x{c} {engine:?}");
                }
            }
        }
    }
}

#[test]
fn a_triple_product_of_50x50_matrices_loads_at_once() {
    // Formerly scalarised into 47 million expression nodes (E282); now two blocks.
    let src = "B = \"zeros(50, 50) + 1\"\nC = \"B * B * B\" | out\n";
    let start = std::time::Instant::now();
    let (c, blocks) = values(src, "C", (50, 50), Engine::Vm);
    assert!(start.elapsed().as_secs_f64() < 5.0);
    assert_eq!(blocks, 2);
    assert!(c.iter().flatten().all(|&x| x == 2500.0), "50 · 50 ones");
}
