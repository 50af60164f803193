//! Fly one descent of a built-in preset with a custom sink (SPEC A.2, A.3).
//!
//! The descent engine reports every slot ([`SlotRecord`]) and every completed cycle
//! ([`CycleRecord`]) to a [`DescentSink`]; it allocates nothing and does no I/O per slot.
//! A sink decides what to keep: here, the wrong integers and the largest range error of
//! the resolved slots, and the RMS velocity error of the cycles.
//!
//! Run: `cargo run --example descent_sink`

use radnav_io::prelude::*;
use radnav_lander::prelude::*;
use std::error::Error;
use std::path::Path;

/// Keeps a few statistics of the descent.
#[derive(Default)]
struct Stats {
    resolved: u64,
    wrong: u64,
    worst_range_error_m: f64,
    velocity_sq_sum: f64,
    velocities: u64,
}

impl DescentSink for Stats {
    fn slot(&mut self, rec: &SlotRecord) {
        if let (Some(range), Some(truth)) = (rec.range_m, rec.true_range_m) {
            if matches!(rec.status, SlotStatus::Fixed | SlotStatus::Prior) {
                self.resolved += 1;
                if rec.n != rec.n_true {
                    self.wrong += 1;
                }
                self.worst_range_error_m = self.worst_range_error_m.max((range - truth).abs());
            }
        }
    }

    fn cycle(&mut self, rec: &CycleRecord) {
        if let Some(v) = rec.velocity_mps {
            self.velocity_sq_sum += (v - rec.true_velocity_mps).norm().powi(2);
            self.velocities += 1;
        }
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    // The 50 m/s preset: a short descent (a few thousand slots). Its TOML text is an
    // editable scenario file (`radnav lander preset paper-50mps`).
    let p = preset("paper-50mps").ok_or("no preset paper-50mps")?;
    let scenario = Scenario::parse(p.text, p.name)?;
    let params = scenario.to_params(p.text, p.name, Path::new("."))?;

    let descent = Descent::new(params, &standard_resolver)?;
    let mut stats = Stats::default();
    let outcome = descent.run(1, 0, &mut stats)?;

    println!(
        "{} slots in {} cycles; {} resolved, {} with a wrong integer",
        outcome.slots, outcome.cycles, stats.resolved, stats.wrong
    );
    println!(
        "largest |resolved − true range| {:.2} m (range noise included); RMS velocity error {:.4} m/s over {} cycles",
        stats.worst_range_error_m,
        (stats.velocity_sq_sum / stats.velocities.max(1) as f64).sqrt(),
        stats.velocities
    );
    match outcome.switch {
        Some(s) => println!("switched to the final frequency: {s:?}"),
        None => println!("no switch to the final frequency"),
    }
    Ok(())
}
