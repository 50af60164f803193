//! Success probability of ambiguity resolution (SPEC A.4).
//!
//! **Pair.** Two frequencies with common step M (L_i = Γ_i·M) and independent Gaussian
//! residue errors σ1, σ2: the integer (n_1Γ_1 − n_2Γ_2) is found by rounding
//! (B_2 − B_1)/M, which is right while |ε_2 − ε_1| < M/2, so
//!
//! ```text
//! P_s = 2Φ(M / (2√(σ1² + σ2²))) − 1.
//! ```
//!
//! It is exact for `crt` on two frequencies (checked against a Monte Carlo). For the
//! seed's scan where δ decides (k = 4 on (f1, f2)) the SPEC calls it exact too, but the
//! Monte Carlo shows it is a lower bound: the scan's 12 candidates x = 0..=11 put their δ
//! on only 12 of the 16 points of the 1/16-spaced lattice (x·L2/(L1 + 4L2) ≈ 3x/16), so
//! an error that overshoots the rounding toward an empty point still decides right
//! (measured 0.8587 against P_s = 0.8492 at σ1 = σ2 = 150 m, 40 000 trials).
//!
//! **N frequencies: integer bootstrapping lower bound.** With reference r and
//! g_j = gcd(Γ_r, Γ_j), the float ambiguities â_j = (B_j − B_r)/(M·g_j), j ≠ r, have
//! covariance Q_jk = (σ_j²·[j = k] + σ_r²)/(M²·g_j·g_k). Sequential conditioning
//! (Q = L·D·Lᵀ) gives the conditional standard deviations σ_{j|J} = √D_jj and the
//! bootstrapping success rate (Teunissen 1998)
//!
//! ```text
//! P_IB = Π_j (2Φ(1/(2σ_{j|J})) − 1),
//! ```
//!
//! a lower bound of the success rate of integer least squares, i.e. of the joint
//! maximum likelihood (`ml`, before its integrity test) — the integers of the
//! (N−1)-dimensional ambiguity space contain every admissible n. The largest bound over
//! the conditioning orders is returned. For N = 2 it equals the pair formula.

use super::crt::Ratios;
use super::{check_half_wavelengths, AmbiguityError, MAX_FREQS};
use crate::error::Param;
use radnav_core::integer::gcd;
use radnav_core::special::{normal_cdf, normal_sf};

fn check_sigma(s: f64, what: Param) -> Result<(), AmbiguityError> {
    if s.is_finite() && s > 0.0 {
        Ok(())
    } else {
        Err(AmbiguityError::InvalidParameter {
            param: what,
            reason: format!("must be finite and positive, got {s}"),
        })
    }
}

/// P_s = 2Φ(M/(2√(σ1² + σ2²))) − 1 for common step `step_m` and residue sigmas (m).
///
/// ```
/// use radnav_lander::ambiguity::probability::{pair_failure_probability, pair_success_probability};
/// // (f1, f2): M = 609.5 m; σ_rel = 1 % at 4000 m on both residues.
/// let f = pair_failure_probability(609.5, 40.0, 40.0).unwrap();
/// assert!((f / 7.153_601_392_112_772e-8 - 1.0).abs() < 1e-12); // mpmath
/// let p = pair_success_probability(609.5, 40.0, 40.0).unwrap();
/// assert!((p - (1.0 - f)).abs() < 1e-16);
/// ```
pub fn pair_success_probability(
    step_m: f64,
    sigma1_m: f64,
    sigma2_m: f64,
) -> Result<f64, AmbiguityError> {
    Ok(1.0 - pair_failure_probability(step_m, sigma1_m, sigma2_m)?)
}

/// 1 − P_s = 2Q(M/(2√(σ1² + σ2²))), accurate when tiny (no cancellation).
pub fn pair_failure_probability(
    step_m: f64,
    sigma1_m: f64,
    sigma2_m: f64,
) -> Result<f64, AmbiguityError> {
    check_sigma(step_m, Param::Step)?;
    check_sigma(sigma1_m, Param::Sigma1)?;
    check_sigma(sigma2_m, Param::Sigma2)?;
    Ok(2.0 * normal_sf(step_m / (2.0 * sigma1_m.hypot(sigma2_m))))
}

/// The integer-bootstrapping lower bound P_IB of the success rate for half-wavelengths
/// `l_m` (ratios found as in [`Ratios::find`] covering `max_range_m`) and residue sigmas
/// `sigmas_m` (one per frequency, m).
pub fn bootstrap_success_lower_bound(
    l_m: &[f64],
    sigmas_m: &[f64],
    max_range_m: f64,
) -> Result<f64, AmbiguityError> {
    check_half_wavelengths(l_m, Param::HalfWavelengths)?;
    let ratios = Ratios::find(l_m, max_range_m)?;
    bootstrap_success_lower_bound_with(&ratios, sigmas_m)
}

