use super::fast::*;
use super::*;
use crate::ambiguity::{CrtResolver, Prior, SeedResolver};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// The seed's printed half-wavelengths (c = 3e8) and the exact-c ones (SPEC A.2).
const L3: [f64; 3] = [2438.0, 1829.0, 1463.0];
const L3C: [f64; 3] = [2436.5446846553964, 1827.3342557600877, 1462.4022341463415];
const L4: [f64; 4] = [2438.0, 1829.0, 1463.0, 800.0];

fn resid(d: f64, l: &[f64]) -> Vec<f64> {
    l.iter().map(|x| d.rem_euclid(*x)).collect()
}

fn gauss(rng: &mut Xoshiro256PlusPlus) -> f64 {
    StandardNormal.sample(rng)
}

/// Residues of D + ε_i (ε_i = s·z) and the true integers, or None when D + ε < 0.
fn draw(rng: &mut Xoshiro256PlusPlus, d: f64, s: f64, l: &[f64]) -> Option<(Vec<f64>, Vec<i64>)> {
    let mut b = Vec::with_capacity(l.len());
    let mut nt = Vec::with_capacity(l.len());
    for &li in l {
        let m = d + s * gauss(rng);
        if m < 0.0 {
            return None;
        }
        let mut k = (m / li).floor();
        let mut r = m - k * li;
        if r >= li {
            r = 0.0;
            k += 1.0;
        }
        b.push(r);
        nt.push(k as i64);
    }
    Some((b, nt))
}

/// Brute force over every n ≥ 0 in a box that holds all ranges up to D̃ + L_max + L:
/// the best cost and vector and S = Σ_{a ≠ best} exp(−Δc/2).
fn brute(r: &MlResolver, obs: &Observation<'_>) -> (f64, Vec<i64>, f64, f64) {
    let l = r.half_wavelengths_m().to_vec();
    let hi: Vec<i64> = l
        .iter()
        .map(|x| ((r.max_range_m + 2.0 * r.l_max) / x).ceil() as i64)
        .collect();
    let mut all = Vec::new();
    let mut n = vec![0i64; l.len()];
    'outer: loop {
        let (c, chi2, _) = r.cost_of(&n, obs).unwrap();
        all.push((c, n.clone(), chi2));
        let mut i = 0;
        loop {
            if i == l.len() {
                break 'outer;
            }
            n[i] += 1;
            if n[i] <= hi[i] {
                break;
            }
            n[i] = 0;
            i += 1;
        }
    }
    let ib = (0..all.len())
        .min_by(|&a, &b| all[a].0.total_cmp(&all[b].0))
        .unwrap();
    let cb = all[ib].0;
    let s: f64 = all
        .iter()
        .enumerate()
        .filter(|(k, _)| *k != ib)
        .map(|(_, a)| (-(a.0 - cb) / 2.0).exp())
        .sum();
    (cb, all[ib].1.clone(), s, all[ib].2)
}

/// The fast path alone (None: it hands the epoch to the walk).
fn fast_only(r: &MlResolver, obs: &Observation<'_>) -> Option<MlResolution> {
    let t = r.fast.as_ref()?;
    let s = obs.sigmas_m?;
    fn go<const N: usize>(
        r: &MlResolver,
        t: &FastTable,
        s: &[f64],
        obs: &Observation<'_>,
    ) -> Option<MlResolution> {
        let mut b = [0.0; N];
        b.copy_from_slice(obs.residues_m);
        r.fast_given(t, &b, s, &r.given_model::<N>(s, obs), obs)
    }
    match r.len {
        2 => go::<2>(r, t, s, obs),
        3 => go::<3>(r, t, s, obs),
        4 => go::<4>(r, t, s, obs),
        _ => None,
    }
}

