//! Instrument frame and beam geometry (SPEC A.1).
//!
//! Beam i has the unit vector
//!
//! ```text
//! u_i = ( -sin ψ_i ,  cos ψ_i cos φ_i ,  -cos ψ_i sin φ_i )
//! ```
//!
//! in the instrument frame OXYZ (+X away from the surface). ψ_i is the angle between the
//! beam and the plane OYZ (default 70°, i.e. 20° off nadir); φ_i is the beam's azimuth in
//! OYZ. The seed's four beams have φ_i = 225° − 90°·i = 135°, 45°, −45°, −135°.

use crate::LanderError;
use radnav_core::InstrumentVector;

/// One beam: its two angles (radians) and its unit vector in the instrument frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beam {
    /// Angle between the beam and the plane OYZ, radians.
    pub psi_rad: f64,
    /// Azimuth of the beam in the OYZ plane, radians (SPEC A.1 convention).
    pub phi_rad: f64,
    /// Unit vector of the beam, pointing from the instrument toward the surface.
    pub u: InstrumentVector,
}

impl Beam {
    /// The beam with angles ψ and φ (radians): u = (−sin ψ, cos ψ cos φ, −cos ψ sin φ).
    pub fn new(psi_rad: f64, phi_rad: f64) -> Result<Self, LanderError> {
        if !psi_rad.is_finite() || !phi_rad.is_finite() {
            return Err(LanderError::InvalidBeamSet(format!(
                "beam angles must be finite (psi {psi_rad} rad, phi {phi_rad} rad)"
            )));
        }
        let (sp, cp) = psi_rad.sin_cos();
        let (sf, cf) = phi_rad.sin_cos();
        Ok(Self {
            psi_rad,
            phi_rad,
            u: InstrumentVector::new(-sp, cp * cf, -cp * sf),
        })
    }
}

/// A set of three or more beams. The order is the beam numbering (beam 1 first).
#[derive(Debug, Clone, PartialEq)]
pub struct BeamSet {
    beams: Vec<Beam>,
    /// True when this is the seed's symmetric four-beam layout (equal ψ,
    /// φ_i = 225° − 90°·i), for which closed forms exist.
    symmetric_four: bool,
}

/// The seed's beam azimuths φ_i = 225° − 90°·i, i = 1..4, in degrees.
pub const DEFAULT_PHI_DEG: [f64; 4] = [135.0, 45.0, -45.0, -135.0];

/// The seed's beam elevation ψ = 70° (20° off nadir), in degrees.
pub const DEFAULT_PSI_DEG: f64 = 70.0;

impl Default for BeamSet {
    /// The seed's four beams at ψ = 70°.
    fn default() -> Self {
        Self::default_four(DEFAULT_PSI_DEG.to_radians())
    }
}

impl BeamSet {
    /// The seed's symmetric four-beam layout, all beams at angle ψ (radians) to OYZ.
    ///
    /// # Panics
    /// Never for finite ψ; a non-finite ψ gives NaN vectors — use [`BeamSet::new`] for
    /// input that may be bad.
    pub fn default_four(psi_rad: f64) -> Self {
        let beams = DEFAULT_PHI_DEG
            .iter()
            .map(|phi| {
                let (sp, cp) = psi_rad.sin_cos();
                let (sf, cf) = phi.to_radians().sin_cos();
                Beam {
                    psi_rad,
                    phi_rad: phi.to_radians(),
                    u: InstrumentVector::new(-sp, cp * cf, -cp * sf),
                }
            })
            .collect();
        Self {
            beams,
            symmetric_four: psi_rad.is_finite(),
        }
    }

    /// Any set of three or more beams from (ψ_i, φ_i) pairs in radians.
    ///
    /// The set is checked for finite angles and for spanning 3-D space (otherwise no
    /// velocity can be solved from it).
    pub fn new(angles_rad: &[(f64, f64)]) -> Result<Self, LanderError> {
        if angles_rad.len() < 3 {
            return Err(LanderError::InvalidBeamSet(format!(
                "{} beam(s) given, at least 3 needed",
                angles_rad.len()
            )));
        }
        let beams = angles_rad
            .iter()
            .map(|&(psi, phi)| Beam::new(psi, phi))
            .collect::<Result<Vec<_>, _>>()?;
        let symmetric_four = beams.len() == 4
            && beams.iter().all(|b| b.psi_rad == beams[0].psi_rad)
            && beams
                .iter()
                .zip(DEFAULT_PHI_DEG)
                .all(|(b, phi)| (b.phi_rad - phi.to_radians()).abs() < 1e-15);
        let set = Self {
            beams,
            symmetric_four,
        };
        let all: Vec<usize> = (0..set.len()).collect();
        crate::linalg::Normal3::from_beams(&set, &all)?;
        Ok(set)
    }

    /// Number of beams.
    pub fn len(&self) -> usize {
        self.beams.len()
    }

    /// Always false: a beam set has at least three beams.
    pub fn is_empty(&self) -> bool {
        self.beams.is_empty()
    }

