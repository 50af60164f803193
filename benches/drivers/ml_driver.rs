//! A bare loop of `ml` resolutions on the bench's epochs (seed's triple, σ = 1 %·D + 1 m
//! given, D uniform on [0, 7300] m), for instruction counts that do not depend on the
//! machine's load:
//!
//! ```text
//! cargo build --release -p radnav-bench --bin ml_driver
//! REPS=1     valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null target/release/ml_driver fast
//! REPS=20001 valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null target/release/ml_driver fast
//! ```
//!
//! (instructions per resolution = difference of the two "I refs" / 20 000; `fast` is
//! `resolve` (its lean route), `detailed` the fast path through `resolve_detailed`
//! (every field of `MlResolution`), `walk` `resolve_reference`, `prior` `resolve` with a
//! 20 m prior). Without valgrind it prints the CPU time per resolution (best of `RUNS`,
//! default 9).

use radnav_lander::ambiguity::{MlResolver, Observation, Resolver};
use std::hint::black_box;

use radnav_bench::cpu::cpu_ns;
use radnav_bench::epochs::{epochs, L};

fn env(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let mode = std::env::args().nth(1).unwrap_or_else(|| "fast".into());
    let (walk, detailed, with_prior) = match mode.as_str() {
        "fast" => (false, false, false),
        "detailed" => (false, true, false),
        "walk" => (true, false, false),
        "prior" => (false, false, true),
        _ => {
            eprintln!("usage: ml_driver [fast|detailed|walk|prior]");
            return;
        }
    };
    let Ok(ml) = MlResolver::new(&L, 7300.0) else {
        return;
    };
    let ep = epochs();
    let n = ep.len();
    let reps = env("REPS", 2_000_000);
    let mut best = f64::INFINITY;
    for _ in 0..env("RUNS", 9) {
        let t0 = cpu_ns();
        for k in 0..reps {
            let e = &ep[k % n];
            let o = Observation {
                residues_m: &e.b,
                sigmas_m: Some(&e.sigma),
                prior: with_prior.then_some(e.prior),
            };
            if walk {
                black_box(ml.resolve_reference(black_box(&o)).ok());
            } else if detailed {
                black_box(ml.resolve_detailed(black_box(&o)).ok());
            } else {
                black_box(ml.resolve(black_box(&o)).ok());
            }
        }
        if let (Some(a), Some(b)) = (t0, cpu_ns()) {
            best = best.min((b - a) as f64 / reps as f64);
        }
    }
    println!("ml {mode}: {best:.1} ns CPU per resolution (best of runs × {reps})");
}
