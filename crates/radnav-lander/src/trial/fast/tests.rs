//! Tests of the lane kernel against the scalar fast path and the general engine.
use super::super::tests::paper;
use super::queue::{floor_u63, int_bits, QUEUE, TWO_52, TWO_63};
use super::*;
use crate::noise::RangeNoise;
use crate::trial::{pair_failure_probability, TrialSetup};

fn trial(method: TrialMethod, sigma: f64, rate: f64) -> Trial {
    Trial::new(TrialSetup {
        params: paper(sigma, rate),
        method,
    })
    .unwrap()
}

/// W descents in lock step count exactly what the kernel at W = 1 counts on each,
/// and that is what the general engine counts (every counter: fixed-point sums,
/// premature switches), on runs whose switches to f4 come at different cycles.
fn lanes_equal_scalar<const W: usize>(t: &Trial, seed: u64, first_run: u64) -> TrialCounts {
    let runs: [u64; W] = std::array::from_fn(|w| first_run + w as u64);
    let g: [FastGeom; W] = std::array::from_fn(|w| t.fast_setup(seed, runs[w]).unwrap().unwrap());
    let mut lanes = t.empty_counts();
    t.fly_lanes(seed, &runs, &g, &mut lanes, &mut ()).unwrap();
    let mut scalar = t.empty_counts();
    for (r, gr) in runs.iter().zip(&g) {
        t.fly_lanes::<1, _>(seed, &[*r], &[*gr], &mut scalar, &mut ())
            .unwrap();
    }
    assert_eq!(lanes, scalar, "W {W} seed {seed} runs {runs:?}");
    let mut engine = t.empty_counts();
    for r in runs {
        t.fly_general(seed, r, &mut engine).unwrap();
    }
    assert_eq!(
        scalar, engine,
        "W 1 against the engine, seed {seed} runs {runs:?}"
    );
    lanes
}

#[test]
fn lanes_match_the_scalar_fast_path() {
    let mut errors = 0;
    let mut premature = 0;
    for (method, sigma, rate) in [
        (TrialMethod::Seed, 0.06, 50.0),
        (TrialMethod::Crt, 0.06, 50.0),
        (TrialMethod::Seed, 0.01, 50.0),
        (TrialMethod::Crt, 0.03, 20.0),
        (TrialMethod::Seed, 0.15, 50.0),
        (TrialMethod::Crt, 0.15, 50.0),
    ] {
        let t = trial(method, sigma, rate);
        for seed in [5, 1234] {
            let c = lanes_equal_scalar::<4>(&t, seed, 3);
            errors += c.beams.iter().map(|b| b.resolution_errors).sum::<u64>();
            premature += c.premature_f4_switches;
            lanes_equal_scalar::<2>(&t, seed, 0);
            lanes_equal_scalar::<8>(&t, seed, 10);
            lanes_equal_scalar::<16>(&t, seed, 20);
        }
    }
    // A late switch range (3000 m, above the half-wavelengths): a wrong latest range
    // can then lie below it, so switches come early in some descents.
    for method in [TrialMethod::Seed, TrialMethod::Crt] {
        let mut params = paper(0.15, 50.0);
        params.schedule.switch_range_m = 3000.0;
        let t = Trial::new(TrialSetup { params, method }).unwrap();
        for seed in [2, 3] {
            premature += lanes_equal_scalar::<4>(&t, seed, 0).premature_f4_switches;
            premature += lanes_equal_scalar::<8>(&t, seed, 4).premature_f4_switches;
            premature += lanes_equal_scalar::<16>(&t, seed, 12).premature_f4_switches;
        }
    }
    assert!(errors > 0, "the test must see resolution errors");
    assert!(premature > 0, "the test must see premature switches");
}

/// The generic (SSE2) loops, which an AVX2 machine does not run, count the same.
#[test]
fn generic_loops_match_the_scalar_fast_path() {
    simd::FORCE_GENERIC.with(|c| c.set(true));
    for (method, sigma) in [(TrialMethod::Seed, 0.06), (TrialMethod::Crt, 0.06)] {
        let t = trial(method, sigma, 50.0);
        lanes_equal_scalar::<16>(&t, 21, 0);
        lanes_equal_scalar::<4>(&t, 22, 3);
    }
    let mut params = paper(0.01, 50.0);
    params.noise.range = RangeNoise::Snr {
        snr_db_at_reference: 20.0,
        reference_range_m: 1000.0,
    };
    let t = Trial::new(TrialSetup {
        params,
        method: TrialMethod::Seed,
    })
    .unwrap();
    lanes_equal_scalar::<8>(&t, 23, 0);
    simd::FORCE_GENERIC.with(|c| c.set(false));
}

