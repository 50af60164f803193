use super::accel::*;
use super::*;
use crate::ambiguity::Prior;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// `first_by_value` gives the order of repeated selection of the first smallest
/// untaken value (the selection it stands for in the construction), ties and short
/// inputs included.
#[test]
fn first_by_value_equals_repeated_selection() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(41);
    for case in 0..20_000 {
        let n = rng.random_range(0..=FAST_SCAN_MAX);
        // few distinct values in some cases, so that ties are common
        let levels = if case % 2 == 0 { 4 } else { 1 << 20 };
        let v: Vec<f64> = (0..n)
            .map(|_| rng.random_range(0..levels) as f64 / levels as f64 * 0.5)
            .collect();
        let mut taken = vec![false; n];
        let mut want = [usize::MAX; 4];
        for slot in want.iter_mut().take(4.min(n)) {
            let mut best = usize::MAX;
            for i in 0..n {
                if !taken[i] && (best == usize::MAX || v[i] < v[best]) {
                    best = i;
                }
            }
            taken[best] = true;
            *slot = best;
        }
        assert_eq!(first_by_value::<4>(&v), want, "{v:?}");
    }
}

/// A literal transcription of SPEC A.4 (a): build every candidate, sort them by
/// (|δ|, x), take the first two. Deliberately different in shape from the streaming
/// scan of the resolver.
#[allow(clippy::too_many_arguments)]
fn reference(
    l1: f64,
    l2: f64,
    k: i64,
    dt: f64,
    big_delta: f64,
    b1: f64,
    b2: f64,
    d_last: Option<f64>,
) -> (Status, Option<(i64, i64)>, f64) {
    let (lo, hi) = if k == -1 {
        (-((dt / l1).floor() as i64), (dt / l2).floor() as i64)
    } else if k == 0 {
        (0, (dt / l2).floor() as i64)
    } else {
        (0, k * (dt / l1).floor() as i64 + (dt / l2).floor() as i64)
    };
    let mut cands: Vec<(f64, i64, i64, i64, f64)> = Vec::new(); // (|δ|, x, n1, n2, δ)
    for x in lo..=hi {
        let nb = (x as f64 * l2 + b2 - b1) / (l1 + k as f64 * l2);
        let n1 = (nb + 0.5).floor() as i64;
        let d = nb - n1 as f64;
        let n2 = x - k * n1;
        if n1 < 0 || n2 < 0 || n1 as f64 * l1 + b1 > dt {
            continue;
        }
        cands.push((d.abs(), x, n1, n2, d));
    }
    cands.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap().then(a.1.cmp(&b.1)));
    match cands.len() {
        0 => (Status::Failed, None, f64::NAN),
        1 => (Status::Fixed, Some((cands[0].2, cands[0].3)), f64::INFINITY),
        _ => {
            let (b, s) = (cands[0], cands[1]);
            let m = (b.4 - s.4).abs();
            if m >= big_delta {
                (Status::Fixed, Some((b.2, b.3)), m)
            } else if let Some(dl) = d_last {
                let db = b.2 as f64 * l1 + b1;
                let ds = s.2 as f64 * l1 + b1;
                if (db - dl).abs() <= (ds - dl).abs() {
                    (Status::Prior, Some((b.2, b.3)), m)
                } else {
                    (Status::Prior, Some((s.2, s.3)), m)
                }
            } else {
                (Status::Failed, Some((b.2, b.3)), m)
            }
        }
    }
}

fn obs<'a>(r: &'a [f64], prior: Option<f64>) -> Observation<'a> {
    Observation {
        residues_m: r,
        sigmas_m: None,
        prior: prior.map(|p| Prior {
            range_m: p,
            sigma_m: 0.0,
        }),
    }
}

fn check_same(r: &SeedResolver, b1: f64, b2: f64, d_last: Option<f64>) {
    let [l1, l2] = r.l;
    let got = r.resolve(&obs(&[b1, b2], d_last)).unwrap();
    let (st, n, m) = reference(l1, l2, r.k, r.max_range_m, r.delta, b1, b2, d_last);
    assert_eq!(
        got.status, st,
        "L=({l1},{l2}) k={} B=({b1},{b2}) D_last={d_last:?}",
        r.k
    );
    match n {
        Some((n1, n2)) => {
            assert_eq!(got.n(), &[n1, n2], "L=({l1},{l2}) k={} B=({b1},{b2})", r.k);
            assert_eq!(got.range_m.to_bits(), (n1 as f64 * l1 + b1).to_bits());
        }
        None => assert_eq!(got.n_len, 0),
    }
    assert!(got.margin.to_bits() == m.to_bits() || (got.margin.is_nan() && m.is_nan()));
}

