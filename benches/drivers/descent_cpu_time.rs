//! CPU time per slot of a simulated descent (the seed's 2 m/s descent, 54 889 slots),
//! read from the thread's scheduler statistics (/proc/thread-self/schedstat, Linux) so
//! that a loaded machine does not inflate the figure. Complements
//! `cargo bench -p radnav-bench --bench descent`.
//!
//! Run: `cargo run --release -p radnav-bench --bin descent_cpu_time [0-3]`

use radnav_lander::descent::{
    standard_resolver, Descent, DescentParams, ProcessingParams, ResolverParams,
};
use radnav_lander::pattern::{Omega, PatternParams, SideVectors};
use std::hint::black_box;

use radnav_bench::cpu::cpu_ns;

fn descent(estimate: bool, pattern: PatternParams, resolver: ResolverParams) -> Descent {
    let params = DescentParams {
        pattern,
        processing: ProcessingParams {
            estimate,
            resolver,
            ..ProcessingParams::default()
        },
        ..DescentParams::paper_2mps()
    };
    Descent::new(params, &standard_resolver).expect("valid parameters")
}

fn main() {
    // An optional argument picks one configuration (0–3), e.g. for a profiler.
    let only: Option<usize> = std::env::args().nth(1).and_then(|a| a.parse().ok());
    let five = PatternParams::FiveDirection {
        omega: Omega::Uniform {
            lo: 7f64.to_radians(),
            hi: 8f64.to_radians(),
        },
        vectors: SideVectors::Unit,
    };
    let seed = ProcessingParams::default().resolver;
    let ml = ResolverParams::Ml {
        max_range_m: 7300.0,
        failure_rate: 0.005,
        prior_rate_sigma_mps: 0.5,
    };
    for (name, d) in [
        (
            "slots only, five-direction, seed",
            descent(false, five, seed),
        ),
        (
            "slots only, axis beam, seed",
            descent(false, PatternParams::Axis, seed),
        ),
        (
            "slots + estimates, five-direction, seed",
            descent(true, five, seed),
        ),
        (
            "slots + estimates, five-direction, ml",
            descent(true, five, ml),
        ),
    ]
    .into_iter()
    .enumerate()
    .filter(|(i, _)| only.is_none_or(|o| o == *i))
    .map(|(_, x)| x)
    {
        // Best of 7 samples of 10 descents each: one descent can take less than the
        // scheduler clock's 4 ms tick, which would quantise a single-descent sample to 0.
        const PER_SAMPLE: u64 = 10;
        let mut best = f64::INFINITY;
        for sample in 0..7u64 {
            let Some(t0) = cpu_ns() else {
                eprintln!("no /proc/thread-self/schedstat");
                return;
            };
            for r in 0..PER_SAMPLE {
                black_box(d.run(1, sample * PER_SAMPLE + r, &mut ()).expect("runs"));
            }
            let t1 = cpu_ns().unwrap_or(t0);
            best = best.min((t1 - t0) as f64 / (PER_SAMPLE as f64 * d.slot_count() as f64));
        }
        println!(
            "{name}: {best:.1} ns CPU per slot (best of 7 samples of {PER_SAMPLE} descents of {} slots)",
            d.slot_count()
        );
    }
}
