//! The resolvers' integrity property (SPEC A.4: never a wrong range without a flag).
//!
//! For every resolver and any input, one of: construction fails with an error; `resolve`
//! returns an error; or the answer keeps the promise —
//! - status `fixed` ⇒ a finite range in [0, D̃] whose residues agree with the input within
//!   the method's stated tolerance (seed: residue 1 exactly, residue 2 within
//!   |δ_best|·|L1 + k·L2|; crt: every reconstruction n_i·L_i + B_i within the spread
//!   2·(τ_eff − margin) of the range; ml: every reconstruction within √χ²·σ_i of the range,
//!   χ² the fit statistic without a prior, the cost with one);
//! - `prior` / `held` ⇒ a finite range;
//! - noise-free residues of a true range inside the bound: `fixed` ⇒ that range.
//!
//! The generators are adversarial: equal, near-equal and commensurate moduli, bounds
//! at and around the unambiguous range, residues at 0 and just below L, tiny and huge
//! sigmas, huge prior offsets. Every accelerated route (the seed's bucket table and
//! fast scan, the crt's fixed-size route, the ml's fast path and lean route) is checked
//! against the same property as its reference route.

use proptest::prelude::*;
use radnav_lander::ambiguity::ml::{MAX_ML_SIGMA_M, MIN_ML_SIGMA_M};
use radnav_lander::ambiguity::{
    first_alias, CrtResolver, MlResolver, Observation, Prior, Resolution, Resolver, SeedResolver,
    Status,
};
use radnav_lander::descent::{
    standard_resolver, Descent, DescentParams, ProcessingParams, ResolverParams,
};
use radnav_lander::pattern::PatternParams;
use radnav_lander::schedule::ScheduleParams;
use radnav_lander::trial::{PairCrt, Trial, TrialMethod, TrialSetup};

const PRINTED: [f64; 3] = [2438.0, 1829.0, 1463.0];

fn obs<'a>(b: &'a [f64], s: Option<&'a [f64]>, prior: Option<Prior>) -> Observation<'a> {
    Observation {
        residues_m: b,
        sigmas_m: s,
        prior,
    }
}

/// Circular distance of x from y modulo l.
fn circ(x: f64, y: f64, l: f64) -> f64 {
    let d = (x - y).rem_euclid(l);
    d.min(l - d)
}

/// The largest double below `l`.
fn below(l: f64) -> f64 {
    f64::from_bits(l.to_bits() - 1)
}

/// Noise-free residues of `d`, each in [0, L).
fn residues(d: f64, l: &[f64]) -> Vec<f64> {
    l.iter()
        .map(|&li| d.rem_euclid(li).min(below(li)))
        .collect()
}

// ---------------------------------------------------------------------------------
// Regression tests of the defects.

/// A bound past the pair's unambiguous range (the lcm, 7315 m) gave a wrong `fixed`
/// 866.5 m for a noise-free 3000 m; now every resolver refuses it at construction and
/// says why, with the numbers.
#[test]
fn a_bound_past_the_unambiguous_range_is_refused_by_every_resolver() {
    let l = [2438.0, 1829.0];
    let errs = [
        CrtResolver::new(&l, 8000.0).unwrap_err().to_string(),
        SeedResolver::new(l[0], l[1], 4, 8000.0, 0.05)
            .unwrap_err()
            .to_string(),
        MlResolver::new(&l, 8000.0).unwrap_err().to_string(),
    ];
    for e in &errs {
        assert!(e.contains("unambiguous range"), "{e}");
        assert!(e.contains("7315.0 m") && e.contains("8000"), "{e}");
    }
    // the triple too (its lcm is the same 7315 m)
    assert!(CrtResolver::new(&PRINTED, 8000.0).is_err());
    assert!(MlResolver::new(&PRINTED, 7315.0).is_err());
    assert!(MlResolver::new(&PRINTED, 7314.0).is_ok());
}

