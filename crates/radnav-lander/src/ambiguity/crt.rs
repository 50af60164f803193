//! Robust Chinese remaindering in closed form (SPEC A.4 (b)).
//!
//! Moduli L_i = M·Γ_i with integers Γ_i (gcd of all = 1). Pick the reference r with the
//! largest min_{j≠r} g_j, g_j = gcd(Γ_r, Γ_j). With D + ε_i = n_i·L_i + B_i:
//!
//! 1. q_j = round((B_j − B_r)/(M·g_j)) (ties to even) estimates the integer
//!    (n_r·Γ_r − n_j·Γ_j)/g_j, exactly when |ε_j − ε_r| < M·g_j/2;
//! 2. hence n_r ≡ q_j·(Γ_r/g_j)⁻¹ (mod Γ_j/g_j) for every j ≠ r;
//! 3. the (generalised) CRT of these congruences gives n_r modulo lcm(Γ)/Γ_r, i.e.
//!    uniquely for D below the lcm; inconsistent congruences (possible when the Γ_j/g_j
//!    share factors, as 3 and 3 for 20 : 15 : 12) prove that an error exceeded the bound;
//! 4. n_j = (n_r·Γ_r − q_j·g_j)/Γ_j, D̂_i = n_i·L_i + B_i, D̂ = their (weighted) mean.
//!
//! For pairwise coprime Γ_i this is the closed-form robust CRT of Wang & Xia (IEEE TSP
//! 58(11), 2010); for general ratios the single-stage robust CRT of Li, Liang & Xia (TSP
//! 57(11), 2009) / Xiao, Xia & Wang (TSP 62(18), 2014). The bound is
//! τ = M·max_r min_{j≠r} g_j/4: 609.6/4 m for (f1, f2), 121.9 m for the triple.
//! Guarantee: every |ε_i| < τ_eff (below) and every D + ε_i in [0, D̃] (D̃ below the lcm)
//! ⇒ every n_i exact, |D̂ − D| ≤ max|ε_i|.
//!
//! **Real half-wavelengths.** The seed's 2438/1829/1463 m are only close to 20 : 15 : 12.
//! The ratios are found from the values: for each candidate Γ_1 ≤ [`MAX_RATIO`] the other
//! Γ_j are the nearest integers to L_j·Γ_1/L_1, M is the least-squares step
//! Σ Γ_i L_i/Σ Γ_i², e_i = L_i − Γ_i·M the mismatch; the ratios with gcd 1, lcm·M ≥ D̃
//! and the largest guaranteed bound (below) are used. Relative to the ideal moduli Γ_i·M
//! the residue B_i carries the extra error −n_i·e_i, so the guaranteed region shrinks to
//! τ_eff = τ − μ, μ = max_i n_i,max·|e_i|, n_i,max the largest integer a measurement can
//! have: max(lcm/Γ_i − 1, ⌊D̃/L_i⌋) (1.0 m for (2438, 1829), 1.5 m for the printed
//! triple, 1.8 m for the exact-c triple, where the two agree at D̃ = 7300 m). The reconstruction D̂_i = n_i·L_i + B_i
//! uses the real L_i, so the mismatch never biases the range itself.
//!
//! **Margin.** The spread of the per-frequency reconstructions, max D̂_i − min D̂_i, is
//! |ε_i − ε_j| for the extreme pair when the decision is right, so max|ε| ≥ spread/2.
//! `margin` = τ_eff − spread/2 (metres of residue error): the distance of the decision
//! from the edge of the guaranteed region, positive when the data are consistent with
//! every error inside it. Status `fixed` when the congruences are consistent, the
//! margin is positive and D̂ lies in [0, D̃]; `failed` otherwise (n and range are still
//! given, for diagnosis). A positive margin is necessary, not sufficient: errors that
//! wrap by whole steps can look consistent, as with any residue-only check.
//!
//! **Construction rules.** [`CrtResolver::new`] refuses (an error that gives the numbers)
//! a bound D̃ at or past the unambiguous range of the half-wavelengths
//! ([`super::first_alias`]: equal or near-equal moduli, or D̃ past their lcm) and
//! half-wavelengths without integer ratios whose lcm·M exceeds D̃; answers modulo a
//! shorter lcm would be wrong ranges marked good. [`CrtResolver::with_ratios`] applies the
//! same rules to the ratios given.
//!
//! **Tolerance of a `fixed` answer.** D̂ is the mean of the reconstructions D̂_i =
//! n_i·L_i + B_i, whose spread is 2·(τ_eff − margin) < 2·τ_eff: so D̂ is within that
//! spread of a range congruent to B_i modulo L_i, for every i, and lies in [0, D̃].

use crate::error::Param;
use crate::fastmath::{rint_small, rint_to_int};
use radnav_core::integer::{gcd, mod_inv};

use super::{
    check_half_wavelengths, check_max_range, check_observation, check_unambiguous, AmbiguityError,
    Observation, Resolution, Resolver, Status, MAX_FREQS,
};

/// The largest integer ratio searched for the first half-wavelength.
pub const MAX_RATIO: i64 = 64;
/// The largest lookup table of the congruence combination (entries).
const MAX_TABLE: usize = 1 << 16;

/// Merge x ≡ a1 (mod m1) and x ≡ a2 (mod m2); None when inconsistent.
fn merge(a1: i64, m1: i64, a2: i64, m2: i64) -> Option<(i64, i64)> {
    let g = gcd(m1, m2);
    if (a2 - a1).rem_euclid(g) != 0 {
        return None;
    }
    let m2g = m2 / g;
    let k = ((a2 - a1) / g).rem_euclid(m2g) * mod_inv(m1 / g, m2g) % m2g.max(1);
    let l = m1 * m2g;
    Some(((a1 + m1 * k).rem_euclid(l), l))
}