/// The fast path makes the walk's decisions: on random epochs (1 %, 2 %, 3 % noise;
/// no prior, a 20 m prior, a 3 %·D prior; equal, unequal and no sigmas; D uniform on
/// [0, 7300] m and near 0 and near D̃; printed and exact-c triples, four and two
/// frequencies) the public path and the walk agree bit for bit in status, n, range,
/// best cost, χ², P_wrong, completeness and candidate count, and in the margin except
/// where the walk reports its runner-up's incremental cost (then within 1e-9
/// relative). `ML_FAST_TRIALS` sets the epoch count (default 400 000).
#[test]
fn fast_path_equals_the_reference() {
    let trials: usize = env_or("ML_FAST_TRIALS", 400_000);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2026);
    let sets: [&[f64]; 4] = [&L3, &L3C, &L4, &L3[..2]];
    let rs: Vec<MlResolver> = sets
        .iter()
        .map(|l| MlResolver::new(l, 7300.0).unwrap())
        .collect();
    let (mut done, mut fast, mut margin_exact, mut fixed) = (0usize, 0usize, 0usize, 0usize);
    // Epochs of the benchmarked kind (seed's triple, 1 %, sigmas given, no prior) and
    // how many of them the fast path took.
    let (mut common, mut common_fast) = (0usize, 0usize);
    let mut margin_rel = 0.0f64;
    while done < trials {
        // Mostly the seed's triple (the benchmarked case).
        let which = [0, 0, 0, 0, 1, 2, 3][rng.random_range(0..7)];
        let (l, r) = (sets[which], &rs[which]);
        let d: f64 = match rng.random_range(0..10) {
            0 => rng.random_range(0.0..30.0),
            1 => rng.random_range(7250.0..7300.0),
            _ => rng.random_range(0.0..7300.0),
        };
        let rel = [0.01, 0.02, 0.03][rng.random_range(0..3)];
        let s = rel * d + 1.0;
        let Some((b, _)) = draw(&mut rng, d, s, l) else {
            continue;
        };
        done += 1;
        let sig: Vec<f64> = match rng.random_range(0..3) {
            0 => l.iter().map(|_| s * rng.random_range(0.5..2.0)).collect(),
            _ => vec![s; l.len()],
        };
        // Half without a prior (the fast path's case; with one the walk decides).
        let prior = match rng.random_range(0..4) {
            0 | 1 => None,
            2 => Some(20.0),
            _ => Some(0.03 * d + 1.0),
        }
        .map(|ps| Prior {
            range_m: d + ps * gauss(&mut rng),
            sigma_m: ps,
        });
        let given = rng.random_range(0..5) > 0;
        let obs = Observation {
            residues_m: &b,
            sigmas_m: given.then_some(&sig[..]),
            prior,
        };
        let want = r.resolve_reference(&obs).unwrap();
        let got = r.resolve_detailed(&obs).unwrap();
        let took = fast_only(r, &obs).is_some();
        fast += took as usize;
        if which == 0 && rel == 0.01 && given && prior.is_none() {
            common += 1;
            common_fast += took as usize;
        }
        let (w, g) = (&want.resolution, &got.resolution);
        let ctx = || {
            format!("L={l:?} D={d} b={b:?} sig={sig:?} given={given} prior={prior:?}\nwant {want:?}\ngot  {got:?}")
        };
        assert_eq!(g.status, w.status, "{}", ctx());
        assert_eq!(g.n(), w.n(), "{}", ctx());
        assert_eq!(g.range_m.to_bits(), w.range_m.to_bits(), "{}", ctx());
        assert_eq!(
            got.cost_best.to_bits(),
            want.cost_best.to_bits(),
            "{}",
            ctx()
        );
        assert_eq!(
            got.chi2_best.to_bits(),
            want.chi2_best.to_bits(),
            "{}",
            ctx()
        );
        assert_eq!(got.p_wrong.to_bits(), want.p_wrong.to_bits(), "{}", ctx());
        assert_eq!(
            got.best_range_m.to_bits(),
            want.best_range_m.to_bits(),
            "{}",
            ctx()
        );
        assert_eq!(
            (got.fit_ok, got.complete),
            (want.fit_ok, want.complete),
            "{}",
            ctx()
        );
        assert_eq!(got.candidates, want.candidates, "{}", ctx());
        // `resolve` (its lean route when sigmas are given without a prior) returns
        // exactly `resolve_detailed`'s resolution.
        let lean = r.resolve(&obs).unwrap();
        assert_eq!(
            (
                lean.status,
                lean.n(),
                lean.range_m.to_bits(),
                lean.margin.to_bits()
            ),
            (g.status, g.n(), g.range_m.to_bits(), g.margin.to_bits()),
            "lean {lean:?}: {}",
            ctx()
        );
        if g.margin.to_bits() == w.margin.to_bits() {
            margin_exact += 1;
        } else {
            margin_rel = margin_rel.max((g.margin - w.margin).abs() / w.margin.abs().max(1.0));
            assert!(
                (g.margin - w.margin).abs() <= 1e-9 * w.margin.abs().max(1.0),
                "margin {} vs {}: {}",
                g.margin,
                w.margin,
                ctx()
            );
        }
        fixed += (g.status == Status::Fixed) as usize;
    }
    println!(
        "{done} epochs: fast path {fast}, margin bit-identical {margin_exact} (largest \
         relative difference otherwise {margin_rel:.1e}), fixed {fixed}; \
         seed's triple at 1 % with sigmas, no prior: fast path {common_fast} of {common}"
    );
    // The fast path must carry the common case (it is the point of it).
    assert!(
        common_fast * 100 >= common * 90,
        "{common_fast} of {common}"
    );
}

