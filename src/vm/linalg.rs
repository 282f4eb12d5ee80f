//! Whole-matrix operations over slots: `inv`, `pinv`, `linsolve`, `qr`, and the product of
//! large matrices.
//!
//! Owns the numerical kernels of [`MatCode`]s. Arguments are read from their slots and
//! results written to theirs, all column-major. `inv` and `linsolve` use an LU factorisation
//! with partial pivoting written here over preallocated buffers (no allocation per call); a
//! pivot below `n·ε·max|A|` counts as singular. `pinv` (SVD) and `qr` (Householder) use
//! nalgebra, whose decompositions allocate their own work matrices on each call; inputs are
//! gathered into preallocated matrices. `qr` returns `[Q, R]` with the full orthogonal Q
//! (m x m) and R (m x n) upper triangular, in nalgebra's Householder sign convention (the
//! diagonal of R may be negative, as with LAPACK).

use crate::ir::program::MatCode;
use crate::ir::BlockOp;
use nalgebra::DMatrix;

/// Why an operation failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MatError {
    /// `inv`/`linsolve` of a (numerically) singular matrix.
    Singular,
    /// The SVD of `pinv` did not converge (non-finite elements).
    NoConvergence,
}

/// Preallocated buffers of one operation.
#[derive(Clone, Debug)]
pub struct MatScratch {
    a: DMatrix<f64>,
    piv: Vec<usize>,
    /// The products of one element of a whole-matrix product.
    terms: Vec<f64>,
}

impl MatScratch {
    /// Buffers for `m`.
    pub fn new(m: &MatCode) -> MatScratch {
        let (r, c) = m.args.first().map(|a| (a.1 as usize, a.2 as usize)).unwrap_or((0, 0));
        MatScratch { a: DMatrix::zeros(r, c), piv: vec![0; r], terms: Vec::with_capacity(c) }
    }
}

/// Runs `m` over the slots `s` (its slots are within `s`, checked by `vm::check`).
pub fn apply(m: &MatCode, s: &mut [f64], sc: &mut MatScratch) -> Result<(), MatError> {
    let Some(&(a0, r, c)) = m.args.first() else { return Ok(()) };
    let (r, c) = (r as usize, c as usize);
    sc.a.as_mut_slice().copy_from_slice(&s[a0 as usize..a0 as usize + r * c]);
    let out = m.out as usize;
    match m.op {
        BlockOp::Inv => {
            lu(&mut sc.a, &mut sc.piv)?;
            let o = &mut s[out..out + r * r];
            o.iter_mut().enumerate().for_each(|(i, x)| *x = if i % (r + 1) == 0 { 1.0 } else { 0.0 });
            (0..r).for_each(|j| lu_solve(&sc.a, &sc.piv, &mut o[j * r..(j + 1) * r]));
        }
        BlockOp::Linsolve => {
            let Some(&(b0, _, k)) = m.args.get(1) else { return Ok(()) };
            lu(&mut sc.a, &mut sc.piv)?;
            let n = r * k as usize;
            s.copy_within(b0 as usize..b0 as usize + n, out);
            let o = &mut s[out..out + n];
            (0..k as usize).for_each(|j| lu_solve(&sc.a, &sc.piv, &mut o[j * r..(j + 1) * r]));
        }
        BlockOp::Pinv => pinv(&sc.a, &mut s[out..out + r * c])?,
        BlockOp::Qr => qr(&sc.a, &mut s[out..out + r * (r + c)]),
        BlockOp::MatMul => {
            let Some(&(b0, _, n)) = m.args.get(1) else { return Ok(()) };
            let (b0, n) = (b0 as usize, n as usize);
            for j in 0..n {
                for i in 0..r {
                    sc.terms.clear();
                    sc.terms.extend((0..c).map(|k| sc.a[(i, k)] * s[b0 + j * c + k]));
                    s[out + j * r + i] = tree_sum(&sc.terms);
                }
            }
        }
    }
    Ok(())
}

