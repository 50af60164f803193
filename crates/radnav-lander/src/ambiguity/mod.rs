//! Range ambiguity resolution (SPEC A.4).
//!
//! A phase-ranging radar measures each slant range only modulo a half-wavelength L_i:
//! the residue B_i = (D + ε_i) mod L_i ∈ [0, L_i). A resolver recovers the integers n_i
//! (D + ε_i = n_i·L_i + B_i) from residues on two or more frequencies and says how sure it
//! is. Every method implements [`Resolver`]:
//!
//! - `seed`: the seed's scan over candidates (SPEC A.4 a);
//! - `crt`: closed-form robust Chinese remaindering (SPEC A.4 b);
//! - `ml`: joint maximum likelihood with an optional prior and a ratio test (SPEC A.4 c).
//!
//! [`probability`] gives the pair success probability of SPEC A.4 and an
//! integer-bootstrapping lower bound for N frequencies.
//!
//! Status per method (SPEC section 6):
//!
//! | method | `fixed` | `prior` | `held` | `failed` |
//! |---|---|---|---|---|
//! | [`SeedResolver`] | the Δ test decided (or a single candidate) | D_last chose between the two best | — | no candidate, or the Δ test failed without D_last (best candidate shown) |
//! | [`CrtResolver`] | congruences consistent, the decision inside the guaranteed region and the range in [0, D̃] | — | — | inconsistent congruences (no n), outside the region or the bound (n shown) |
//! | [`MlResolver`] | posterior probability of a wrong n ≤ the failure rate | — | test failed, range = the prior | test failed without a prior (best candidate shown) |
//!
//! `margin`: seed |δ_best − δ_second| (+∞ for a single candidate); crt the distance (m of
//! residue error) from the edge of the guaranteed region; ml c_second − c_best.
//!
//! **Integrity.** A configuration no resolver can answer — a range bound D̃ at or past
//! the unambiguous range of the half-wavelengths ([`first_alias`]: equal or near-equal
//! moduli, or D̃ past their lcm) — is refused by every constructor with an error that
//! gives both numbers; `crt` also needs integer ratios covering D̃. For every accepted
//! configuration and any input, `resolve` either returns an error or an answer where
//! `fixed` carries a finite range in [0, D̃] whose residues agree with the input within
//! the method's stated tolerance (see each module), `prior` and `held` a finite range,
//! and noise-free residues of a range inside D̃ are `fixed` only at that range. The
//! property tests in `tests/resolver_integrity.rs` check this on every route (bucket
//! table, fast scan, fixed-size CRT, ml fast path and walk) with adversarial inputs.

use crate::error::Param;
use thiserror::Error;

pub mod crt;
pub mod ml;
mod pair_crt;
pub mod probability;
pub mod seed;

pub use crt::{CrtFix, CrtResolver};
pub use ml::MlResolver;
pub use pair_crt::{common_step_m, PairCrt};
pub use seed::{SeedParams, SeedResolver};

/// The largest number of frequencies a resolver handles (fixed-size, no allocation).
pub const MAX_FREQS: usize = 8;

/// How a resolution was decided (SPEC section 6 names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    /// The integers were decided by the measurements alone (a claim that n is right).
    Fixed,
    /// `seed`: the margin test did not decide; the prior range (D_last) chose between the
    /// two best candidates.
    Prior,
    /// `ml`: the ratio test failed; the range is the prior, flagged.
    Held,
    /// No answer: no admissible candidate, or the ratio test failed without a prior.
    Failed,
}

impl Status {
    /// The lower-case name used in JSON and CSV output.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Fixed => "fixed",
            Status::Prior => "prior",
            Status::Held => "held",
            Status::Failed => "failed",
        }
    }
}

/// A prior on the range: the previous resolved range (the seed's D_last) or a prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prior {
    /// Predicted range, m.
    pub range_m: f64,
    /// Its standard deviation, m (used by `ml`; `seed` uses the range only).
    pub sigma_m: f64,
}

/// One epoch's measurement: the residues on each frequency, in the order of the
/// resolver's half-wavelengths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation<'a> {
    /// Residues B_i ∈ [0, L_i), m.
    pub residues_m: &'a [f64],
    /// Standard deviations of the residues, m (for `ml` weighting; `None` = equal).
    pub sigmas_m: Option<&'a [f64]>,
    /// Prior on the range, if any.
    pub prior: Option<Prior>,
}

/// The answer of a resolver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolution {
    /// The resolved range, m (method-specific definition, SPEC section 6).
    pub range_m: f64,
    /// The integers n_i, one per frequency; only the first `n_len` are meaningful.
    pub n: [i64; MAX_FREQS],
    /// Number of frequencies.
    pub n_len: usize,
    /// How the decision was made.
    pub status: Status,
    /// The margin the decision was made on (method-specific, SPEC section 6).
    pub margin: f64,
}

