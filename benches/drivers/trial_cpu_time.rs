//! CPU time per measurement of the statistical trial's loop (the fast plane path), on the
//! `paper-2mps` model (four beams, five-direction pattern, 2 m/s from 4500 m,
//! σ_rel = 1 %), one thread, read from the thread's scheduler statistics
//! (/proc/thread-self/schedstat, Linux) so that a loaded machine does not inflate it.
//! Complements `radnav lander montecarlo` (whose `ns_per_slot_per_core` is wall time).
//!
//! The scalar path (`Trial::fly` per descent) and the lane path (`Trial::fly_batch`, W
//! descents in lock step) are alternated in one process, best of `passes` each, and their
//! counts compared.
//!
//! Run: `cargo run --release -p radnav-bench --bin trial_cpu_time
//! [descents] [seed|crt] [both|scalar|lanes] [passes]`

use radnav_lander::descent::DescentParams;
use radnav_lander::trial::{Trial, TrialCounts, TrialMethod, TrialSetup};

use radnav_bench::cpu::cpu_ns;

fn main() {
    let descents: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(32);
    let method = match std::env::args().nth(2).as_deref() {
        Some("crt") => TrialMethod::Crt,
        _ => TrialMethod::Seed,
    };
    let mode = std::env::args().nth(3).unwrap_or_else(|| "both".into());
    let passes: usize = std::env::args()
        .nth(4)
        .and_then(|a| a.parse().ok())
        .unwrap_or(3);
    let params = DescentParams::paper_2mps();
    let trial = Trial::new(TrialSetup { params, method }).expect("valid parameters");
    // The scalar path (`fly` per descent) and the lane path (`fly_batch` over all the
    // descents) alternated, best of `passes` each; the counts must agree.
    let mut best = [f64::INFINITY; 2];
    let mut counts: [Option<TrialCounts>; 2] = [None, None];
    for _ in 0..passes {
        for (i, lanes) in [false, true].into_iter().enumerate() {
            if (i == 0 && mode == "lanes") || (i == 1 && mode == "scalar") {
                continue;
            }
            let mut acc = trial.empty_counts();
            let Some(t0) = cpu_ns() else {
                eprintln!("no /proc/thread-self/schedstat");
                return;
            };
            if lanes {
                trial
                    .fly_batch(1, 0..descents, &mut acc)
                    .expect("trial runs");
            } else {
                for r in 0..descents {
                    trial.fly(1, r, &mut acc).expect("trial runs");
                }
            }
            let t1 = cpu_ns().unwrap_or(t0);
            let m: u64 = acc.beams.iter().map(|b| b.measurements).sum();
            best[i] = best[i].min((t1 - t0) as f64 / m as f64);
            counts[i] = Some(acc);
        }
    }
    if let [Some(a), Some(b)] = &counts {
        assert_eq!(
            a, b,
            "the lane path must count exactly what the scalar path counts"
        );
    }
    for (i, name) in ["scalar (fly)", "lanes (fly_batch)"]
        .into_iter()
        .enumerate()
    {
        let Some(acc) = &counts[i] else { continue };
        let m: u64 = acc.beams.iter().map(|b| b.measurements).sum();
        let e: u64 = acc.beams.iter().map(|b| b.resolution_errors).sum();
        println!(
            "{method:?} {name}: {descents} descents, {m} measurements, {e} resolution errors, \
             {:.1} ns CPU per measurement (best of {passes})",
            best[i]
        );
    }
}