/// Other noise models go through the general `sigma_m` (the SNR model's σ depends on
/// the half-wavelength, i.e. on each lane's frequency).
#[test]
fn lanes_match_with_other_noise_models() {
    for range in [
        RangeNoise::Absolute { sigma_m: 60.0 },
        RangeNoise::Snr {
            snr_db_at_reference: 20.0,
            reference_range_m: 1000.0,
        },
    ] {
        for method in [TrialMethod::Seed, TrialMethod::Crt] {
            let mut params = paper(0.01, 50.0);
            params.noise.range = range;
            let t = Trial::new(TrialSetup { params, method }).unwrap();
            lanes_equal_scalar::<4>(&t, 77, 0);
        }
    }
}

/// The batch entry point equals one `fly` per run, for batch sizes that are and are
/// not multiples of the lane count, and however the runs are split into batches.
#[test]
fn batch_equals_single_descents() {
    for (method, sigma) in [(TrialMethod::Seed, 0.05), (TrialMethod::Crt, 0.05)] {
        let t = trial(method, sigma, 50.0);
        for (seed, n) in [
            (0, 2 * LANES as u64 + 3),
            (9, LANES as u64 + 5),
            // a remainder of 13: a group of eight, one of four and one descent
            (7, LANES as u64 + 13),
            (31337, 2 * LANES as u64 + 3),
        ] {
            let mut single = t.empty_counts();
            for r in 0..n {
                t.fly(seed, r, &mut single).unwrap();
            }
            let mut batch = t.empty_counts();
            t.fly_batch(seed, 0..n, &mut batch).unwrap();
            assert_eq!(batch, single, "{method:?} seed {seed}");
            let mut split = t.empty_counts();
            for r in [0..1, 1..6, 6..n] {
                t.fly_batch(seed, r, &mut split).unwrap();
            }
            assert_eq!(split, single, "{method:?} seed {seed} split");
            assert_eq!(batch.descents, n);
        }
    }
}

/// The lane lookup against the resolver's own `resolve_pair_n2` for the three pairs
/// of the printed schedule: random residues, residues on and next to bucket edges,
/// D_last anywhere (and far outside [0, D̃]); AVX2 and generic loops.
#[test]
fn seed_lanes_equal_resolve_pair_n2() {
    use crate::ambiguity::seed::DEFAULT_BUCKETS;
    use crate::ambiguity::SeedResolver;
    let ls = [2438.0, 1829.0, 1463.0];
    let mut rng = Stream::new(5, 1, StreamId(79));
    for (a, c) in [(0, 1), (1, 2), (2, 0)] {
        let r = SeedResolver::new(ls[a], ls[c], 4, 7300.0, 0.05)
            .unwrap()
            .with_bucket_table(DEFAULT_BUCKETS);
        let cols = r.bucket_rows().unwrap();
        let w_m = 1.0 / cols.inv_w;
        let (mut hits, mut misses) = (0u64, 0u64);
        for avx2 in [true, false] {
            for _ in 0..20_000 {
                let mut b1 = [0.0; 8];
                let mut b2 = [0.0; 8];
                let mut dl = [0.0; 8];
                for w in 0..8 {
                    b1[w] = rng.uniform() * ls[a];
                    b2[w] = if w % 2 == 0 {
                        rng.uniform() * ls[c]
                    } else {
                        // near a bucket edge: c = B2 − B1 on an edge ± a few ulps
                        let e = (rng.uniform() * 1000.0).floor();
                        let cc = cols.c_mid0 + (e - 0.5) * w_m;
                        let x = b1[w] + cc + (rng.uniform() - 0.5) * 1e-9;
                        x.clamp(0.0, ls[c] * (1.0 - 1e-16))
                    };
                    dl[w] = (rng.uniform() * 1.2 - 0.1) * 7300.0;
                }
                let mut n2 = [0i64; 8];
                let miss = simd::seed_lanes_as(avx2, cols, &b1, &b2, &dl, &mut n2);
                for w in 0..8 {
                    if miss >> w & 1 == 0 {
                        hits += 1;
                        assert_eq!(
                            Some(n2[w]),
                            r.resolve_pair_n2(b1[w], b2[w], dl[w]),
                            "{a}{c} b1 {} b2 {} d_last {}",
                            b1[w],
                            b2[w],
                            dl[w]
                        );
                    } else {
                        misses += 1;
                    }
                }
            }
        }
        assert!(
            hits > 200_000 && misses > 100,
            "{hits} hits, {misses} misses"
        );
    }
}