/// c/(2f) for f1, f2, f3: 2436.5, 1827.3, 1462.4 m.
const C: f64 = radnav_core::SPEED_OF_LIGHT_MPS;
const PAIRS: [(f64, f64); 6] = [
    (2438.0, 1829.0),
    (1829.0, 1463.0),
    (1463.0, 2438.0),
    (C / 123_040.0, C / 164_060.0),
    (C / 164_060.0, C / 205_000.0),
    (C / 205_000.0, C / 123_040.0),
];

#[test]
fn matches_literal_reference_on_noisy_cases() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0xA4A);
    for &(l1, l2) in &PAIRS {
        for k in [-1, 0, 1, 2, 4, 7] {
            let r = SeedResolver::new(l1, l2, k, 7300.0, 0.05).unwrap();
            for _ in 0..20_000 {
                let d: f64 = rng.random_range(0.0..7300.0);
                let s = 0.01 * d;
                let e1 = s * (rng.random::<f64>() - 0.5) * 3.4;
                let e2 = s * (rng.random::<f64>() - 0.5) * 3.4;
                let b1 = (d + e1).rem_euclid(l1);
                let b2 = (d + e2).rem_euclid(l2);
                if b1 >= l1 || b2 >= l2 {
                    continue; // rem_euclid can round up to L
                }
                let dl = if rng.random::<bool>() {
                    Some(d + rng.random_range(-300.0..300.0))
                } else {
                    None
                };
                check_same(&r, b1, b2, dl);
            }
        }
    }
}

/// Exact ties: residues on a coarse grid make many candidates share |δ| exactly, and
/// D_last halfway between two candidate ranges.
#[test]
fn matches_literal_reference_on_exact_ties() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let small: [(f64, f64); 3] = [(4.0, 3.0), (5.0, 4.0), (3.0, 5.0)];
    for &(l1, l2) in small.iter().chain(PAIRS.iter().take(3)) {
        // (below the lcm 12 m of (4, 3): the unambiguous range)
        let dt = if l1 < 10.0 { 11.875 } else { 7300.0 };
        for k in [-1, 0, 1, 4] {
            for big_delta in [0.05, 0.25, 0.5] {
                let r = SeedResolver::new(l1, l2, k, dt, big_delta).unwrap();
                let step = if l1 < 10.0 { 0.125 } else { 0.5 };
                for _ in 0..3_000 {
                    let b1 = step * rng.random_range(0..(l1 / step) as i64) as f64;
                    let b2 = step * rng.random_range(0..(l2 / step) as i64) as f64;
                    let dl = match rng.random_range(0..3) {
                        0 => None,
                        1 => Some(step * rng.random_range(0..(dt / step) as i64) as f64),
                        // halfway between two candidate ranges of L1
                        _ => Some(b1 + l1 * (rng.random_range(0..4) as f64 + 0.5)),
                    };
                    check_same(&r, b1, b2, dl);
                }
            }
        }
    }
}

