//! The parameters of a descent (SPEC A.1–A.6) and its processing choices.

use crate::ambiguity::seed::SeedParams;
use crate::beams::BeamSet;
use crate::noise::NoiseParams;
use crate::pattern::PatternParams;
use crate::schedule::ScheduleParams;
use crate::terrain::Terrain;
use crate::trajectory::TrajectoryParams;

/// Which resolver pairs the residues (SPEC A.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ResolverParams {
    /// The seed's scan on consecutive residues of a beam (SPEC A.4 (a)).
    Seed {
        /// The integer k (k ≥ −1; the seed's simulation used 4).
        k: i64,
        /// The margin Δ (0.05).
        delta: f64,
        /// The range bound D̃, m (7300).
        max_range_m: f64,
    },
    /// Joint maximum likelihood over the beam's latest residue on every rotation
    /// frequency, with the predicted range as prior (SPEC A.4 (c)). Older residues are
    /// carried to the slot's time by the predicted slant-range rate
    /// dD_i/dt = (n·V)/(−n·u_i) (not the Doppler rate). The prior's σ grows with the time
    /// since the beam's last fix: σ_pred² = σ_D(D_last)² + (σ_rate·Δt)².
    Ml {
        /// The range bound D̃, m.
        max_range_m: f64,
        /// The integrity test's failure rate, in (0, 1).
        failure_rate: f64,
        /// σ_rate of the predicted slant-range rate, m/s.
        prior_rate_sigma_mps: f64,
    },
}

/// The surface estimator of each cycle (SPEC A.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceMethod {
    /// The seed's averaged cross products, corrected triangle list.
    Seed,
    /// The seed's printed triangle list.
    SeedLiteral,
    /// Least-squares plane fit (also gives the height).
    Lsq,
}

/// Processing choices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProcessingParams {
    /// The resolver.
    pub resolver: ResolverParams,
    /// Propagate ranges to a common epoch (and the prior to the slot) by their slant-range
    /// rates; off reproduces the seed.
    pub propagate_to_epoch: bool,
    /// The surface estimator.
    pub surface_method: SurfaceMethod,
    /// Estimate velocity and surface every cycle (a trial that only counts resolutions may
    /// turn this off).
    pub estimate: bool,
    /// Remove the beam pattern's bias from the ranges and range rates fed to the velocity
    /// and surface estimates (SPEC A.3's optional calibration): each beam's range is
    /// divided by c_D = mean_k(−1/q_k,x)/(−1/u_x) and its rate by c_V = mean_k(q_k,x)/u_x,
    /// the factors of the nominal pattern (ω at the middle of its range) over level
    /// ground below a level instrument. Off by default (the seed does not correct). The
    /// per-slot `range_m` and `range_rate_mps` stay as measured.
    pub calibrate_pattern: bool,
}

impl Default for ProcessingParams {
    /// The seed's processing: seed resolver k = 4, Δ = 0.05, D̃ = 7300 m, propagation on,
    /// the seed's normal.
    fn default() -> Self {
        Self {
            resolver: ResolverParams::Seed {
                k: SeedParams::PAPER.k,
                delta: SeedParams::PAPER.delta,
                max_range_m: SeedParams::PAPER.max_range_m,
            },
            propagate_to_epoch: true,
            surface_method: SurfaceMethod::Seed,
            estimate: true,
            calibrate_pattern: false,
        }
    }
}

/// Everything that defines a descent, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct DescentParams {
    /// The beams (SPEC A.1).
    pub beams: BeamSet,
    /// The schedule and frequencies (SPEC A.2).
    pub schedule: ScheduleParams,
    /// The trajectory (SPEC A.3).
    pub trajectory: TrajectoryParams,
    /// The terrain (SPEC A.3).
    pub terrain: Terrain,
    /// The beam pattern (SPEC A.3).
    pub pattern: PatternParams,
    /// Noise and dropout (SPEC A.3).
    pub noise: NoiseParams,
    /// Processing choices.
    pub processing: ProcessingParams,
}