/// Integer ratios found for a set of half-wavelengths.
#[derive(Debug, Clone, PartialEq)]
pub struct Ratios {
    /// Γ_i, gcd 1.
    pub gamma: Vec<i64>,
    /// The least-squares common step M, m.
    pub step_m: f64,
    /// The largest mismatch effect μ = max_i n_i,max·|L_i − Γ_i·M|, m, with n_i,max =
    /// lcm/Γ_i − 1 (ranges below the lcm), raised to ⌊D̃/L_i⌋ by [`Ratios::for_bound`].
    pub mismatch_m: f64,
    /// The bound τ = M·max_r min_{j≠r} gcd(Γ_r, Γ_j)/4, m (ideal moduli).
    pub tau_m: f64,
    /// lcm(Γ)·M, m: the unambiguous range.
    pub lcm_m: f64,
}

impl Ratios {
    /// Ratios `gamma` given for half-wavelengths `l_m`.
    pub fn from_gamma(l_m: &[f64], gamma: &[i64]) -> Result<Self, AmbiguityError> {
        let bad = |reason: String| AmbiguityError::InvalidParameter {
            param: Param::Ratios,
            reason,
        };
        if gamma.len() != l_m.len() {
            return Err(bad(format!(
                "{} ratios for {} half-wavelengths",
                gamma.len(),
                l_m.len()
            )));
        }
        if gamma.iter().any(|&g| !(1..=1_000_000).contains(&g)) {
            return Err(bad(format!(
                "ratios must be integers in 1..=1e6, got {gamma:?}"
            )));
        }
        if gamma.iter().fold(0, |a, &g| gcd(a, g)) != 1 {
            return Err(bad(format!("ratios {gamma:?} must have gcd 1")));
        }
        let mut lcm: i64 = 1;
        for &g in gamma {
            lcm = (lcm / gcd(lcm, g))
                .checked_mul(g)
                .filter(|&v| v <= 1 << 40)
                .ok_or_else(|| bad(format!("lcm of {gamma:?} is too large")))?;
        }
        let (num, den) = gamma.iter().zip(l_m).fold((0.0, 0.0), |(n, d), (&g, &l)| {
            (n + g as f64 * l, d + (g * g) as f64)
        });
        let step = num / den;
        let mismatch = gamma
            .iter()
            .zip(l_m)
            .map(|(&g, &l)| ((lcm / g - 1) as f64) * (l - g as f64 * step).abs())
            .fold(0.0, f64::max);
        let (_, gmin) = best_reference(gamma);
        Ok(Self {
            gamma: gamma.to_vec(),
            step_m: step,
            mismatch_m: mismatch,
            tau_m: step * gmin as f64 / 4.0,
            lcm_m: lcm as f64 * step,
        })
    }

    /// The same ratios for ranges (with their errors) up to `max_range_m`: μ takes the
    /// largest integer n_i = ⌊D̃/L_i⌋ a measurement inside [0, D̃] can have, when that is
    /// above lcm/Γ_i − 1 (as it is when a mismatch |e_i| is a sizeable part of the step:
    /// 100, 50, 50 m read as 1 : 1 : 1 with M = 66.7 m).
    pub fn for_bound(mut self, l_m: &[f64], max_range_m: f64) -> Self {
        let bounded = self
            .gamma
            .iter()
            .zip(l_m)
            .map(|(&g, &l)| (max_range_m / l).floor() * (l - g as f64 * self.step_m).abs())
            .fold(0.0, f64::max);
        if bounded > self.mismatch_m {
            self.mismatch_m = bounded;
        }
        self
    }

    /// Find small-integer ratios of `l_m` covering `max_range_m` (see the module docs):
    /// among Γ_1 = 1..=[`MAX_RATIO`] with μ < τ/2, the one with the largest τ − μ whose
    /// unambiguous range lcm·M exceeds `max_range_m`. None of them: an error that says
    /// why — with the widest ratios found, their unambiguous range and the bound (ranges
    /// past lcm·M would be answered modulo lcm·M, a wrong range marked good).
    pub fn find(l_m: &[f64], max_range_m: f64) -> Result<Self, AmbiguityError> {
        let mut best: Option<Ratios> = None;
        // The ratios with the widest unambiguous range among those that do not cover D̃,
        // for the error message.
        let mut widest: Option<Ratios> = None;
        for g1 in 1..=MAX_RATIO {
            let m = l_m[0] / g1 as f64;
            let gamma: Vec<i64> = l_m.iter().map(|&l| (l / m).round() as i64).collect();
            if gamma.iter().any(|&g| g < 1) {
                continue;
            }
            let Ok(r) = Self::from_gamma(l_m, &gamma) else {
                continue;
            };
            let r = r.for_bound(l_m, max_range_m);
            if r.mismatch_m >= r.tau_m / 2.0 {
                continue;
            }
            if r.lcm_m <= max_range_m {
                if widest.as_ref().map_or(true, |w| r.lcm_m > w.lcm_m) {
                    widest = Some(r);
                }
                continue;
            }
            if best
                .as_ref()
                .map_or(true, |b| r.tau_m - r.mismatch_m > b.tau_m - b.mismatch_m)
            {
                best = Some(r);
            }
        }
        best.ok_or_else(|| AmbiguityError::InvalidParameter {
            param: Param::HalfWavelengths,
            reason: match widest {
                Some(w) => format!(
                    "the integer ratios {:?} of {l_m:?} m (step {:.3} m) have the unambiguous \
                     range lcm·M = {:.1} m, not above the range bound max_range_m = \
                     {max_range_m} m, and no ratios with a first term ≤ {MAX_RATIO} and a \
                     mismatch below half the robustness bound cover it",
                    w.gamma, w.step_m, w.lcm_m
                ),
                None => format!(
                    "no integer ratios (first ≤ {MAX_RATIO}) with a mismatch below half the \
                     robustness bound were found for {l_m:?}"
                ),
            },
        })
    }
}

/// min(a, b) by one comparison (without `f64::min`'s NaN rule): the
/// spread of the reconstructions is taken the same way on every route, so the routes
/// agree bit for bit. A NaN `b` is ignored, a NaN `a` kept (NaN only reaches here from an
/// inconsistent cell, which is rejected by its NaN sum).
#[inline(always)]
fn lesser(a: f64, b: f64) -> f64 {
    if b < a {
        b
    } else {
        a
    }
}