/// Equal and near-equal half-wavelengths were `fixed` (crt) or silently ambiguous;
/// now an error at construction naming the unambiguous range and the bound.
#[test]
fn equal_and_near_equal_half_wavelengths_are_refused() {
    for l in [[1829.0, 1829.0], [1829.0, 1829.5], [1829.0, 1810.0]] {
        let errs = [
            CrtResolver::new(&l, 7300.0).unwrap_err().to_string(),
            SeedResolver::new(l[0], l[1], 4, 7300.0, 0.05)
                .unwrap_err()
                .to_string(),
            MlResolver::new(&l, 7300.0).unwrap_err().to_string(),
        ];
        for e in &errs {
            assert!(
                e.contains("unambiguous range") && e.contains("7300"),
                "{l:?}: {e}"
            );
        }
    }
    // (with a third frequency the pattern of the set does not repeat inside the bound:
    // the duplicate is redundant, not ambiguous)
    assert!(MlResolver::new(&[1829.0, 1829.0, 1463.0], 7300.0).is_ok());
    // below the repeat the pair is fine
    assert!(SeedResolver::new(1829.0, 1829.5, 4, 1800.0, 0.05).is_ok());
}

/// The seed's rotation pairs (printed and exact-c, both orders), the triple and the
/// triple with f4, with the bound 7300 m just below their lcm (≈ 7309–7316 m): accepted.
#[test]
fn the_seed_configurations_are_accepted() {
    let c = radnav_core::SPEED_OF_LIGHT_MPS;
    let exact = [c / 123_040.0, c / 164_060.0, c / 205_000.0];
    for l in [PRINTED, exact] {
        for (i, j) in [(0, 1), (1, 2), (2, 0), (1, 0), (2, 1), (0, 2)] {
            for k in [-1, 0, 1, 4] {
                SeedResolver::new(l[i], l[j], k, 7300.0, 0.05).unwrap();
            }
            CrtResolver::new(&[l[i], l[j]], 7300.0).unwrap();
            MlResolver::new(&[l[i], l[j]], 7300.0).unwrap();
        }
        CrtResolver::new(&l, 7300.0).unwrap();
        MlResolver::new(&l, 7300.0).unwrap();
        MlResolver::new(&[l[0], l[1], l[2], 800.0], 7300.0).unwrap();
    }
    let a = first_alias(&PRINTED[..2], 1e5).unwrap();
    assert_eq!(a.multiples, vec![3, 4]);
    assert!((a.range_m - 7315.0).abs() < 1e-9 && (a.half_spread_m - 1.0).abs() < 1e-9);
}

/// `ml` printed `"range_m": null, "status": "fixed"` for `prior_sigma_m` 1e-160 (1/σ²
/// overflows) and a null range for sigmas of 1e-200: such sigmas are now an error naming
/// the field, on every route.
#[test]
fn ml_refuses_sigmas_outside_the_accepted_range() {
    let r = MlResolver::new(&PRINTED, 7300.0).unwrap();
    let b = residues(3000.0, &PRINTED);
    let p = |s: f64| {
        Some(Prior {
            range_m: 3000.0,
            sigma_m: s,
        })
    };
    for s in [1e-160, 1e-7, 1e10, 1e200] {
        let e = r.resolve(&obs(&b, Some(&[10.0; 3]), p(s))).unwrap_err();
        assert!(e.to_string().contains("prior_sigma_m"), "{e}");
        let e = r.resolve(&obs(&b, None, p(s))).unwrap_err();
        assert!(e.to_string().contains("prior_sigma_m"), "{e}");
        for sig in [[s; 3], [10.0, 10.0, s]] {
            for o in [obs(&b, Some(&sig), None), obs(&b, Some(&sig), p(10.0))] {
                let e = r.resolve(&o).unwrap_err();
                assert!(e.to_string().contains("sigmas_m["), "{e}");
                assert!(r.resolve_detailed(&o).is_err());
                assert!(r.resolve_reference(&o).is_err());
            }
        }
    }
    let e = r
        .resolve(&obs(
            &b,
            Some(&[10.0; 3]),
            Some(Prior {
                range_m: 1e300,
                sigma_m: 10.0,
            }),
        ))
        .unwrap_err();
    assert!(e.to_string().contains("prior_m"), "{e}");
    // the edges of the accepted range are accepted, and answer with finite numbers
    for s in [MIN_ML_SIGMA_M, MAX_ML_SIGMA_M] {
        let res = r.resolve(&obs(&b, Some(&[s; 3]), p(s))).unwrap();
        assert!(res.range_m.is_finite(), "{res:?}");
    }
    assert!(r.clone().with_relative_sigma(1e-200, 50.0).is_err());
    assert!(r.clone().with_relative_sigma(1e10, 50.0).is_err());
}

