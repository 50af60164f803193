//! The velocity vector from beam range rates (SPEC A.5).
//!
//! Least squares over the valid beams: minimise Φ = Σ_i ((V, u_i) + V_i)², i.e. solve
//! (Σ u_i u_iᵀ) V = −Σ V_i u_i (Cholesky of the 3×3 normal matrix). For the seed's symmetric four-beam set this reduces to
//!
//! ```text
//! v_x = (V1 + V2 + V3 + V4) / (4 sin ψ)
//! v_y = (V1 − V2 − V3 + V4) / (2√2 cos ψ)
//! v_z = (V1 + V2 − V3 − V4) / (2√2 cos ψ)     (the seed prints the opposite sign)
//! ```
//!
//! With four beams there is one redundant measurement; the error velocity
//! e = ŵᵀV_meas/2 (ŵ the unit left null vector of the beam matrix, ŵ_1 > 0) is the
//! integrity figure: zero on consistent data, and each beam's least-squares residual is ±e.
//! For the seed's beams e = (V1 − V2 + V3 − V4)/4. With three beams e is undefined (`None`):
//! there is no redundancy.

use crate::beams::BeamSet;
use crate::linalg::{left_null_4, lstsq};
use crate::LanderError;
use radnav_core::InstrumentVector;

/// The velocity solution of one set of beam range rates.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocitySolution {
    /// Instrument velocity relative to the ground, instrument frame, m/s.
    pub velocity_mps: InstrumentVector,
    /// Error velocity, m/s (SPEC A.5). Signed ŵᵀV/2 for exactly four valid beams; `None`
    /// for three (no redundancy: the solve fits any three rates exactly, so there is no
    /// integrity figure); for five or more beams, the RMS least-squares residual
    /// (unsigned), since the left null space then has more than one dimension.
    pub error_velocity_mps: Option<f64>,
    /// Least-squares residual (V, u_i) + V_i of each beam, m/s; `None` for lost beams.
    pub residuals_mps: Vec<Option<f64>>,
    /// Number of beams used.
    pub beams_used: usize,
}

/// Check the measurement vector's length and finiteness and return the valid beams'
/// indices (0-based).
pub(crate) fn valid_beams(
    beams: &BeamSet,
    values: &[Option<f64>],
    what: &'static str,
) -> Result<Vec<usize>, LanderError> {
    if values.len() != beams.len() {
        return Err(LanderError::BeamCountMismatch {
            expected: beams.len(),
            got: values.len(),
        });
    }
    let mut idx = Vec::with_capacity(values.len());
    for (i, v) in values.iter().enumerate() {
        if let Some(v) = *v {
            if !v.is_finite() {
                return Err(LanderError::NonFinite {
                    what,
                    beam: i + 1,
                    value: v,
                });
            }
            idx.push(i);
        }
    }
    Ok(idx)
}

/// Solve the velocity vector from beam range rates V_i (m/s; `None` for a lost beam),
/// by least squares over the valid beams (SPEC A.5).
///
/// Errors: a length that does not match the beam set, a NaN/∞ rate, fewer than three
/// valid beams, or valid beams that do not span 3-D.
pub fn solve_velocity(
    beams: &BeamSet,
    range_rates_mps: &[Option<f64>],
) -> Result<VelocitySolution, LanderError> {
    let idx = valid_beams(beams, range_rates_mps, "range rate")?;
    let y: Vec<f64> = idx
        .iter()
        .map(|&i| -range_rates_mps[i].unwrap_or(0.0))
        .collect();
    let velocity_mps = lstsq(beams, &idx, &y)?;
    let residuals_mps: Vec<Option<f64>> = range_rates_mps
        .iter()
        .enumerate()
        .map(|(i, v)| v.map(|v| velocity_mps.dot(beams.u(i)) + v))
        .collect();
    let error_velocity_mps = match idx.len() {
        3 => None,
        4 => {
            let w = left_null_4(beams, &[idx[0], idx[1], idx[2], idx[3]]);
            Some(
                idx.iter()
                    .zip(w)
                    .map(|(&i, wi)| wi * range_rates_mps[i].unwrap_or(0.0))
                    .sum::<f64>()
                    / 2.0,
            )
        }
        n => {
            let ss: f64 = residuals_mps.iter().flatten().map(|r| r * r).sum();
            Some((ss / n as f64).sqrt())
        }
    };
    Ok(VelocitySolution {
        velocity_mps,
        error_velocity_mps,
        residuals_mps,
        beams_used: idx.len(),
    })
}

