//! The `ml` resolver's measured integrity (docs/ml-integrity.md): fix rate, wrong fixes
//! and the model's own wrong-fix estimate, by Monte Carlo through the public resolver.

use super::{header, Args, Opt, Table};
use radnav_lander::ambiguity::ml::{DEFAULT_FAILURE_RATE, DEFAULT_MIN_SIGMA_RANGE_M};
use radnav_lander::ambiguity::{MlResolver, Observation, Prior, Status};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::fmt::Write as _;

/// The seed's printed half-wavelengths (c = 3e8) and the exact-c ones (SPEC A.2).
const L3: [f64; 3] = [2438.0, 1829.0, 1463.0];
const L3C: [f64; 3] = [2436.5446846553964, 1827.3342557600877, 1462.4022341463415];

/// The prior's σ as a function of the true range, or none.
type PriorSigma = Option<fn(f64) -> f64>;

/// One Monte Carlo setting.
#[derive(Clone, Copy)]
struct Setting {
    /// Half-wavelengths, m.
    l: &'static [f64; 3],
    /// True relative noise σ_rel (σ_i = σ_rel·D on every residue).
    rel: f64,
    /// The prior's σ (the prior is D plus that σ times a standard normal).
    prior: PriorSigma,
    /// Whether the true sigmas are passed to the resolver.
    given: bool,
    /// The resolver's assumed σ_rel when no sigmas are given.
    assumed: f64,
    /// D is uniform on [0, d_hi) m.
    d_hi: f64,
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

/// `trials` epochs of `st`: (fraction fixed, wrong fixes, mean P_wrong over the fixed
/// epochs per epoch).
fn integrity_mc(
    st: Setting,
    rate: f64,
    trials: usize,
    seed: u64,
) -> Result<(f64, usize, f64), String> {
    let err = |e: radnav_lander::AmbiguityError| e.to_string();
    let r = MlResolver::new(st.l, 7300.0)
        .map_err(err)?
        .with_relative_sigma(st.assumed, DEFAULT_MIN_SIGMA_RANGE_M)
        .map_err(err)?
        .with_failure_rate(rate)
        .map_err(err)?;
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
        let det = r.resolve_detailed(&obs).map_err(err)?;
        if det.resolution.status == Status::Fixed {
            fixed += 1;
            est += det.p_wrong;
            if det.resolution.n() != nt.as_slice() {
                wrong += 1;
            }
        }
    }
    Ok((fixed as f64 / trials as f64, wrong, est / trials as f64))
}

const NO_PRIOR: PriorSigma = None;

/// Every setting of docs/ml-integrity.md's first table (and the exact-c half-wavelengths).
fn integrity(a: &Args) -> Result<String, String> {
    let trials: usize = a.get("trials")?;
    let rate: f64 = a.get("failure-rate")?;
    let seed: u64 = a.get("seed")?;
    let p20: PriorSigma = Some(|_| 20.0);
    let p50: PriorSigma = Some(|_| 50.0);
    let p100: PriorSigma = Some(|_| 100.0);
    let p3: PriorSigma = Some(|d| 0.03 * d + 1.0);
    let mut out = header(&[
        "half-wavelengths",
        "noise",
        "prior σ",
        "sigmas",
        "D_hi",
        "fixed",
        "wrong",
        "est",
    ]);
    for (l, lname) in [(&L3, "printed"), (&L3C, "exact c")] {
        for (rel, prior, pname) in [
            (0.01, NO_PRIOR, "none"),
            (0.02, NO_PRIOR, "none"),
            (0.03, p20, "20 m"),
            (0.03, p50, "50 m"),
            (0.03, p100, "100 m"),
            (0.03, p3, "3 %·D"),
        ] {
            for given in [true, false] {
                for d_hi in [7300.0, 4500.0] {
                    let st = Setting {
                        l,
                        rel,
                        prior,
                        given,
                        assumed: 0.02,
                        d_hi,
                    };
                    let (f, w, est) = integrity_mc(st, rate, trials, seed)?;
                    let _ = writeln!(
                        out,
                        "| {lname} | {:.0} % | {pname} | {} | {d_hi} | {:.3} % | {w} | {est:.1e} |",
                        rel * 100.0,
                        if given { "given" } else { "relative 2 %" },
                        f * 100.0
                    );
                }
            }
        }
    }
    Ok(out)
}

/// Without sigmas, no prior: fix rate and wrong fixes against the assumed σ_rel.
fn assumed_sigma(a: &Args) -> Result<String, String> {
    let trials: usize = a.get("trials")?;
    let seed: u64 = a.get("seed")?;
    let mut out = header(&["assumed", "true", "D_hi", "fixed", "wrong", "est"]);
    for assumed in [0.01, 0.015, 0.02] {
        for rel in [0.01, 0.02] {
            for d_hi in [7300.0, 4500.0] {
                let st = Setting {
                    l: &L3,
                    rel,
                    prior: NO_PRIOR,
                    given: false,
                    assumed,
                    d_hi,
                };
                let (f, w, est) = integrity_mc(st, DEFAULT_FAILURE_RATE, trials, seed)?;
                let _ = writeln!(
                    out,
                    "| {:.1} % | {:.0} % | {d_hi} | {:.3} % | {w} | {est:.1e} |",
                    assumed * 100.0,
                    rel * 100.0,
                    f * 100.0
                );
            }
        }
    }
    Ok(out)
}

pub(super) const INTEGRITY: Table = Table {
    name: "ml-integrity",
    title: "`ml` resolver: fix rate against wrong fixes, every setting",
    about: "Relative noise σ_i = σ_rel·D on every residue, D uniform on [0, D_hi) m, the \
resolver's maximum range 7300 m, its assumed σ_rel 2 % (minimum σ 50 m) when the sigmas \
are not given. \"est\" is E[P_wrong; fixed], the model's own wrong-fix rate per epoch. \
The prior, when there is one, is D plus its σ times a standard normal.",
    opts: &[
        Opt {
            key: "trials",
            default: "200000",
            help: "epochs per row",
        },
        Opt {
            key: "failure-rate",
            default: "1e-6",
            help: "the resolver's failure rate α",
        },
        Opt {
            key: "seed",
            default: "99",
            help: "random seed (the same for every row)",
        },
    ],
    run: integrity,
};

pub(super) const ASSUMED_SIGMA: Table = Table {
    name: "ml-assumed-sigma",
    title: "`ml` resolver without sigmas: the assumed σ_rel",
    about: "No sigmas and no prior given: the resolver assumes σ_i = σ_rel·D (minimum σ \
50 m) with the assumed σ_rel of the first column; the true noise is the second. The \
seed's printed half-wavelengths, failure rate 1e-6, D uniform on [0, D_hi) m. \"est\" is \
E[P_wrong; fixed] per epoch.",
    opts: &[
        Opt {
            key: "trials",
            default: "200000",
            help: "epochs per row",
        },
        Opt {
            key: "seed",
            default: "99",
            help: "random seed (the same for every row)",
        },
    ],
    run: assumed_sigma,
};