/// `resolve`'s lean route (sigmas given, no prior) against the walk, near the
/// thresholds it decides with shortcuts: the χ² fit test (the stated sigmas scaled
/// so that the true vector's χ² lies within 1e-17 … 1e-2 relative of the quantile, on
/// both sides), the integrity test's S (2 % and 3 % noise near D̃, where the ±(1,1,1)
/// aliases come within the window), D near 0 and near D̃, equal and unequal sigmas;
/// the four resolvers of `fast_path_equals_the_reference`. Status, n and range bit
/// for bit, the margin as there (bit for bit against `resolve_detailed`).
/// `ML_LEAN_TRIALS` sets the epoch count (default 200 000).
#[test]
fn lean_route_equals_the_reference_near_thresholds() {
    let trials: usize = env_or("ML_LEAN_TRIALS", 200_000);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2027);
    let sets: [&[f64]; 4] = [&L3, &L3C, &L4, &L3[..2]];
    let rs: Vec<MlResolver> = sets
        .iter()
        .map(|l| MlResolver::new(l, 7300.0).unwrap())
        .collect();
    let (mut done, mut fast, mut near_chi2, mut near_chi2_fast) = (0usize, 0, 0, 0);
    let (mut fixed, mut failed, mut in_window) = (0usize, 0, 0);
    while done < trials {
        let which = [0, 0, 0, 1, 2, 3][rng.random_range(0..6)];
        let (l, r) = (sets[which], &rs[which]);
        let d: f64 = match rng.random_range(0..10) {
            0 | 1 => rng.random_range(0.0..30.0),
            2 | 3 => rng.random_range(7200.0..7300.0),
            _ => rng.random_range(0.0..7300.0),
        };
        let rel = [0.01, 0.02, 0.03][rng.random_range(0..3)];
        let s = rel * d + 1.0;
        let Some((b, nt)) = draw(&mut rng, d, s, l) else {
            continue;
        };
        let mut sig: Vec<f64> = match rng.random_range(0..3) {
            0 => l.iter().map(|_| s * rng.random_range(0.5..2.0)).collect(),
            _ => vec![s; l.len()],
        };
        if rng.random_range(0..2) == 0 {
            // Scale the sigmas so that the true vector's χ² is chi2_max·(1 + ε).
            let obs = Observation {
                residues_m: &b,
                sigmas_m: Some(&sig),
                prior: None,
            };
            let (_, chi2_true, _) = r.cost_of(&nt, &obs).unwrap();
            if chi2_true > 0.0 {
                let eps = 10f64.powf(rng.random_range(-17.0..-2.0))
                    * if rng.random::<bool>() { 1.0 } else { -1.0 };
                let k = (chi2_true / (r.chi2_max * (1.0 + eps))).sqrt();
                sig.iter_mut().for_each(|x| *x *= k);
            }
        }
        done += 1;
        let obs = Observation {
            residues_m: &b,
            sigmas_m: Some(&sig),
            prior: None,
        };
        let want = r.resolve_reference(&obs).unwrap();
        let det = r.resolve_detailed(&obs).unwrap();
        let got = r.resolve(&obs).unwrap();
        let took = fast_only(r, &obs).is_some();
        fast += took as usize;
        let near = (want.chi2_best / r.chi2_max - 1.0).abs() < 1e-6;
        near_chi2 += near as usize;
        near_chi2_fast += (near && took) as usize;
        in_window += (want.p_wrong > 0.0) as usize;
        fixed += (got.status == Status::Fixed) as usize;
        failed += (got.status == Status::Failed) as usize;
        let w = &want.resolution;
        let ctx = || format!("L={l:?} D={d} b={b:?} sig={sig:?}\nwant {want:?}\ngot  {got:?}");
        assert_eq!(got.status, w.status, "{}", ctx());
        assert_eq!(got.n(), w.n(), "{}", ctx());
        assert_eq!(got.range_m.to_bits(), w.range_m.to_bits(), "{}", ctx());
        assert!(
            (got.margin - w.margin).abs() <= 1e-9 * w.margin.abs().max(1.0),
            "margin: {}",
            ctx()
        );
        assert_eq!(
            (
                got.status,
                got.n(),
                got.range_m.to_bits(),
                got.margin.to_bits()
            ),
            (
                det.resolution.status,
                det.resolution.n(),
                det.resolution.range_m.to_bits(),
                det.resolution.margin.to_bits()
            ),
            "{}",
            ctx()
        );
    }
    println!(
        "{done} epochs: fast path {fast}, χ² within 1e-6 of the quantile {near_chi2} \
         ({near_chi2_fast} on the fast path), a competitor inside the window {in_window}, \
         fixed {fixed}, failed {failed}"
    );
    // The thresholds were exercised, on the fast path too.
    assert!(near_chi2_fast * 50 >= trials, "{near_chi2_fast}");
    assert!(
        fixed * 4 >= trials && failed * 4 >= trials,
        "{fixed} {failed}"
    );
    assert!(in_window * 100 >= trials, "{in_window}");
}

