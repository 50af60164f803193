//! Property tests across the three resolvers (SPEC A.4): noise-free residues give the
//! exact range for every range below the bound, and all methods agree when the noise is
//! small.

use proptest::prelude::*;
use radnav_lander::ambiguity::{
    CrtResolver, MlResolver, Observation, Prior, Resolver, SeedResolver, Status,
};

const L: [f64; 3] = [2438.0, 1829.0, 1463.0];
const PAIRS: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];

fn obs<'a>(b: &'a [f64], s: Option<&'a [f64]>, prior: Option<Prior>) -> Observation<'a> {
    Observation {
        residues_m: b,
        sigmas_m: s,
        prior,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn noise_free_exact_for_every_method(d in 0.0f64..7300.0, kick in -300.0f64..300.0) {
        let b: Vec<f64> = L.iter().map(|l| d % l).collect();
        // seed, all three pairs and several k; D_last within 300 m.
        for (i, j) in PAIRS {
            for k in [4, -1, 0, 1] {
                let r = SeedResolver::new(L[i], L[j], k, 7300.0, 0.05).unwrap();
                let p = Prior { range_m: d + kick, sigma_m: 0.0 };
                let res = r.resolve(&obs(&[b[i], b[j]], None, Some(p))).unwrap();
                prop_assert!((res.range_m - d).abs() < 1e-9, "seed ({},{}) k={} D={}: {:?}", i, j, k, d, res);
            }
        }
        // crt and ml on the triple and on each pair.
        for idx in [vec![0, 1, 2], vec![0, 1], vec![1, 2], vec![2, 0]] {
            let l: Vec<f64> = idx.iter().map(|&i| L[i]).collect();
            let bb: Vec<f64> = idx.iter().map(|&i| b[i]).collect();
            let res = CrtResolver::new(&l, 7300.0).unwrap().resolve(&obs(&bb, None, None)).unwrap();
            prop_assert_eq!(res.status, Status::Fixed);
            prop_assert!((res.range_m - d).abs() < 1e-9, "crt {:?} D={}: {:?}", l, d, res);
            let ml = MlResolver::new(&l, 7300.0).unwrap();
            // 1 m: with 5 m the lcm alias 14 m past D̃ competes with D = 0 at α = 1e-6.
            let s = vec![1.0; l.len()];
            let res = ml.resolve(&obs(&bb, Some(&s), None)).unwrap();
            prop_assert_eq!(res.status, Status::Fixed, "ml {:?} D={}: {:?}", l, d, res);
            prop_assert!((res.range_m - d).abs() < 1e-6, "ml {:?} D={}: {:?}", l, d, res);
        }
    }

    #[test]
    fn all_methods_agree_when_noise_is_small(
        d in 30.0f64..7270.0,
        e in proptest::array::uniform3(-10.0f64..10.0),
    ) {
        let mut b = [0.0; 3];
        for i in 0..3 {
            b[i] = (d + e[i]).rem_euclid(L[i]);
            prop_assume!(b[i] < L[i]);
        }
        let truth: Vec<i64> = (0..3).map(|i| ((d + e[i]) / L[i]).floor() as i64).collect();
        let crt = CrtResolver::new(&L, 7300.0).unwrap().resolve(&obs(&b, None, None)).unwrap();
        let ml = MlResolver::new(&L, 7300.0).unwrap();
        let ml_s = ml.resolve(&obs(&b, Some(&[10.0; 3]), None)).unwrap();
        let ml_rel = ml
            .clone()
            .with_relative_sigma(0.005, 50.0)
            .unwrap()
            .resolve(&obs(&b, None, None))
            .unwrap();
        let seed = SeedResolver::new(L[0], L[1], 4, 7300.0, 0.05)
            .unwrap()
            .resolve(&obs(&b[..2], None, None))
            .unwrap();
        prop_assert_eq!(crt.n(), truth.as_slice());
        prop_assert_eq!(ml_s.n(), truth.as_slice());
        prop_assert_eq!(seed.n(), &truth[..2]);
        // Without sigmas ml assumes relative noise σ = σ_rel·max(D, 50 m), here told
        // σ_rel = 0.5 %; "small" noise for it means small against that (10 m at 30 m range
        // is 33 %, outside its model). Below ≈ 400 m the lcm alias just past D̃ (measured
        // with σ_rel·D̃) is a real competitor for this model at the default failure rate.
        let emax = e.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        if emax <= 0.005 * d && d >= 400.0 {
            prop_assert_eq!(ml_rel.n(), truth.as_slice());
            prop_assert_eq!(ml_rel.status, Status::Fixed);
        }
        for r in [&crt, &ml_s, &seed] {
            prop_assert_eq!(r.status, Status::Fixed);
            prop_assert!((r.range_m - d).abs() <= 10.0 + 1e-9, "{:?}", r);
        }
    }
}