    /// The beams, beam 1 first.
    pub fn beams(&self) -> &[Beam] {
        &self.beams
    }

    /// The unit vector of beam `i` (0-based).
    pub fn u(&self, i: usize) -> InstrumentVector {
        self.beams[i].u
    }

    /// True for the seed's symmetric four-beam layout (closed forms apply).
    pub fn is_symmetric_four(&self) -> bool {
        self.symmetric_four
    }

    /// The common ψ of a symmetric four-beam set.
    pub fn symmetric_psi(&self) -> Option<f64> {
        self.symmetric_four.then(|| self.beams[0].psi_rad)
    }

    /// Beam range rates V_i = −(V, u_i) for an instrument velocity V relative to the
    /// ground (SPEC A.3); negative while approaching along the beam.
    pub fn range_rates(&self, velocity_mps: InstrumentVector) -> Vec<f64> {
        self.beams.iter().map(|b| -velocity_mps.dot(b.u)).collect()
    }

    /// Slant ranges to the plane {p : n·p = −h} (n unit, toward the instrument; h > 0):
    /// D_i = −h/(n·u_i), or `None` where the beam misses (n·u_i ≥ 0).
    pub fn ranges_to_plane(&self, normal: InstrumentVector, height_m: f64) -> Vec<Option<f64>> {
        self.beams
            .iter()
            .map(|b| {
                let c = normal.dot(b.u);
                (c < 0.0).then(|| -height_m / c)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn default_beams_match_spec_formula() {
        let set = BeamSet::default();
        let psi = 70f64.to_radians();
        for (i, b) in set.beams().iter().enumerate() {
            let phi = (225.0 - 90.0 * (i as f64 + 1.0)).to_radians();
            assert_abs_diff_eq!(b.u.x(), -psi.sin(), epsilon = 1e-15);
            assert_abs_diff_eq!(b.u.y(), psi.cos() * phi.cos(), epsilon = 1e-15);
            assert_abs_diff_eq!(b.u.z(), -psi.cos() * phi.sin(), epsilon = 1e-15);
            assert_abs_diff_eq!(b.u.norm(), 1.0, epsilon = 1e-15);
        }
        // Beam 1 at φ = 135°: y < 0, z < 0. Beam 2 at 45°: y > 0, z < 0.
        assert!(set.u(0).y() < 0.0 && set.u(0).z() < 0.0);
        assert!(set.u(1).y() > 0.0 && set.u(1).z() < 0.0);
        assert!(set.u(2).y() > 0.0 && set.u(2).z() > 0.0);
        assert!(set.u(3).y() < 0.0 && set.u(3).z() > 0.0);
        // Every beam is 20° off nadir (−X).
        for b in set.beams() {
            let off = (-b.u.x()).acos().to_degrees();
            assert_abs_diff_eq!(off, 20.0, epsilon = 1e-12);
        }
    }

    #[test]
    fn new_recognises_symmetric_set_and_rejects_bad_ones() {
        let angles: Vec<(f64, f64)> = DEFAULT_PHI_DEG
            .iter()
            .map(|p| (60f64.to_radians(), p.to_radians()))
            .collect();
        let set = BeamSet::new(&angles).unwrap();
        assert!(set.is_symmetric_four());
        assert_eq!(set, BeamSet::default_four(60f64.to_radians()));
        let skew = BeamSet::new(&[(1.2, 0.1), (1.2, 2.0), (1.1, 4.0)]).unwrap();
        assert!(!skew.is_symmetric_four());
        assert!(BeamSet::new(&[(1.2, 0.1), (1.2, 2.0)]).is_err());
        assert!(BeamSet::new(&[(f64::NAN, 0.1), (1.2, 2.0), (1.2, 3.0)]).is_err());
        // Three beams at ψ = 90° all point along −X: coplanar (collinear), rejected.
        let straight = std::f64::consts::FRAC_PI_2;
        assert!(matches!(
            BeamSet::new(&[(straight, 0.0), (straight, 1.0), (straight, 2.0)]),
            Err(LanderError::DegenerateGeometry { .. })
        ));
        // ψ = 0 puts every beam in the OYZ plane: coplanar, rejected.
        assert!(BeamSet::new(&[(0.0, 0.0), (0.0, 1.0), (0.0, 2.0), (0.0, 3.0)]).is_err());
    }

    #[test]
    fn level_plane_ranges() {
        let set = BeamSet::default();
        let r = set.ranges_to_plane(InstrumentVector::new(1.0, 0.0, 0.0), 1000.0);
        for d in r {
            assert_abs_diff_eq!(
                d.unwrap(),
                1000.0 / 70f64.to_radians().sin(),
                epsilon = 1e-9
            );
        }
        // Upside down: every beam misses.
        let r = set.ranges_to_plane(InstrumentVector::new(-1.0, 0.0, 0.0), 1000.0);
        assert!(r.iter().all(|d| d.is_none()));
    }
}