/// The two-pass fast scan decides exactly as the full scan (the same Resolution, bit
/// for bit), on uniform residues and on the trial's systematic case — small noise and
/// D_last on a candidate of the older residue, where the two best candidates meet an
/// exact tie in real arithmetic — for every pair of the seed's rotation, both in the
/// printed and in the exact half-wavelengths (600 000 cases per set).
#[test]
fn fast_scan_equals_the_full_scan() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0xFA57);
    let mut fast_used = 0usize;
    let mut checked = 0usize;
    for (set, pairs) in [&PAIRS[..3], &PAIRS[3..]].iter().enumerate() {
        for (&(l1, l2), table) in pairs.iter().flat_map(|p| [(p, false), (p, true)]) {
            let mut r = SeedResolver::new(l1, l2, 4, 7300.0, 0.05).unwrap();
            if table {
                r = r.with_bucket_table(8192);
                assert!(r.bucket_table_settled_fraction() > 0.9);
            }
            assert!(r.has_fast_scan());
            for i in 0..200_000 {
                let (b1, b2, dl) = if i % 2 == 0 {
                    (
                        rng.random::<f64>() * l1,
                        rng.random::<f64>() * l2,
                        rng.random::<f64>() * 7300.0,
                    )
                } else {
                    let d = rng.random::<f64>() * 7000.0;
                    let e1: f64 = 200.0 * (rng.random::<f64>() - 0.5);
                    let e2: f64 = 200.0 * (rng.random::<f64>() - 0.5);
                    let b1 = (d + e1).rem_euclid(l1);
                    let b2 = (d + e2).rem_euclid(l2);
                    if b1 >= l1 || b2 >= l2 {
                        continue;
                    }
                    let n = rng.random_range(0..4) as f64;
                    (b1, b2, n * l1 + b1)
                };
                let dl = (i % 5 != 1).then_some(dl);
                let fast = r.resolve_pair(b1, b2, dl);
                let full = r.resolve_pair_full_scan(b1, b2, dl);
                if let Some(d) = dl {
                    let n2 = (full.status != Status::Failed).then_some(full.n[1]);
                    assert_eq!(r.resolve_pair_n2(b1, b2, d), n2, "B=({b1},{b2}) {d}");
                }
                assert_eq!(
                    fast.status, full.status,
                    "set {set} L=({l1},{l2}) B=({b1},{b2}) {dl:?}"
                );
                assert_eq!(
                    fast.n(),
                    full.n(),
                    "set {set} L=({l1},{l2}) B=({b1},{b2}) {dl:?}"
                );
                assert!(
                    fast.range_m.to_bits() == full.range_m.to_bits()
                        || (fast.range_m.is_nan() && full.range_m.is_nan())
                );
                assert!(
                    fast.margin.to_bits() == full.margin.to_bits()
                        || (fast.margin.is_nan() && full.margin.is_nan())
                );
                let sc = r.scan(b1, b2);
                fast_used += (sc.second.is_some_and(|c| c.delta.abs() <= 0.45)) as usize;
                checked += 1;
            }
        }
    }
    assert!(checked > 2_380_000, "{checked}");
    // The fast pass decides nearly everywhere (the fallback is for degenerate cases).
    assert!(fast_used > checked * 99 / 100, "{fast_used} of {checked}");
}

/// Exact ties on a coarse grid, many k, bounds and Δ: fast scan = full scan.
#[test]
fn fast_scan_equals_the_full_scan_on_exact_ties() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let small: [(f64, f64); 3] = [(4.0, 3.0), (5.0, 4.0), (3.0, 5.0)];
    for &(l1, l2) in small.iter().chain(PAIRS.iter().take(3)) {
        // (below the lcm 12 m of (4, 3): the unambiguous range)
        let dt = if l1 < 10.0 { 11.875 } else { 7300.0 };
        for k in [0, 1, 2, 4] {
            for (big_delta, table) in [(0.05, false), (0.5, false), (0.05, true), (0.5, true)] {
                let mut r = SeedResolver::new(l1, l2, k, dt, big_delta).unwrap();
                if table {
                    r = r.with_bucket_table(1024);
                }
                let step = if l1 < 10.0 { 0.125 } else { 0.5 };
                for _ in 0..3_000 {
                    let b1 = step * rng.random_range(0..(l1 / step) as i64) as f64;
                    let b2 = step * rng.random_range(0..(l2 / step) as i64) as f64;
                    let dl = match rng.random_range(0..3) {
                        0 => None,
                        1 => Some(step * rng.random_range(0..(dt / step) as i64) as f64),
                        _ => Some(b1 + l1 * (rng.random_range(0..4) as f64 + 0.5)),
                    };
                    let fast = r.resolve_pair(b1, b2, dl);
                    let full = r.resolve_pair_full_scan(b1, b2, dl);
                    if let Some(d) = dl {
                        let n2 = (full.status != Status::Failed).then_some(full.n[1]);
                        assert_eq!(r.resolve_pair_n2(b1, b2, d), n2, "B=({b1},{b2}) {d}");
                    }
                    assert_eq!(
                        (fast.status, fast.n()),
                        (full.status, full.n()),
                        "L=({l1},{l2}) k={k} B=({b1},{b2}) {dl:?}"
                    );
                    assert!(
                        fast.margin.to_bits() == full.margin.to_bits()
                            || (fast.margin.is_nan() && full.margin.is_nan())
                    );
                }
            }
        }
    }
}