/// max(a, b) by one comparison (see [`lesser`]).
#[inline(always)]
fn greater(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

/// The reference index r maximising min_{j≠r} gcd(Γ_r, Γ_j), and that minimum.
fn best_reference(gamma: &[i64]) -> (usize, i64) {
    let mut best = (0, 0);
    for r in 0..gamma.len() {
        let m = (0..gamma.len())
            .filter(|&j| j != r)
            .map(|j| gcd(gamma[r], gamma[j]))
            .min()
            .unwrap_or(1);
        if m > best.1 {
            best = (r, m);
        }
    }
    best
}

/// The closed-form robust CRT resolver (SPEC A.4 (b)).
///
/// ```
/// use radnav_lander::ambiguity::{CrtResolver, Observation, Resolver, Status};
/// let l = [2438.0, 1829.0, 1463.0];
/// let r = CrtResolver::new(&l, 7300.0).unwrap();
/// assert_eq!(r.ratios().gamma, vec![20, 15, 12]);
/// let b = [3050.0 % 2438.0, 2950.0 % 1829.0, 3000.0 % 1463.0]; // errors ±50 m
/// let res = r.resolve(&Observation { residues_m: &b, sigmas_m: None, prior: None }).unwrap();
/// assert_eq!(res.status, Status::Fixed);
/// assert_eq!(res.n(), &[1, 1, 2]);
/// assert!((res.range_m - 3000.0).abs() < 50.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct CrtResolver {
    l: [f64; MAX_FREQS],
    len: usize,
    ratios: Ratios,
    gamma: [i64; MAX_FREQS],
    reference: usize,
    /// 1/(M·g_j) per j (unused for the reference).
    inv_step: [f64; MAX_FREQS],
    /// g_j = gcd(Γ_r, Γ_j).
    g: [i64; MAX_FREQS],
    /// Modulus Γ_j/g_j of the congruence from j, and (Γ_r/g_j)⁻¹ modulo it.
    modulus: [i64; MAX_FREQS],
    inverse: [i64; MAX_FREQS],
    /// Period of n_r: lcm(Γ)/Γ_r.
    period: i64,
    /// τ − μ, m.
    tau_eff_m: f64,
    /// The range bound D̃, m: a decision whose range lies outside [0, D̃] is not `fixed`.
    max_range_m: f64,
    /// Combined table: index Σ_j a_j·stride_j → n_r, or −1 when inconsistent. Empty when
    /// too large (then the congruences are merged arithmetically).
    table: Vec<i64>,
    stride: [i64; MAX_FREQS],
    /// Per j ≠ r: the smallest possible q_j and, from `qtab_start[j]` on, one entry per
    /// q_j ∈ [q_min, q_max]: its residue class a_j·stride_j (in `qa`) and, for each
    /// n_r ∈ [0, period), n_j = (n_r·Γ_r − q_j·g_j)/Γ_j (in `nj`, period entries per q).
    q_min: [i64; MAX_FREQS],
    q_count: [i64; MAX_FREQS],
    qtab_start: [usize; MAX_FREQS],
    qa: Vec<i64>,
    nj: Vec<i64>,
    /// 1/len, for the unweighted mean.
    inv_len: f64,
    /// The indices j ≠ r, in order (the first len − 1 are meaningful).
    others: [usize; MAX_FREQS],
    /// The cell table of the two- and three-frequency route ([`Self::resolve_fixed`]):
    /// one cell per combination of q_j (j ≠ r, in order; index Σ offset_j·cell_stride_j),
    /// holding n_i·L_i and n_i for every i (NaN products: inconsistent congruences).
    /// Empty when that route does not apply.
    cells: Vec<Cell>,
    cell_stride: [usize; MAX_FREQS],
}

/// One cell of [`CrtResolver`]'s two- and three-frequency table: the decision for one
/// combination of the rounded differences q_j, with the products n_i·L_i precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cell {
    nl: [f64; 3],
    n: [i64; 3],
}

/// The answer of [`CrtResolver::resolve_fixed`] for N frequencies: the range (the
/// unweighted mean of the per-frequency reconstructions), the integers and the margin
/// (m; the decision lay inside the guaranteed region, status `fixed`, when it is > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrtFix<const N: usize> {
    /// D̂ = mean of n_i·L_i + B_i, m.
    pub range_m: f64,
    /// The integers n_i.
    pub n: [i64; N],
    /// τ_eff − (max D̂_i − min D̂_i)/2, m.
    pub margin: f64,
    /// Whether D̂ lies in [0, D̃].
    pub in_bound: bool,
}

impl<const N: usize> CrtFix<N> {
    /// Whether the decision lay inside the guaranteed region (status `fixed`): a positive
    /// margin and a range in [0, D̃].
    #[inline]
    pub fn inside(&self) -> bool {
        self.margin > 0.0 && self.in_bound
    }
}

impl CrtResolver {
    /// A resolver for half-wavelengths `l_m` with ratios found from the values (see
    /// [`Ratios::find`]) covering the range bound `max_range_m`.
    ///
    /// Construction rules (errors that name the numbers): the bound lies below the
    /// unambiguous range of the half-wavelengths ([`super::first_alias`]: equal or
    /// near-equal moduli, or a bound past their lcm, are refused), and integer ratios
    /// whose lcm·M exceeds the bound exist ([`Ratios::find`]).
    pub fn new(l_m: &[f64], max_range_m: f64) -> Result<Self, AmbiguityError> {
        check_half_wavelengths(l_m, Param::HalfWavelengths)?;
        check_max_range(max_range_m)?;
        check_unambiguous(l_m, max_range_m)?;
        let ratios = Ratios::find(l_m, max_range_m)?;
        Self::with_ratios(l_m, ratios, max_range_m)
    }

