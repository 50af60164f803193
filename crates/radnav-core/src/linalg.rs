//! Small dense linear algebra of fixed size, without allocation: the one choice for the
//! normal equations of both systems (the landing radar's 3×3 beam geometry, the transit
//! radar's 5-parameter track problems). The Kalman filters use nalgebra, whose general
//! matrices they need.
//!
//! [`Cholesky`] factors a symmetric positive-definite matrix as L·Lᵀ, with the caller's
//! test of each pivot; [`ScaledCholesky`] factors D·N·D, D = diag(N)^(−1/2), so that
//! parameters of very different units (m/s, m, s) condition well; [`solve_general`] is
//! Gaussian elimination with partial pivoting for a square system that is not symmetric.
//! Each element is computed by the same sequence of operations as the textbook
//! recurrence (k ascending), so the results are reproducible bit for bit.

// Index loops read like the matrix algebra they implement.
#![allow(clippy::needless_range_loop)]

/// A pivot the factorisation refused: its index and its value (before the square root).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefusedPivot {
    /// The diagonal index.
    pub index: usize,
    /// The pivot d_jj = a_jj − Σ_k l_jk².
    pub value: f64,
}

/// The lower Cholesky factor L of a symmetric positive-definite A = L·Lᵀ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cholesky<const N: usize> {
    l: [[f64; N]; N],
}

impl<const N: usize> Cholesky<N> {
    /// Factor `a` (only its lower triangle is read). `pivot_ok` accepts each pivot
    /// d_jj before its square root is taken; the first it refuses is the error.
    pub fn new(a: &[[f64; N]; N], pivot_ok: impl Fn(f64) -> bool) -> Result<Self, RefusedPivot> {
        let mut l = [[0.0f64; N]; N];
        for j in 0..N {
            let mut d = a[j][j];
            for k in 0..j {
                d -= l[j][k] * l[j][k];
            }
            if !pivot_ok(d) {
                return Err(RefusedPivot { index: j, value: d });
            }
            let djj = d.sqrt();
            l[j][j] = djj;
            for i in (j + 1)..N {
                let mut s = a[i][j];
                for k in 0..j {
                    s -= l[i][k] * l[j][k];
                }
                l[i][j] = s / djj;
            }
        }
        Ok(Self { l })
    }

    /// Solve A x = b by forward and back substitution.
    pub fn solve(&self, b: &[f64; N]) -> [f64; N] {
        let l = &self.l;
        let mut y = [0.0; N];
        for i in 0..N {
            let mut s = b[i];
            for k in 0..i {
                s -= l[i][k] * y[k];
            }
            y[i] = s / l[i][i];
        }
        let mut x = [0.0; N];
        for i in (0..N).rev() {
            let mut s = y[i];
            for k in (i + 1)..N {
                s -= l[k][i] * x[k];
            }
            x[i] = s / l[i][i];
        }
        x
    }
}

/// The Cholesky factor of D·N·D for a symmetric positive-definite N,
/// D = diag(N)^(−1/2).
#[derive(Copy, Clone, Debug)]
pub struct ScaledCholesky<const N: usize> {
    c: Cholesky<N>,
    d: [f64; N],
}

impl<const N: usize> ScaledCholesky<N> {
    /// Factor `n`. Returns `None` when it is not (numerically) positive definite: a
    /// scaled pivot below `min_pivot` (e.g. 1e-14) or a non-finite entry.
    pub fn new(n: &[[f64; N]; N], min_pivot: f64) -> Option<Self> {
        let mut d = [0.0; N];
        for i in 0..N {
            if !(n[i][i] > 0.0 && n[i][i].is_finite()) {
                return None;
            }
            d[i] = 1.0 / n[i][i].sqrt();
        }
        let mut m = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..=i {
                m[i][j] = n[i][j] * d[i] * d[j];
            }
        }
        let ok = |p: f64| !(p.is_nan() || p <= min_pivot || !p.is_finite());
        let c = Cholesky::new(&m, ok).ok()?;
        Some(Self { c, d })
    }

    /// Solve N x = b.
    pub fn solve(&self, b: &[f64; N]) -> [f64; N] {
        let mut bd = [0.0; N];
        for i in 0..N {
            bd[i] = b[i] * self.d[i];
        }
        let mut x = self.c.solve(&bd);
        for i in 0..N {
            x[i] *= self.d[i];
        }
        x
    }

    /// N⁻¹ (a covariance, when N is an information matrix), by solving for unit columns.
    pub fn inverse(&self) -> [[f64; N]; N] {
        let mut out = [[0.0; N]; N];
        for j in 0..N {
            let mut e = [0.0; N];
            e[j] = 1.0;
            let col = self.solve(&e);
            for i in 0..N {
                out[i][j] = col[i];
            }
        }
        // Symmetrise the rounding.
        for i in 0..N {
            for j in 0..i {
                let v = 0.5 * (out[i][j] + out[j][i]);
                out[i][j] = v;
                out[j][i] = v;
            }
        }
        out
    }
}