/// The anchor's pair is within the G the difference table is built for, for every
/// x = B_2 − B_1 that residues in [0, L) can give (both orders of L_1, L_2).
#[test]
fn anchor_pair_is_within_the_tables_allowance() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let rev = [L3[2], L3[1], L3[0]];
    let sets: [&[f64]; 6] = [&L3, &L3C, &L4, &L3[..2], &rev, &L3[1..]];
    for l in sets {
        let r = MlResolver::new(l, 7300.0).unwrap();
        let t = r.fast.as_ref().unwrap();
        let check = |x: f64| {
            let p = t.anchor_pair(x);
            let v = p[0] as f64 * l[0] - p[1] as f64 * l[1];
            assert!(
                (v - x).abs() <= t.pair_g,
                "L={l:?} x={x}: pair {p:?} ({v}) off by {} > G {}",
                (v - x).abs(),
                t.pair_g
            );
        };
        for k in 0..=20_000 {
            check(-l[0] + (l[0] + l[1]) * k as f64 / 20_000.0);
        }
        for _ in 0..20_000 {
            let b0: f64 = rng.random_range(0.0..l[0]);
            let b1: f64 = rng.random_range(0.0..l[1]);
            check(b1 - b0);
        }
    }
}

/// The walk finds the global minimum, and the window holds every candidate the
/// integrity test needs: the decision agrees with a brute force over all integer
/// vectors, with and without sigmas and prior, at noise from 0.5 % to 4 %.
#[test]
fn search_agrees_with_brute_force() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let (mut checked, mut fixed, mut incomplete) = (0, 0, 0);
    for l in [&L3[..], &L3C[..], &L4[..], &L3[..2]] {
        let r = MlResolver::new(l, 7300.0).unwrap();
        for _ in 0..400 {
            let d: f64 = rng.random_range(0.0..7300.0);
            let rel = rng.random_range(0.005..0.04);
            let s = rel * d + 0.5;
            let Some((b, _)) = draw(&mut rng, d, s, l) else {
                continue;
            };
            let sig = vec![s; l.len()];
            let prior = rng.random::<bool>().then(|| {
                let ps = [20.0, 100.0, 0.03 * d + 1.0][rng.random_range(0..3)];
                Prior {
                    range_m: d + ps * gauss(&mut rng),
                    sigma_m: ps,
                }
            });
            for given in [true, false] {
                let obs = Observation {
                    residues_m: &b,
                    sigmas_m: given.then_some(&sig[..]),
                    prior,
                };
                let got = r.resolve_detailed(&obs).unwrap();
                let (cb, nb, s_all, chi2) = brute(&r, &obs);
                checked += 1;
                assert!(
                    (got.cost_best - cb).abs() <= 1e-9 * cb.abs().max(1.0),
                    "L={l:?} D={d} s={s} given={given}: walk {} {:?} brute {cb} {nb:?}",
                    got.cost_best,
                    got.resolution.n()
                );
                // The fit test looks at the best vector only (the same one, asserted below).
                let _ = chi2;
                let brute_fix = s_all <= r.s_max && got.fit_ok;
                let got_fix = got.resolution.status == Status::Fixed;
                if got_fix {
                    fixed += 1;
                    // Never fixed where the complete candidate set says no.
                    assert!(
                        s_all <= r.s_max * 1.001,
                        "L={l:?} D={d} s={s} given={given}: fixed with S {s_all} (window {})",
                        got.p_wrong
                    );
                    assert_eq!(got.resolution.n(), nb.as_slice());
                } else if brute_fix && s_all < 0.999 * r.s_max {
                    assert!(!got.complete, "L={l:?} D={d} s={s} given={given}: {got:?}");
                    incomplete += 1;
                }
            }
        }
    }
    println!("checked {checked}, fixed {fixed}, not fixed for an incomplete search {incomplete}");
    assert!(incomplete * 100 <= checked, "{incomplete} of {checked}");
}