/// The lane CRT and `solve_n2` against `PairCrt::solve` for the three pairs: random
/// residues and residue differences on and next to the rounding's half-integers
/// (x = k + ½ and its neighbouring floats); AVX2 and generic loops.
#[test]
fn crt_lanes_equal_solve() {
    let ls = [2438.0, 1829.0, 1463.0];
    let mut rng = Stream::new(6, 1, StreamId(80));
    for (a, c) in [(0, 1), (1, 2), (2, 0)] {
        let crt = PairCrt::new(ls[a], ls[c]).unwrap();
        let m = crt.step_m();
        let mut halves = 0u64;
        for avx2 in [true, false] {
            for _ in 0..20_000 {
                let mut b1 = [0.0; 8];
                let mut b2 = [0.0; 8];
                for w in 0..8 {
                    b1[w] = rng.uniform() * ls[a];
                    b2[w] = rng.uniform() * ls[c];
                    if w % 2 == 1 {
                        // B2 − B1 = (k + ½)·M, then one float either side
                        let k = (rng.uniform() * 8.0).floor() - 4.0;
                        let x = b1[w] + (k + 0.5) * m;
                        let steps = (rng.uniform() * 3.0).floor() as i32 - 1;
                        let mut y = x;
                        for _ in 0..steps.abs() {
                            y = if steps > 0 {
                                y.next_up()
                            } else {
                                y.next_down()
                            };
                        }
                        if (0.0..ls[c]).contains(&y) {
                            b2[w] = y;
                            let xr = (y - b1[w]) / m;
                            halves += u64::from((xr.abs().fract() - 0.5).abs() < 1e-12);
                        }
                    }
                }
                let mut n2 = [0i64; 8];
                let miss = simd::crt_lanes_as(avx2, &crt, &b1, &b2, &mut n2);
                for w in 0..8 {
                    let want = crt.solve(b1[w], b2[w]).1;
                    assert_eq!(crt.solve_n2(b1[w], b2[w]), want, "{} {}", b1[w], b2[w]);
                    if miss >> w & 1 == 0 {
                        assert_eq!(n2[w], want, "{a}{c} b1 {} b2 {}", b1[w], b2[w]);
                    }
                }
                assert_eq!(miss, 0, "residues in [0, L) stay inside the table");
            }
        }
        assert!(halves > 10_000, "{halves} differences at half-integers");
    }
    // off the table: NaN and huge differences go to the scalar route
    let crt = PairCrt::new(2438.0, 1829.0).unwrap();
    let mut n2 = [0i64; 2];
    let miss = crt_lanes(&crt, &[f64::NAN, 0.0], &[0.0, 1e20], &mut n2);
    assert_eq!(miss, 0b11);
    assert_eq!(crt.solve_n2(f64::NAN, 0.0), crt.solve(f64::NAN, 0.0).1);
    assert_eq!(crt.solve_n2(0.0, 1e20), crt.solve(0.0, 1e20).1);
}