/// The terms summed as `model::matrix::sum` sums them: up to 64 left to right, longer ones
/// as a balanced tree of left-to-right chunks (so a whole-matrix product gives the bits of
/// the scalarised one).
fn tree_sum(v: &[f64]) -> f64 {
    const LINEAR: usize = 64;
    if v.len() <= LINEAR {
        return v.iter().copied().reduce(|a, b| a + b).unwrap_or(0.0);
    }
    // At most 64 chunks, so their sums are added left to right (no buffer per call).
    let chunk = v.len().div_ceil(LINEAR).max(LINEAR);
    v.chunks(chunk).map(tree_sum).reduce(|a, b| a + b).unwrap_or(0.0)
}

/// In-place LU with partial pivoting (row swaps recorded in `piv`).
fn lu(a: &mut DMatrix<f64>, piv: &mut [usize]) -> Result<(), MatError> {
    let n = a.nrows();
    let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let tol = f64::EPSILON * n as f64 * scale;
    if !scale.is_finite() {
        return Err(MatError::Singular);
    }
    for k in 0..n {
        let mut p = k;
        for i in k + 1..n {
            if a[(i, k)].abs() > a[(p, k)].abs() {
                p = i;
            }
        }
        piv[k] = p;
        let nonzero = a[(p, k)].abs() > tol;
        if !nonzero {
            return Err(MatError::Singular);
        }
        if p != k {
            a.swap_rows(k, p);
        }
        let d = a[(k, k)];
        for i in k + 1..n {
            a[(i, k)] /= d;
        }
        for j in k + 1..n {
            let akj = a[(k, j)];
            for i in k + 1..n {
                a[(i, j)] -= a[(i, k)] * akj;
            }
        }
    }
    Ok(())
}

/// Solves `A x = b` in place with the factors of [`lu`].
fn lu_solve(a: &DMatrix<f64>, piv: &[usize], b: &mut [f64]) {
    let n = a.nrows();
    for (k, &p) in piv.iter().enumerate().take(n) {
        b.swap(k, p);
    }
    for j in 0..n {
        let bj = b[j];
        for i in j + 1..n {
            b[i] -= a[(i, j)] * bj;
        }
    }
    for j in (0..n).rev() {
        b[j] /= a[(j, j)];
        let bj = b[j];
        for i in 0..j {
            b[i] -= a[(i, j)] * bj;
        }
    }
}

/// Moore-Penrose pseudo-inverse by SVD; singular values below `max(m, n)·ε·σ_max` are zero.
fn pinv(a: &DMatrix<f64>, out: &mut [f64]) -> Result<(), MatError> {
    let (m, n) = a.shape();
    if a.iter().any(|x| !x.is_finite()) {
        return Err(MatError::NoConvergence);
    }
    let svd =
        nalgebra::linalg::SVD::try_new(a.clone(), true, true, f64::EPSILON, 10_000).ok_or(MatError::NoConvergence)?;
    let (Some(u), Some(vt)) = (&svd.u, &svd.v_t) else { return Err(MatError::NoConvergence) };
    let sv = &svd.singular_values;
    let smax = sv.iter().fold(0.0f64, |x, y| x.max(*y));
    let tol = m.max(n) as f64 * f64::EPSILON * smax;
    out.iter_mut().for_each(|x| *x = 0.0);
    for (k, &sk) in sv.iter().enumerate() {
        if sk > tol {
            let inv = 1.0 / sk;
            for j in 0..m {
                let w = u[(j, k)] * inv;
                for i in 0..n {
                    out[i + j * n] += vt[(k, i)] * w;
                }
            }
        }
    }
    Ok(())
}

/// `[Q, R]` of A (m x n): Q is m x m, R is m x n.
fn qr(a: &DMatrix<f64>, out: &mut [f64]) {
    let (m, n) = a.shape();
    let d = nalgebra::linalg::QR::new(a.clone());
    let mut qt = DMatrix::<f64>::identity(m, m);
    d.q_tr_mul(&mut qt);
    let r = d.r();
    for j in 0..m {
        for i in 0..m {
            out[i + j * m] = qt[(j, i)];
        }
    }
    for j in 0..n {
        for i in 0..m {
            out[i + (m + j) * m] = if i < r.nrows() { r[(i, j)] } else { 0.0 };
        }
    }
}
