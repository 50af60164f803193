//! Benchmarks of the track solution (SPEC B.2): forward model, closed form, least squares.
//! Run: `cargo bench -p radnav-bench --bench track`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use radnav_transit::geometry::{crossing_times, BeamOffsets, Beams, PlaneVector, Track};
use radnav_transit::lsq::{solve_lsq, LsqOptions};
use radnav_transit::solve::closed_form;

fn bench(c: &mut Criterion) {
    let off = BeamOffsets::new(300.0, 400.0).unwrap();
    let beams = Beams::new(off, 800.0).unwrap();
    let track = Track::from_offset(40.0, 3.0, PlaneVector::new(900.0, -300.0)).unwrap();
    let exact = crossing_times(&beams, &track).unwrap();
    // Slightly inconsistent times so the least squares has work to do.
    let mut t = exact.to_array();
    t[5] += 2e-6;
    let noisy = radnav_transit::geometry::CrossingTimes::new(t).unwrap();
    c.bench_function("crossing_times", |b| {
        b.iter(|| crossing_times(black_box(&beams), black_box(&track)))
    });
    c.bench_function("closed_form", |b| {
        b.iter(|| closed_form(black_box(off), black_box(noisy), 0.0, 0.0))
    });
    c.bench_function("solve_lsq", |b| {
        b.iter(|| {
            solve_lsq(
                black_box(off),
                black_box(noisy),
                [1e-6; 6],
                LsqOptions::default(),
            )
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
