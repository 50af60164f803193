//! Throughput of the SPEC B.6 filters: one constant-velocity Kalman filter, the dual
//! (narrow + wide + Wald's test) filter, and the two-model IMM, per sample.
//!
//! Run: `cargo bench -p radnav-bench --bench kalman`. Criterion reports time per
//! iteration and elements (samples) per second; one iteration filters N_SAMPLES samples
//! from a fresh filter (so the first few thousand steps of each run, before the covariance
//! reaches its fixed point, are full steps). docs/PERFORMANCE.md records the figures.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::{Matrix2, Vector1, Vector2};
use radnav_estimation::imm::Imm;
use radnav_estimation::kalman::{constant_velocity, KalmanFilter};
use radnav_estimation::sprt::{DualFilter, WaldThresholds};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::time::Duration;

const N_SAMPLES: usize = 100_000;
const H: f64 = 1e-4;
const SIGMA: f64 = 0.1;

/// A train of Gaussian echo pulses in white noise, so the test decides both ways.
fn signal() -> Vec<f64> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let noise = Normal::new(0.0, SIGMA).unwrap();
    (0..N_SAMPLES)
        .map(|i| {
            let t = (i % 10_000) as f64 * H - 0.5;
            (-0.5 * (t / 0.02).powi(2)).exp() + noise.sample(&mut rng)
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let y = signal();
    let narrow = constant_velocity(H, 10.0, SIGMA * SIGMA).unwrap();
    let wide = constant_velocity(H, 1e6, SIGMA * SIGMA).unwrap();
    let x0 = Vector2::zeros();
    let p0 = Matrix2::identity();
    let thresholds = WaldThresholds::from_error_rates(0.01, 0.01).unwrap();

    let mut g = c.benchmark_group("kalman");
    g.throughput(Throughput::Elements(N_SAMPLES as u64));
    g.sample_size(30);
    g.measurement_time(Duration::from_secs(4));

    g.bench_function("single_cv_filter", |b| {
        b.iter(|| {
            let mut kf = KalmanFilter::new(narrow, x0, p0).unwrap();
            let mut acc = 0.0;
            for &v in &y {
                let inn = kf.step_scalar(black_box(v)).unwrap();
                acc += inn.nis;
            }
            black_box((acc, *kf.state()))
        })
    });

    g.bench_function("single_cv_filter_loglik", |b| {
        b.iter(|| {
            let mut kf = KalmanFilter::new(narrow, x0, p0).unwrap();
            let mut acc = 0.0;
            for &v in &y {
                let inn = kf.step_scalar(black_box(v)).unwrap();
                acc += inn.log_likelihood();
            }
            black_box((acc, *kf.state()))
        })
    });

    g.bench_function("dual_filter_wald", |b| {
        b.iter(|| {
            let mut d = DualFilter::new(narrow, wide, x0, p0, thresholds).unwrap();
            let mut acc = 0.0;
            for &v in &y {
                let st = d.step(&Vector1::new(black_box(v))).unwrap();
                acc += st.x[0];
            }
            black_box(acc)
        })
    });

    // The same with the steady-state shortcut off: every step recomputes P, K and P_z
    // (what FilterPy does every step).
    g.bench_function("single_cv_filter_full_covariance", |b| {
        b.iter(|| {
            let mut kf = KalmanFilter::new(narrow, x0, p0)
                .unwrap()
                .without_steady_shortcut();
            let mut acc = 0.0;
            for &v in &y {
                let inn = kf.step_scalar(black_box(v)).unwrap();
                acc += inn.nis;
            }
            black_box((acc, *kf.state()))
        })
    });

    g.bench_function("dual_filter_wald_full_covariance", |b| {
        b.iter(|| {
            let mut d = DualFilter::new(narrow, wide, x0, p0, thresholds)
                .unwrap()
                .without_steady_shortcut();
            let mut acc = 0.0;
            for &v in &y {
                let st = d.step(&Vector1::new(black_box(v))).unwrap();
                acc += st.x[0];
            }
            black_box(acc)
        })
    });

    g.bench_function("dual_filter_run_channel", |b| {
        b.iter(|| {
            let mut d = DualFilter::new(narrow, wide, x0, p0, thresholds).unwrap();
            let run = d.run_channel(black_box(&y)).unwrap();
            black_box(run.switches)
        })
    });

    g.bench_function("imm_two_models", |b| {
        let pi = Matrix2::new(0.99, 0.01, 0.01, 0.99);
        b.iter(|| {
            let mut imm = Imm::new([narrow, wide], pi, Vector2::new(0.5, 0.5), x0, p0).unwrap();
            let mut acc = 0.0;
            for &v in &y {
                let st = imm.step(&Vector1::new(black_box(v))).unwrap();
                acc += st.x[0];
            }
            black_box(acc)
        })
    });
    g.finish();
}

criterion_group!(kalman, benches);
criterion_main!(kalman);
