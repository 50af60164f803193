//! CPU time per resolution of each ambiguity resolver, read from the thread's scheduler
//! statistics (/proc/thread-self/schedstat, Linux), so that a loaded machine does not
//! inflate the figure the way wall-clock benches are inflated. Complements
//! `cargo bench -p radnav-bench --bench ambiguity`.
//!
//! Run: `cargo run --release -p radnav-bench --bin ambiguity_cpu_time`

use radnav_lander::ambiguity::{CrtResolver, MlResolver, Observation, Resolver, SeedResolver};
use std::hint::black_box;

use radnav_bench::cpu::cpu_ns;
use radnav_bench::epochs::{epochs, L};

fn time<F: FnMut(usize)>(name: &str, reps: usize, mut f: F) {
    // best of 7 runs of `reps` calls (CPU time of this thread)
    let mut best = f64::INFINITY;
    for _ in 0..7 {
        let (Some(t0), w0) = (cpu_ns(), std::time::Instant::now()) else {
            eprintln!("no /proc/thread-self/schedstat");
            return;
        };
        for k in 0..reps {
            f(k);
        }
        let t1 = cpu_ns().unwrap_or(t0);
        let _ = w0;
        best = best.min((t1 - t0) as f64 / reps as f64);
    }
    println!("{name:28} {best:8.1} ns CPU per resolution (best of 7 × {reps})");
}

fn main() {
    let ep = epochs();
    let n = ep.len();
    let b: Vec<[f64; 3]> = ep.iter().map(|e| e.b).collect();
    let sig: Vec<[f64; 3]> = ep.iter().map(|e| e.sigma).collect();
    let pri: Vec<_> = ep.iter().map(|e| e.prior).collect();
    let seed = SeedResolver::new(L[0], L[1], 4, 7300.0, 0.05).unwrap();
    let crt2 = CrtResolver::new(&L[..2], 7300.0).unwrap();
    let crt3 = CrtResolver::new(&L, 7300.0).unwrap();
    let ml = MlResolver::new(&L, 7300.0).unwrap();
    // The scheduler's CPU clock may tick coarsely (4 ms on this VM): 1e7 calls per run
    // keep that below 0.4 ns per call for the fast resolvers.
    let reps = 10_000_000;
    // ml: 1e6 calls per run (4 ns steps of the 4 ms tick at ≈ 100 ns per call).
    let reps_ml = 1_000_000;
    let obs = |k: usize, m: usize, s: bool, p: bool| Observation {
        residues_m: &b[k % n][..m],
        sigmas_m: if s { Some(&sig[k % n][..m]) } else { None },
        prior: if p { Some(pri[k % n]) } else { None },
    };
    time("seed (f1,f2) k=4", reps, |k| {
        black_box(seed.resolve(black_box(&obs(k, 2, false, true))).ok());
    });
    time("seed (f1,f2) resolve_pair", reps, |k| {
        let x = &b[k % n];
        black_box(seed.resolve_pair(black_box(x[0]), black_box(x[1]), Some(pri[k % n].range_m)));
    });
    // With the bucket table (`with_bucket_table`, as the statistical trial uses it).
    let seed_t = seed.clone().with_bucket_table(4096);
    time("seed (f1,f2) table, resolve", reps, |k| {
        black_box(seed_t.resolve(black_box(&obs(k, 2, false, true))).ok());
    });
    time("seed (f1,f2) table, res._pair", reps, |k| {
        let x = &b[k % n];
        black_box(seed_t.resolve_pair(black_box(x[0]), black_box(x[1]), Some(pri[k % n].range_m)));
    });
    time("seed (f1,f2) table, n2 only", reps, |k| {
        let x = &b[k % n];
        black_box(seed_t.resolve_pair_n2(black_box(x[0]), black_box(x[1]), pri[k % n].range_m));
    });
    time("crt (f1,f2) resolve_residues", reps, |k| {
        black_box(crt2.resolve_residues(black_box(&b[k % n][..2]), None));
    });
    time("crt (f1,f2,f3) resolve_resid.", reps, |k| {
        black_box(crt3.resolve_residues(black_box(&b[k % n]), None));
    });
    time("crt (f1,f2) resolve_fixed", reps, |k| {
        let x = &b[k % n];
        black_box(crt2.resolve_fixed(black_box(&[x[0], x[1]])));
    });
    time("crt (f1,f2,f3) resolve_fixed", reps, |k| {
        black_box(crt3.resolve_fixed(black_box(&b[k % n])));
    });
    time("crt (f1,f2)", reps, |k| {
        black_box(crt2.resolve(black_box(&obs(k, 2, false, false))).ok());
    });
    time("crt (f1,f2,f3)", reps, |k| {
        black_box(crt3.resolve(black_box(&obs(k, 3, false, false))).ok());
    });
    time("ml 3 freq, sigmas", reps_ml, |k| {
        black_box(ml.resolve(black_box(&obs(k, 3, true, false))).ok());
    });
    time("ml 3 freq, sigmas, detailed", reps_ml, |k| {
        black_box(ml.resolve_detailed(black_box(&obs(k, 3, true, false))).ok());
    });
    time("ml 3 freq, sigmas + prior", reps_ml, |k| {
        black_box(ml.resolve(black_box(&obs(k, 3, true, true))).ok());
    });
    time("ml 3 freq, sigmas, walk", reps_ml, |k| {
        black_box(
            ml.resolve_reference(black_box(&obs(k, 3, true, false)))
                .ok(),
        );
    });
    time("ml 3 freq, sigmas+prior, walk", reps_ml, |k| {
        black_box(ml.resolve_reference(black_box(&obs(k, 3, true, true))).ok());
    });
    time("ml 3 freq, relative", reps_ml, |k| {
        black_box(ml.resolve(black_box(&obs(k, 3, false, false))).ok());
    });
}
