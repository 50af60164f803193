//! Steps 3–4 of the chain: the threshold from the processed peak and each channel's
//! crossing times.

use radnav_estimation::crossing::{
    find_crossings, longest_pulse, threshold_from_peak, CrossingOptions, Interpolation,
};

use super::{ChainConfig, FilteredChannel};
use crate::signal_error::SignalError;

/// The threshold level (the fraction × the largest processed sample) and the six crossing
/// times (each channel's longest pulse) of three processed channels (module docs, 3–4).
pub fn crossing_times_of(
    filtered: &[FilteredChannel; 3],
    t0_s: f64,
    dt_s: f64,
    cfg: &ChainConfig,
) -> Result<(f64, [f64; 6]), SignalError> {
    let refs = [
        &filtered[0].samples[..],
        &filtered[1].samples[..],
        &filtered[2].samples[..],
    ];
    let level = threshold_from_peak(&refs, cfg.threshold)?;
    Ok((level, times_at_level(filtered, level, t0_s, dt_s, cfg)?))
}

/// The six crossing times of `level` (each channel's longest pulse).
pub fn times_at_level(
    filtered: &[FilteredChannel; 3],
    level: f64,
    t0_s: f64,
    dt_s: f64,
    cfg: &ChainConfig,
) -> Result<[f64; 6], SignalError> {
    let mut times_s = [0.0; 6];
    for (i, f) in filtered.iter().enumerate() {
        let opts = CrossingOptions {
            threshold: level,
            hysteresis: cfg.hysteresis_sigmas * f.sigma,
            method: Interpolation::Linear,
            noise_sigma: f.sigma,
        };
        let cs = find_crossings(&f.samples, t0_s, dt_s, &opts)?;
        let (entry, exit) = longest_pulse(&cs).ok_or(SignalError::NoPulse {
            channel: i as u8 + 1,
            threshold: level,
        })?;
        times_s[2 * i] = entry.time_s;
        times_s[2 * i + 1] = exit.time_s;
    }
    Ok(times_s)
}