/// The conversion helpers equal the conversions they replace, on random values over
/// their ranges and on the edges (ties, powers of two, the ends of the ranges).
#[test]
fn conversion_helpers_are_exact() {
    const TWO_51: f64 = 2_251_799_813_685_248.0;
    let mut rng = Stream::new(3, 1, StreamId(77));
    let mut vals: Vec<f64> = vec![
        0.0,
        f64::from_bits(1),
        f64::MIN_POSITIVE,
        1e-300,
        0.5,
        1.0,
        1.5,
        2.5,
        0.499_999_999_999_999_94,
        4_503_599_627_370_495.5,
        TWO_51 - 0.5,
        TWO_51 - 1.0,
        TWO_52,
        TWO_52 + 1.0,
        4_294_967_295.5,
        4_294_967_296.0,
        TWO_63 - 1024.0,
    ];
    for i in 0..200_000i32 {
        let e = (i % 124) - 62;
        vals.push(rng.uniform() * 2f64.powi(e));
    }
    for &v in &vals {
        if v < TWO_51 {
            assert_eq!(floor_nonneg(v), v.floor(), "{v}");
        }
        if v < TWO_52 && v.fract() == 0.0 {
            assert_eq!(int_bits(v), v as u64, "{v}");
        }
        if (0.5..TWO_63).contains(&v) {
            assert_eq!(floor_u63(v), v as i64 as u64, "{v}");
        }
        // the fixed-point value as `fixed` computes it (`flush`'s y, held to ½)
        for v in [v, -v] {
            let y = (v + 0.5).max(0.5);
            if y < TWO_63 {
                assert_eq!(u128::from(floor_u63(y)), fixed(v), "{v}");
            }
        }
    }
    // same_integer(n, v) ⇔ n == round_fast(v), near every integer and at the ties
    for n in -5i64..2000 {
        for d in [
            -0.5,
            -0.499_999_999_999,
            -0.25,
            0.0,
            0.25,
            0.499_999_999_999,
            0.5,
        ] {
            for v in [
                n as f64 + d,
                -(n as f64) + d,
                (n as f64 + d) * 1.000_000_000_1,
            ] {
                for m in [n - 1, n, n + 1, -n] {
                    assert_eq!(same_integer(m, v), m == round_fast(v), "{m} {v}");
                }
            }
        }
    }
    assert_eq!(same_integer(0, f64::NAN), 0 == round_fast(f64::NAN));
    assert_eq!(same_integer(1, f64::NAN), 1 == round_fast(f64::NAN));
    assert_eq!(
        same_integer(3, f64::INFINITY),
        3 == round_fast(f64::INFINITY)
    );
}

/// The queued predictions, by the generic (SSE2) and the dispatched (AVX2 here)
/// flush, equal the scalar functions' fixed-point sum, value by value: random σ over
/// the regimes (cut-off, table, large probabilities), zeros, NaN and off-table values.
#[test]
fn flush_paths_agree() {
    const W: usize = 8;
    let table = erfc_table();
    let mut rng = Stream::new(8, 2, StreamId(78));
    for round in 0..40 {
        let mut q = [PfQueue::new(), PfQueue::new()];
        let mut want = vec![LocalBeam::default(); 2];
        let mut loc = [vec![LocalBeam::default(); 2], vec![LocalBeam::default(); 2]];
        for slot in 0..(QUEUE / W) {
            let m = [609.6, 365.8, 487.7][slot % 3];
            let scale = 10f64.powf(4.0 * rng.uniform() - 1.0);
            let mut s1: [f64; W] = std::array::from_fn(|_| scale * rng.uniform());
            let s2: [f64; W] = std::array::from_fn(|_| scale * rng.uniform());
            if slot == 5 {
                s1[0] = 0.0;
                s1[1] = if round % 2 == 0 { f64::NAN } else { 1e300 };
            }
            let ok: [bool; W] = std::array::from_fn(|_| rng.uniform() < 0.9);
            let target = (slot % 2, slot % 3);
            let mut sum = 0u128;
            for w in 0..W {
                if ok[w] {
                    sum += fixed(pair_failure_probability(m, s1[w], s2[w]) * P_SCALE);
                }
            }
            want[target.0].pairs[target.1].predicted_fx += sum;
            for (qi, li) in q.iter_mut().zip(loc.iter_mut()) {
                let se2: [f64; W] = std::array::from_fn(|w| s1[w] * s1[w] + s2[w] * s2[w]);
                qi.push(target, m, &se2, &ok, li, table);
            }
        }
        let [q0, q1] = &mut q;
        let [l0, l1] = &mut loc;
        q0.flush_generic::<W>(l0, table);
        q1.flush::<W>(l1, table);
        for b in 0..2 {
            for p in 0..3 {
                let w = want[b].pairs[p].predicted_fx;
                assert_eq!(l0[b].pairs[p].predicted_fx, w, "generic, round {round}");
                assert_eq!(l1[b].pairs[p].predicted_fx, w, "dispatched, round {round}");
            }
        }
    }
}

/// Descents outside the fast path (dropout) go to the general engine.
#[test]
fn batch_falls_back_to_the_general_engine() {
    let mut params = paper(0.03, 50.0);
    params.noise.dropout_probability = 0.01;
    let t = Trial::new(TrialSetup {
        params,
        method: TrialMethod::Seed,
    })
    .unwrap();
    let mut single = t.empty_counts();
    for r in 0..5 {
        t.fly_general(4, r, &mut single).unwrap();
    }
    let mut batch = t.empty_counts();
    t.fly_batch(4, 0..5, &mut batch).unwrap();
    assert_eq!(batch, single);
}
