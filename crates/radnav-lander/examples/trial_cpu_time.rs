//! CPU time per measurement of the statistical trial's loop (`Trial::fly`, the fast plane
//! path), on the `paper-2mps` model (four beams, five-direction pattern, 2 m/s from
//! 4500 m, σ_rel = 1 %), one thread, read from the thread's scheduler statistics
//! (/proc/thread-self/schedstat, Linux) so that a loaded machine does not inflate it.
//! Complements `radnav lander montecarlo` (whose `ns_per_slot_per_core` is wall time).
//!
//! Run: `cargo run --release -p radnav-lander --example trial_cpu_time [descents] [seed|crt]`

use radnav_lander::beams::BeamSet;
use radnav_lander::descent::{DescentParams, ProcessingParams};
use radnav_lander::noise::{NoiseParams, RangeNoise};
use radnav_lander::pattern::{Omega, PatternParams, SideVectors};
use radnav_lander::schedule::ScheduleParams;
use radnav_lander::terrain::{Plane, Terrain};
use radnav_lander::trajectory::TrajectoryParams;
use radnav_lander::trial::{Trial, TrialMethod, TrialSetup};

fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn main() {
    let descents: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(32);
    let method = match std::env::args().nth(2).as_deref() {
        Some("crt") => TrialMethod::Crt,
        _ => TrialMethod::Seed,
    };
    let params = DescentParams {
        beams: BeamSet::default(),
        schedule: ScheduleParams::seed_printed(),
        trajectory: TrajectoryParams {
            descent_rate_mps: 2.0,
            ..Default::default()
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
            ..NoiseParams::default()
        },
        processing: ProcessingParams::default(),
    };
    let trial = Trial::new(TrialSetup { params, method }).expect("valid parameters");
    // best of 3 passes over the same descents
    let mut best = f64::INFINITY;
    let mut counts = None;
    for _ in 0..3 {
        let mut acc = trial.empty_counts();
        let (Some(t0), w0) = (cpu_ns(), std::time::Instant::now()) else {
            eprintln!("no /proc/thread-self/schedstat");
            return;
        };
        for r in 0..descents {
            trial.fly(1, r, &mut acc).expect("trial runs");
        }
        let t1 = cpu_ns().unwrap_or(t0);
        let _ = w0;
        let m: u64 = acc.beams.iter().map(|b| b.measurements).sum();
        best = best.min((t1 - t0) as f64 / m as f64);
        counts = Some((
            m,
            acc.beams.iter().map(|b| b.resolution_errors).sum::<u64>(),
        ));
    }
    let (m, e) = counts.unwrap_or((0, 0));
    println!(
        "{method:?}: {descents} descents, {m} measurements, {e} resolution errors, \
         {best:.1} ns CPU per measurement (best of 3)"
    );
}
