//! Matrices at build time: static shapes, column-major element lists of scalar expressions.
//!
//! Owns: the [`Mat`] value every expression lowers to, broadcasting rules, matrix product,
//! transpose, concatenation and the shape-only built-ins (zeros, eye, diag, tril, triu, vcat,
//! size, length, sum, product, sqsum, hypot, min, max, csum, rsum). Matrices never reach the
//! runtime as such: every element is its own scalar expression, so a vector equation
//! compiles to exactly the code of the same equations written per element.

use crate::ir::dag::{rewrite, Memo};
use crate::ir::{BinOp, Expr, Func, Term, UnOp};

/// A matrix of scalar expressions, column-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Mat {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Elements, column-major: element (r, c) is `e[c * rows + r]`.
    pub e: Vec<Expr>,
}

impl Mat {
    /// A 1x1 matrix.
    pub fn scalar(e: Expr) -> Mat {
        Mat { rows: 1, cols: 1, e: vec![e] }
    }

    /// A matrix of constants given row by row (for tests and literals).
    pub fn from_fn(rows: usize, cols: usize, f: impl Fn(usize, usize) -> Expr) -> Mat {
        let mut e = Vec::with_capacity(rows * cols);
        for c in 0..cols {
            for r in 0..rows {
                e.push(f(r, c));
            }
        }
        Mat { rows, cols, e }
    }

    /// Whether it is 1x1.
    pub fn is_scalar(&self) -> bool {
        self.rows == 1 && self.cols == 1
    }

    /// Element (r, c).
    pub fn at(&self, r: usize, c: usize) -> &Expr {
        &self.e[c * self.rows + r]
    }

    /// The shape as `r x c`.
    pub fn shape(&self) -> String {
        format!("{}x{}", self.rows, self.cols)
    }

    /// Applies `f` to every element.
    pub fn map(self, f: impl Fn(Expr) -> Expr) -> Mat {
        Mat { rows: self.rows, cols: self.cols, e: self.e.into_iter().map(f).collect() }
    }

    /// The transpose.
    pub fn transpose(&self) -> Mat {
        Mat::from_fn(self.cols, self.rows, |r, c| self.at(c, r).clone())
    }
}

/// The shape two operands broadcast to: equal shapes, a scalar against anything, a row vector
/// against a matrix with as many columns, a column vector against one with as many rows.
pub fn broadcast_shape(a: &Mat, b: &Mat) -> Option<(usize, usize)> {
    let dim = |x: usize, y: usize| {
        if x == y {
            Some(x)
        } else if x == 1 {
            Some(y)
        } else if y == 1 {
            Some(x)
        } else {
            None
        }
    };
    Some((dim(a.rows, b.rows)?, dim(a.cols, b.cols)?))
}

/// The element of `m` seen at (r, c) of a broadcast result.
pub fn bcast(m: &Mat, r: usize, c: usize) -> &Expr {
    m.at(if m.rows == 1 { 0 } else { r }, if m.cols == 1 { 0 } else { c })
}

/// Combines operands elementwise with broadcasting; None on a shape mismatch.
pub fn zip(args: &[&Mat], f: impl Fn(Vec<Expr>) -> Expr) -> Option<Mat> {
    let mut shape = (1, 1);
    for a in args {
        let (r, c) = broadcast_shape(&Mat { rows: shape.0, cols: shape.1, e: vec![] }, a)?;
        shape = (r, c);
    }
    Some(Mat::from_fn(shape.0, shape.1, |r, c| f(args.iter().map(|m| bcast(m, r, c).clone()).collect())))
}

/// `a op b` for two scalar expressions.
pub fn bin(op: BinOp, a: Expr, b: Expr) -> Expr {
    Expr::Binary(op, a, b)
}

/// Up to this many terms are added left to right, as written; longer sums (reductions of
/// large matrices) are added as a balanced tree of left-to-right chunks, so the expression
/// stays shallow (its depth grows with the logarithm of the length).
pub const LINEAR_SUM: usize = 64;

/// The sum of a list of expressions (0 when empty).
pub fn sum(items: impl IntoIterator<Item = Expr>) -> Expr {
    let v: Vec<Expr> = items.into_iter().collect();
    sum_slice(v)
}

fn sum_slice(mut v: Vec<Expr>) -> Expr {
    if v.len() <= LINEAR_SUM {
        return v.into_iter().reduce(|a, b| bin(BinOp::Add, a, b)).unwrap_or(Expr::Const(0.0));
    }
    let chunk = v.len().div_ceil(LINEAR_SUM).max(LINEAR_SUM);
    let mut parts = Vec::new();
    while !v.is_empty() {
        let rest = v.split_off(chunk.min(v.len()));
        parts.push(sum_slice(std::mem::replace(&mut v, rest)));
    }
    sum_slice(parts)
}

