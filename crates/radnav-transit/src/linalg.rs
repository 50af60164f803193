//! Small dense linear algebra for the 5-parameter track problems: a Cholesky factor with
//! Jacobi (diagonal) scaling, so that parameters of very different units (m/s, m, s)
//! condition well. Fixed sizes, no allocation.

// Index loops read like the matrix algebra they implement.
#![allow(clippy::needless_range_loop)]

/// Cholesky factor of D·N·D for a symmetric positive-definite N, D = diag(N)^(−1/2).
#[derive(Copy, Clone, Debug)]
pub struct ScaledCholesky<const N: usize> {
    l: [[f64; N]; N],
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
        let mut l = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..=i {
                let mut sum = n[i][j] * d[i] * d[j];
                for k in 0..j {
                    sum -= l[i][k] * l[j][k];
                }
                if i == j {
                    if sum.is_nan() || sum <= min_pivot || !sum.is_finite() {
                        return None;
                    }
                    l[i][i] = sum.sqrt();
                } else {
                    l[i][j] = sum / l[j][j];
                }
            }
        }
        Some(Self { l, d })
    }

    /// Solve N x = b.
    pub fn solve(&self, b: &[f64; N]) -> [f64; N] {
        let mut y = [0.0; N];
        for i in 0..N {
            let mut s = b[i] * self.d[i];
            for k in 0..i {
                s -= self.l[i][k] * y[k];
            }
            y[i] = s / self.l[i][i];
        }
        let mut x = [0.0; N];
        for i in (0..N).rev() {
            let mut s = y[i];
            for k in i + 1..N {
                s -= self.l[k][i] * x[k];
            }
            x[i] = s / self.l[i][i];
        }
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
    fn singular_is_none() {
        let n = [[1.0, 1.0], [1.0, 1.0]];
        assert!(ScaledCholesky::new(&n, 1e-14).is_none());
        assert!(solve_general(&n, &[1.0, 2.0]).is_none());
    }
}
