//! The small least-squares kernel shared by the velocity (SPEC A.5) and the plane fit
//! (SPEC A.6): both solve `A x ≈ y` with A the matrix whose rows are the valid beams' unit
//! vectors u_iᵀ.
//!
//! The 3×3 normal matrix N = Σ u_i u_iᵀ is factored by Cholesky (no explicit inverse;
//! `radnav_core::linalg::Cholesky`).
//! Its conditioning is checked: valid beams that do not span 3-D space (coplanar beams,
//! fewer than three beams) give [`LanderError::DegenerateGeometry`]. For the seed's beams
//! cond(N) ≈ 15, so the normal equations lose nothing measurable against QR; a test
//! checks the solution against an independent Householder QR.

// Index loops read like the matrix algebra they implement.
#![allow(clippy::needless_range_loop)]

use crate::beams::BeamSet;
use crate::LanderError;
use radnav_core::linalg::Cholesky;
use radnav_core::InstrumentVector;

/// The relative pivot below which the beam geometry is called degenerate.
const MIN_RELATIVE_PIVOT: f64 = 1e-10;

/// The Cholesky factor of N = Σ u_i u_iᵀ over a subset of the beams.
#[derive(Debug, Clone, Copy)]
pub struct Normal3 {
    /// N = L Lᵀ.
    c: Cholesky<3>,
}

impl Normal3 {
    /// Factor the normal matrix of the beams `idx` (0-based) of `beams`.
    pub fn from_beams(beams: &BeamSet, idx: &[usize]) -> Result<Self, LanderError> {
        if idx.len() < 3 {
            return Err(LanderError::TooFewBeams {
                valid: idx.len(),
                needed: 3,
            });
        }
        let mut n = [[0.0f64; 3]; 3];
        for &i in idx {
            let u = beams.u(i).to_array();
            for r in 0..3 {
                for c in 0..3 {
                    n[r][c] += u[r] * u[c];
                }
            }
        }
        let scale = n[0][0] + n[1][1] + n[2][2];
        let ok = |d: f64| !(d.is_nan() || d <= MIN_RELATIVE_PIVOT * scale);
        let c = Cholesky::new(&n, ok).map_err(|p| LanderError::DegenerateGeometry {
            beams: idx.iter().map(|i| i + 1).collect(),
            condition: p.value / scale,
        })?;
        Ok(Self { c })
    }

    /// Solve N x = b by forward and back substitution.
    pub fn solve(&self, b: [f64; 3]) -> [f64; 3] {
        self.c.solve(&b)
    }
}

/// Least-squares solution of u_iᵀ x ≈ y_i over the beams `idx` (0-based), with one step of
/// iterative refinement so the result is as accurate as a QR solve.
pub fn lstsq(beams: &BeamSet, idx: &[usize], y: &[f64]) -> Result<InstrumentVector, LanderError> {
    let f = Normal3::from_beams(beams, idx)?;
    let rhs = |x: Option<[f64; 3]>| {
        let mut b = [0.0; 3];
        for (&i, &yi) in idx.iter().zip(y) {
            let u = beams.u(i);
            let r = match x {
                None => yi,
                Some(x) => yi - u.dot(InstrumentVector::from_array(x)),
            };
            let u = u.to_array();
            for c in 0..3 {
                b[c] += u[c] * r;
            }
        }
        b
    };
    let x0 = f.solve(rhs(None));
    let dx = f.solve(rhs(Some(x0)));
    Ok(InstrumentVector::new(
        x0[0] + dx[0],
        x0[1] + dx[1],
        x0[2] + dx[2],
    ))
}

/// The unit vector ŵ spanning the left null space of the 4×3 beam matrix of exactly four
/// beams (ŵᵀA = 0), signed so that its first non-zero component is positive.
///
/// By Cramer's rule w_i = (−1)^i det(A without row i). For the seed's beams
/// ŵ = (1, −1, 1, −1)/2.
pub fn left_null_4(beams: &BeamSet, idx: &[usize; 4]) -> [f64; 4] {
    let rows: [[f64; 3]; 4] = idx.map(|i| beams.u(i).to_array());
    let det3 = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
        a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0])
    };
    let mut w = [
        det3(rows[1], rows[2], rows[3]),
        -det3(rows[0], rows[2], rows[3]),
        det3(rows[0], rows[1], rows[3]),
        -det3(rows[0], rows[1], rows[2]),
    ];
    let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
    let lead = w
        .iter()
        .copied()
        .find(|x| x.abs() > 1e-12 * norm)
        .unwrap_or(1.0);
    let s = lead.signum() / norm;
    for x in &mut w {
        *x *= s;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    /// An independent least-squares solve by Householder QR of the n×3 matrix.
    fn qr_lstsq(a: &[[f64; 3]], y: &[f64]) -> [f64; 3] {
        let n = a.len();
        let mut m: Vec<[f64; 4]> = a
            .iter()
            .zip(y)
            .map(|(r, &yi)| [r[0], r[1], r[2], yi])
            .collect();
        for j in 0..3 {
            let norm = (j..n).map(|i| m[i][j] * m[i][j]).sum::<f64>().sqrt();
            let alpha = if m[j][j] > 0.0 { -norm } else { norm };
            let mut v: Vec<f64> = (0..n).map(|i| if i < j { 0.0 } else { m[i][j] }).collect();
            v[j] -= alpha;
            let vv: f64 = v.iter().map(|x| x * x).sum();
            for c in j..4 {
                let dot: f64 = (j..n).map(|i| v[i] * m[i][c]).sum();
                for i in j..n {
                    m[i][c] -= 2.0 * v[i] * dot / vv;
                }
            }
        }
        let mut x = [0.0; 3];
        for i in (0..3).rev() {
            let mut s = m[i][3];
            for k in (i + 1)..3 {
                s -= m[i][k] * x[k];
            }
            x[i] = s / m[i][i];
        }
        x
    }

    #[test]
    fn lstsq_matches_householder_qr() {
        let beams =
            BeamSet::new(&[(1.2, 0.3), (1.1, 1.9), (1.25, 3.4), (1.3, 5.0), (0.9, 2.5)]).unwrap();
        let idx: Vec<usize> = (0..5).collect();
        let y = [0.3, -1.7, 2.2, 0.05, -0.4];
        let x = lstsq(&beams, &idx, &y).unwrap();
        let a: Vec<[f64; 3]> = idx.iter().map(|&i| beams.u(i).to_array()).collect();
        let xq = qr_lstsq(&a, &y);
        for c in 0..3 {
            assert_abs_diff_eq!(x.to_array()[c], xq[c], epsilon = 1e-13);
        }
    }

    #[test]
    fn default_null_vector() {
        let beams = BeamSet::default();
        let w = left_null_4(&beams, &[0, 1, 2, 3]);
        for (wi, e) in w.iter().zip([0.5, -0.5, 0.5, -0.5]) {
            assert_abs_diff_eq!(*wi, e, epsilon = 1e-15);
        }
    }
}