    /// A resolver with the ratios given, for ranges up to `max_range_m`: the rules of
    /// [`Self::new`], with the given ratios' lcm·M in place of the found ones'.
    pub fn with_ratios(
        l_m: &[f64],
        ratios: Ratios,
        max_range_m: f64,
    ) -> Result<Self, AmbiguityError> {
        check_half_wavelengths(l_m, Param::HalfWavelengths)?;
        check_max_range(max_range_m)?;
        check_unambiguous(l_m, max_range_m)?;
        if ratios.lcm_m <= max_range_m {
            return Err(AmbiguityError::InvalidParameter {
                param: Param::Ratios,
                reason: format!(
                    "the ratios {:?} (step {:.3} m) have the unambiguous range lcm·M = {:.1} m, \
                     not above the range bound max_range_m = {max_range_m} m",
                    ratios.gamma, ratios.step_m, ratios.lcm_m
                ),
            });
        }
        if ratios.gamma.len() != l_m.len() {
            return Err(AmbiguityError::InvalidParameter {
                param: Param::Ratios,
                reason: format!(
                    "{} ratios for {} half-wavelengths",
                    ratios.gamma.len(),
                    l_m.len()
                ),
            });
        }
        let ratios = ratios.for_bound(l_m, max_range_m);
        let len = l_m.len();
        let mut l = [0.0; MAX_FREQS];
        l[..len].copy_from_slice(l_m);
        let mut gamma = [0i64; MAX_FREQS];
        gamma[..len].copy_from_slice(&ratios.gamma);
        let (reference, _) = best_reference(&ratios.gamma);
        let gr = gamma[reference];
        let (mut inv_step, mut g, mut modulus, mut inverse) = (
            [0.0; MAX_FREQS],
            [1i64; MAX_FREQS],
            [1i64; MAX_FREQS],
            [0i64; MAX_FREQS],
        );
        let mut period = 1i64;
        let mut size = 1usize;
        let mut stride = [0i64; MAX_FREQS];
        for j in 0..len {
            if j == reference {
                continue;
            }
            g[j] = gcd(gr, gamma[j]);
            inv_step[j] = 1.0 / (ratios.step_m * g[j] as f64);
            modulus[j] = gamma[j] / g[j];
            inverse[j] = mod_inv(gr / g[j], modulus[j]);
            period = period / gcd(period, modulus[j]) * modulus[j];
            stride[j] = size as i64;
            size = size.saturating_mul(modulus[j] as usize);
        }
        let mut r = Self {
            l,
            len,
            tau_eff_m: ratios.tau_m - ratios.mismatch_m,
            max_range_m,
            ratios,
            gamma,
            reference,
            inv_step,
            g,
            modulus,
            inverse,
            period,
            table: Vec::new(),
            stride,
            q_min: [0; MAX_FREQS],
            q_count: [0; MAX_FREQS],
            qtab_start: [0; MAX_FREQS],
            qa: Vec::new(),
            nj: Vec::new(),
            inv_len: 1.0 / len as f64,
            others: [0; MAX_FREQS],
            cells: Vec::new(),
            cell_stride: [0; MAX_FREQS],
        };
        for (p, j) in (0..len).filter(|&j| j != reference).enumerate() {
            r.others[p] = j;
        }
        r.build_q_tables();
        if size <= MAX_TABLE {
            r.build_combination_table(size);
        }
        r.build_cells();
        Ok(r)
    }

    /// Fill the lookup tables of q_j (bounded: residues lie in [0, L)): per j ≠ r the
    /// range of q_j, and, when q range × period fits [`MAX_TABLE`], the congruence term
    /// a_j·stride_j of each q_j and n_j for each (q_j, n_r).
    fn build_q_tables(&mut self) {
        let (len, reference) = (self.len, self.reference);
        let gr = self.gamma[reference];
        let mut total = 0usize;
        for j in 0..len {
            if j == reference {
                continue;
            }
            let lo = (-self.l[reference] * self.inv_step[j] + 0.5).floor() as i64 - 1;
            let hi = (self.l[j] * self.inv_step[j] + 0.5).floor() as i64 + 1;
            self.q_min[j] = lo;
            self.q_count[j] = hi - lo + 1;
            self.qtab_start[j] = total;
            total += (hi - lo + 1) as usize;
        }
        let period = self.period;
        if total.saturating_mul(period as usize) > MAX_TABLE {
            return;
        }
        let mut qa = Vec::with_capacity(total);
        let mut nj = Vec::with_capacity(total * period as usize);
        for j in 0..len {
            if j == reference {
                continue;
            }
            let (modulus, g, gamma) = (self.modulus[j], self.g[j], self.gamma[j]);
            for q in self.q_min[j]..self.q_min[j] + self.q_count[j] {
                let a = (q.rem_euclid(modulus) * self.inverse[j]) % modulus;
                qa.push(a * self.stride[j]);
                for n_r in 0..period {
                    nj.push((n_r * gr - q * g).div_euclid(gamma));
                }
            }
        }
        self.qa = qa;
        self.nj = nj;
    }

    /// Fill the combination table of `size` entries: n_r (−1: inconsistent) for every
    /// tuple of congruence residues a_j, j ≠ r, by [`Self::combine`].
    // (a and modulus are parallel arrays, indexed together)
    #[allow(clippy::needless_range_loop)]
    fn build_combination_table(&mut self, size: usize) {
        let mut table = vec![-1i64; size];
        let mut a = [0i64; MAX_FREQS];
        for (idx, slot) in table.iter_mut().enumerate() {
            let mut rest = idx as i64;
            for j in 0..self.len {
                if j != self.reference {
                    a[j] = rest % self.modulus[j];
                    rest /= self.modulus[j];
                }
            }
            if let Some(n) = self.combine(&a) {
                *slot = n;
            }
        }
        self.table = table;
    }

