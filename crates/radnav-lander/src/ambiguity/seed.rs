//! The seed's scan over candidates (SPEC A.4 (a)), two frequencies.
//!
//! Half-wavelengths L1 (the older measurement) and L2 (the newer), residues B1, B2, an
//! integer k ≥ −1, a range bound D̃, a margin Δ ∈ (0, 1) and the previous range D_last:
//!
//! 1. x runs over 0..=x_max with x_max = k·⌊D̃/L1⌋ + ⌊D̃/L2⌋ (k = 0: ⌊D̃/L2⌋); for k = −1
//!    it runs over −⌊D̃/L1⌋..=⌊D̃/L2⌋.
//! 2. For each x: n̄1 = (x·L2 + B2 − B1)/(L1 + k·L2), n1 = ⌊n̄1 + ½⌋, δ = n̄1 − n1,
//!    n2 = x − k·n1; a candidate is dropped when n1 < 0, n2 < 0 or n1·L1 + B1 > D̃.
//! 3. best = smallest |δ|, second = next smallest; an exact tie goes to the smaller x.
//! 4. If |δ_best − δ_second| ≥ Δ the best is taken (status `fixed`); otherwise the one of
//!    D_best = n1_best·L1 + B1 and D_second closer to D_last is taken (status `prior`).
//! 5. The range is D = n1·L1 + B1 (the older measurement's).
//!
//! Every step is evaluated in f64 in exactly this operation order (n̄1 is
//! `((x·L2) + B2) − B1` divided by `L1 + k·L2`), so the decision is bit-for-bit that of a
//! literal implementation of the SPEC, including near and exact ties.
//!
//! Cases the SPEC leaves open, and what this implementation does:
//! - a single admissible candidate: it is taken, status `fixed`, margin `+∞` (there is
//!   nothing to confuse it with inside the bound);
//! - no admissible candidate: status `failed`, `n` empty, range and margin NaN;
//! - the Δ test fails and there is no prior: status `failed`; the range and `n` are those
//!   of the best candidate (shown for diagnosis, not a claim), margin as usual;
//! - D_last exactly halfway between D_best and D_second: the best candidate is kept.

use super::{
    check_half_wavelengths, check_max_range, check_observation, AmbiguityError, Observation,
    Resolution, Resolver, Status, MAX_FREQS,
};

/// The largest number of candidates x one scan may visit (a guard against absurd
/// parameters such as D̃ = 1e12 m).
pub const MAX_SEED_CANDIDATES: i64 = 1_000_000;

/// One admissible candidate of the seed's scan (SPEC A.4 (a) step 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedCandidate {
    /// The scan index x.
    pub x: i64,
    /// n̄1 = (x·L2 + B2 − B1)/(L1 + k·L2).
    pub n1_bar: f64,
    /// n1 = ⌊n̄1 + ½⌋.
    pub n1: i64,
    /// n2 = x − k·n1.
    pub n2: i64,
    /// δ = n̄1 − n1.
    pub delta: f64,
}

/// The outcome of the scan (steps 1–3): the best and second-best admissible candidates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedScan {
    /// The candidate with the smallest |δ| (ties: smaller x), if any is admissible.
    pub best: Option<SeedCandidate>,
    /// The next one in that order, if there are at least two.
    pub second: Option<SeedCandidate>,
    /// How many candidates were admissible.
    pub admissible: usize,
}

/// The seed's two-frequency scan (SPEC A.4 (a)).
///
/// ```
/// use radnav_lander::ambiguity::{Observation, Resolver, SeedResolver, Status};
/// let r = SeedResolver::new(2438.0, 1829.0, 4, 7300.0, 0.05).unwrap();
/// let d = 3000.0_f64;
/// let res = r
///     .resolve(&Observation { residues_m: &[d % 2438.0, d % 1829.0], sigmas_m: None, prior: None })
///     .unwrap();
/// assert_eq!(res.status, Status::Fixed);
/// assert_eq!(res.n(), &[1, 1]);
/// assert!((res.range_m - 3000.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SeedResolver {
    l: [f64; 2],
    k: i64,
    max_range_m: f64,
    delta: f64,
    /// Scan range of x, inclusive.
    x_lo: i64,
    x_hi: i64,
    /// L1 + k·L2.
    den: f64,
    /// k as f64 (exact).
    k_f: f64,
}