/// The bucket table where it is most exposed: residue differences at the edges of
/// settled buckets that border an unsettled one (an event lies within that unsettled
/// bucket, at least 1e-6 m away), for many B1 — the table's answer is the full
/// scan's, bit for bit, and so is `resolve_pair_n2`.
#[test]
fn bucket_table_is_exact_next_to_events() {
    let mut checked = 0usize;
    for &(l1, l2) in &PAIRS {
        for nb in [256usize, 4096] {
            let r = SeedResolver::new(l1, l2, 4, 7300.0, 0.05)
                .unwrap()
                .with_bucket_table(nb);
            let t = r.buckets.as_deref().unwrap();
            let w = 1.0 / t.rows.inv_w;
            let settled = |q: usize| t.buckets[q].mode != 0;
            for q in 1..nb - 1 {
                if !settled(q) || (settled(q - 1) && settled(q + 1)) {
                    continue;
                }
                let lo = -l1 + q as f64 * w;
                let mut cs = Vec::new();
                for eps in [0.0, 1e-12, 1e-9, 1e-7, 1e-4] {
                    if !settled(q - 1) {
                        cs.push(lo + eps);
                    }
                    if !settled(q + 1) {
                        cs.push(lo + w - eps - 1e-12);
                    }
                }
                for c in cs {
                    for m in 0..40 {
                        let b1 = (m as f64 + 0.37) / 40.0 * l1;
                        let b2 = b1 + c;
                        if !(0.0..l2).contains(&b2) {
                            continue;
                        }
                        for dl in [None, Some(b1 + 1.5 * l1), Some(b1 + 0.5 * l1)] {
                            let got = r.resolve_pair(b1, b2, dl);
                            let want = r.resolve_pair_full_scan(b1, b2, dl);
                            assert_eq!(
                                (got.status, got.n()),
                                (want.status, want.n()),
                                "L=({l1},{l2}) nb={nb} q={q} B=({b1},{b2}) {dl:?}"
                            );
                            assert!(
                                got.margin.to_bits() == want.margin.to_bits()
                                    || (got.margin.is_nan() && want.margin.is_nan())
                            );
                            if let Some(d) = dl {
                                let n2 = (want.status != Status::Failed).then_some(want.n[1]);
                                assert_eq!(r.resolve_pair_n2(b1, b2, d), n2);
                            }
                            checked += 1;
                        }
                    }
                }
            }
        }
    }
    assert!(checked > 10_000, "{checked}");
}

#[test]
fn noise_free_residues_give_the_range_for_every_range_below_the_bound() {
    // k = 4 on (f1, f2): δ decides everywhere (candidate spacing 0.0625 > Δ).
    let r = SeedResolver::new(2438.0, 1829.0, 4, 7300.0, 0.05).unwrap();
    let mut d = 0.0;
    while d < 7300.0 {
        let res = r.resolve(&obs(&[d % 2438.0, d % 1829.0], None)).unwrap();
        assert_eq!(res.status, Status::Fixed, "D = {d}");
        assert!(
            (res.range_m - d).abs() < 1e-9,
            "D = {d}: got {}",
            res.range_m
        );
        d += 0.75;
    }
    // The other pairs fall back on D_last; a prior within a few hundred metres decides.
    for (l1, l2) in [(1829.0, 1463.0), (1463.0, 2438.0)] {
        let r = SeedResolver::new(l1, l2, 4, 7300.0, 0.05).unwrap();
        let mut d = 0.0;
        while d < 7300.0 {
            let res = r.resolve(&obs(&[d % l1, d % l2], Some(d + 150.0))).unwrap();
            assert!(
                (res.range_m - d).abs() < 1e-9,
                "L=({l1},{l2}) D = {d}: {res:?}"
            );
            d += 0.75;
        }
    }
}