    /// Fill [`Self::cells`] from the congruence tables (two or three frequencies, tables
    /// present, at most [`MAX_TABLE`] cells): each cell is what the table route decides
    /// for its q_j, with n_i·L_i computed as that route computes it.
    fn build_cells(&mut self) {
        let k = self.len - 1;
        if !(1..=2).contains(&k) || self.table.is_empty() || self.qa.is_empty() {
            return;
        }
        let oth = self.others;
        let mut count = 1usize;
        for &j in oth[..k].iter().rev() {
            self.cell_stride[j] = count;
            count = count.saturating_mul(self.q_count[j] as usize);
        }
        if count > MAX_TABLE {
            return;
        }
        let p = self.period as usize;
        let mut cells = Vec::with_capacity(count);
        for c in 0..count {
            let mut slot = [0usize; MAX_FREQS];
            let mut idx = 0i64;
            for &j in &oth[..k] {
                let off = (c / self.cell_stride[j]) % self.q_count[j] as usize;
                slot[j] = self.qtab_start[j] + off;
                idx += self.qa[slot[j]];
            }
            let n_r = self.table[idx as usize];
            let mut cell = Cell {
                nl: [f64::NAN; 3],
                n: [0; 3],
            };
            if n_r >= 0 {
                for (i, &si) in slot.iter().enumerate().take(self.len) {
                    let n = if i == self.reference {
                        n_r
                    } else {
                        self.nj[si * p + n_r as usize]
                    };
                    cell.n[i] = n;
                    cell.nl[i] = n as f64 * self.l[i];
                }
            }
            cells.push(cell);
        }
        self.cells = cells;
    }

    /// The ratios in use.
    pub fn ratios(&self) -> &Ratios {
        &self.ratios
    }

    /// The guaranteed bound on every residue error, τ − μ, m.
    pub fn guaranteed_bound_m(&self) -> f64 {
        self.tau_eff_m
    }

    /// The index of the reference frequency.
    pub fn reference(&self) -> usize {
        self.reference
    }

    /// n_r from the residue classes a_j (mod Γ_j/g_j), arithmetically.
    fn combine(&self, a: &[i64; MAX_FREQS]) -> Option<i64> {
        let (mut x, mut m) = (0i64, 1i64);
        for (j, (&aj, &mj)) in a.iter().zip(&self.modulus).enumerate().take(self.len) {
            if j != self.reference {
                (x, m) = merge(x, m, aj, mj)?;
            }
        }
        Some(x)
    }

    /// Resolve, returning also whether the decision lay inside the guaranteed region.
    pub fn resolve_detailed(
        &self,
        obs: &Observation<'_>,
    ) -> Result<(Resolution, bool), AmbiguityError> {
        let l = &self.l[..self.len];
        let b = obs.residues_m;
        // The common case (residues only, all in [0, L)) is checked inline; anything else
        // goes through the full check with its error messages.
        let plain = obs.sigmas_m.is_none()
            && obs.prior.is_none()
            && b.len() == self.len
            && b.iter().zip(l).all(|(&x, &li)| x >= 0.0 && x < li);
        if !plain {
            check_observation(l, obs, false)?;
        }
        Ok(self.resolve_residues(b, obs.sigmas_m))
    }

    /// [`Self::resolve_detailed`] without input checks and without allocation: the
    /// residues `b` (one per frequency, in [0, L_i)) and optional sigmas. Two and three
    /// frequencies on the table path take a fixed-size, division-free route. The caller
    /// guarantees the input; otherwise the answer is unspecified (`failed` when the
    /// lengths are wrong), but there is no panic.
    #[inline]
    pub fn resolve_residues(&self, b: &[f64], sigmas: Option<&[f64]>) -> (Resolution, bool) {
        let failed = (
            Resolution {
                range_m: f64::NAN,
                n: [0; MAX_FREQS],
                n_len: 0,
                status: Status::Failed,
                margin: f64::NAN,
            },
            false,
        );
        if b.len() != self.len || sigmas.is_some_and(|s| s.len() != self.len) {
            return failed;
        }
        if sigmas.is_none() && !self.cells.is_empty() {
            let fix = match self.len {
                2 => <[f64; 2]>::try_from(b)
                    .ok()
                    .map(|bb| self.resolve_fixed(&bb).map(|f| Self::widen(&f))),
                3 => <[f64; 3]>::try_from(b)
                    .ok()
                    .map(|bb| self.resolve_fixed(&bb).map(|f| Self::widen(&f))),
                _ => None,
            };
            if let Some(fix) = fix {
                return fix.unwrap_or(failed);
            }
        }
        self.general(b, sigmas).unwrap_or(failed)
    }

    /// A fixed-size answer as a [`Resolution`] and the inside flag.
    #[inline(always)]
    fn widen<const N: usize>(f: &CrtFix<N>) -> (Resolution, bool) {
        let mut n = [0i64; MAX_FREQS];
        n[..N].copy_from_slice(&f.n);
        let inside = f.inside();
        (
            Resolution {
                range_m: f.range_m,
                n,
                n_len: N,
                status: if inside {
                    Status::Fixed
                } else {
                    Status::Failed
                },
                margin: f.margin,
            },
            inside,
        )
    }