/// The crt's fixed answer lies in [0, D̃]: a consistent decision (positive margin)
/// whose range falls outside the bound is not `fixed`. Residues of −2 m (D + ε < 0 on
/// both) are consistent with lcm − 2 ≈ 7313 m, past D̃.
#[test]
fn crt_fixed_lies_inside_the_bound() {
    let r = CrtResolver::new(&PRINTED[..2], 7300.0).unwrap();
    let b = [PRINTED[0] - 2.0, PRINTED[1] - 2.0];
    let (res, inside) = r.resolve_detailed(&obs(&b, None, None)).unwrap();
    assert!(res.range_m > 7300.0 && res.margin > 0.0, "{res:?}");
    assert!(!inside);
    assert_eq!(res.status, Status::Failed, "{res:?}");
    let fix = r.resolve_fixed(&b).unwrap();
    assert!(!fix.inside() && !fix.in_bound);
}

/// A residue at L (outside [0, L)), NaN or infinite is an error on every route, never
/// an answer.
#[test]
fn residues_outside_zero_to_l_are_errors() {
    let l = PRINTED;
    let seed = SeedResolver::new(l[0], l[1], 4, 7300.0, 0.05).unwrap();
    let tabled = seed.clone().with_bucket_table(1024);
    let crt = CrtResolver::new(&l, 7300.0).unwrap();
    let ml = MlResolver::new(&l, 7300.0).unwrap();
    for bad in [l[0], l[0] * 2.0, -1e-300, f64::NAN, f64::INFINITY] {
        let b = [bad, 3.0, 4.0];
        assert!(seed.resolve(&obs(&b[..2], None, None)).is_err());
        assert!(tabled.resolve(&obs(&b[..2], None, None)).is_err());
        assert!(crt.resolve(&obs(&b, None, None)).is_err());
        for s in [None, Some(&[5.0; 3][..])] {
            assert!(ml.resolve(&obs(&b, s, None)).is_err());
            assert!(ml.resolve_detailed(&obs(&b, s, None)).is_err());
            assert!(ml.resolve_reference(&obs(&b, s, None)).is_err());
        }
    }
}

/// The preset `paper-2mps` with axis beams, with the rotation half-wavelengths `l`
/// and the resolver `resolver`.
fn paper_with(l: &[f64], resolver: ResolverParams) -> DescentParams {
    let mut schedule = ScheduleParams::seed_printed();
    schedule.rotation_half_wavelengths_m = l.to_vec();
    DescentParams {
        schedule,
        pattern: PatternParams::Axis,
        processing: ProcessingParams {
            resolver,
            ..ProcessingParams::default()
        },
        ..DescentParams::paper_2mps()
    }
}

