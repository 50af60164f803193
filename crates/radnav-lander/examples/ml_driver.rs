//! A bare loop of `ml` resolutions on the bench's epochs (seed's triple, σ = 1 %·D + 1 m
//! given, D uniform on [0, 7300] m), for instruction counts that do not depend on the
//! machine's load:
//!
//! ```text
//! cargo build --release -p radnav-lander --example ml_driver
//! REPS=1     valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null target/release/examples/ml_driver fast
//! REPS=20001 valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null target/release/examples/ml_driver fast
//! ```
//!
//! (instructions per resolution = difference of the two "I refs" / 20 000; `walk` for
//! `resolve_reference`, `prior` for the fast entry point with a 20 m prior). Without
//! valgrind it prints the CPU time per resolution (best of `RUNS`, default 9).

use radnav_lander::ambiguity::{MlResolver, Observation, Prior, Resolver};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::hint::black_box;

const L: [f64; 3] = [2438.0, 1829.0, 1463.0];

fn env(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn main() {
    let mode = std::env::args().nth(1).unwrap_or_else(|| "fast".into());
    let (walk, with_prior) = match mode.as_str() {
        "fast" => (false, false),
        "walk" => (true, false),
        "prior" => (false, true),
        _ => {
            eprintln!("usage: ml_driver [fast|walk|prior]");
            return;
        }
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    let Ok(ml) = MlResolver::new(&L, 7300.0) else {
        return;
    };
    let n = 4096;
    let mut ep = Vec::with_capacity(n);
    for _ in 0..n {
        let d: f64 = rng.random_range(0.0..7300.0);
        let s = 0.01 * d + 1.0;
        let mut x = [0.0; 3];
        for i in 0..3 {
            let e: f64 = StandardNormal.sample(&mut rng);
            x[i] = (d + s * e)
                .rem_euclid(L[i])
                .min(L[i] * (1.0 - f64::EPSILON));
        }
        let e: f64 = StandardNormal.sample(&mut rng);
        let p = Prior {
            range_m: d + 20.0 * e,
            sigma_m: 20.0,
        };
        ep.push((x, [s; 3], p));
    }
    let reps = env("REPS", 2_000_000);
    let mut best = f64::INFINITY;
    for _ in 0..env("RUNS", 9) {
        let t0 = cpu_ns();
        for k in 0..reps {
            let (x, s, p) = &ep[k % n];
            let o = Observation {
                residues_m: x,
                sigmas_m: Some(s),
                prior: with_prior.then_some(*p),
            };
            if walk {
                black_box(ml.resolve_reference(black_box(&o)).ok());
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
