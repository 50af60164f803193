//! The surface normal and the tilt angles (SPEC A.6).
//!
//! Beam points P_i = D_i·u_i lie on the surface. Two estimators:
//!
//! - [`seed_normal`]: the seed's averaged cross products. For a triple (i, j, k),
//!   n_ijk = (P_j − P_i) × (P_k − P_i), and n_4231 = (P_4 − P_2) × (P_3 − P_1);
//!   ñ = (n_142 + n_143 + n_243 + n_213 + n_4231)/5 (un-normalised), then oriented toward
//!   the instrument (ñ_x > 0) and normalised. The seed printed n_214 — the same triangle as
//!   n_142 — in place of n_213; [`SeedVariant::Literal`] keeps that list.
//! - [`lsq_plane`]: the least-squares plane fit. For a plane n·p = −h,
//!   1/D_i = −(n·u_i)/h is linear in g = −n/h and is solved with the same beam matrix as
//!   the velocity; n = −g/|g|, h = 1/|g|. With four or more beams the fit has a residual:
//!   the planarity figure.
//!
//! Angles (deviation of the normal from OX in the planes OXY and OXZ):
//! θ_xy = atan2(n_y, n_x), θ_xz = atan2(n_z, n_x).

use crate::beams::BeamSet;
use crate::linalg::lstsq;
use crate::velocity::valid_beams;
use crate::LanderError;
use radnav_core::InstrumentVector;

/// Which list of triangles the seed estimator averages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SeedVariant {
    /// n_142, n_143, n_243, n_213, n_4231 (SPEC A.6).
    #[default]
    Corrected,
    /// The seed's printed list n_142, n_143, n_243, n_214, n_4231 (n_214 repeats n_142).
    Literal,
}

/// A surface estimate in the instrument frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceEstimate {
    /// Unit normal of the surface, pointing toward the instrument (n_x > 0 for a lander
    /// above level ground).
    pub normal: InstrumentVector,
    /// θ_xy = atan2(n_y, n_x), radians.
    pub theta_xy_rad: f64,
    /// θ_xz = atan2(n_z, n_x), radians.
    pub theta_xz_rad: f64,
    /// Height of the instrument above the plane, m: for `lsq` the fitted h; for the seed
    /// method the mean of −n·P_i over the beams.
    pub height_m: f64,
    /// Planarity residual (dimensionless): the RMS over the beams of D_i·r_i, r_i the fit
    /// residual of 1/D_i — to first order the RMS relative range misfit to the best plane.
    /// Zero with three beams; for the seed method, the same figure for its normal and
    /// height.
    pub planarity: f64,
}

impl SurfaceEstimate {
    fn from_normal(normal: InstrumentVector, height_m: f64, planarity: f64) -> Self {
        Self {
            normal,
            theta_xy_rad: normal.y().atan2(normal.x()),
            theta_xz_rad: normal.z().atan2(normal.x()),
            height_m,
            planarity,
        }
    }
}

/// Check the ranges (finite, positive) and return the valid beams' indices (0-based).
fn valid_ranges(beams: &BeamSet, ranges_m: &[Option<f64>]) -> Result<Vec<usize>, LanderError> {
    let idx = valid_beams(beams, ranges_m, "range")?;
    for &i in &idx {
        let d = ranges_m[i].unwrap_or(0.0);
        if d <= 0.0 {
            return Err(LanderError::NonPositiveRange {
                beam: i + 1,
                value: d,
            });
        }
    }
    Ok(idx)
}

/// The planarity residual of the points D_i·u_i against the plane n·p = −h
/// (see [`SurfaceEstimate::planarity`]).
fn planarity(beams: &BeamSet, idx: &[usize], ranges_m: &[Option<f64>], g: InstrumentVector) -> f64 {
    if idx.len() <= 3 {
        return 0.0;
    }
    let ss: f64 = idx
        .iter()
        .map(|&i| {
            let d = ranges_m[i].unwrap_or(0.0);
            let r = 1.0 / d - beams.u(i).dot(g);
            (d * r) * (d * r)
        })
        .sum();
    (ss / idx.len() as f64).sqrt()
}