/// Two equal rotation half-wavelengths made 37 482 of 54 885 resolutions of a descent
/// wrong; now the descent and the statistical trial refuse to build (the resolvers'
/// construction error, which names the unambiguous range and the bound).
#[test]
fn a_descent_with_equal_rotation_half_wavelengths_is_refused() {
    let seed = ResolverParams::Seed {
        k: 4,
        delta: 0.05,
        max_range_m: 7300.0,
    };
    let ml = ResolverParams::Ml {
        max_range_m: 7300.0,
        failure_rate: 1e-6,
        prior_rate_sigma_mps: 0.5,
    };
    for l in [
        [2438.0, 1829.0, 1829.0],
        [1829.0, 1829.0, 1463.0],
        [1463.0, 1829.0, 1463.0],
    ] {
        for p in [seed, ml] {
            let e = match Descent::new(paper_with(&l, p), &standard_resolver) {
                Ok(_) => panic!("{l:?} {p:?}: a descent was built"),
                Err(e) => radnav_core::error_chain::text(&e),
            };
            assert!(e.contains("unambiguous range"), "{e}");
        }
        for method in [TrialMethod::Seed, TrialMethod::Crt, TrialMethod::Ml] {
            let setup = TrialSetup {
                params: paper_with(&l, seed),
                method,
            };
            let e = match Trial::new(setup) {
                Ok(_) => panic!("{l:?} {method:?}: a trial was built"),
                Err(e) => radnav_core::error_chain::text(&e),
            };
            assert!(e.contains("unambiguous range"), "{method:?}: {e}");
        }
    }
    // the seed's own set builds
    for p in [seed, ml] {
        assert!(Descent::new(paper_with(&PRINTED, p), &standard_resolver).is_ok());
    }
    assert!(PairCrt::new(1829.0, 1829.0).is_err());
    assert!(PairCrt::new(2438.0, 1829.0).is_ok());
}

// ---------------------------------------------------------------------------------
// The property.

/// A configuration of half-wavelengths: the seed's, equal, near-equal, commensurate
/// with a small lcm, near-commensurate, or a random ratio.
fn half_wavelengths(n: usize) -> impl Strategy<Value = Vec<f64>> {
    let base = 100.0f64..5000.0;
    (
        base,
        0usize..7,
        proptest::collection::vec(0.25f64..0.97, n),
        1i64..7,
        1i64..7,
        -1e-3f64..1e-3,
    )
        .prop_map(move |(l1, kind, ratios, p, q, eps)| {
            let mut l = vec![l1];
            for (i, &r) in ratios.iter().enumerate().take(n - 1) {
                l.push(match kind {
                    0 => PRINTED[(i + 1) % 3] / PRINTED[0] * l1,
                    1 => l1,
                    2 => l1 * (1.0 + eps * 1e-3),
                    3 => l1 * p as f64 / (p + q) as f64,
                    4 => l1 * p as f64 / (p + q) as f64 * (1.0 + eps),
                    5 => l1 * (1.0 + eps),
                    _ => l1 * r,
                });
            }
            l
        })
}

/// A range bound relative to the set's unambiguous range U (the first repeat, or a
/// large multiple of L_max when there is none): at, just below, just above, well below
/// or past U.
fn bound_for(l: &[f64], pick: usize, f: f64) -> f64 {
    let lmax = l.iter().fold(0.0f64, |a, &x| a.max(x));
    let u = first_alias(l, 40.0 * lmax).map_or(40.0 * lmax, |a| a.range_m);
    match pick {
        0 => u,
        1 => u * (1.0 - 1e-12),
        2 => u * (1.0 + 1e-12),
        3 => u * f,
        _ => u * (1.0 + f),
    }
    .max(1.0)
}

#[derive(Debug, Clone)]
enum Residues {
    /// Noise-free residues of this fraction of the bound.
    Truth(f64),
    /// Arbitrary residues, as fractions of each L.
    Any(Vec<f64>),
    /// Residues at 0 or just below L (per frequency: true = just below L).
    Edges(Vec<bool>),
    /// Residues of this fraction of the bound with errors e_i·scale, the scale picked
    /// from 1e-6 m and L_min/64, /8, /4 (near ties between neighbouring candidates).
    Noisy(f64, Vec<f64>, usize),
}

fn residue_case(n: usize) -> impl Strategy<Value = Residues> {
    prop_oneof![
        (0.0f64..=1.0).prop_map(Residues::Truth),
        proptest::collection::vec(0.0f64..1.0, n).prop_map(Residues::Any),
        proptest::collection::vec(any::<bool>(), n).prop_map(Residues::Edges),
        (
            0.0f64..=1.0,
            proptest::collection::vec(-1.0f64..1.0, n),
            0usize..4
        )
            .prop_map(|(f, e, k)| Residues::Noisy(f, e, k)),
    ]
}