/// Solve a general square system A x = b by Gaussian elimination with partial pivoting;
/// `None` when A is singular to working precision.
pub fn solve_general<const N: usize>(a: &[[f64; N]; N], b: &[f64; N]) -> Option<[f64; N]> {
    let mut m = *a;
    let mut x = *b;
    let scale = m
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0f64, |acc, v| acc.max(v.abs()));
    for c in 0..N {
        let p = (c..N).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))?;
        if m[p][c].is_nan() || m[p][c].abs() <= 1e-300 * scale.max(1e-300) {
            return None;
        }
        m.swap(c, p);
        x.swap(c, p);
        for r in c + 1..N {
            let f = m[r][c] / m[c][c];
            for k in c..N {
                m[r][k] -= f * m[c][k];
            }
            x[r] -= f * x[c];
        }
    }
    for i in (0..N).rev() {
        let mut s = x[i];
        for k in i + 1..N {
            s -= m[i][k] * x[k];
        }
        x[i] = s / m[i][i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_and_inverts_badly_scaled_spd() {
        // N = Sᵀ S with columns of very different scales.
        let s = [[1e3, 2.0, 0.1], [0.0, 3e-3, 0.5], [4e2, 0.0, 7e-6]];
        let mut n = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                n[i][j] = (0..3).map(|k| s[k][i] * s[k][j]).sum();
            }
        }
        let ch = ScaledCholesky::new(&n, 1e-14).unwrap();
        let inv = ch.inverse();
        for i in 0..3 {
            for j in 0..3 {
                let p: f64 = (0..3).map(|k| n[i][k] * inv[k][j]).sum();
                assert!((p - if i == j { 1.0 } else { 0.0 }).abs() < 1e-8, "{p}");
            }
        }
        let b = [1.0, -2.0, 3.0];
        let x = solve_general(&n, &b).unwrap();
        let y = ch.solve(&b);
        for i in 0..3 {
            assert!(
                (x[i] - y[i]).abs() <= 1e-8 * x[i].abs().max(1e-30),
                "{} {}",
                x[i],
                y[i]
            );
        }
    }

    #[test]
    fn cholesky_factor_reproduces_the_matrix_and_refuses_a_bad_pivot() {
        let a = [[4.0, 2.0, 0.4], [2.0, 5.0, 1.0], [0.4, 1.0, 3.0]];
        let c = Cholesky::new(&a, |p| p > 0.0).unwrap();
        let x = c.solve(&[1.0, 2.0, 3.0]);
        for i in 0..3 {
            let ax: f64 = (0..3).map(|k| a[i][k] * x[k]).sum();
            assert!((ax - [1.0, 2.0, 3.0][i]).abs() < 1e-14, "{ax}");
        }
        let e = Cholesky::new(&[[1.0, 1.0], [1.0, 1.0]], |p| p > 1e-12).unwrap_err();
        assert_eq!(e.index, 1);
        assert_eq!(e.value, 0.0);
    }

    #[test]
    fn singular_is_none() {
        let n = [[1.0, 1.0], [1.0, 1.0]];
        assert!(ScaledCholesky::new(&n, 1e-14).is_none());
        assert!(solve_general(&n, &[1.0, 2.0]).is_none());
    }
}
