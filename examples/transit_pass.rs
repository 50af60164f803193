//! Simulate a transit pass and process it into a track solution (SPEC B.5–B.7).
//!
//! The simulation gives the three channels' sampled echo envelopes and the truth; the
//! chain filters each channel, finds the six threshold crossings t_A … t_F and solves the
//! track (closed form, SPEC B.2, with a weighted least-squares fit for the uncertainty).
//!
//! Run: `cargo run --example transit_pass`

use radnav_transit::pass::simulate_scenario;
use radnav_transit::prelude::*;
use radnav_transit::scenario::Scenario;
use std::error::Error;

fn main() -> Result<(), Box<dyn Error>> {
    let scenario = Scenario::paper();
    // Pass 0 of seed 1: the same numbers on every machine and thread count.
    let pass = simulate_scenario(&scenario, 1, 0)?;
    let truth = &pass.truth;
    println!(
        "simulated {} samples per channel at {} Hz, SNR {:.1}",
        pass.channels[0].len(),
        truth.sample_rate_hz,
        truth.snr
    );

    let [c1, c2, c3] = &pass.channels;
    let cfg = ChainConfig::from_scenario(&scenario);
    let out = process(
        [c1, c2, c3],
        pass.t0_s,
        pass.dt_s,
        scenario.offsets()?,
        FilterKind::Dual,
        &cfg,
    )?;

    let t = &out.track;
    println!(
        "filter {}: {} switches; track by {}",
        out.filter.name(),
        out.switches(),
        t.method
    );
    // The 1-σ figures come from the least-squares fit, absent when it failed.
    let sigma = |s: Option<f64>| s.map_or("n/a".to_string(), |s| format!("{s:.3}"));
    println!(
        "V_f {:8.2} m/s (true {:8.2}), σ {}",
        t.v_f_mps,
        truth.v_f_mps,
        sigma(t.sigma_v_f_mps)
    );
    println!(
        "μ   {:8.3} deg (true {:8.3}), σ {}",
        t.mu_deg,
        truth.mu_deg,
        sigma(t.sigma_mu_deg)
    );
    Ok(())
}