/// The seed's surface normal from four beam ranges (SPEC A.6). Needs a four-beam set and
/// all four ranges positive and finite.
pub fn seed_normal(
    beams: &BeamSet,
    ranges_m: &[Option<f64>],
    variant: SeedVariant,
) -> Result<SurfaceEstimate, LanderError> {
    if beams.len() != 4 {
        return Err(LanderError::InvalidBeamSet(format!(
            "the seed's normal method needs exactly 4 beams, the set has {}",
            beams.len()
        )));
    }
    let idx = valid_ranges(beams, ranges_m)?;
    if idx.len() < 4 {
        return Err(LanderError::TooFewBeams {
            valid: idx.len(),
            needed: 4,
        });
    }
    let p: Vec<InstrumentVector> = (0..4)
        .map(|i| beams.u(i) * ranges_m[i].unwrap_or(0.0))
        .collect();
    // 1-based triangle normal n_ijk = (P_j − P_i) × (P_k − P_i).
    let tri = |i: usize, j: usize, k: usize| (p[j - 1] - p[i - 1]).cross(p[k - 1] - p[i - 1]);
    let fourth = match variant {
        SeedVariant::Corrected => tri(2, 1, 3),
        SeedVariant::Literal => tri(2, 1, 4),
    };
    let sum =
        tri(1, 4, 2) + tri(1, 4, 3) + tri(2, 4, 3) + fourth + (p[3] - p[1]).cross(p[2] - p[0]);
    let mean = sum * 0.2;
    let n = mean
        .normalize()
        .ok_or_else(|| LanderError::NoSurface("the beam points are collinear".into()))?;
    let n = if n.x() < 0.0 { -n } else { n };
    let height_m = -p.iter().map(|pi| n.dot(*pi)).sum::<f64>() / 4.0;
    let g = n * (-1.0 / height_m);
    Ok(SurfaceEstimate::from_normal(
        n,
        height_m,
        planarity(beams, &idx, ranges_m, g),
    ))
}