/// [`bootstrap_success_lower_bound`] with the ratios given.
pub fn bootstrap_success_lower_bound_with(
    ratios: &Ratios,
    sigmas_m: &[f64],
) -> Result<f64, AmbiguityError> {
    let n = ratios.gamma.len();
    if sigmas_m.len() != n {
        return Err(AmbiguityError::InvalidParameter {
            param: Param::Sigmas,
            reason: format!("{} sigmas for {n} frequencies", sigmas_m.len()),
        });
    }
    for &s in sigmas_m {
        check_sigma(s, Param::Sigmas)?;
    }
    let gamma = &ratios.gamma;
    // Reference: largest min gcd, as the CRT.
    let mut r = 0;
    let mut best_min = 0;
    for i in 0..n {
        let m = (0..n)
            .filter(|&j| j != i)
            .map(|j| gcd(gamma[i], gamma[j]))
            .min()
            .unwrap_or(1);
        if m > best_min {
            best_min = m;
            r = i;
        }
    }
    let others: Vec<usize> = (0..n).filter(|&j| j != r).collect();
    let k = others.len();
    let scale: Vec<f64> = others
        .iter()
        .map(|&j| ratios.step_m * gcd(gamma[r], gamma[j]) as f64)
        .collect();
    let mut q = [[0.0f64; MAX_FREQS]; MAX_FREQS];
    for a in 0..k {
        for b in 0..k {
            let diag = if a == b {
                sigmas_m[others[a]].powi(2)
            } else {
                0.0
            };
            q[a][b] = (diag + sigmas_m[r].powi(2)) / (scale[a] * scale[b]);
        }
    }
    // Best over conditioning orders (all permutations; k ≤ 7).
    let mut perm: Vec<usize> = (0..k).collect();
    let mut best = 0.0f64;
    loop {
        best = best.max(bootstrap_rate(&q, &perm));
        if !next_permutation(&mut perm) {
            break;
        }
    }
    Ok(best)
}

/// Π (2Φ(1/(2σ_{j|J})) − 1) for the conditioning order `order` (Cholesky-like LDLᵀ).
fn bootstrap_rate(q: &[[f64; MAX_FREQS]; MAX_FREQS], order: &[usize]) -> f64 {
    let k = order.len();
    let mut a = [[0.0f64; MAX_FREQS]; MAX_FREQS];
    for i in 0..k {
        for j in 0..k {
            a[i][j] = q[order[i]][order[j]];
        }
    }
    let mut p = 1.0;
    // Sequential conditioning: D_ii = A_ii − Σ_{m<i} L_im² D_mm.
    let mut l = [[0.0f64; MAX_FREQS]; MAX_FREQS];
    let mut d = [0.0f64; MAX_FREQS];
    for i in 0..k {
        let mut s = a[i][i];
        for m in 0..i {
            s -= l[i][m] * l[i][m] * d[m];
        }
        d[i] = s;
        for j in i + 1..k {
            let mut t = a[j][i];
            for m in 0..i {
                t -= l[j][m] * l[i][m] * d[m];
            }
            l[j][i] = t / d[i];
        }
        p *= 2.0 * normal_cdf(0.5 / d[i].sqrt()) - 1.0;
    }
    p
}