/// (residues, the true range when they are noise-free).
fn make_residues(case: &Residues, l: &[f64], bound: f64) -> (Vec<f64>, Option<f64>) {
    match case {
        Residues::Truth(f) => {
            let d = f * bound;
            (residues(d, l), Some(d))
        }
        Residues::Any(u) => (
            l.iter()
                .zip(u)
                .map(|(&li, &x)| (x * li).min(below(li)))
                .collect(),
            None,
        ),
        Residues::Edges(e) => (
            l.iter()
                .zip(e)
                .map(|(&li, &hi)| if hi { below(li) } else { 0.0 })
                .collect(),
            None,
        ),
        Residues::Noisy(f, e, k) => {
            let l_min = l.iter().fold(f64::INFINITY, |a, &x| a.min(x));
            let scale = [1e-6, l_min / 64.0, l_min / 8.0, l_min / 4.0][*k];
            let d = f * bound;
            (
                l.iter()
                    .zip(e)
                    .map(|(&li, &ei)| (d + ei * scale).rem_euclid(li).min(below(li)))
                    .collect(),
                None,
            )
        }
    }
}

/// A sigma: tiny, ordinary or huge (some outside the accepted range).
fn sigma() -> impl Strategy<Value = f64> {
    prop_oneof![
        (-300.0f64..-5.0).prop_map(|e| 10f64.powf(e)),
        0.1f64..300.0,
        (5.0f64..300.0).prop_map(|e| 10f64.powf(e)),
    ]
}

/// A prior relative to the truth: none, at it (within its sigma), or a huge offset.
fn prior_case() -> impl Strategy<Value = Option<(f64, f64)>> {
    prop_oneof![
        Just(None),
        (-1.0f64..1.0, sigma()).prop_map(|(k, s)| Some((k, s))),
        (
            prop_oneof![Just(1e6), Just(1e12), Just(1e300), Just(-1e12)],
            sigma()
        )
            .prop_map(|(off, s)| Some((off, s))),
    ]
}

/// The common part of the property: `fixed` ⇒ finite range in [0, D̃]; `prior` /
/// `held` ⇒ finite range; `fixed` on noise-free residues (and a prior, if any, at the
/// truth) ⇒ the true range.
fn common(
    res: &Resolution,
    bound: f64,
    truth: Option<f64>,
    what: &str,
) -> Result<(), TestCaseError> {
    common_with(res, bound, truth, None, what)
}

/// [`common`], with the truth judged by the integers `truth_n` when given (ml: its range
/// is the weighted mean with the prior, not a reconstruction).
fn common_with(
    res: &Resolution,
    bound: f64,
    truth: Option<f64>,
    truth_n: Option<&[i64]>,
    what: &str,
) -> Result<(), TestCaseError> {
    match res.status {
        Status::Fixed => {
            prop_assert!(
                res.range_m.is_finite() && res.range_m >= 0.0 && res.range_m <= bound,
                "{what}: fixed range outside [0, {bound}]: {res:?}"
            );
            prop_assert!(!res.margin.is_nan(), "{what}: {res:?}");
            match (truth, truth_n) {
                (Some(d), Some(n)) => prop_assert_eq!(
                    res.n(),
                    n,
                    "{}: fixed {} for the noise-free {}: {:?}",
                    what,
                    res.range_m,
                    d,
                    res
                ),
                (Some(d), None) => prop_assert!(
                    (res.range_m - d).abs() <= 1e-6 * (1.0 + d),
                    "{what}: fixed {} for the noise-free {d}: {res:?}",
                    res.range_m
                ),
                _ => {}
            }
        }
        Status::Prior | Status::Held => {
            prop_assert!(res.range_m.is_finite(), "{what}: {res:?}");
        }
        Status::Failed => {}
    }
    Ok(())
}