/// The seed's closed form for the symmetric four-beam set at angle ψ (radians), with the
/// corrected sign of v_z (SPEC A.5 and section 5). Returns (V, e) with e the error velocity
/// (V1 − V2 + V3 − V4)/4. A fast path and a test oracle for [`solve_velocity`].
pub fn closed_form_four(psi_rad: f64, v: [f64; 4]) -> (InstrumentVector, f64) {
    let [v1, v2, v3, v4] = v;
    let (s, c) = psi_rad.sin_cos();
    let k = 2.0 * std::f64::consts::SQRT_2 * c;
    (
        InstrumentVector::new(
            (v1 + v2 + v3 + v4) / (4.0 * s),
            (v1 - v2 - v3 + v4) / k,
            (v1 + v2 - v3 - v4) / k,
        ),
        (v1 - v2 + v3 - v4) / 4.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn all(v: &[f64]) -> Vec<Option<f64>> {
        v.iter().copied().map(Some).collect()
    }

    #[test]
    fn level_descent_and_sign_of_vz() {
        let beams = BeamSet::default();
        // Moving toward +Z: beams 3 and 4 (z > 0) see the distance shrink: V_3, V_4 < 0.
        let v = InstrumentVector::new(0.0, 0.0, 1.0);
        let r = beams.range_rates(v);
        assert!(r[2] < 0.0 && r[3] < 0.0 && r[0] > 0.0 && r[1] > 0.0);
        let sol = solve_velocity(&beams, &all(&r)).unwrap();
        assert!((sol.velocity_mps - v).norm() < 1e-14);
        let (cf, e) = closed_form_four(70f64.to_radians(), [r[0], r[1], r[2], r[3]]);
        assert!((cf - v).norm() < 1e-14, "closed form {cf:?}");
        assert!(e.abs() < 1e-15);
    }

    #[test]
    fn biased_beam_shows_in_error_velocity() {
        let beams = BeamSet::default();
        let mut r = beams.range_rates(InstrumentVector::new(-2.0, 0.3, -0.1));
        r[2] += 0.4;
        let sol = solve_velocity(&beams, &all(&r)).unwrap();
        assert_relative_eq!(sol.error_velocity_mps.unwrap(), 0.1, epsilon = 1e-12);
        for (i, res) in sol.residuals_mps.iter().enumerate() {
            assert_relative_eq!(res.unwrap().abs(), 0.1, epsilon = 1e-12);
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            assert_relative_eq!(res.unwrap(), sign * 0.1, epsilon = 1e-12);
        }
    }

    #[test]
    fn three_beams_have_no_error_velocity() {
        let beams = BeamSet::default();
        let mut r = all(&beams.range_rates(InstrumentVector::new(-2.0, 0.3, -0.1)));
        r[2] = Some(r[2].unwrap() + 0.4);
        let four = solve_velocity(&beams, &r).unwrap();
        assert!(four.error_velocity_mps.is_some_and(|e| e.abs() > 0.09));
        for lost in 0..4 {
            let mut three = r.clone();
            three[lost] = None;
            let sol = solve_velocity(&beams, &three).unwrap();
            assert_eq!(sol.beams_used, 3);
            assert_eq!(sol.error_velocity_mps, None, "beam {} lost", lost + 1);
        }
    }

    #[test]
    fn errors_on_bad_input() {
        let beams = BeamSet::default();
        assert!(matches!(
            solve_velocity(&beams, &[Some(1.0), None, None, Some(2.0)]),
            Err(LanderError::TooFewBeams { valid: 2, .. })
        ));
        assert!(matches!(
            solve_velocity(&beams, &[Some(1.0), Some(f64::NAN), Some(1.0), Some(2.0)]),
            Err(LanderError::NonFinite { beam: 2, .. })
        ));
        assert!(matches!(
            solve_velocity(
                &beams,
                &[Some(1.0), Some(f64::INFINITY), Some(1.0), Some(2.0)]
            ),
            Err(LanderError::NonFinite { beam: 2, .. })
        ));
        assert!(matches!(
            solve_velocity(&beams, &[Some(1.0); 3]),
            Err(LanderError::BeamCountMismatch {
                expected: 4,
                got: 3
            })
        ));
        // Three of five beams coplanar with the origin: degenerate when the others are lost.
        let b = BeamSet::new(&[(0.0, 0.0), (0.0, 1.0), (0.0, 2.0), (1.2, 0.5)]).unwrap();
        assert!(matches!(
            solve_velocity(&b, &[Some(1.0), Some(1.0), Some(1.0), None]),
            Err(LanderError::DegenerateGeometry { .. })
        ));
    }

    proptest! {
        #[test]
        fn velocity_round_trips(vx in -100.0..100.0f64, vy in -50.0..50.0f64, vz in -50.0..50.0f64,
                                psi_deg in 30.0..85.0f64, lost in 0usize..5) {
            let beams = BeamSet::default_four(psi_deg.to_radians());
            let v = InstrumentVector::new(vx, vy, vz);
            let mut r: Vec<Option<f64>> = all(&beams.range_rates(v));
            if lost < 4 { r[lost] = None; }
            let sol = solve_velocity(&beams, &r).unwrap();
            let scale = v.norm().max(1.0);
            prop_assert!((sol.velocity_mps - v).norm() <= 1e-12 * scale);
            match sol.error_velocity_mps {
                Some(e) => prop_assert!(lost == 4 && e.abs() <= 1e-12 * scale),
                None => prop_assert!(lost < 4, "four beams give an error velocity"),
            }
        }

        #[test]
        fn closed_form_agrees_with_least_squares(v in proptest::array::uniform4(-30.0..30.0f64),
                                                 psi_deg in 20.0..85.0f64) {
            let beams = BeamSet::default_four(psi_deg.to_radians());
            let sol = solve_velocity(&beams, &all(&v)).unwrap();
            let (cf, e) = closed_form_four(psi_deg.to_radians(), v);
            prop_assert!((sol.velocity_mps - cf).norm() <= 1e-11 * (1.0 + cf.norm()));
            let got = sol.error_velocity_mps.unwrap();
            prop_assert!((got - e).abs() <= 1e-12 * (1.0 + e.abs()));
        }

        #[test]
        fn general_beam_sets_round_trip(psis in proptest::array::uniform5(0.5..1.4f64),
                                        phis in proptest::array::uniform5(0.0..std::f64::consts::TAU),
                                        v in proptest::array::uniform3(-20.0..20.0f64)) {
            let angles: Vec<(f64, f64)> = psis.iter().copied().zip(phis).collect();
            if let Ok(beams) = BeamSet::new(&angles) {
                let v = InstrumentVector::from_array(v);
                match solve_velocity(&beams, &all(&beams.range_rates(v))) {
                    Ok(sol) => prop_assert!((sol.velocity_mps - v).norm() <= 1e-8 * (1.0 + v.norm())),
                    Err(LanderError::DegenerateGeometry { .. }) => {}
                    Err(e) => prop_assert!(false, "unexpected error {e}"),
                }
            }
        }
    }
}
