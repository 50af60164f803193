//! Cost of a whole simulated descent (SPEC A.2, A.3): the seed's 2 m/s descent from
//! 4500 m (54 889 slots), five-direction beam pattern, σ_rel = 0.01, seed resolver, into a
//! sink that ignores the records. "slots" runs the per-slot path only (truth, noise,
//! resolution — what a statistical trial needs); "slots+estimates" adds the per-cycle
//! velocity and surface solutions. Divide the time by 54 889 for the cost per slot.
//!
//! Run: `cargo bench -p radnav-bench --bench descent`

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use radnav_lander::descent::{standard_resolver, Descent, DescentParams};

fn paper(estimate: bool) -> Descent {
    let mut params = DescentParams::paper_2mps();
    params.processing.estimate = estimate;
    Descent::new(params, &standard_resolver).expect("valid preset")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("descent_paper_2mps");
    g.sample_size(20);
    for (name, estimate) in [("slots", false), ("slots+estimates", true)] {
        let d = paper(estimate);
        g.throughput(Throughput::Elements(d.slot_count()));
        let mut run = 0u64;
        g.bench_function(name, |b| {
            b.iter(|| {
                run += 1;
                black_box(d.run(1, run, &mut ()).expect("runs"))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