impl SeedResolver {
    /// A resolver for the older half-wavelength `l1_m` and the newer `l2_m`, with the
    /// seed's integer `k` (≥ −1), range bound D̃ `max_range_m` (m) and margin Δ `delta`
    /// (in (0, 1)).
    pub fn new(
        l1_m: f64,
        l2_m: f64,
        k: i64,
        max_range_m: f64,
        delta: f64,
    ) -> Result<Self, AmbiguityError> {
        check_half_wavelengths(&[l1_m, l2_m], "half_wavelengths_m")?;
        if k < -1 {
            return Err(AmbiguityError::InvalidParameter {
                param: "k",
                reason: format!("must be an integer ≥ -1, got {k}"),
            });
        }
        check_max_range(max_range_m)?;
        if !(delta > 0.0 && delta < 1.0) {
            return Err(AmbiguityError::InvalidParameter {
                param: "delta",
                reason: format!("must lie in (0, 1), got {delta}"),
            });
        }
        let q1 = (max_range_m / l1_m).floor();
        let q2 = (max_range_m / l2_m).floor();
        let limit = MAX_SEED_CANDIDATES as f64;
        if q1 > limit || q2 > limit {
            return Err(AmbiguityError::InvalidParameter {
                param: "max_range_m",
                reason: format!(
                    "{max_range_m} m is more than {MAX_SEED_CANDIDATES} half-wavelengths"
                ),
            });
        }
        let (q1, q2) = (q1 as i64, q2 as i64);
        let (x_lo, x_hi) = if k == -1 {
            (-q1, q2)
        } else {
            let hi = k
                .checked_mul(q1)
                .and_then(|v| v.checked_add(q2))
                .filter(|&v| v <= MAX_SEED_CANDIDATES)
                .ok_or_else(|| AmbiguityError::InvalidParameter {
                    param: "k",
                    reason: format!(
                        "k = {k} gives more than {MAX_SEED_CANDIDATES} candidates for D̃ = {max_range_m} m"
                    ),
                })?;
            (0, hi)
        };
        let k_f = k as f64;
        let den = l1_m + k_f * l2_m;
        if den == 0.0 || !den.is_finite() {
            return Err(AmbiguityError::InvalidParameter {
                param: "k",
                reason: format!(
                    "L1 + k·L2 = {den} (k = {k}, L1 = {l1_m}, L2 = {l2_m}): no scan possible"
                ),
            });
        }
        Ok(Self {
            l: [l1_m, l2_m],
            k,
            max_range_m,
            delta,
            x_lo,
            x_hi,
            den,
            k_f,
        })
    }

    /// The seed's integer k.
    pub fn k(&self) -> i64 {
        self.k
    }

    /// The margin Δ.
    pub fn delta(&self) -> f64 {
        self.delta
    }

    /// The range bound D̃, m.
    pub fn max_range_m(&self) -> f64 {
        self.max_range_m
    }

    /// The scan range of x (step 1), inclusive.
    pub fn x_range(&self) -> (i64, i64) {
        (self.x_lo, self.x_hi)
    }