fn check_seed(
    r: &SeedResolver,
    b: &[f64],
    d_last: Option<f64>,
    bound: f64,
    truth: Option<f64>,
) -> Result<(), TestCaseError> {
    let [l1, l2] = [r.half_wavelengths_m()[0], r.half_wavelengths_m()[1]];
    let full = r.resolve_pair_full_scan(b[0], b[1], d_last);
    let p = d_last.map(|d| Prior {
        range_m: d,
        sigma_m: 0.0,
    });
    let res = r.resolve(&obs(b, None, p)).unwrap();
    prop_assert_eq!(
        (res.status, res.n()),
        (full.status, full.n()),
        "fast ≠ full scan"
    );
    if let Some(d) = d_last {
        let n2 = (full.status != Status::Failed).then_some(full.n[1]);
        prop_assert_eq!(r.resolve_pair_n2(b[0], b[1], d), n2);
    }
    // the noise-free claim needs the prior (D_last) at the truth when D_last decides
    let t = match (res.status, d_last) {
        (Status::Prior, _) => truth.filter(|&d| d_last == Some(d)),
        _ => truth,
    };
    for x in [&res, &full] {
        common(x, bound, t, "seed")?;
        if x.status == Status::Prior {
            prop_assert!(x.range_m >= 0.0 && x.range_m <= bound, "{x:?}");
            if let Some(d) = t {
                prop_assert!((x.range_m - d).abs() <= 1e-6 * (1.0 + d), "{x:?}");
            }
        }
        if matches!(x.status, Status::Fixed | Status::Prior) {
            // residue 1 exactly, residue 2 within |δ_best|·|L1 + k·L2|
            prop_assert!(circ(x.range_m, b[0], l1) <= 1e-9 * (1.0 + x.range_m));
            let den = (l1 + r.k() as f64 * l2).abs();
            let scan = r.scan(b[0], b[1]);
            let best = scan.best.unwrap();
            let tol = if x.status == Status::Fixed {
                best.delta.abs() * den
            } else {
                0.5 * den
            };
            prop_assert!(
                circ(x.range_m, b[1], l2) <= tol + 1e-6 * (1.0 + x.range_m),
                "seed residue 2: {x:?} δ_best {} den {den}",
                best.delta
            );
        }
    }
    Ok(())
}

