//! Finite beam width: the five-direction beam pattern (SPEC A.3, seed §5).
//!
//! A beam's return is the mean over five directions: q_5 = u and
//! q_{1..4} = normalize(u ± tan(ω)·e1), normalize(u ± tan(ω)·e2), with
//! e1 = normalize(u × e_x), e2 = normalize(e1 × u); ω is the beam's half-width (the side
//! directions lie exactly ω off the axis). The mean is taken over ranges and over range
//! rates. [`SideVectors::SeedLiteral`] keeps the seed's unnormalised e1 = u × e_x,
//! e2 = e1 × u (|e1| = |e2| = cos ψ, so the side directions lie only
//! atan(cos ψ·tan ω) ≈ 2.58° off the axis at ψ = 70°, ω = 7.5°).
//!
//! At ω = 7.5° over level ground below a level instrument this biases the range by about
//! +0.78 % and the range rate by −0.8·(1 − cos ω) ≈ −0.68 %; neither the seed nor radnav
//! corrects it by default.

use crate::error::Param;
use crate::sim_error::SimError;
use radnav_core::rng::Stream;
use radnav_core::InstrumentVector;

/// How the side vectors e1, e2 are formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SideVectors {
    /// Unit e1, e2: the side directions are ω off the axis (SPEC A.3).
    #[default]
    Unit,
    /// The seed's literal, unnormalised e1 = u × e_x, e2 = e1 × u.
    SeedLiteral,
}

/// How the half-width ω of each beam is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Omega {
    /// The same fixed ω for every beam, radians.
    Fixed(f64),
    /// Per beam and per run, uniform in [lo, hi), radians (the seed: 7.0°–8.0°).
    Uniform {
        /// Lower bound, radians.
        lo: f64,
        /// Upper bound, radians.
        hi: f64,
    },
}

/// The beam-pattern model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PatternParams {
    /// An infinitely narrow beam: the axis direction only.
    Axis,
    /// The seed's five-direction mean.
    FiveDirection {
        /// The half-width ω.
        omega: Omega,
        /// How e1, e2 are formed.
        vectors: SideVectors,
    },
}

impl PatternParams {
    /// Check the parameters (0 ≤ ω < 45°, lo ≤ hi).
    pub fn validate(&self) -> Result<(), SimError> {
        let ok = |w: f64| w.is_finite() && (0.0..45f64.to_radians()).contains(&w);
        match *self {
            PatternParams::Axis => Ok(()),
            PatternParams::FiveDirection { omega, .. } => match omega {
                Omega::Fixed(w) if !ok(w) => Err(SimError::param(
                    Param::PatternOmega,
                    format!("must be in [0, 45)°, got {}°", w.to_degrees()),
                )),
                Omega::Uniform { lo, hi } if !(ok(lo) && ok(hi) && lo <= hi) => {
                    Err(SimError::param(
                        Param::PatternOmegaRange,
                        format!(
                            "need 0 ≤ omega_min_deg ≤ omega_max_deg < 45, got {}°, {}°",
                            lo.to_degrees(),
                            hi.to_degrees()
                        ),
                    ))
                }
                _ => Ok(()),
            },
        }
    }

    /// Draw this run's ω for one beam (radians); `None` for the axis model.
    pub fn draw_omega(&self, rng: &mut Stream) -> Option<f64> {
        match *self {
            PatternParams::Axis => None,
            PatternParams::FiveDirection { omega, .. } => Some(match omega {
                Omega::Fixed(w) => w,
                Omega::Uniform { lo, hi } => rng.uniform_in(lo, hi),
            }),
        }
    }
}

/// The five directions of a beam with axis `u` (unit) and half-width `omega_rad`; the
/// axis itself is last (q_5 = u).
pub fn five_directions(
    u: InstrumentVector,
    omega_rad: f64,
    vectors: SideVectors,
) -> Result<[InstrumentVector; 5], SimError> {
    let ex = InstrumentVector::new(1.0, 0.0, 0.0);
    let bad = || SimError::param(Param::Beams, "a beam along ±X has no side vectors");
    let (e1, e2) = match vectors {
        SideVectors::Unit => {
            let e1 = u.cross(ex).normalize().ok_or_else(bad)?;
            let e2 = e1.cross(u).normalize().ok_or_else(bad)?;
            (e1, e2)
        }
        SideVectors::SeedLiteral => {
            let e1 = u.cross(ex);
            (e1, e1.cross(u))
        }
    };
    let t = omega_rad.tan();
    let n = |v: InstrumentVector| v.normalize().ok_or_else(bad);
    Ok([
        n(u + e1 * t)?,
        n(u - e1 * t)?,
        n(u + e2 * t)?,
        n(u - e2 * t)?,
        u,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::beams::BeamSet;
    use approx::assert_abs_diff_eq;

    #[test]
    fn side_directions_lie_omega_off_axis() {
        let beams = BeamSet::default();
        let w = 7.5f64.to_radians();
        for b in beams.beams() {
            let q = five_directions(b.u, w, SideVectors::Unit).unwrap();
            for qk in &q[..4] {
                assert_abs_diff_eq!(qk.dot(b.u).acos(), w, epsilon = 1e-12);
            }
            let lit = five_directions(b.u, w, SideVectors::SeedLiteral).unwrap();
            let expect = (70f64.to_radians().cos() * w.tan()).atan();
            for qk in &lit[..4] {
                assert_abs_diff_eq!(qk.dot(b.u).acos(), expect, epsilon = 1e-12);
            }
            assert_abs_diff_eq!(expect.to_degrees(), 2.58, epsilon = 0.01);
        }
    }

    #[test]
    fn level_ground_biases_match_spec() {
        // Level plane 1000 m below: range along q is 1000/(−q_x); Doppler rate of a
        // 1 m/s fall is −(V, q) = q_x·1 (V = −e_x).
        let u = BeamSet::default().u(0);
        let q = five_directions(u, 7.5f64.to_radians(), SideVectors::Unit).unwrap();
        let mean_d: f64 = q.iter().map(|qk| 1000.0 / -qk.x()).sum::<f64>() / 5.0;
        let mean_v: f64 = q.iter().map(|qk| qk.x()).sum::<f64>() / 5.0;
        let bias_d = mean_d / (1000.0 / -u.x()) - 1.0;
        let bias_v = mean_v / u.x() - 1.0;
        assert_abs_diff_eq!(bias_d, 0.0078, epsilon = 0.0002);
        assert_abs_diff_eq!(
            bias_v,
            -0.8 * (1.0 - 7.5f64.to_radians().cos()),
            epsilon = 1e-12
        );
        assert!(PatternParams::FiveDirection {
            omega: Omega::Fixed(1.0),
            vectors: SideVectors::Unit
        }
        .validate()
        .is_err());
        assert!(PatternParams::FiveDirection {
            omega: Omega::Uniform { lo: 0.2, hi: 0.1 },
            vectors: SideVectors::Unit
        }
        .validate()
        .is_err());
    }
}