    /// Steps 1–3 on residues `b1`, `b2` (not checked here; [`Resolver::resolve`] checks).
    #[inline]
    pub fn scan(&self, b1: f64, b2: f64) -> SeedScan {
        let [l1, l2] = self.l;
        let mut best: Option<SeedCandidate> = None;
        let mut second: Option<SeedCandidate> = None;
        let mut admissible = 0usize;
        // Two passes per chunk: the divisions first (a branch-free loop the compiler can
        // vectorise), then the admissibility and ranking. Same arithmetic, same order.
        const CHUNK: usize = 32;
        let mut nbar = [0.0f64; CHUNK];
        let mut x0 = self.x_lo;
        while x0 <= self.x_hi {
            let m = ((self.x_hi - x0 + 1) as usize).min(CHUNK);
            for (t, v) in nbar[..m].iter_mut().enumerate() {
                // The SPEC's operation order, literally: ((x·L2) + B2) − B1, then ÷ (L1 + k·L2).
                *v = (((x0 + t as i64) as f64) * l2 + b2 - b1) / self.den;
            }
            for (t, &n1_bar) in nbar[..m].iter().enumerate() {
                let x = x0 + t as i64;
                let n1_f = (n1_bar + 0.5).floor();
                let delta = n1_bar - n1_f;
                let n1 = n1_f as i64;
                let n2 = x - self.k * n1;
                if n1 < 0 || n2 < 0 || n1_f * l1 + b1 > self.max_range_m {
                    continue;
                }
                admissible += 1;
                let c = SeedCandidate {
                    x,
                    n1_bar,
                    n1,
                    n2,
                    delta,
                };
                let a = delta.abs();
                // x increases, so "strictly smaller" keeps the smaller x on exact ties.
                match best {
                    Some(b) if a >= b.delta.abs() => {
                        if second.map_or(true, |s| a < s.delta.abs()) {
                            second = Some(c);
                        }
                    }
                    _ => {
                        second = best;
                        best = Some(c);
                    }
                }
            }
            x0 += m as i64;
        }
        SeedScan {
            best,
            second,
            admissible,
        }
    }

    /// Steps 4–5 given the scan and D_last (if any), for residue `b1`.
    fn decide(&self, scan: &SeedScan, b1: f64, d_last: Option<f64>) -> Resolution {
        let l1 = self.l[0];
        let out = |c: &SeedCandidate, status: Status, margin: f64| {
            let mut n = [0i64; MAX_FREQS];
            n[0] = c.n1;
            n[1] = c.n2;
            Resolution {
                range_m: (c.n1 as f64) * l1 + b1,
                n,
                n_len: 2,
                status,
                margin,
            }
        };
        match (scan.best, scan.second) {
            (None, _) => Resolution {
                range_m: f64::NAN,
                n: [0; MAX_FREQS],
                n_len: 0,
                status: Status::Failed,
                margin: f64::NAN,
            },
            (Some(b), None) => out(&b, Status::Fixed, f64::INFINITY),
            (Some(b), Some(s)) => {
                let margin = (b.delta - s.delta).abs();
                if margin >= self.delta {
                    out(&b, Status::Fixed, margin)
                } else if let Some(dl) = d_last {
                    let d_best = (b.n1 as f64) * l1 + b1;
                    let d_second = (s.n1 as f64) * l1 + b1;
                    if (d_best - dl).abs() <= (d_second - dl).abs() {
                        out(&b, Status::Prior, margin)
                    } else {
                        out(&s, Status::Prior, margin)
                    }
                } else {
                    out(&b, Status::Failed, margin)
                }
            }
        }
    }
}

impl Resolver for SeedResolver {
    fn half_wavelengths_m(&self) -> &[f64] {
        &self.l
    }

    /// SPEC A.4 (a). `obs.prior` is D_last (its sigma is ignored); `obs.sigmas_m` is
    /// ignored. The range is n1·L1 + B1.
    fn resolve(&self, obs: &Observation<'_>) -> Result<Resolution, AmbiguityError> {
        check_observation(&self.l, obs, false)?;
        let (b1, b2) = (obs.residues_m[0], obs.residues_m[1]);
        let scan = self.scan(b1, b2);
        Ok(self.decide(&scan, b1, obs.prior.map(|p| p.range_m)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ambiguity::Prior;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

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
            let dt = if l1 < 10.0 { 12.0 } else { 7300.0 };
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
}