/// Noise-free residues: the exact range for every range below D̃, fixed, with 1 m
/// sigmas given or with the relative model told σ_rel = 0.1 %. (With the default 2 %
/// the best candidate is still exact, but a 2 % noise level makes the ±(1,1,1)
/// competitor 697 m away too likely to fix at α = 1e-6 above ≈ 4800 m, and the lcm
/// alias just past D̃ below ≈ 350 m — see the module docs.)
#[test]
fn noise_free_residues_give_the_range_for_every_range_below_the_bound() {
    for l in [&L3[..], &L3C[..], &L4[..], &L3[..2], &L3[1..], &L3C[1..]] {
        let r = MlResolver::new(l, 7300.0).unwrap();
        let tight = r
            .clone()
            .with_relative_sigma(0.001, DEFAULT_MIN_SIGMA_RANGE_M)
            .unwrap();
        let mut d = 0.0;
        while d < 7300.0 {
            let b = resid(d, l);
            let sig = vec![1.0; l.len()];
            let o = |s| Observation {
                residues_m: &b,
                sigmas_m: s,
                prior: None,
            };
            // The lcm of each pair is above D̃ (7314 m, 7316 m; exact c 7310 m).
            for (k, res) in [
                r.resolve(&o(Some(&sig))).unwrap(),
                tight.resolve(&o(None)).unwrap(),
                r.resolve(&o(None)).unwrap(),
            ]
            .into_iter()
            .enumerate()
            {
                // k = 1 (tight relative) below 50 m: with exact c the lcm alias lies
                // 9.6 m past D̃, 1.3 σ at σ_rel = 0.1 %: a real competitor (S ≈ 2e-6).
                if k == 0 || (k == 1 && d >= 50.0) {
                    assert_eq!(res.status, Status::Fixed, "L={l:?} D={d} case {k}: {res:?}");
                }
                assert!(
                    (res.range_m - d).abs() < 1e-6,
                    "L={l:?} D={d} case {k}: {res:?}"
                );
            }
            d += 0.7;
        }
    }
}