    /// The two- and three-frequency route, unweighted mean, without input checks: one
    /// subtract-multiply and its rounding per q_j (j ≠ r, ties to even, read from the bit
    /// pattern: no float→int conversion), one load of the precomputed cell (n_i and
    /// n_i·L_i), the N reconstructions D̂_i = n_i·L_i + B_i, their mean and spread —
    /// bit for bit the general route's answer. No integer division, no libm call.
    ///
    /// The caller guarantees residues in [0, L_i). `None`: inconsistent congruences
    /// (status `failed`, no n), or this route does not apply (N is not the resolver's
    /// number of frequencies, N > 3, or the tables were too large to build).
    #[inline]
    pub fn resolve_fixed<const N: usize>(&self, b: &[f64; N]) -> Option<CrtFix<N>> {
        if N != self.len || N > 3 || self.cells.is_empty() {
            return None;
        }
        let br = b[self.reference];
        let mut cell = 0usize;
        for (k, &j) in self.others[..N - 1].iter().enumerate() {
            // q_j − q_min,j: |q_j| ≤ L/(M·g) + 1 is small (the table exists), far below 2⁵¹
            let off = rint_to_int((b[j] - br) * self.inv_step[j]).wrapping_sub(self.q_min[j]);
            let count = self.q_count[j] as u64;
            if off as u64 >= count {
                return None; // cannot happen for residues in [0, L)
            }
            // Horner over the others: Σ offset_j·cell_stride_j
            cell = if k == 0 {
                off as usize
            } else {
                cell * count as usize + off as usize
            };
        }
        let c = self.cells.get(cell)?;
        let mut d = [0.0; N];
        let mut n = [0i64; N];
        for i in 0..N {
            d[i] = c.nl[i] + b[i];
            n[i] = c.n[i];
        }
        // the general route's sums and extremes (which start from 0 and ±∞: the same
        // values: d[0] = n·L + B is never −0)
        let (mut lo, mut hi, mut d_hat) = (d[0], d[0], d[0]);
        for &di in &d[1..] {
            lo = lesser(lo, di);
            hi = greater(hi, di);
            d_hat += di;
        }
        if d_hat.is_nan() {
            return None; // an inconsistent cell
        }
        let range_m = d_hat * self.inv_len;
        Some(CrtFix {
            range_m,
            n,
            margin: self.tau_eff_m - 0.5 * (hi - lo),
            in_bound: range_m >= 0.0 && range_m <= self.max_range_m,
        })
    }

    /// Any number of frequencies, weighted or not (table or arithmetic merging).
    /// None: failed.
    fn general(&self, b: &[f64], sigmas: Option<&[f64]>) -> Option<(Resolution, bool)> {
        let l = &self.l[..self.len];
        let r = self.reference;
        let mut q = [0i64; MAX_FREQS];
        let mut n = [0i64; MAX_FREQS];
        let fast = !self.table.is_empty() && !self.qa.is_empty();
        if fast {
            // Table path: no integer division at run time.
            let mut slot = [0usize; MAX_FREQS];
            let mut idx = 0i64;
            for j in 0..self.len {
                if j == r {
                    continue;
                }
                let qj = rint_small((b[j] - b[r]) * self.inv_step[j]) as i64;
                let off = qj - self.q_min[j];
                if off < 0 || off >= self.q_count[j] {
                    return None; // cannot happen for residues in [0, L)
                }
                slot[j] = self.qtab_start[j] + off as usize;
                idx += self.qa[slot[j]];
            }
            let n_r = self.table.get(idx as usize).copied().filter(|&v| v >= 0)?;
            let p = self.period as usize;
            for j in 0..self.len {
                n[j] = if j == r {
                    n_r
                } else {
                    self.nj[slot[j] * p + n_r as usize]
                };
            }
        } else {
            let mut a = [0i64; MAX_FREQS];
            for j in 0..self.len {
                if j == r {
                    continue;
                }
                q[j] = rint_small((b[j] - b[r]) * self.inv_step[j]) as i64;
                a[j] = (q[j].rem_euclid(self.modulus[j]) * self.inverse[j]) % self.modulus[j];
            }
            let n_r = self.combine(&a)?;
            for j in 0..self.len {
                n[j] = if j == r {
                    n_r
                } else {
                    (n_r * self.gamma[r] - q[j] * self.g[j]) / self.gamma[j]
                };
            }
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut d_hat = 0.0;
        match sigmas {
            None => {
                for j in 0..self.len {
                    let d = n[j] as f64 * l[j] + b[j];
                    lo = lesser(lo, d);
                    hi = greater(hi, d);
                    d_hat += d;
                }
                d_hat *= self.inv_len;
            }
            Some(s) => {
                let (mut sw, mut swd) = (0.0, 0.0);
                for j in 0..self.len {
                    let d = n[j] as f64 * l[j] + b[j];
                    lo = lesser(lo, d);
                    hi = greater(hi, d);
                    let w = 1.0 / (s[j] * s[j]);
                    sw += w;
                    swd += w * d;
                }
                d_hat = swd / sw;
            }
        }
        let margin = self.tau_eff_m - 0.5 * (hi - lo);
        let inside = margin > 0.0 && d_hat >= 0.0 && d_hat <= self.max_range_m;
        Some((
            Resolution {
                range_m: d_hat,
                n,
                n_len: self.len,
                status: if inside {
                    Status::Fixed
                } else {
                    Status::Failed
                },
                margin,
            },
            inside,
        ))
    }
}

impl Resolver for CrtResolver {
    fn half_wavelengths_m(&self) -> &[f64] {
        &self.l[..self.len]
    }