/// The matrix product; None when `a.cols != b.rows`.
pub fn matmul(a: &Mat, b: &Mat) -> Option<Mat> {
    (a.cols == b.rows).then(|| {
        Mat::from_fn(a.rows, b.cols, |r, c| {
            sum((0..a.cols).map(|k| bin(BinOp::Mul, a.at(r, k).clone(), b.at(k, c).clone())))
        })
    })
}

/// Horizontal concatenation; None when the row counts differ.
pub fn hcat(parts: &[Mat]) -> Option<Mat> {
    let rows = parts.first()?.rows;
    if parts.iter().any(|p| p.rows != rows) {
        return None;
    }
    let cols = parts.iter().map(|p| p.cols).sum();
    Some(Mat { rows, cols, e: parts.iter().flat_map(|p| p.e.iter().cloned()).collect() })
}

/// Vertical concatenation; None when the column counts differ.
pub fn vcat(parts: &[Mat]) -> Option<Mat> {
    let cols = parts.first()?.cols;
    if parts.iter().any(|p| p.cols != cols) {
        return None;
    }
    let rows = parts.iter().map(|p| p.rows).sum();
    let mut e = Vec::with_capacity(rows * cols);
    for c in 0..cols {
        for p in parts {
            e.extend((0..p.rows).map(|r| p.at(r, c).clone()));
        }
    }
    Some(Mat { rows, cols, e })
}

/// Reductions of one matrix argument to a scalar.
pub fn reduce(name: &str, m: &Mat) -> Option<Expr> {
    let items = m.e.iter().cloned();
    Some(match name {
        "sum" => sum(items),
        "product" => items.reduce(|a, b| bin(BinOp::Mul, a, b)).unwrap_or(Expr::Const(1.0)),
        "sqsum" => sum(items.map(|x| bin(BinOp::Mul, x.clone(), x))),
        "hypot" => Expr::Call(Func::Sqrt, vec![sum(items.map(|x| bin(BinOp::Mul, x.clone(), x)))]),
        "min" => items.reduce(|a, b| Expr::Call(Func::Min, vec![a, b]))?,
        "max" => items.reduce(|a, b| Expr::Call(Func::Max, vec![a, b]))?,
        _ => return None,
    })
}

/// `csum(M)`: the row totals as a column vector (sums across columns).
pub fn csum(m: &Mat) -> Mat {
    Mat::from_fn(m.rows, 1, |r, _| sum((0..m.cols).map(|c| m.at(r, c).clone())))
}

/// `rsum(M)`: the column totals as a row vector (sums across rows).
pub fn rsum(m: &Mat) -> Mat {
    Mat::from_fn(1, m.cols, |_, c| sum((0..m.rows).map(|r| m.at(r, c).clone())))
}

/// `diag(v)` of a vector: the square matrix with v on its diagonal; `diag(M)` of a matrix:
/// its diagonal as a column vector.
pub fn diag(m: &Mat) -> Mat {
    if m.rows == 1 || m.cols == 1 {
        let n = m.e.len();
        Mat::from_fn(n, n, |r, c| if r == c { m.e[r].clone() } else { Expr::Const(0.0) })
    } else {
        let n = m.rows.min(m.cols);
        Mat::from_fn(n, 1, |r, _| m.at(r, r).clone())
    }
}

/// `tril(M)` (`lower = true`) or `triu(M)`.
pub fn triangle(m: &Mat, lower: bool) -> Mat {
    Mat::from_fn(m.rows, m.cols, |r, c| {
        if (lower && r >= c) || (!lower && r <= c) {
            m.at(r, c).clone()
        } else {
            Expr::Const(0.0)
        }
    })
}

/// A constant matrix of zeros.
pub fn zeros(rows: usize, cols: usize) -> Mat {
    Mat::from_fn(rows, cols, |_, _| Expr::Const(0.0))
}

/// The identity.
pub fn eye(n: usize) -> Mat {
    Mat::from_fn(n, n, |r, c| Expr::Const(if r == c { 1.0 } else { 0.0 }))
}

/// Folds an expression to a number when it is made of constants only (each shared node
/// once).
pub fn const_value(e: &Expr) -> Option<f64> {
    let mut memo = Memo::new();
    let v = rewrite(e, &mut memo, |n, kids| {
        let k = |i: usize| kids[i].as_const();
        let v = match n.term() {
            Term::Const(v) => *v,
            Term::Unary(UnOp::Neg, _) => -k(0)?,
            Term::Unary(UnOp::Plus, _) => k(0)?,
            Term::Binary(op, ..) => {
                let (a, b) = (k(0)?, k(1)?);
                match op {
                    BinOp::Add => a + b,
                    BinOp::Sub => a - b,
                    BinOp::Mul => a * b,
                    BinOp::Div => a / b,
                    BinOp::Pow => libm::pow(a, b),
                    _ => return None,
                }
            }
            _ => return None,
        };
        Some(Expr::Const(v))
    })?;
    v.as_const()
}