proptest! {
    #[test]
    fn noise_free_residues_give_the_exact_range(d in 0.0f64..7300.0, exact_c in any::<bool>(), with_f4 in any::<bool>()) {
        let mut l = if exact_c { L3C.to_vec() } else { L3.to_vec() };
        if with_f4 {
            l.push(if exact_c { 799.4465546666667 } else { 800.0 });
        }
        let b = resid(d, &l);
        let r = MlResolver::new(&l, 7300.0).unwrap();
        let tight = r.clone().with_relative_sigma(0.001, DEFAULT_MIN_SIGMA_RANGE_M).unwrap();
        let sig = vec![1.0; l.len()];
        let o = |s| Observation { residues_m: &b, sigmas_m: s, prior: None };
        for (k, res) in [r.resolve(&o(Some(&sig))).unwrap(), tight.resolve(&o(None)).unwrap()].into_iter().enumerate() {
            if k == 0 || d >= 50.0 {
                prop_assert_eq!(res.status, Status::Fixed);
            }
            prop_assert!((res.range_m - d).abs() < 1e-6, "D={} {:?}", d, res);
        }
        let res = r.resolve(&o(None)).unwrap();
        prop_assert!((res.range_m - d).abs() < 1e-6, "D={} {:?}", d, res);
    }

    /// With small noise ml, crt and seed (k = 4, D_last = truth) give the same integers
    /// (ml with sigmas fixes; without, its best candidate agrees).
    #[test]
    fn ml_agrees_with_crt_and_seed_when_noise_is_small(
        d in 50.0f64..7250.0,
        z in proptest::array::uniform3(-3.0f64..3.0),
    ) {
        let s = 0.002 * d + 1.0;
        let mut b = [0.0; 3];
        for i in 0..3 {
            b[i] = (d + s * z[i]).rem_euclid(L3[i]);
            prop_assume!(b[i] < L3[i]);
        }
        let ml = MlResolver::new(&L3, 7300.0).unwrap();
        let given = ml.resolve(&Observation { residues_m: &b, sigmas_m: Some(&[s; 3]), prior: None }).unwrap();
        let rel = ml.resolve(&Observation { residues_m: &b, sigmas_m: None, prior: None }).unwrap();
        let crt = CrtResolver::new(&L3, 7300.0).unwrap()
            .resolve(&Observation { residues_m: &b, sigmas_m: None, prior: None }).unwrap();
        let seed = SeedResolver::new(L3[0], L3[1], 4, 7300.0, 0.05).unwrap()
            .resolve(&Observation { residues_m: &b[..2], sigmas_m: None, prior: Some(Prior { range_m: d, sigma_m: 0.0 }) }).unwrap();
        prop_assert_eq!(given.status, Status::Fixed);
        prop_assert_eq!(given.n(), crt.n());
        prop_assert_eq!(rel.n(), crt.n());
        prop_assert_eq!(&given.n()[..2], seed.n());
    }
}

#[test]
fn held_with_prior_failed_without() {
    let r = MlResolver::new(&L3[..2], 7300.0).unwrap();
    // Residues that disagree by L/2-ish: no candidate is convincing.
    let b = [1000.0, 1000.0 + 600.0];
    let sig = [300.0, 300.0];
    let o = |p| Observation {
        residues_m: &b,
        sigmas_m: Some(&sig),
        prior: p,
    };
    let res = r.resolve(&o(None)).unwrap();
    assert_eq!(res.status, Status::Failed);
    let res = r
        .resolve(&o(Some(Prior {
            range_m: 1234.0,
            sigma_m: 2000.0,
        })))
        .unwrap();
    assert_eq!(res.status, Status::Held);
    assert_eq!(res.range_m, 1234.0);
}

/// A measured D + ε below 0 (absolute noise at a few metres) is outside the SPEC's
/// n ≥ 0: no candidate fits, and the χ² test refuses to fix the lcm alias near D̃.
#[test]
fn negative_measured_range_is_not_fixed() {
    let r = MlResolver::new(&L3, 7300.0).unwrap();
    let b = [L3[0] - 2.0, 4.0, 1.0];
    let det = r
        .resolve_detailed(&Observation {
            residues_m: &b,
            sigmas_m: Some(&[3.0; 3]),
            prior: None,
        })
        .unwrap();
    assert_eq!(det.resolution.status, Status::Failed, "{det:?}");
    assert!(!det.fit_ok);
}