fn next_permutation(v: &mut [usize]) -> bool {
    if v.len() < 2 {
        return false;
    }
    let mut i = v.len() - 1;
    while i > 0 && v[i - 1] >= v[i] {
        i -= 1;
    }
    if i == 0 {
        return false;
    }
    let mut j = v.len() - 1;
    while v[j] <= v[i - 1] {
        j -= 1;
    }
    v.swap(i - 1, j);
    v[i..].reverse();
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ambiguity::{CrtResolver, MlResolver, Observation, Resolver, SeedResolver, Status};
    use rand::{Rng, SeedableRng};
    use rand_distr::{Distribution, Normal};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// |p̂ − p| within 4 binomial standard deviations.
    fn close(hat: f64, p: f64, trials: usize) -> bool {
        let sd = (p * (1.0 - p) / trials as f64).sqrt();
        (hat - p).abs() <= 4.0 * sd + 1e-12
    }

    fn draw(
        rng: &mut Xoshiro256PlusPlus,
        d: f64,
        l: &[f64],
        s: &[f64],
    ) -> Option<(Vec<f64>, Vec<i64>)> {
        let mut b = Vec::new();
        let mut n = Vec::new();
        for (li, si) in l.iter().zip(s) {
            let m = d + Normal::new(0.0, *si).ok()?.sample(rng);
            let ni = (m / li).floor();
            let bi = m - ni * li;
            if !(0.0..*li).contains(&bi) {
                return None;
            }
            b.push(bi);
            n.push(ni as i64);
        }
        Some((b, n))
    }

    #[test]
    fn pair_formula_matches_monte_carlo_for_crt_and_seed() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
        let l = [2438.0, 1829.0];
        let crt = CrtResolver::new(&l, 7300.0).unwrap();
        let seed = SeedResolver::new(2438.0, 1829.0, 4, 7300.0, 0.05).unwrap();
        let step = crt.ratios().step_m;
        for (s1, s2) in [(150.0, 150.0), (100.0, 200.0), (250.0, 60.0)] {
            let p = pair_success_probability(step, s1, s2).unwrap();
            let trials = 40_000;
            let (mut ok_crt, mut ok_seed, mut done) = (0usize, 0usize, 0usize);
            while done < trials {
                // Away from 0 and the bound, where truncation would change the problem.
                let d: f64 = rng.random_range(1500.0..5500.0);
                let Some((b, n)) = draw(&mut rng, d, &l, &[s1, s2]) else {
                    continue;
                };
                done += 1;
                let o = Observation {
                    residues_m: &b,
                    sigmas_m: None,
                    prior: None,
                };
                if crt.resolve(&o).unwrap().n() == n.as_slice() {
                    ok_crt += 1;
                }
                let r = seed.resolve(&o).unwrap();
                assert_eq!(r.status, Status::Fixed, "δ decides on (f1, f2) with k = 4");
                if r.n()[0] == n[0] {
                    ok_seed += 1;
                }
            }
            let (pc, ps) = (
                ok_crt as f64 / trials as f64,
                ok_seed as f64 / trials as f64,
            );
            assert!(
                close(pc, p, trials),
                "crt σ=({s1},{s2}): MC {pc} vs P_s {p}"
            );
            // The seed's scan: a lower bound, not exact (see the module docs).
            let sd = (p * (1.0 - p) / trials as f64).sqrt();
            assert!(ps >= p - 4.0 * sd, "seed σ=({s1},{s2}): MC {ps} vs P_s {p}");
            println!(
                "σ=({s1},{s2}): P_s {p:.5}, crt MC {pc:.5}, seed MC {ps:.5} ({trials} trials)"
            );
        }
    }

    #[test]
    fn bootstrap_equals_pair_formula_for_two() {
        let r = Ratios::find(&[2438.0, 1829.0], 7300.0).unwrap();
        let ib = bootstrap_success_lower_bound_with(&r, &[120.0, 90.0]).unwrap();
        let p = pair_success_probability(r.step_m, 120.0, 90.0).unwrap();
        assert!((ib - p).abs() < 1e-14, "{ib} vs {p}");
    }

    #[test]
    fn bootstrap_bounds_the_ml_success_rate() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(23);
        let l = [2438.0, 1829.0, 1463.0];
        let ml = MlResolver::new(&l, 7300.0).unwrap();
        for s in [60.0, 90.0, 120.0] {
            let sig = [s; 3];
            let p_ib = bootstrap_success_lower_bound(&l, &sig, 7300.0).unwrap();
            let trials = 20_000;
            let (mut ok, mut done) = (0usize, 0usize);
            while done < trials {
                let d: f64 = rng.random_range(1500.0..5500.0);
                let Some((b, n)) = draw(&mut rng, d, &l, &sig) else {
                    continue;
                };
                done += 1;
                let o = Observation {
                    residues_m: &b,
                    sigmas_m: Some(&sig),
                    prior: None,
                };
                // The ML decision itself (before the integrity test).
                if ml.resolve_detailed(&o).unwrap().resolution.n() == n.as_slice() {
                    ok += 1;
                }
            }
            let hat = ok as f64 / trials as f64;
            let sd = (p_ib * (1.0 - p_ib) / trials as f64).sqrt();
            assert!(
                hat >= p_ib - 4.0 * sd,
                "σ={s}: ML MC {hat} below the IB bound {p_ib}"
            );
            // and the bound is not vacuous
            assert!(p_ib > 0.5, "σ={s}: P_IB {p_ib}");
            println!("σ={s}: P_IB {p_ib:.5}, ML MC {hat:.5} ({trials} trials)");
        }
    }

    #[test]
    fn bad_input() {
        assert!(pair_success_probability(0.0, 1.0, 1.0).is_err());
        assert!(pair_success_probability(609.5, f64::NAN, 1.0).is_err());
        assert!(bootstrap_success_lower_bound(&[2438.0, 1829.0], &[1.0], 7300.0).is_err());
        assert!(bootstrap_success_lower_bound(&[2438.0, 1829.0], &[1.0, -1.0], 7300.0).is_err());
    }
}