/// The least-squares plane through the beam points (SPEC A.6): unit normal toward the
/// instrument, height above the plane and planarity residual. Works for any beam set with
/// three or more valid ranges (`None` marks a lost beam).
pub fn lsq_plane(
    beams: &BeamSet,
    ranges_m: &[Option<f64>],
) -> Result<SurfaceEstimate, LanderError> {
    let idx = valid_ranges(beams, ranges_m)?;
    let y: Vec<f64> = idx
        .iter()
        .map(|&i| 1.0 / ranges_m[i].unwrap_or(1.0))
        .collect();
    let g = lstsq(beams, &idx, &y)?;
    let gn = g.norm();
    let n = (-g)
        .normalize()
        .ok_or_else(|| LanderError::NoSurface("the fitted plane is at infinity".into()))?;
    if !gn.is_finite() || gn <= 0.0 {
        return Err(LanderError::NoSurface(
            "the fitted plane is degenerate".into(),
        ));
    }
    // Every beam point must lie below the instrument on the fitted plane: n·u_i < 0.
    if let Some(&i) = idx.iter().find(|&&i| n.dot(beams.u(i)) >= 0.0) {
        return Err(LanderError::NoSurface(format!(
            "beam {} would point away from the fitted plane",
            i + 1
        )));
    }
    Ok(SurfaceEstimate::from_normal(
        n,
        1.0 / gn,
        planarity(beams, &idx, ranges_m, g),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;

    /// A unit normal tilted by θ_xy and θ_xz as defined by the SPEC's angles.
    fn normal_from_angles(txy: f64, txz: f64) -> InstrumentVector {
        InstrumentVector::new(1.0, txy.tan(), txz.tan())
            .normalize()
            .unwrap()
    }

    #[test]
    fn level_surface() {
        let beams = BeamSet::default();
        let d = 1000.0 / 70f64.to_radians().sin();
        let r = vec![Some(d); 4];
        for est in [
            seed_normal(&beams, &r, SeedVariant::Corrected).unwrap(),
            seed_normal(&beams, &r, SeedVariant::Literal).unwrap(),
            lsq_plane(&beams, &r).unwrap(),
        ] {
            assert_abs_diff_eq!(est.normal.x(), 1.0, epsilon = 1e-14);
            assert_abs_diff_eq!(est.theta_xy_rad, 0.0, epsilon = 1e-14);
            assert_abs_diff_eq!(est.theta_xz_rad, 0.0, epsilon = 1e-14);
            assert_abs_diff_eq!(est.height_m, 1000.0, epsilon = 1e-9);
            assert_abs_diff_eq!(est.planarity, 0.0, epsilon = 1e-14);
        }
    }

    #[test]
    fn sign_of_the_angles() {
        // Ground rising toward +Y: beams with y > 0 (2 and 3) see shorter ranges; the
        // normal leans toward −Y, so θ_xy < 0.
        let beams = BeamSet::default();
        let n = normal_from_angles(-0.2, 0.0);
        let r = beams.ranges_to_plane(n, 1000.0);
        assert!(r[1].unwrap() < r[0].unwrap() && r[2].unwrap() < r[3].unwrap());
        let est = seed_normal(&beams, &r, SeedVariant::Corrected).unwrap();
        assert_abs_diff_eq!(est.theta_xy_rad, -0.2, epsilon = 1e-12);
        assert_abs_diff_eq!(est.theta_xz_rad, 0.0, epsilon = 1e-12);
    }

    #[test]
    fn non_planar_points_show_in_planarity() {
        let beams = BeamSet::default();
        let mut r = beams.ranges_to_plane(normal_from_angles(0.1, -0.05), 800.0);
        r[0] = r[0].map(|d| d * 1.02);
        let est = lsq_plane(&beams, &r).unwrap();
        assert!(est.planarity > 1e-3, "planarity {}", est.planarity);
        // The seed's printed triangle list weights beam 1 differently: off a plane the
        // two lists give different normals.
        let a = seed_normal(&beams, &r, SeedVariant::Corrected).unwrap();
        let b = seed_normal(&beams, &r, SeedVariant::Literal).unwrap();
        assert!((a.normal - b.normal).norm() > 1e-4, "{a:?} {b:?}");
    }

    #[test]
    fn bad_ranges_are_errors() {
        let beams = BeamSet::default();
        assert!(matches!(
            lsq_plane(&beams, &[Some(1.0), Some(0.0), Some(1.0), Some(1.0)]),
            Err(LanderError::NonPositiveRange { beam: 2, .. })
        ));
        assert!(matches!(
            lsq_plane(&beams, &[Some(1.0), Some(-3.0), Some(1.0), Some(1.0)]),
            Err(LanderError::NonPositiveRange { beam: 2, .. })
        ));
        assert!(matches!(
            seed_normal(
                &beams,
                &[Some(1.0), Some(1.0), Some(f64::NAN), Some(1.0)],
                SeedVariant::Corrected
            ),
            Err(LanderError::NonFinite { beam: 3, .. })
        ));
        assert!(matches!(
            seed_normal(
                &beams,
                &[Some(1.0), None, Some(1.0), Some(1.0)],
                SeedVariant::Corrected
            ),
            Err(LanderError::TooFewBeams {
                valid: 3,
                needed: 4
            })
        ));
        assert!(lsq_plane(&beams, &[Some(1.0), None, None, Some(1.0)]).is_err());
    }

    proptest! {
        #[test]
        fn planes_round_trip(txy in -0.5..0.5f64, txz in -0.5..0.5f64, h in 1.0..8000.0f64,
                             psi_deg in 55.0..85.0f64, lost in 0usize..5) {
            let beams = BeamSet::default_four(psi_deg.to_radians());
            let n = normal_from_angles(txy, txz);
            let r = beams.ranges_to_plane(n, h);
            prop_assume!(r.iter().all(|d| d.is_some()));
            for est in [seed_normal(&beams, &r, SeedVariant::Corrected).unwrap(),
                        seed_normal(&beams, &r, SeedVariant::Literal).unwrap(),
                        lsq_plane(&beams, &r).unwrap()] {
                prop_assert!((est.normal - n).norm() < 1e-10);
                prop_assert!((est.theta_xy_rad - txy).abs() < 1e-10);
                prop_assert!((est.theta_xz_rad - txz).abs() < 1e-10);
                prop_assert!((est.height_m - h).abs() < 1e-9 * h);
                prop_assert!(est.planarity < 1e-12);
            }
            let mut r3 = r.clone();
            if lost < 4 { r3[lost] = None; }
            let est = lsq_plane(&beams, &r3).unwrap();
            prop_assert!((est.normal - n).norm() < 1e-10);
            prop_assert!((est.height_m - h).abs() < 1e-9 * h);
        }
    }
}