#[test]
fn bad_input_is_an_error() {
    assert!(MlResolver::new(&[2438.0], 7300.0).is_err());
    assert!(MlResolver::new(&[2438.0, -1.0], 7300.0).is_err());
    assert!(MlResolver::new(&[2438.0, f64::NAN], 7300.0).is_err());
    assert!(MlResolver::new(&L3, f64::INFINITY).is_err());
    assert!(MlResolver::new(&[1e-3, 1.0], 7300.0).is_err());
    let r = MlResolver::new(&L3, 7300.0).unwrap();
    assert!(r.clone().with_failure_rate(0.0).is_err());
    assert!(r.clone().with_failure_rate(1.0).is_err());
    assert!(r.clone().with_relative_sigma(-0.01, 50.0).is_err());
    let b = [1.0, 2.0, 3.0];
    let bad_prior = Observation {
        residues_m: &b,
        sigmas_m: None,
        prior: Some(Prior {
            range_m: 100.0,
            sigma_m: 0.0,
        }),
    };
    assert!(r.resolve(&bad_prior).is_err());
    let bad_sig = Observation {
        residues_m: &b,
        sigmas_m: Some(&[1.0, 0.0, 1.0]),
        prior: None,
    };
    assert!(r.resolve(&bad_sig).is_err());
    let short_sig = Observation {
        residues_m: &b,
        sigmas_m: Some(&[1.0, 1.0]),
        prior: None,
    };
    assert!(r.resolve(&short_sig).is_err());
    let bad_res = Observation {
        residues_m: &[1.0, 2.0, 1463.0],
        sigmas_m: None,
        prior: None,
    };
    assert!(r.resolve(&bad_res).is_err());
    assert!(r
        .cost_of(
            &[1, 2],
            &Observation {
                residues_m: &b,
                sigmas_m: None,
                prior: None
            }
        )
        .is_err());
}

/// One setting of the integrity Monte Carlo: relative noise σ_i = rel·D on every
/// residue, D uniform on [0, d_hi), the resolver told the sigmas (`given`) or assuming
/// `assumed` relative noise, an optional prior D + σ_p·z with σ_p = `prior`(D).
#[derive(Clone, Copy, Debug)]
struct Setting {
    l: &'static [f64],
    rel: f64,
    prior: Option<fn(f64) -> f64>,
    given: bool,
    assumed: f64,
    d_hi: f64,
}

/// (fixed fraction, wrong fixes, E[P_wrong; fixed] per epoch).
fn integrity_mc(st: Setting, rate: f64, trials: usize, seed: u64) -> (f64, usize, f64) {
    let r = MlResolver::new(st.l, 7300.0)
        .unwrap()
        .with_relative_sigma(st.assumed, DEFAULT_MIN_SIGMA_RANGE_M)
        .unwrap()
        .with_failure_rate(rate)
        .unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let (mut done, mut fixed, mut wrong, mut est) = (0usize, 0usize, 0usize, 0.0);
    while done < trials {
        let d: f64 = rng.random_range(0.0..st.d_hi);
        let s = st.rel * d;
        let Some((b, nt)) = draw(&mut rng, d, s, st.l) else {
            continue;
        };
        done += 1;
        let sig = vec![s.max(1e-3); st.l.len()];
        let prior = st.prior.map(|f| {
            let ps = f(d);
            Prior {
                range_m: d + ps * gauss(&mut rng),
                sigma_m: ps,
            }
        });
        let obs = Observation {
            residues_m: &b,
            sigmas_m: st.given.then_some(&sig[..]),
            prior,
        };
        let det = r.resolve_detailed(&obs).unwrap();
        if det.resolution.status == Status::Fixed {
            fixed += 1;
            est += det.p_wrong;
            if det.resolution.n() != nt.as_slice() {
                wrong += 1;
                if std::env::var("ML_DEBUG").is_ok() {
                    eprintln!("WRONG {st:?} D={d} b={b:?} nt={nt:?} prior={prior:?} {det:?}");
                }
            }
        }
    }
    (fixed as f64 / trials as f64, wrong, est / trials as f64)
}