    fn resolve(&self, obs: &Observation<'_>) -> Result<Resolution, AmbiguityError> {
        self.resolve_detailed(obs).map(|r| r.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// The fixed-size route (two and three frequencies) gives bit for bit the general
    /// route's answer, on noisy residues over the whole range, for the printed, the
    /// exact-c and exact-ratio moduli.
    #[test]
    fn fixed_route_equals_the_general_route() {
        let c = radnav_core::SPEED_OF_LIGHT_MPS;
        let exact = [c / 123_040.0, c / 164_060.0, c / 205_000.0];
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0xC27);
        let sets: Vec<Vec<f64>> = vec![
            vec![2438.0, 1829.0, 1463.0],
            vec![2438.0, 1829.0],
            vec![1829.0, 1463.0],
            vec![1463.0, 2438.0],
            exact.to_vec(),
            exact[..2].to_vec(),
            vec![500.0, 400.0],
            vec![700.0, 500.0, 300.0],
        ];
        let mut fixed_used = 0;
        for l in &sets {
            // (500, 400) repeats at 2000 m: its bound lies below that
            let bound = if l.len() == 2 && l[0] == 500.0 {
                1999.0
            } else {
                7300.0
            };
            let r = CrtResolver::new(l, bound).unwrap();
            for _ in 0..20_000 {
                let d: f64 = rng.random_range(0.0..bound);
                let s = rng.random_range(0.0..0.05) * d;
                let b: Vec<f64> = l
                    .iter()
                    .map(|&li| {
                        let e: f64 = s * (rng.random::<f64>() - 0.5) * 3.4;
                        (d + e).rem_euclid(li).min(li * (1.0 - f64::EPSILON))
                    })
                    .collect();
                let got = r.resolve_residues(&b, None);
                let want = r.general(&b, None);
                match want {
                    Some(w) => {
                        assert_eq!(got.0.status, w.0.status, "{l:?} {b:?}");
                        assert_eq!(got.0.n(), w.0.n(), "{l:?} {b:?}");
                        assert_eq!(got.0.range_m.to_bits(), w.0.range_m.to_bits());
                        assert_eq!(got.0.margin.to_bits(), w.0.margin.to_bits());
                        assert_eq!(got.1, w.1);
                    }
                    None => assert_eq!(got.0.n_len, 0, "{l:?} {b:?}"),
                }
                // and the checked API agrees
                let api = r.resolve(&obs(&b)).unwrap();
                assert_eq!(api.n(), got.0.n());
                // and so does the fixed-size answer itself (None = no n)
                let fix = match b.len() {
                    2 => r
                        .resolve_fixed(&[b[0], b[1]])
                        .map(|f| CrtResolver::widen(&f)),
                    3 => r
                        .resolve_fixed(&[b[0], b[1], b[2]])
                        .map(|f| CrtResolver::widen(&f)),
                    _ => None,
                };
                if b.len() <= 3 {
                    match fix {
                        Some(f) => {
                            assert_eq!(f.0.n(), got.0.n(), "{l:?} {b:?}");
                            assert_eq!(f.0.range_m.to_bits(), got.0.range_m.to_bits());
                            assert_eq!(f.0.margin.to_bits(), got.0.margin.to_bits());
                            assert_eq!(f.1, got.1);
                        }
                        None => assert_eq!(got.0.n_len, 0, "{l:?} {b:?}"),
                    }
                }
                fixed_used += usize::from(!r.table.is_empty() && l.len() <= 3);
            }
        }
        assert!(fixed_used > 100_000);
        // wrong lengths: failed, no panic
        let r = CrtResolver::new(&[2438.0, 1829.0], 7300.0).unwrap();
        assert_eq!(r.resolve_fixed(&[1.0, 2.0, 3.0]), None);
        assert_eq!(r.resolve_fixed(&[1.0]), None);
        assert!(r.resolve_fixed(&[1.0, 2.0]).is_some());
        assert_eq!(r.resolve_residues(&[1.0], None).0.status, Status::Failed);
        assert_eq!(
            r.resolve_residues(&[1.0, 2.0], Some(&[1.0])).0.status,
            Status::Failed
        );
    }

    fn obs(b: &[f64]) -> Observation<'_> {
        Observation {
            residues_m: b,
            sigmas_m: None,
            prior: None,
        }
    }

    #[test]
    fn finds_the_seed_ratios() {
        let c = radnav_core::SPEED_OF_LIGHT_MPS;
        let exact = [c / 123_040.0, c / 164_060.0, c / 205_000.0];
        for (l, gamma) in [
            (vec![2438.0, 1829.0, 1463.0], vec![20, 15, 12]),
            (exact.to_vec(), vec![20, 15, 12]),
            (vec![2438.0, 1829.0], vec![4, 3]),
            (vec![1829.0, 1463.0], vec![5, 4]),
            (vec![1463.0, 2438.0], vec![3, 5]),
            (vec![700.0, 500.0, 300.0], vec![7, 5, 3]),
            (exact[..2].to_vec(), vec![4, 3]),
        ] {
            let r = Ratios::find(&l, 7300.0).unwrap();
            assert_eq!(r.gamma, gamma, "{l:?}");
            assert!(r.mismatch_m < 2.0, "{l:?}: {r:?}");
        }
        // exact ratios whose lcm (2000 m) lies below D̃: no ratios, an error that says so
        let e = Ratios::find(&[500.0, 400.0], 7300.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("2000.0 m") && e.contains("7300"), "{e}");
        assert_eq!(
            Ratios::find(&[500.0, 400.0], 1999.0).unwrap().gamma,
            vec![5, 4]
        );
        let r = Ratios::find(&[2438.0, 1829.0, 1463.0], 7300.0).unwrap();
        assert!((r.tau_m - 121.9).abs() < 0.1, "{r:?}");
        let r = Ratios::find(&[2438.0, 1829.0], 7300.0).unwrap();
        assert!((r.tau_m - 609.6 / 4.0).abs() < 0.1, "{r:?}");
    }

    /// Exact-ratio moduli, errors uniformly inside the bound, ranges (with their errors)
    /// inside [0, D̃]: every n exact and the range within max|ε|.
    #[test]
    fn exact_inside_the_bound() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        for (gamma, m) in [
            (vec![20i64, 15, 12], 121.9),
            (vec![4, 3], 609.5),
            (vec![5, 4], 365.8),
            (vec![3, 5], 487.6),
            (vec![7, 5, 3], 100.0),
            (vec![6, 10, 15], 50.0),
            (vec![2, 3, 5, 7], 30.0),
        ] {
            let l: Vec<f64> = gamma.iter().map(|&g| g as f64 * m).collect();
            let lcm = Ratios::from_gamma(&l, &gamma).unwrap().lcm_m;
            let res = CrtResolver::new(&l, lcm * 0.999).unwrap();
            assert_eq!(res.ratios().gamma, gamma);
            let tau = res.guaranteed_bound_m();
            assert!(tau > 0.0);
            for _ in 0..20_000 {
                let d: f64 = rng.random_range(tau..lcm * 0.999 - tau);
                let eps: Vec<f64> = (0..l.len())
                    .map(|_| rng.random_range(-0.999..0.999) * tau)
                    .collect();
                let b: Vec<f64> = l
                    .iter()
                    .zip(&eps)
                    .map(|(li, e)| (d + e).rem_euclid(*li))
                    .collect();
                if b.iter().zip(&l).any(|(x, li)| x >= li) {
                    continue;
                }
                let (r, inside) = res.resolve_detailed(&obs(&b)).unwrap();
                assert!(inside, "Γ={gamma:?} D={d} ε={eps:?}: {r:?}");
                assert_eq!(r.status, Status::Fixed);
                // modulo the lcm
                let mut err = (r.range_m - d).rem_euclid(lcm);
                if err > lcm / 2.0 {
                    err -= lcm;
                }
                let emax = eps.iter().fold(0.0f64, |a, e| a.max(e.abs()));
                assert!(
                    err.abs() <= emax + 1e-6,
                    "Γ={gamma:?} D={d} ε={eps:?}: {r:?}"
                );
                for (i, li) in l.iter().enumerate() {
                    let want = ((d + eps[i]) / li).floor() as i64;
                    let per = (lcm / li).round() as i64;
                    assert_eq!(
                        (r.n()[i] - want).rem_euclid(per),
                        0,
                        "Γ={gamma:?} D={d} i={i}"
                    );
                }
            }
        }
    }