fn check_crt(
    r: &CrtResolver,
    b: &[f64],
    bound: f64,
    truth: Option<f64>,
) -> Result<(), TestCaseError> {
    let l = r.half_wavelengths_m();
    let res = r.resolve(&obs(b, None, None)).unwrap();
    // the fixed-size route against the general one (forced by giving equal sigmas,
    // which take the general, weighted route with the same mean)
    let ones = vec![1.0; l.len()];
    let gen = r.resolve(&obs(b, Some(&ones), None)).unwrap();
    prop_assert_eq!(res.n(), gen.n());
    // (the weighted mean may differ from the plain one in its last bit, which decides
    // the bound test only at the edges of [0, D̃])
    let edge = |x: f64| x.abs() <= 1e-9 * bound || (x - bound).abs() <= 1e-9 * bound;
    if !edge(res.range_m) {
        prop_assert_eq!(res.status, gen.status);
    }
    for x in [&res, &gen] {
        common(x, bound, truth, "crt")?;
        if x.status == Status::Fixed {
            prop_assert!(x.margin > 0.0);
            let spread = 2.0 * (r.guaranteed_bound_m() - x.margin);
            for (i, &li) in l.iter().enumerate() {
                let di = x.n()[i] as f64 * li + b[i];
                prop_assert!(
                    (x.range_m - di).abs() <= spread + 1e-9 * (1.0 + di.abs()),
                    "crt reconstruction {i}: {x:?}"
                );
            }
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn check_ml(
    r: &MlResolver,
    b: &[f64],
    sig: Option<&[f64]>,
    prior: Option<Prior>,
    bound: f64,
    truth: Option<f64>,
) -> Result<(), TestCaseError> {
    let o = obs(b, sig, prior);
    let (lean, det, refr) = (
        r.resolve(&o),
        r.resolve_detailed(&o),
        r.resolve_reference(&o),
    );
    prop_assert_eq!(lean.is_ok(), refr.is_ok());
    prop_assert_eq!(det.is_ok(), refr.is_ok());
    let (Ok(lean), Ok(det), Ok(refr)) = (lean, det, refr) else {
        return Ok(());
    };
    prop_assert_eq!(
        (lean.status, lean.n()),
        (refr.resolution.status, refr.resolution.n()),
        "lean ≠ walk"
    );
    // the noise-free claim holds for a prior that agrees with the truth
    let t = truth.filter(|&d| prior.map_or(true, |p| (p.range_m - d).abs() <= p.sigma_m));
    let l = r.half_wavelengths_m();
    let tn: Option<Vec<i64>> = t.map(|d| {
        l.iter()
            .zip(b)
            .map(|(&li, &bi)| ((d - bi) / li).round() as i64)
            .collect()
    });
    let tn = tn.as_deref();
    for (x, what) in [(&det, "ml detailed"), (&refr, "ml walk")] {
        let res = &x.resolution;
        common_with(res, bound, t, tn, what)?;
        common_with(&lean, bound, t, tn, "ml lean")?;
        if res.status == Status::Fixed {
            prop_assert!(x.cost_best.is_finite() && x.chi2_best.is_finite());
            // every reconstruction within √stat·σ_i of the range (stat: the fit χ²
            // without a prior, the cost with one; sigmas given)
            let l = r.half_wavelengths_m();
            for (i, &li) in l.iter().enumerate() {
                let yi = res.n()[i] as f64 * li + b[i];
                let s_i = match sig {
                    Some(s) => s[i],
                    None => continue,
                };
                let stat = if prior.is_some() {
                    x.cost_best
                } else {
                    x.chi2_best
                };
                prop_assert!(
                    (yi - res.range_m).abs() <= stat.max(0.0).sqrt() * s_i * (1.0 + 1e-9) + 1e-6,
                    "{what} reconstruction {i}: {x:?}"
                );
            }
            // with or without a prior: a fixed vector's reconstructions agree
            prop_assert!(
                x.fit_ok,
                "{what}: fixed without passing the fit test: {x:?}"
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn seed_integrity(
        l in half_wavelengths(2),
        pick in 0usize..5,
        f in 0.05f64..1.0,
        k in prop_oneof![Just(-1i64), Just(0), Just(1), Just(4)],
        delta in prop_oneof![Just(0.05), Just(0.25)],
        cases in proptest::collection::vec((residue_case(2), prop_oneof![Just(None), Just(Some(0.0)), (-1e12f64..1e12).prop_map(Some)]), 40),
    ) {
        let bound = bound_for(&l, pick, f);
        let Ok(r) = SeedResolver::new(l[0], l[1], k, bound, delta) else {
            return Ok(());
        };
        let tabled = r.clone().with_bucket_table(1024);
        for (case, dl) in &cases {
            let (b, truth) = make_residues(case, &l, bound);
            // D_last: none, at the truth, or anywhere
            let d_last = match (dl, truth) {
                (Some(x), Some(d)) if *x == 0.0 => Some(d),
                (Some(x), _) => Some(*x),
                (None, _) => None,
            };
            check_seed(&r, &b, d_last, bound, truth)?;
            check_seed(&tabled, &b, d_last, bound, truth)?;
        }
    }

    #[test]
    fn crt_integrity(
        l in half_wavelengths(2).prop_union(half_wavelengths(3)),
        pick in 0usize..5,
        f in 0.05f64..1.0,
        cases in proptest::collection::vec(residue_case(3), 40),
    ) {
        let bound = bound_for(&l, pick, f);
        let Ok(r) = CrtResolver::new(&l, bound) else {
            return Ok(());
        };
        for case in &cases {
            let (b, truth) = make_residues(case, &l, bound);
            let b = b[..l.len()].to_vec();
            check_crt(&r, &b, bound, truth)?;
        }
    }

    /// The crt's guarantee on adversarial accepted configurations, checked against the
    /// brute-force integers: every |ε_i| < τ_eff and D + ε inside [0, D̃] ⇒ `fixed`, every
    /// n_i = ⌊(D + ε_i)/L_i⌋, |D̂ − D| ≤ max|ε_i|.
    #[test]
    fn crt_guarantee_against_brute_force(
        l in half_wavelengths(2).prop_union(half_wavelengths(3)),
        pick in 0usize..5,
        f in 0.05f64..1.0,
        cases in proptest::collection::vec((0.0f64..1.0, proptest::collection::vec(-0.999f64..0.999, 3)), 40),
    ) {
        let bound = bound_for(&l, pick, f);
        let Ok(r) = CrtResolver::new(&l, bound) else {
            return Ok(());
        };
        let tau = r.guaranteed_bound_m();
        if tau <= 0.0 || bound <= 2.0 * tau {
            return Ok(());
        }
        for (u, e) in &cases {
            let d = tau + u * (bound - 2.0 * tau);
            let eps: Vec<f64> = e[..l.len()].iter().map(|x| x * tau).collect();
            let b: Vec<f64> = l.iter().zip(&eps).map(|(&li, &ei)| (d + ei).rem_euclid(li)).collect();
            if b.iter().zip(&l).any(|(x, li)| x >= li) {
                continue;
            }
            let res = r.resolve(&obs(&b, None, None)).unwrap();
            prop_assert_eq!(res.status, Status::Fixed, "{:?} D={} ε={:?}: {:?}", l, d, eps, res);
            let want: Vec<i64> = l.iter().zip(&eps).map(|(&li, &ei)| ((d + ei) / li).floor() as i64).collect();
            prop_assert_eq!(res.n(), want.as_slice(), "{:?} D={} ε={:?}", l, d, eps);
            let emax = eps.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            prop_assert!((res.range_m - d).abs() <= emax + 1e-6 * (1.0 + d));
        }
    }

    #[test]
    fn ml_integrity(
        l in half_wavelengths(2).prop_union(half_wavelengths(3)),
        pick in 0usize..5,
        f in 0.05f64..1.0,
        cases in proptest::collection::vec(
            (residue_case(3), proptest::option::of(proptest::collection::vec(sigma(), 3)), prior_case()),
            12,
        ),
    ) {
        let bound = bound_for(&l, pick, f);
        let Ok(r) = MlResolver::new(&l, bound) else {
            return Ok(());
        };
        for (case, sig, pc) in &cases {
            let (b, truth) = make_residues(case, &l, bound);
            let b = &b[..l.len()];
            let sig = sig.as_ref().map(|s| &s[..l.len()]);
            let centre = truth.unwrap_or(0.5 * bound);
            let prior = pc.map(|(k, s)| Prior {
                range_m: if k.abs() <= 1.0 { centre + k * s } else { centre + k },
                sigma_m: s,
            });
            check_ml(&r, b, sig, prior, bound, truth)?;
        }
    }
}

/// A confident prior that contradicts noise-free residues (3000 m measured, 5000 ± 1 m
/// predicted) does not buy a wrong `fixed`: the prior-aided best vector fails the fit
/// test and the residues alone decide.
#[test]
fn a_confident_wrong_prior_does_not_fix_a_wrong_range() {
    let l = [2438.0, 1829.0, 1463.0];
    let r = MlResolver::new(&l, 7300.0).unwrap();
    let b: Vec<f64> = l.iter().map(|li| 3000.0 % li).collect();
    for sig in [None, Some(&[30.0, 30.0, 30.0][..])] {
        for (p, ps) in [(5000.0, 1.0), (5000.0, 30.0), (3500.0, 5.0), (100.0, 1.0)] {
            let prior = Some(Prior {
                range_m: p,
                sigma_m: ps,
            });
            let det = r.resolve_detailed(&obs(&b, sig, prior)).unwrap();
            let res = det.resolution;
            assert!(
                res.status != Status::Fixed || res.n() == [1, 1, 2],
                "prior {p} ± {ps}, sigmas {sig:?}: wrong fix {det:?}"
            );
            if p == 5000.0 && ps == 1.0 {
                // the prior fails the fit test outright: the residues alone decide
                assert_eq!(res.status, Status::Fixed, "{det:?}");
                assert!((res.range_m - 3000.0).abs() < 1e-6, "{det:?}");
            }
        }
    }
}