const NO_PRIOR: Option<fn(f64) -> f64> = None;

/// An environment variable's value, or `default` when unset or unparsable (the
/// trial-count knobs of the Monte Carlo tests).
fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The issue's settings, ~1e5 epochs each, sigmas given (the honest use of `ml`),
/// D uniform on [0, 7300) m, default failure rate 1e-6. Zero wrong fixes asserted; the
/// fix rates asserted are the ones the lattice allows at that integrity (module docs),
/// a little below the measured figures. A correct implementation fails the zero-wrong
/// part with probability ≤ Σ trials·E[P_wrong; fixed] ≈ 1e5·(2e-11 + 2e-8 + 1e-8 +
/// …) < 0.5 % (the estimated rates are printed), and the fix-rate part only if the
/// binomial fraction falls > 4 standard deviations below the measured rate.
#[test]
fn integrity_with_sigmas_at_the_issue_settings() {
    let p50: Option<fn(f64) -> f64> = Some(|_| 50.0);
    for (st, min_fix) in [
        (
            Setting {
                l: &L3,
                rel: 0.01,
                prior: NO_PRIOR,
                given: true,
                assumed: 0.02,
                d_hi: 7300.0,
            },
            0.999,
        ),
        (
            Setting {
                l: &L3C,
                rel: 0.01,
                prior: NO_PRIOR,
                given: true,
                assumed: 0.02,
                d_hi: 7300.0,
            },
            0.999,
        ),
        (
            Setting {
                l: &L3,
                rel: 0.02,
                prior: NO_PRIOR,
                given: true,
                assumed: 0.02,
                d_hi: 7300.0,
            },
            0.76,
        ),
        (
            Setting {
                l: &L3,
                rel: 0.03,
                prior: p50,
                given: true,
                assumed: 0.02,
                d_hi: 7300.0,
            },
            0.975,
        ),
    ] {
        let (f, w, est) = integrity_mc(st, DEFAULT_FAILURE_RATE, 100_000, 7);
        println!("{st:?}: fixed {f:.5}, wrong {w}, E[P_wrong; fixed] {est:.2e}");
        assert_eq!(w, 0, "{st:?}");
        assert!(f >= min_fix, "{st:?}: fixed {f}");
    }
}

/// Without sigmas (relative model): zero wrong fixes at 1 % and 2 % with the default
/// σ_rel = 2 % assumed, and at 3 % with a 50 m prior when the model is told 3 %. (Told
/// only 2 % at 3 % noise the guarantee does not hold: the bench's `ml-integrity` table,
/// docs/tables/ml-integrity.md, measures about 30 wrong fixes per 2e5 epochs there.) Fix rates as measured (docs/ml-integrity.md);
/// probability of a spurious failure as for the test above (E[P_wrong; fixed] ≈ 1e-7
/// per epoch → < 3 % over the 3e5 epochs).
#[test]
fn integrity_without_sigmas() {
    let p50: Option<fn(f64) -> f64> = Some(|_| 50.0);
    for (st, min_fix) in [
        (
            Setting {
                l: &L3,
                rel: 0.01,
                prior: NO_PRIOR,
                given: false,
                assumed: 0.02,
                d_hi: 7300.0,
            },
            0.80,
        ),
        (
            Setting {
                l: &L3,
                rel: 0.02,
                prior: NO_PRIOR,
                given: false,
                assumed: 0.02,
                d_hi: 7300.0,
            },
            0.70,
        ),
        (
            Setting {
                l: &L3,
                rel: 0.03,
                prior: p50,
                given: false,
                assumed: 0.03,
                d_hi: 7300.0,
            },
            0.88,
        ),
    ] {
        let (f, w, est) = integrity_mc(st, DEFAULT_FAILURE_RATE, 100_000, 8);
        println!("{st:?}: fixed {f:.5}, wrong {w}, E[P_wrong; fixed] {est:.2e}");
        assert_eq!(w, 0, "{st:?}");
        assert!(f >= min_fix, "{st:?}: fixed {f}");
    }
}