    /// The seed's printed values: exact inside τ − μ, for every range below D̃.
    #[test]
    fn printed_values_inside_the_shrunk_bound() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
        for l in [
            vec![2438.0, 1829.0, 1463.0],
            vec![2438.0, 1829.0],
            vec![1829.0, 1463.0],
        ] {
            let res = CrtResolver::new(&l, 7300.0).unwrap();
            let tau = res.guaranteed_bound_m();
            for _ in 0..20_000 {
                let d: f64 = rng.random_range(0.0..7300.0 - tau);
                let eps: Vec<f64> = (0..l.len())
                    .map(|_| rng.random_range(-0.999..0.999) * tau)
                    .collect();
                let b: Vec<f64> = l
                    .iter()
                    .zip(&eps)
                    .map(|(li, e)| (d + e).rem_euclid(*li))
                    .collect();
                if b.iter().zip(&l).any(|(x, li)| x >= li)
                    || d + eps.iter().cloned().fold(f64::INFINITY, f64::min) < 0.0
                {
                    continue;
                }
                let r = res.resolve(&obs(&b)).unwrap();
                assert_eq!(r.status, Status::Fixed, "L={l:?} D={d} ε={eps:?}: {r:?}");
                for (i, li) in l.iter().enumerate() {
                    assert_eq!(
                        r.n()[i],
                        ((d + eps[i]) / li).floor() as i64,
                        "L={l:?} D={d}"
                    );
                }
            }
        }
    }

    #[test]
    fn noise_free_every_range_below_the_bound() {
        for l in [
            vec![2438.0, 1829.0, 1463.0],
            vec![2438.0, 1829.0],
            vec![1463.0, 2438.0],
        ] {
            let res = CrtResolver::new(&l, 7300.0).unwrap();
            let mut d = 0.0;
            while d < 7300.0 {
                let b: Vec<f64> = l.iter().map(|x| d % x).collect();
                let r = res.resolve(&obs(&b)).unwrap();
                assert_eq!(r.status, Status::Fixed);
                assert!((r.range_m - d).abs() < 1e-9, "L={l:?} D={d}: {r:?}");
                d += 0.7;
            }
        }
    }

    #[test]
    fn outside_is_flagged() {
        let l = [2438.0, 1829.0, 1463.0];
        let res = CrtResolver::new(&l, 7300.0).unwrap();
        // 3000 m with errors +300 / −300 / 0: far outside τ = 121.9 m.
        let b = [3300.0 % 2438.0, 2700.0 % 1829.0, 3000.0 % 1463.0];
        let r = res.resolve(&obs(&b)).unwrap();
        assert_eq!(r.status, Status::Failed);
        assert!(r.margin.is_nan() || r.margin <= 0.0);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(CrtResolver::new(&[2438.0], 7300.0).is_err());
        assert!(CrtResolver::new(&[2438.0, 0.0], 7300.0).is_err());
        assert!(CrtResolver::new(&[2438.0, 1829.0], f64::NAN).is_err());
        // π-ish ratio: no small-integer ratio with a useful bound.
        assert!(CrtResolver::new(&[1000.0, 1000.0 / std::f64::consts::PI], 7300.0).is_err());
        assert!(Ratios::from_gamma(&[2.0, 4.0], &[1, 2, 3]).is_err());
        assert!(Ratios::from_gamma(&[2.0, 4.0], &[2, 4]).is_err());
        let res = CrtResolver::new(&[2438.0, 1829.0], 7300.0).unwrap();
        assert!(res.resolve(&obs(&[2438.0, 1.0])).is_err());
        assert!(res.resolve(&obs(&[f64::NAN, 1.0])).is_err());
    }
}

#[cfg(test)]
mod path_tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// The table path and the arithmetic path decide identically, inside and outside
    /// the bound.
    #[test]
    fn table_and_arithmetic_paths_agree() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
        for l in [
            vec![2438.0, 1829.0, 1463.0],
            vec![2438.0, 1829.0],
            vec![700.0, 500.0, 300.0],
        ] {
            let fast = CrtResolver::new(&l, 7300.0f64.min(l[0] * 10.0)).unwrap();
            assert!(!fast.table.is_empty() && !fast.qa.is_empty());
            let mut slow = fast.clone();
            slow.table.clear();
            for _ in 0..50_000 {
                let b: Vec<f64> = l.iter().map(|x| rng.random_range(0.0..*x)).collect();
                let o = Observation {
                    residues_m: &b,
                    sigmas_m: None,
                    prior: None,
                };
                let (a, c) = (fast.resolve(&o).unwrap(), slow.resolve(&o).unwrap());
                assert_eq!(a.n(), c.n(), "L={l:?} B={b:?}");
                assert_eq!(a.status, c.status);
                assert!(
                    a.range_m.to_bits() == c.range_m.to_bits()
                        || (a.range_m.is_nan() && c.range_m.is_nan())
                );
            }
        }
    }
}
