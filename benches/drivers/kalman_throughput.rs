//! Per-core throughput of the SPEC B.6 filters, by thread CPU time as well as wall time.
//!
//! On a shared machine criterion's wall-clock figures include time the thread spent
//! waiting for a core; the thread's own CPU time (Linux `/proc/thread-self/schedstat`)
//! measures samples per second per core. Same model and signal as `criterion/kalman.rs`.
//!
//! Run: `cargo run --release -p radnav-bench --bin kalman_throughput [SAMPLES]`
//! (default 20 000 000 samples per case).

use nalgebra::{Matrix2, Vector1, Vector2};
use radnav_bench::cpu::cpu_ns;
use radnav_estimation::imm::Imm;
use radnav_estimation::kalman::{constant_velocity, KalmanFilter};
use radnav_estimation::sprt::{DualFilter, WaldThresholds};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::hint::black_box;
use std::time::Instant;

const H: f64 = 1e-4;
const SIGMA: f64 = 0.1;

/// This thread's CPU time in seconds, if the platform tells.
fn thread_cpu_s() -> Option<f64> {
    cpu_ns().map(|ns| ns as f64 * 1e-9)
}

fn measure(name: &str, n: usize, f: impl FnOnce() -> f64) {
    let (w0, c0) = (Instant::now(), thread_cpu_s());
    let check = f();
    let wall = w0.elapsed().as_secs_f64();
    let cpu = match (c0, thread_cpu_s()) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    let per = |t: f64| (t / n as f64 * 1e9, n as f64 / t / 1e6);
    let (wn, wm) = per(wall);
    match cpu {
        Some(c) => {
            let (cn, cm) = per(c);
            println!("{name:<34} wall {wn:7.2} ns/sample ({wm:6.1} M/s)   cpu {cn:7.2} ns/sample ({cm:6.1} M/s per core)   [{check:.6e}]");
        }
        None => {
            println!("{name:<34} wall {wn:7.2} ns/sample ({wm:6.1} M/s)   cpu n/a   [{check:.6e}]")
        }
    }
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(20_000_000);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let noise = Normal::new(0.0, SIGMA).expect("valid sigma");
    let y: Vec<f64> = (0..n)
        .map(|i| {
            let t = (i % 10_000) as f64 * H - 0.5;
            (-0.5 * (t / 0.02).powi(2)).exp() + noise.sample(&mut rng)
        })
        .collect();
    let narrow = constant_velocity(H, 10.0, SIGMA * SIGMA).expect("valid model");
    let wide = constant_velocity(H, 1e6, SIGMA * SIGMA).expect("valid model");
    let (x0, p0) = (Vector2::zeros(), Matrix2::identity());
    let t = WaldThresholds::from_error_rates(0.01, 0.01).expect("valid rates");
    println!("{n} samples per case");
    for full in [false, true] {
        let tag = if full { " (full covariance)" } else { "" };
        measure(&format!("single filter{tag}"), n, || {
            let mut kf = KalmanFilter::new(narrow, x0, p0).expect("valid start");
            if full {
                kf = kf.without_steady_shortcut();
            }
            let mut acc = 0.0;
            for &v in &y {
                acc += kf.step_scalar(black_box(v)).expect("finite").nis;
            }
            acc
        });
        measure(&format!("dual filter + Wald{tag}"), n, || {
            let mut d = DualFilter::new(narrow, wide, x0, p0, t).expect("valid start");
            if full {
                d = d.without_steady_shortcut();
            }
            let mut acc = 0.0;
            for &v in &y {
                acc += d.step(&Vector1::new(black_box(v))).expect("finite").x[0];
            }
            acc
        });
    }
    measure("IMM, two models", n / 10, || {
        let pi = Matrix2::new(0.99, 0.01, 0.01, 0.99);
        let mut imm = Imm::new([narrow, wide], pi, Vector2::new(0.5, 0.5), x0, p0).expect("valid");
        let mut acc = 0.0;
        for &v in &y[..n / 10] {
            acc += imm.step(&Vector1::new(black_box(v))).expect("finite").x[0];
        }
        acc
    });
}
