//! Per-resolution cost of the three ambiguity resolvers (SPEC A.4) on the seed's
//! frequencies. Each iteration resolves one epoch, cycling through 4096 pre-drawn noisy
//! epochs (D uniform on [0, 7300] m, σ_rel = 1 %), so branch prediction sees realistic data.
//!
//! Run: `cargo bench -p radnav-bench --bench ambiguity`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use radnav_lander::ambiguity::{CrtResolver, MlResolver, Observation, Resolver, SeedResolver};

use radnav_bench::epochs::{epochs, L, N};

fn bench(c: &mut Criterion) {
    let ep = epochs();
    let seed = SeedResolver::new(L[0], L[1], 4, 7300.0, 0.05).unwrap();
    let crt2 = CrtResolver::new(&L[..2], 7300.0).unwrap();
    let crt3 = CrtResolver::new(&L, 7300.0).unwrap();
    let ml = MlResolver::new(&L, 7300.0).unwrap();

    let mut g = c.benchmark_group("ambiguity");
    let mut i = 0usize;
    // Without and with the bucket table (as the trial, the descent engine and
    // `lander resolve` use it): the checked API, then the allocation-free, unchecked
    // hot-path method.
    let seed_t = seed.clone().with_bucket_table(4096);
    for (name, r) in [("seed_f1f2_k4", &seed), ("seed_f1f2_k4_table", &seed_t)] {
        g.bench_function(name, |bch| {
            bch.iter(|| {
                i = (i + 1) % N;
                let e = &ep[i];
                let o = Observation {
                    residues_m: &e.b[..2],
                    sigmas_m: None,
                    prior: Some(e.prior),
                };
                black_box(r.resolve(black_box(&o)))
            })
        });
        g.bench_function(format!("{name}_resolve_pair"), |bch| {
            bch.iter(|| {
                i = (i + 1) % N;
                let e = &ep[i];
                black_box(r.resolve_pair(
                    black_box(e.b[0]),
                    black_box(e.b[1]),
                    Some(e.prior.range_m),
                ))
            })
        });
    }
    g.bench_function("seed_f1f2_k4_table_n2", |bch| {
        bch.iter(|| {
            i = (i + 1) % N;
            let e = &ep[i];
            black_box(seed_t.resolve_pair_n2(black_box(e.b[0]), black_box(e.b[1]), e.prior.range_m))
        })
    });
    g.bench_function("crt_f1f2_resolve_residues", |bch| {
        bch.iter(|| {
            i = (i + 1) % N;
            black_box(crt2.resolve_residues(black_box(&ep[i].b[..2]), None))
        })
    });
    g.bench_function("crt_f1f2f3_resolve_residues", |bch| {
        bch.iter(|| {
            i = (i + 1) % N;
            black_box(crt3.resolve_residues(black_box(&ep[i].b), None))
        })
    });
    // The fixed-size route alone (range, n, margin; no Resolution to fill).
    g.bench_function("crt_f1f2_fixed", |bch| {
        bch.iter(|| {
            i = (i + 1) % N;
            let b = &ep[i].b;
            black_box(crt2.resolve_fixed(black_box(&[b[0], b[1]])))
        })
    });
    g.bench_function("crt_f1f2f3_fixed", |bch| {
        bch.iter(|| {
            i = (i + 1) % N;
            black_box(crt3.resolve_fixed(black_box(&ep[i].b)))
        })
    });
    g.bench_function("crt_f1f2", |bch| {
        bch.iter(|| {
            i = (i + 1) % N;
            let o = Observation {
                residues_m: &ep[i].b[..2],
                sigmas_m: None,
                prior: None,
            };
            black_box(crt2.resolve(black_box(&o)))
        })
    });
    g.bench_function("crt_f1f2f3", |bch| {
        bch.iter(|| {
            i = (i + 1) % N;
            let o = Observation {
                residues_m: &ep[i].b,
                sigmas_m: None,
                prior: None,
            };
            black_box(crt3.resolve(black_box(&o)))
        })
    });
    g.bench_function("ml_f1f2f3_sigmas", |bch| {
        bch.iter(|| {
            i = (i + 1) % N;
            let o = Observation {
                residues_m: &ep[i].b,
                sigmas_m: Some(&ep[i].sigma),
                prior: None,
            };
            black_box(ml.resolve(black_box(&o)))
        })
    });
    // The fast path with every detail (`resolve_detailed`: P_wrong, χ², walk length).
    g.bench_function("ml_f1f2f3_sigmas_detailed", |bch| {
        bch.iter(|| {
            i = (i + 1) % N;
            let o = Observation {
                residues_m: &ep[i].b,
                sigmas_m: Some(&ep[i].sigma),
                prior: None,
            };
            black_box(ml.resolve_detailed(black_box(&o)))
        })
    });
    g.bench_function("ml_f1f2f3_sigmas_prior", |bch| {
        bch.iter(|| {
            i = (i + 1) % N;
            let o = Observation {
                residues_m: &ep[i].b,
                sigmas_m: Some(&ep[i].sigma),
                prior: Some(ep[i].prior),
            };
            black_box(ml.resolve(black_box(&o)))
        })
    });
    // The same epochs through the walk alone (the reference the fast path is checked
    // against), for a before/after in one run.
    g.bench_function("ml_f1f2f3_sigmas_reference", |bch| {
        bch.iter(|| {
            i = (i + 1) % N;
            let o = Observation {
                residues_m: &ep[i].b,
                sigmas_m: Some(&ep[i].sigma),
                prior: None,
            };
            black_box(ml.resolve_reference(black_box(&o)).map(|r| r.resolution))
        })
    });
    g.bench_function("ml_f1f2f3_sigmas_prior_reference", |bch| {
        bch.iter(|| {
            i = (i + 1) % N;
            let o = Observation {
                residues_m: &ep[i].b,
                sigmas_m: Some(&ep[i].sigma),
                prior: Some(ep[i].prior),
            };
            black_box(ml.resolve_reference(black_box(&o)).map(|r| r.resolution))
        })
    });
    g.bench_function("ml_f1f2f3_relative", |bch| {
        bch.iter(|| {
            i = (i + 1) % N;
            let o = Observation {
                residues_m: &ep[i].b,
                sigmas_m: None,
                prior: None,
            };
            black_box(ml.resolve(black_box(&o)))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
