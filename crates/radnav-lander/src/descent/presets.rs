//! The seed's descents as parameters (SPEC A.7 item 2): the presets `paper-2mps` and
//! `paper-50mps`. The files `scenarios/paper-2mps.toml` and `scenarios/paper-50mps.toml`
//! hold the same values with a comment on each; radnav-io's tests hold each file equal to
//! its constructor.

use super::{DescentParams, ProcessingParams};
use crate::beams::BeamSet;
use crate::noise::{NoiseParams, RangeNoise};
use crate::pattern::{Omega, PatternParams, SideVectors};
use crate::schedule::ScheduleParams;
use crate::terrain::{Plane, Terrain};
use crate::trajectory::TrajectoryParams;

impl DescentParams {
    /// The seed's descent at 2 m/s (seed Fig. 4–6): vertical, from 4500 m to the ground
    /// over a level plane; four beams at ψ = 70°, φ = 135°, 45°, −45°, −135°; the seed's
    /// printed half-wavelengths (2438, 1829, 1463 m, final 800 m, switch below 600 m) in
    /// 40.992 ms slots; the five-direction pattern with ω uniform in [7°, 8°] and unit side
    /// vectors; σ_rel = 0.01, σ_v = 0.05 m/s, no dropout; the seed resolver k = 4,
    /// Δ = 0.05, D̃ = 7300 m, ranges propagated to a common epoch, the seed's surface
    /// normal, no pattern calibration.
    pub fn paper_2mps() -> Self {
        Self::paper(0.0, 2.0)
    }

    /// The seed's descent at 50 m/s (seed Fig. 7): [`Self::paper_2mps`] from 4500 m to
    /// 500 m at 50 m/s.
    pub fn paper_50mps() -> Self {
        Self::paper(500.0, 50.0)
    }

    /// The seed's descent to `end_altitude_m` at `descent_rate_mps`.
    fn paper(end_altitude_m: f64, descent_rate_mps: f64) -> Self {
        Self {
            beams: BeamSet::default(),
            schedule: ScheduleParams::seed_printed(),
            trajectory: TrajectoryParams {
                start_altitude_m: 4500.0,
                end_altitude_m,
                descent_rate_mps,
                deceleration_mps2: 0.0,
                horizontal_velocity_mps: [0.0, 0.0],
                tilt_rad: [0.0, 0.0],
            },
            terrain: Terrain::Plane(Plane::level()),
            pattern: PatternParams::FiveDirection {
                omega: Omega::Uniform {
                    lo: 7f64.to_radians(),
                    hi: 8f64.to_radians(),
                },
                vectors: SideVectors::Unit,
            },
            noise: NoiseParams {
                range: RangeNoise::Relative { sigma_rel: 0.01 },
                range_rate_sigma_mps: 0.05,
                dropout_probability: 0.0,
            },
            processing: ProcessingParams::default(),
        }
    }
}