#[test]
fn documented_edge_cases() {
    // Δ test fails without a prior: failed, best candidate shown.
    let r = SeedResolver::new(1829.0, 1463.0, 4, 7300.0, 0.05).unwrap();
    let res = r
        .resolve(&obs(&[3000.0 % 1829.0, 3000.0 % 1463.0], None))
        .unwrap();
    assert_eq!(res.status, Status::Failed);
    assert!(res.margin < 0.05);
    // With k = 0 and a tiny bound there is a single candidate.
    let r = SeedResolver::new(2438.0, 1829.0, 0, 1000.0, 0.05).unwrap();
    let res = r.resolve(&obs(&[500.0, 500.0], None)).unwrap();
    assert_eq!(res.status, Status::Fixed);
    assert_eq!(res.margin, f64::INFINITY);
    assert_eq!(res.n(), &[0, 0]);
    // No admissible candidate: B1 above the bound.
    let r = SeedResolver::new(2438.0, 1829.0, 4, 100.0, 0.05).unwrap();
    let res = r.resolve(&obs(&[500.0, 500.0], None)).unwrap();
    assert_eq!(res.status, Status::Failed);
    assert_eq!(res.n_len, 0);
    assert!(res.range_m.is_nan());
}

#[test]
fn bad_input_is_an_error() {
    assert!(SeedResolver::new(2438.0, 1829.0, -2, 7300.0, 0.05).is_err());
    assert!(SeedResolver::new(2438.0, 1829.0, 4, 7300.0, 0.0).is_err());
    assert!(SeedResolver::new(2438.0, 1829.0, 4, 7300.0, 1.0).is_err());
    assert!(SeedResolver::new(2438.0, 1829.0, 4, 7300.0, f64::NAN).is_err());
    assert!(SeedResolver::new(0.0, 1829.0, 4, 7300.0, 0.05).is_err());
    assert!(SeedResolver::new(f64::INFINITY, 1829.0, 4, 7300.0, 0.05).is_err());
    assert!(SeedResolver::new(2438.0, 1829.0, 4, f64::NAN, 0.05).is_err());
    assert!(SeedResolver::new(2438.0, 1829.0, 4, 1e12, 0.05).is_err());
    assert!(SeedResolver::new(1829.0, 1829.0, -1, 7300.0, 0.05).is_err());
    let r = SeedResolver::new(2438.0, 1829.0, 4, 7300.0, 0.05).unwrap();
    assert!(r.resolve(&obs(&[2438.0, 10.0], None)).is_err());
    assert!(r.resolve(&obs(&[-1.0, 10.0], None)).is_err());
    assert!(r.resolve(&obs(&[f64::NAN, 10.0], None)).is_err());
    assert!(r.resolve(&obs(&[1.0], None)).is_err());
    assert!(r.resolve(&obs(&[1.0, 2.0, 3.0], None)).is_err());
    assert!(r.resolve(&obs(&[1.0, 2.0], Some(f64::NAN))).is_err());
}

/// `SeedParams::PAPER` is the seed's k = 4, Δ = 0.05, D̃ = 7300 m, and the copies that
/// still spell those values out (the trial's constants, the descent's default
/// processing) agree with it.
#[test]
fn paper_parameters_are_the_single_source() {
    let p = SeedParams::PAPER;
    assert_eq!((p.k, p.delta, p.max_range_m), (4, 0.05, 7300.0));
    assert_eq!(
        (
            crate::trial::SEED_K,
            crate::trial::SEED_DELTA,
            crate::trial::SEED_MAX_RANGE_M
        ),
        (p.k, p.delta, p.max_range_m)
    );
    match crate::descent::ProcessingParams::default().resolver {
        crate::descent::ResolverParams::Seed {
            k,
            delta,
            max_range_m,
        } => assert_eq!((k, delta, max_range_m), (p.k, p.delta, p.max_range_m)),
        other => panic!("the default resolver is not the seed's: {other:?}"),
    }
    let r = SeedResolver::with_params(2438.0, 1829.0, p).unwrap();
    assert_eq!(r.params(), p);
    let q = SeedResolver::new(2438.0, 1829.0, 4, 7300.0, 0.05).unwrap();
    assert_eq!(
        (r.x_range(), r.has_fast_scan()),
        (q.x_range(), q.has_fast_scan())
    );
}