impl Resolution {
    /// The integers n_i, one per frequency.
    pub fn n(&self) -> &[i64] {
        &self.n[..self.n_len]
    }
}

/// Errors of the ambiguity resolvers: bad configuration or bad input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AmbiguityError {
    /// The configuration is unusable (named parameter and why).
    #[error("invalid resolver parameter {param}: {reason}")]
    InvalidParameter {
        /// The parameter.
        param: Param,
        /// Why it is refused, with the value.
        reason: String,
    },
    /// The observation does not fit the resolver (count, range or finiteness of a value).
    #[error("invalid observation: {0}")]
    InvalidObservation(String),
}

impl AmbiguityError {
    /// The parameter a configuration error names and why it is refused; `None` for an
    /// invalid observation.
    pub fn invalid_parameter(&self) -> Option<(Param, &str)> {
        match self {
            AmbiguityError::InvalidParameter { param, reason } => Some((*param, reason)),
            AmbiguityError::InvalidObservation(_) => None,
        }
    }
}

/// A range-ambiguity resolver (SPEC A.4). Implementations are cheap to call (no
/// allocation) and deterministic.
pub trait Resolver {
    /// The half-wavelengths L_i, m, in the order the residues are given.
    fn half_wavelengths_m(&self) -> &[f64];
    /// Resolve one epoch.
    fn resolve(&self, obs: &Observation<'_>) -> Result<Resolution, AmbiguityError>;
}

/// Check the range bound D̃: finite and positive (m).
pub(crate) fn check_max_range(max_range_m: f64) -> Result<(), AmbiguityError> {
    if max_range_m.is_finite() && max_range_m > 0.0 {
        Ok(())
    } else {
        Err(AmbiguityError::InvalidParameter {
            param: Param::MaxRange,
            reason: format!("must be finite and positive, got {max_range_m}"),
        })
    }
}

/// The residue patterns of two ranges count as the same when they differ by at most this
/// fraction of the smallest half-wavelength on every frequency ([`first_alias`]).
pub const REPEAT_TOLERANCE_FRACTION: f64 = 1.0 / 64.0;

/// A repeat of the residue pattern: a range Δ > 0 within `tol` (m) of a whole multiple
/// a_i·L_i of every half-wavelength. Ranges D and D + Δ then give residues that differ by
/// at most `half_spread_m` ≤ `tol` on every frequency: no resolver can tell them apart
/// once the residue errors reach that, and with equal moduli not even without noise.
#[derive(Debug, Clone, PartialEq)]
pub struct Alias {
    /// Δ, the midpoint of the a_i·L_i, m.
    pub range_m: f64,
    /// The multiples a_i (≥ 1), one per frequency.
    pub multiples: Vec<i64>,
    /// Half the spread of the a_i·L_i, m.
    pub half_spread_m: f64,
}

/// The first repeat of the residue pattern of `l_m` (finite, positive half-wavelengths)
/// at a range Δ ≤ `up_to_m`, with tolerance [`REPEAT_TOLERANCE_FRACTION`]·min L_i; None
/// when there is none up to `up_to_m`. Δ is the unambiguous range of the set: below it
/// every range has its own residue pattern (to that tolerance).
///
/// Every repeat has Δ within the tolerance of a multiple of the largest half-wavelength,
/// and each other multiple is then the nearest one to it (the tolerance is below L_i/4),
/// so one pass over the multiples of L_max finds it: ⌈up_to/L_max⌉ + 1 steps.
pub fn first_alias(l_m: &[f64], up_to_m: f64) -> Option<Alias> {
    let l_min = l_m.iter().fold(f64::INFINITY, |a, &x| a.min(x));
    let l_max = l_m.iter().fold(0.0f64, |a, &x| a.max(x));
    if l_m.len() < 2 || !(l_min > 0.0 && l_max.is_finite() && up_to_m.is_finite()) {
        return None;
    }
    let tol = REPEAT_TOLERANCE_FRACTION * l_min;
    let steps = ((up_to_m + tol) / l_max).floor();
    if steps < 1.0 {
        return None;
    }
    let mut a = 1.0;
    while a <= steps {
        let x = a * l_max;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &li in l_m {
            let v = (x / li).round().max(1.0) * li;
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        if half <= tol && mid <= up_to_m {
            return Some(Alias {
                range_m: mid,
                multiples: l_m
                    .iter()
                    .map(|&li| (x / li).round().max(1.0) as i64)
                    .collect(),
                half_spread_m: half,
            });
        }
        a += 1.0;
    }
    None
}

/// The construction rule every resolver applies: the range bound D̃ must lie below the
/// unambiguous range of the half-wavelengths ([`first_alias`]). Otherwise two ranges
/// inside [0, D̃] share (to the tolerance) one residue pattern, and any answer would be
/// a guess: an error naming both numbers. Run after [`check_half_wavelengths`] and
/// [`check_max_range`].
pub(crate) fn check_unambiguous(l_m: &[f64], max_range_m: f64) -> Result<(), AmbiguityError> {
    match first_alias(l_m, max_range_m) {
        None => Ok(()),
        Some(a) => {
            let terms: Vec<String> = a
                .multiples
                .iter()
                .zip(l_m)
                .map(|(m, l)| format!("{m}·{l} m"))
                .collect();
            Err(AmbiguityError::InvalidParameter {
                param: Param::UnambiguousRange,
                reason: format!(
                    "the unambiguous range of the half-wavelengths {l_m:?} m is {:.1} m \
                     (their residues repeat within {:.3} m at {}), not above the range \
                     bound {max_range_m} m: two ranges in [0, {max_range_m}] m would give \
                     the same residues; lower the bound below {:.1} m or choose other \
                     half-wavelengths",
                    a.range_m,
                    a.half_spread_m,
                    terms.join(" ≈ "),
                    a.range_m,
                ),
            })
        }
    }
}

/// Check a set of half-wavelengths: at least two, at most [`MAX_FREQS`], each finite and
/// positive. `param` names the parameter in the error.
pub(crate) fn check_half_wavelengths(l: &[f64], param: Param) -> Result<(), AmbiguityError> {
    if l.len() < 2 {
        return Err(AmbiguityError::InvalidParameter {
            param,
            reason: format!("at least two frequencies are needed, got {}", l.len()),
        });
    }
    if l.len() > MAX_FREQS {
        return Err(AmbiguityError::InvalidParameter {
            param,
            reason: format!(
                "at most {MAX_FREQS} frequencies are supported, got {}",
                l.len()
            ),
        });
    }
    for (i, &x) in l.iter().enumerate() {
        if !(x.is_finite() && x > 0.0) {
            return Err(AmbiguityError::InvalidParameter {
                param,
                reason: format!(
                    "half-wavelength {} must be finite and positive, got {x}",
                    i + 1
                ),
            });
        }
    }
    Ok(())
}

/// Check an observation against the half-wavelengths: one residue per frequency, each in
/// [0, L_i); sigmas (if any) one per frequency, finite and positive; the prior (if any)
/// finite with a positive finite sigma (or, when `prior_sigma_needed` is false, any
/// non-negative sigma).
pub(crate) fn check_observation(
    l: &[f64],
    obs: &Observation<'_>,
    prior_sigma_needed: bool,
) -> Result<(), AmbiguityError> {
    let r = obs.residues_m;
    if r.len() != l.len() {
        return Err(AmbiguityError::InvalidObservation(format!(
            "{} residues given for {} half-wavelengths",
            r.len(),
            l.len()
        )));
    }
    for (i, (&b, &li)) in r.iter().zip(l).enumerate() {
        // `!(b >= 0 && b < L)` also rejects NaN.
        if !(b >= 0.0 && b < li) {
            return Err(AmbiguityError::InvalidObservation(format!(
                "residue {} is {b} m, outside [0, {li}) m",
                i + 1
            )));
        }
    }
    if let Some(s) = obs.sigmas_m {
        if s.len() != l.len() {
            return Err(AmbiguityError::InvalidObservation(format!(
                "{} sigmas given for {} half-wavelengths",
                s.len(),
                l.len()
            )));
        }
        for (i, &x) in s.iter().enumerate() {
            if !(x.is_finite() && x > 0.0) {
                return Err(AmbiguityError::InvalidObservation(format!(
                    "sigma {} must be finite and positive, got {x} m",
                    i + 1
                )));
            }
        }
    }
    if let Some(p) = obs.prior {
        if !p.range_m.is_finite() {
            return Err(AmbiguityError::InvalidObservation(format!(
                "prior range must be finite, got {} m",
                p.range_m
            )));
        }
        let ok = if prior_sigma_needed {
            p.sigma_m.is_finite() && p.sigma_m > 0.0
        } else {
            !p.sigma_m.is_nan()
        };
        if !ok {
            return Err(AmbiguityError::InvalidObservation(format!(
                "prior sigma must be finite and positive, got {} m",
                p.sigma_m
            )));
        }
    }
    Ok(())
}
