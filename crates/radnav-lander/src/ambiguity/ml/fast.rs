//! The `ml` fast path (sigmas given, no prior, 2 to [`FAST_MAX_FREQS`] frequencies): the
//! walk vectors that decide an epoch, found from an anchor through a sorted table of
//! integer differences instead of walking (module docs of [`super`]), ranked and tested by
//! the walk's own [`MlResolver::conclude`].

use super::cost::{Cand, Given, Model};
use super::walk::rank;
use super::{MlResolution, MlResolver, MAX_ML_SIGMA_M, MIN_ML_SIGMA_M, NEAR_CAP};
use crate::ambiguity::{Observation, Resolution, Status, MAX_FREQS};
use crate::fastmath::{rint_small, rint_to_int};
use std::sync::{Arc, Mutex, OnceLock};

/// Frequencies up to which the fast path's difference table is built.
pub(super) const FAST_MAX_FREQS: usize = 4;
/// The largest difference table the fast path builds (entries).
const FAST_MAX_ENTRIES: usize = 1 << 18;
/// Distinct (L, D̃) whose fast-path tables are kept for the process.
const FAST_CACHE: usize = 64;
/// Cells of the anchor's pair table.
const PAIR_CELLS: usize = 1024;
/// Width of the fast path's anchor-mean buckets, m.
const BUCKET_M: f64 = 128.0;
/// Entries kept per bucket (a search that needs more goes to the walk).
const BUCKET_CAP: usize = 192;
/// Walk vectors the fast path evaluates before it hands the epoch to the walk.
const FAST_CAP: usize = 6;

/// One integer difference Δ (anchor → candidate) of the fast path's table.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DiffEntry {
    /// ‖P(Δ∘L)‖, m: the spread of Δ_i·L_i about their mean (P projects out (1, …, 1)).
    norm: f64,
    /// mean_i Δ_i·L_i, m.
    mean: f64,
    d: [i8; FAST_MAX_FREQS],
}

/// Tables of the fast path, built once per resolver (they depend on L and D̃ only).
///
/// **Anchor.** The pair (n_1, n_2) whose n_1·L_1 − n_2·L_2 is nearest to B_2 − B_1 (a
/// sorted table, binary search), the other n_i rounded at the pair's mean range. It
/// only has to be a lattice vector of small unconstrained cost; it need not be a walk
/// vector nor the best.
///
/// **Differences.** Every Δ that can separate the anchor from a walk vector, sorted by
/// ‖P(Δ∘L)‖. For the unconstrained cost c_u(n) = min over D ∈ ℝ of Σ w_i (y_i − D)²
/// (a squared seminorm of y, prior left out) the triangle inequality gives
/// √c(a + Δ) ≥ √c_u(a + Δ) ≥ √w_min·‖P(Δ∘L)‖ − √c_u(a), so once
/// ‖P(Δ∘L)‖ > (√T + √c_u(a))·σ_max no later entry can cost less than T (clipping D to
/// [0, D̃] and the prior term only add to c).
#[derive(Clone, PartialEq)]
pub(super) struct FastTable {
    /// n_1·L_1 − n_2·L_2, ascending, padded with +∞ to a power of two (≥ one pad).
    pair_v: Vec<f64>,
    pair_n: Vec<[i64; 2]>,
    /// The pair nearest to the centre of each of PAIR_CELLS cells of x = B_2 − B_1 over
    /// [−L_1, L_2] (within a cell width of the nearest one for every x in the cell). The
    /// span is that of x for residues in [0, L): with L_1 > L_2 a span of [−L_2, L_1]
    /// would give the x below −L_2 cell 0's pair, up to 609 m off for the seed's triple
    /// against the 309 m the difference table allows for.
    pair_lut: Vec<u16>,
    /// −L_1 and PAIR_CELLS/(L_1 + L_2).
    pair_x0: f64,
    pair_scale: f64,
    /// Walk vector means lie in [−reach_lo, walk_hi + reach_hi], m.
    reach_lo: f64,
    reach_hi: f64,
    /// G: the anchor pair's |n_1·L_1 − n_2·L_2 − x| is at most this for every x in
    /// [−L_1, L_2] (the table's radii allow for G/2 on each of the pair's components).
    pub(super) pair_g: f64,
    /// Box the anchor always lies in (component bounds, inclusive).
    a_lo: [i64; FAST_MAX_FREQS],
    a_hi: [i64; FAST_MAX_FREQS],
    /// 1/L_i.
    inv_l: [f64; FAST_MAX_FREQS],
    /// Start of the anchor-mean buckets, m.
    y0: f64,
    /// Per bucket: (first entry, entry count, whether all qualifying entries fit).
    bucket: Vec<(u32, u32, bool)>,
    /// The buckets' entries, each bucket's in order of norm.
    entries: Vec<DiffEntry>,
}

impl std::fmt::Debug for FastTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "FastTable {{ pairs: {}, buckets: {}, entries: {} }}",
            self.pair_n.len(),
            self.bucket.len(),
            self.entries.len()
        )
    }
}

/// ⌊x⌋ for |x| < 2^51 without a library call or a saturating float→int conversion
/// (baseline x86-64 has no `roundsd`): rint by the 2⁵²+2⁵¹ bit pattern, minus one when
/// it rounded up. (Outside that range: some integer, no panic; the callers' arguments are
/// bounded by the residues' [0, L) and D̃.)
#[inline(always)]
fn floor_i64(x: f64) -> i64 {
    let k = rint_to_int(x);
    k - i64::from(rint_small(x) > x)
}

/// The largest walk reach w ≤ `w_max` for which the walk visits at most NEAR_CAP vectors
/// whatever the residues: it visits 1 + Σ_i #{m ≥ 0 : B_i + (m + ½)·L_i < w} ≤ 1 +
/// Σ_i max(⌈w/L_i − ½⌉, 0) of them (B_i ≥ 0), plus at most one per frequency for its
/// incremental breakpoints' rounding. (Bisection on that monotone bound; 0 when even
/// w = 0 exceeds it.)
pub(super) fn walk_free_reach(l: &[f64], w_max: f64) -> f64 {
    let bound = |w: f64| {
        1 + l.len()
            + l.iter()
                .map(|x| (w / x - 0.5).ceil().max(0.0) as usize)
                .sum::<usize>()
    };
    if bound(w_max) <= NEAR_CAP {
        return w_max;
    }
    if bound(0.0) > NEAR_CAP {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0f64, w_max);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if bound(mid) <= NEAR_CAP {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // (A hair below the last good w: the bound's steps are exact in w/L_i.)
    lo * (1.0 - 1e-12)
}

/// a + Δ for a difference-table entry's Δ (first N components).
#[inline(always)]
fn add_diff<const N: usize>(a: &[i64; N], d: &[i8; FAST_MAX_FREQS]) -> [i64; N] {
    let mut m = *a;
    for i in 0..N {
        m[i] += i64::from(d[i]);
    }
    m
}

/// Every Δ with a common t (inside `t_range`) such that |Δ_i·L_i − t| ≤ r_i for all i,
/// depth-first over the components (`d[..i]` fixed). None when the table would be too
/// large or a Δ_i would not fit an i8.
fn collect_differences(
    l: &[f64],
    r: &[f64; FAST_MAX_FREQS],
    (t_lo, t_hi): (f64, f64),
    i: usize,
    d: &mut [i8; FAST_MAX_FREQS],
    out: &mut Vec<DiffEntry>,
) -> Option<()> {
    let nf = l.len();
    if i == nf {
        if out.len() >= FAST_MAX_ENTRIES {
            return None;
        }
        let mut v = [0.0; FAST_MAX_FREQS];
        for k in 0..nf {
            v[k] = d[k] as f64 * l[k];
        }
        let mean = v[..nf].iter().sum::<f64>() / nf as f64;
        let norm = v[..nf]
            .iter()
            .map(|x| (x - mean) * (x - mean))
            .sum::<f64>()
            .sqrt();
        out.push(DiffEntry { norm, mean, d: *d });
        return Some(());
    }
    let lo = ((t_lo - r[i]) / l[i]).ceil() as i64;
    let hi = ((t_hi + r[i]) / l[i]).floor() as i64;
    for di in lo..=hi {
        let c = di as f64 * l[i];
        let (a, b) = (t_lo.max(c - r[i]), t_hi.min(c + r[i]));
        if a > b {
            continue;
        }
        d[i] = i8::try_from(di).ok()?;
        collect_differences(l, r, (a, b), i + 1, d, out)?;
    }
    Some(())
}

/// The anchor's pair table: every n_1·L_1 − n_2·L_2 for n_i ≤ mw_i, ascending and padded
/// with +∞ to a power of two (≥ one pad), the pairs in the same order, and the largest
/// range estimate d_hi an anchor can have (residues below L).
fn pair_table(l: &[f64], mw: &[i64; FAST_MAX_FREQS]) -> (Vec<f64>, Vec<[i64; 2]>, f64) {
    let mut pairs: Vec<(f64, [i64; 2])> = Vec::new();
    let mut d_hi = 0.0f64;
    for a in 0..=mw[0] {
        for c in 0..=mw[1] {
            let (ya, yc) = (a as f64 * l[0], c as f64 * l[1]);
            pairs.push((ya - yc, [a, c]));
            // The anchor's range estimate, with residues below L: ≤ this.
            d_hi = d_hi.max(0.5 * (ya + yc + l[0] + l[1]));
        }
    }
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
    let size = (pairs.len() + 1).next_power_of_two();
    let mut pair_v: Vec<f64> = pairs.iter().map(|p| p.0).collect();
    let pair_n: Vec<[i64; 2]> = pairs.iter().map(|p| p.1).collect();
    pair_v.resize(size, f64::INFINITY);
    (pair_v, pair_n, d_hi)
}

/// The largest |v − x| from any x ∈ [x_lo, x_hi] to its nearest pair value v (`pair_v`
/// without its padding, ascending).
fn pair_gap(pair_v: &[f64], x_lo: f64, x_hi: f64) -> f64 {
    let near = |x: f64| {
        pair_v
            .iter()
            .fold(f64::INFINITY, |m, v| m.min((x - v).abs()))
    };
    let mut g = 0.0f64.max(near(x_lo)).max(near(x_hi));
    for w in pair_v.windows(2) {
        let mid = 0.5 * (w[0] + w[1]);
        if (x_lo..=x_hi).contains(&mid) {
            g = g.max(0.5 * (w[1] - w[0]));
        }
    }
    g
}

/// Every difference Δ = walk vector − anchor, sorted by norm, for a pair allowance G, the
/// walk's reach `hi` = D̃ + L_max and the anchors' largest range estimate `d_hi`. A walk
/// vector m at a range D' in its own interval has |y_i(m) − D'| ≤ L_i (≤ L_i/2 when
/// m_i > 0; y_i = B_i < L_i and D' ≤ B_i + L_i/2 when m_i = 0), and the anchor has
/// |y_i(a) − D_est| ≤ E_i (L_i/2 for the rounded components, half the pair mismatch
/// |v − x| ≤ G for the pair), so Δ_i·L_i lies within R_i = L_i + E_i of t = D' − D_est
/// for every i. None when the table would be too large.
fn differences(l: &[f64], g: f64, hi: f64, d_hi: f64) -> Option<Vec<DiffEntry>> {
    let mut r = [0.0; FAST_MAX_FREQS];
    for i in 0..l.len() {
        let e = if i < 2 { 0.5 * g } else { 0.5 * l[i] };
        r[i] = l[i] + e + 1e-6 * (1.0 + hi);
    }
    let mut entries = Vec::new();
    let mut d = [0i8; FAST_MAX_FREQS];
    collect_differences(l, &r, (-d_hi - 1.0, hi + 1.0), 0, &mut d, &mut entries)?;
    entries.sort_by(|x, y| x.norm.total_cmp(&y.norm));
    Some(entries)
}

/// Per anchor-mean bucket of width [`BUCKET_M`] over [y0, y1], the entries whose range
/// test can pass there (walk vector means in [mean_lo, mean_hi], the walk reaching at
/// most D̃ + L_max), in norm order, at most [`BUCKET_CAP`] of them: (per bucket (first
/// entry, count, whether all qualifying entries fit), the entries).
fn mean_buckets(
    entries: &[DiffEntry],
    (y0, y1): (f64, f64),
    (mean_lo, mean_hi): (f64, f64),
) -> (Vec<(u32, u32, bool)>, Vec<DiffEntry>) {
    let nb = ((y1 - y0) / BUCKET_M).ceil() as usize + 1;
    let mut bucket = Vec::with_capacity(nb);
    let mut flat = Vec::new();
    for k in 0..nb {
        let u = y0 + k as f64 * BUCKET_M;
        let lo = mean_lo - u - BUCKET_M - 1.0;
        let hi = mean_hi - u + 1.0;
        let start = flat.len();
        let mut all = true;
        for e in entries.iter().filter(|e| (lo..=hi).contains(&e.mean)) {
            if flat.len() - start == BUCKET_CAP {
                all = false;
                break;
            }
            flat.push(*e);
        }
        bucket.push((start as u32, (flat.len() - start) as u32, all));
    }
    (bucket, flat)
}

impl FastTable {
    /// The tables for (L, D̃), built once per process and shared: a descent or a Monte
    /// Carlo builds a resolver per run, the tables (≈ 0.1 ms to build) depend on L and D̃
    /// only.
    pub(super) fn shared(l: &[f64], max_range_m: f64, l_max: f64) -> Option<Arc<FastTable>> {
        type Cache = Mutex<Vec<(Vec<u64>, Option<Arc<FastTable>>)>>;
        static CACHE: OnceLock<Cache> = OnceLock::new();
        let mut key: Vec<u64> = l.iter().map(|x| x.to_bits()).collect();
        key.push(max_range_m.to_bits());
        let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
        // A poisoned lock still holds valid tables (they are written whole).
        let mut c = cache.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, t)) = c.iter().find(|(k, _)| *k == key) {
            return t.clone();
        }
        let t = FastTable::build(l, max_range_m, l_max).map(Arc::new);
        if c.len() < FAST_CACHE {
            c.push((key, t.clone()));
        }
        t
    }

    /// The tables for half-wavelengths `l` and bound D̃, or None when the fast path does
    /// not apply (more than [`FAST_MAX_FREQS`] frequencies, or a table too large).
    fn build(l: &[f64], max_range_m: f64, l_max: f64) -> Option<FastTable> {
        let nf = l.len();
        if !(2..=FAST_MAX_FREQS).contains(&nf) {
            return None;
        }
        // The walk reaches at most D̃ + L_max; its vectors have n_i ≤ mw_i.
        let hi = max_range_m + l_max;
        let mut mw = [0i64; FAST_MAX_FREQS];
        for i in 0..nf {
            mw[i] = (hi / l[i]).ceil() as i64 + 1;
        }
        let (pair_v, pair_n, d_hi) = pair_table(l, &mw);
        // Anchor box: the pair from the table, the others rounded from a range estimate
        // in [0, d_hi] (residues in [0, L) make the rounded value ≥ −1).
        let mut a_lo = [0i64; FAST_MAX_FREQS];
        let mut a_hi = [0i64; FAST_MAX_FREQS];
        a_hi[0] = mw[0];
        a_hi[1] = mw[1];
        for i in 2..nf {
            a_lo[i] = -1;
            a_hi[i] = (d_hi / l[i]).ceil() as i64 + 1;
        }
        // x = B_2 − B_1 ∈ (−L_1, L_2) for residues in [0, L). The anchor's pair comes from
        // a cell table: within a cell width of the nearest.
        let (x_lo, x_hi) = (-l[0], l[1]);
        let cell = (x_hi - x_lo) / PAIR_CELLS as f64;
        let g = pair_gap(&pair_v[..pair_n.len()], x_lo, x_hi) + cell;
        let entries = differences(l, g, hi, d_hi)?;
        let mut inv_l = [0.0; FAST_MAX_FREQS];
        for i in 0..nf {
            inv_l[i] = 1.0 / l[i];
        }
        // Walk vector means: a walk vector m is the nearest (n ≥ 0) vector at some
        // D' ∈ [0, walk_hi], so y_i ≥ D' − L_i/2 for every i (|y_i − D'| ≤ L_i/2 when
        // m_i > 0; y_i = B_i with D' ≤ B_i + L_i/2 when m_i = 0), and y_i ≤ D' + L_i/2
        // (m_i > 0) or y_i = B_i < L_i ≤ walk_hi + L_i/2 + max(0, L_max/2 − D̃) (m_i = 0):
        // its mean lies in [−L̄/2, walk_hi + L̄/2 + max(0, L_max/2 − D̃)].
        let l_bar = l.iter().sum::<f64>() / nf as f64;
        let reach_lo = 0.5 * l_bar;
        let reach_hi = 0.5 * l_bar + (0.5 * l_max - max_range_m).max(0.0);
        let (mut y0, mut y1) = (0.0, 0.0);
        for i in 0..nf {
            y0 += a_lo[i] as f64 * l[i];
            y1 += (a_hi[i] + 1) as f64 * l[i];
        }
        let (y0, y1) = (y0 / nf as f64, y1 / nf as f64);
        let (bucket, flat) = mean_buckets(&entries, (y0, y1), (-reach_lo, hi + reach_hi));
        let mut t = FastTable {
            pair_v,
            pair_n,
            pair_lut: Vec::new(),
            pair_x0: x_lo,
            pair_scale: PAIR_CELLS as f64 / (x_hi - x_lo),
            pair_g: g,
            reach_lo,
            reach_hi,
            a_lo,
            a_hi,
            inv_l,
            y0,
            bucket,
            entries: flat,
        };
        if t.pair_n.len() > u16::MAX as usize {
            return None;
        }
        t.pair_lut = (0..PAIR_CELLS)
            .map(|c| t.nearest_pair(x_lo + (c as f64 + 0.5) * cell) as u16)
            .collect();
        Some(t)
    }

    /// The anchor pair for x = B_2 − B_1 (see `pair_lut`).
    #[inline(always)]
    pub(super) fn anchor_pair(&self, x: f64) -> [i64; 2] {
        // (x is inside (−L_1, L_2) for valid residues; the clamp keeps any x in the table.)
        let c = floor_i64((x - self.pair_x0) * self.pair_scale).clamp(0, PAIR_CELLS as i64 - 1)
            as usize;
        self.pair_n[self.pair_lut[c] as usize]
    }

    /// The entries for an anchor of mean range `mean_a` (and whether they are all of
    /// them), or None outside the tabulated span.
    #[inline(always)]
    fn bucket(&self, mean_a: f64) -> Option<(&[DiffEntry], bool)> {
        let k = floor_i64((mean_a - self.y0) * (1.0 / BUCKET_M));
        let &(start, len, all) = self.bucket.get(usize::try_from(k).ok()?)?;
        let (start, len) = (start as usize, len as usize);
        Some((self.entries.get(start..start + len)?, all))
    }

    /// Index of the pair whose n_1·L_1 − n_2·L_2 is nearest to x.
    #[inline(always)]
    fn nearest_pair(&self, x: f64) -> usize {
        let v = &self.pair_v;
        // k = number of entries < x (at most len − 1: the last entry is a pad).
        let mut k = 0usize;
        let mut step = v.len() / 2;
        while step > 0 {
            k += if v[k + step - 1] < x { step } else { 0 };
            step /= 2;
        }
        if k > 0 && x - v[k - 1] < v[k] - x {
            k - 1
        } else {
            k
        }
    }
}

impl MlResolver {
    /// The fast path (sigmas given, no prior) with the integrity test, in full
    /// (`resolve_detailed`): [`Self::fast_scan`], then [`Self::conclude`]. None when the
    /// epoch needs the walk.
    ///
    /// Identical to the walk (`resolve_reference`) in status, n, range, χ², S and
    /// candidate count; the margin too, except when no other candidate lies inside the
    /// window: then the walk reports its runner-up's incremental cost and the fast path
    /// its exact cost (they differ by rounding, ≈ 1e-14 of Σ w·y²).
    #[inline(always)]
    pub(super) fn fast_given<const N: usize>(
        &self,
        t: &FastTable,
        b: &[f64; N],
        sig: &[f64],
        model: &Given<N>,
        obs: &Observation<'_>,
    ) -> Option<MlResolution> {
        // With a prior the runner-up is usually pinned by the prior term, which the
        // norm bound ignores: the scan grows past the walk's cost (measured), so the
        // walk decides.
        if N > FAST_MAX_FREQS || sig.len() != N || obs.prior.is_some() {
            return None;
        }
        let (ranked, count) = self.fast_scan(t, b, sig, model, true)?;
        let mut l = [0.0; N];
        l.copy_from_slice(&self.l[..N]);
        Some(self.conclude(b, &l, model, obs, ranked, true, count))
    }

    /// `resolve` for its common case — sigmas given, no prior, 2 to [`FAST_MAX_FREQS`]
    /// frequencies, every input valid — through [`Self::fast_scan`], returning only the
    /// [`Resolution`] (what `conclude` would put in it, by the same operations). None:
    /// the checked route decides (and names bad input).
    #[inline(always)]
    pub(super) fn resolve_lean(&self, obs: &Observation<'_>) -> Option<Resolution> {
        if obs.prior.is_some() {
            return None;
        }
        let s = obs.sigmas_m?;
        let t = self.fast.as_deref()?;
        match self.len {
            2 => self.lean::<2>(t, obs.residues_m, s),
            3 => self.lean::<3>(t, obs.residues_m, s),
            4 => self.lean::<4>(t, obs.residues_m, s),
            _ => None,
        }
    }

    /// The residues and sigmas of an observation the fast path can take (N of each,
    /// every one valid; the caller has checked that sigmas are given and no prior), or
    /// None: `check_observation`'s tests (residue in [0, L), sigma finite and positive;
    /// NaN fails both), without building its messages.
    #[inline(always)]
    fn fast_inputs<'o, const N: usize>(
        &self,
        r: &'o [f64],
        s: &'o [f64],
    ) -> Option<(&'o [f64; N], &'o [f64; N])> {
        let b: &[f64; N] = r.try_into().ok()?;
        let sig: &[f64; N] = s.try_into().ok()?;
        // (Σσ < ∞ with every σ > 0 holds exactly when every σ is finite, short of an
        // overflow of the sum, which the checked route then accepts: one sum in place of
        // an `is_finite` bit test per σ.)
        let mut ok = true;
        let mut sum = 0.0;
        for i in 0..N {
            ok &= (b[i] >= 0.0)
                & (b[i] < self.l[i])
                & (sig[i] >= MIN_ML_SIGMA_M)
                & (sig[i] <= MAX_ML_SIGMA_M);
            sum += sig[i];
        }
        (ok & (sum < f64::INFINITY)).then_some((b, sig))
    }

    /// `resolve_detailed` through the fast path: Err(()) when the observation is not
    /// the fast path's (no sigmas, a prior, another frequency count, or bad input: the
    /// checked route decides), Ok(None) when the fast path hands it to the walk.
    #[inline(always)]
    pub(super) fn detailed_fast<const N: usize>(
        &self,
        obs: &Observation<'_>,
    ) -> Result<Option<MlResolution>, ()> {
        let (Some(s), None, Some(t)) = (obs.sigmas_m, obs.prior, self.fast.as_deref()) else {
            return Err(());
        };
        let (b, sig) = self.fast_inputs::<N>(obs.residues_m, s).ok_or(())?;
        let model = self.given_from::<N>(sig, 0.0, 0.0);
        Ok(self.fast_given(t, b, sig, &model, obs))
    }

    #[inline(always)]
    fn lean<const N: usize>(&self, t: &FastTable, r: &[f64], s: &[f64]) -> Option<Resolution> {
        let (b, sig) = self.fast_inputs::<N>(r, s)?;
        let model = self.given_from::<N>(sig, 0.0, 0.0);
        let ((best, second, s), _) = self.fast_scan(t, b, sig, &model, false)?;
        // `conclude` without a prior (complete: the fast path hands incomplete searches to
        // the walk). Its χ² fit statistic, data_chi2, is the best cost but for its range
        // d' = clamp(Σw·y / Σw) where the cost has d = clamp(Σw·y · (1/Σw)): |d − d'| ≤
        // δ = 3.01·2⁻⁵³·D̃, so (f(x) = Σ w (y − x)², |f'| ≤ 2√(W·f), 2ab ≤ a²/ε + ε·b² with
        // ε = 1e-9, and each evaluation good to 8·2⁻⁵³ relative) the two differ by less
        // than 1.2e-22·W·D̃² + 1.01e-9·f. Only within the tolerance below of the threshold
        // is the statistic computed.
        let c = best.cost;
        let tol =
            1e-21 * model.wt * self.max_range_m * self.max_range_m + 4e-9 * (c + self.chi2_max);
        let fit_ok = if c + tol < self.chi2_max {
            true
        } else if c - tol > self.chi2_max {
            false
        } else {
            let mut yb = [0.0; N];
            for i in 0..N {
                yb[i] = best.n[i] as f64 * self.l[i] + b[i];
            }
            model.data_chi2(&yb) <= self.chi2_max
        };
        let finite = best.cost.is_finite() && best.range_m.is_finite() && !second.is_nan();
        let status = if fit_ok && s <= self.s_max && finite {
            Status::Fixed
        } else {
            Status::Failed
        };
        let mut n = [0i64; MAX_FREQS];
        n[..N].copy_from_slice(&best.n);
        Some(Resolution {
            range_m: best.range_m,
            n,
            n_len: N,
            status,
            margin: second - best.cost,
        })
    }

    /// The fast path's search (sigmas given, no prior): the walk vectors that can matter,
    /// found from an anchor through the sorted difference table ([`FastTable`]), then the
    /// walk's own ranking: ((best, second cost, S), walk length). None when the epoch needs
    /// the walk: the window calls for off-walk neighbours, the walk is longer than the
    /// near list, more than [`FAST_CAP`] walk vectors come into question, or a decision
    /// lies within rounding of a threshold (window edge, walk membership, the walk's end)
    /// where the walk's incremental sums could decide otherwise.
    #[inline(always)]
    fn fast_scan<const N: usize>(
        &self,
        t: &FastTable,
        b: &[f64; N],
        sig: &[f64],
        model: &Given<N>,
        need_count: bool,
    ) -> Option<((Cand<N>, f64, f64), usize)> {
        let mut l = [0.0; N];
        l.copy_from_slice(&self.l[..N]);
        let reach = self.scan_reach(sig, model);
        let count = if need_count || reach.walk_hi > self.walk_free_hi {
            walk_length(t, b, reach.walk_hi)?
        } else {
            0
        };
        let anchor = anchor(t, b, &l, model)?;
        let mut found = Scanned::EMPTY;
        self.scan_bucket(t, (b, &l), model, &anchor, &reach, &mut found)?;
        let ranked = self.window_candidates(&anchor, model, &found, reach.slack)?;
        // No overflow (the walk fits in the near list), no neighbours needed: complete.
        Some((ranked, count as usize))
    }

    /// The walk's reach and the rounding allowances of one epoch ([`ScanReach`]).
    #[inline(always)]
    fn scan_reach<const N: usize>(&self, sig: &[f64], model: &Given<N>) -> ScanReach {
        let mut s_hi = 0.0f64;
        for &x in sig {
            if x > s_hi {
                s_hi = x;
            }
        }
        // The walk's reach, with max σ_i for its 1/√(min w_i) (equal up to rounding; the
        // reach is only compared with allowances below). (L_max.min(8σ) by a plain
        // compare: σ is finite here.)
        let e8 = 8.0 * s_hi;
        let walk_hi = self.max_range_m + if e8 < self.l_max { e8 } else { self.l_max };
        // Rounding allowances: incremental costs carry ≲ 1e-14·Σ w·y², incremental
        // breakpoints ≲ 1e-11 m.
        let span = walk_hi + self.l_max;
        ScanReach {
            s_hi,
            walk_hi,
            slack: 1e-10 * (model.wt * span * span + model.wp * model.dp * model.dp),
            eps_m: 1e-9 * span,
        }
    }

    /// The walk vectors of the anchor's bucket, into `s`, in order of the norm bound until
    /// it passes T = max(c1 + W, c2) + slack (T only falls). A vector costing more than T
    /// can be neither inside the final window nor the runner-up, walk vector or not: it is
    /// not kept. None when the walk decides: a walk membership within rounding of a
    /// breakpoint, more than [`FAST_CAP`] walk vectors, or the bucket's list ending before
    /// the bound (or holding no walk vector). (`s` is an out-parameter, not a return
    /// value, so that the kept vectors are written in place.)
    #[inline(always)]
    fn scan_bucket<const N: usize>(
        &self,
        t: &FastTable,
        (b, l): (&[f64; N], &[f64; N]),
        model: &Given<N>,
        anchor: &Anchor<N>,
        reach: &ScanReach,
        s: &mut Scanned,
    ) -> Option<()> {
        let window = self.window;
        let (walk_hi, eps_m) = (reach.walk_hi, reach.eps_m);
        // A walk vector's mean y lies in [−L̄/2, walk_hi + L̄/2 + max(0, L_max/2 − D̃)]
        // (see `FastTable::build`), here with the breakpoints' rounding allowance.
        let (mean_lo, mean_hi) = (-t.reach_lo - eps_m, walk_hi + t.reach_hi + eps_m);
        let a = &anchor.a;
        // T = max(c1 + W, c2) + slack and the norm bound it gives; both only fall.
        let mut tt = f64::INFINITY;
        let mut lim = f64::INFINITY;
        let (entries, _) = t.bucket(anchor.mean)?;
        let mut exhausted = true;
        for e in entries {
            if e.norm > lim {
                exhausted = false;
                break;
            }
            let my = anchor.mean + e.mean;
            if my < mean_lo || my > mean_hi {
                continue;
            }
            let mut m = [0i64; N];
            let mut neg = false;
            for i in 0..N {
                m[i] = a[i] + i64::from(e.d[i]);
                neg |= m[i] < 0;
            }
            if neg {
                continue;
            }
            let mut y = [0.0; N];
            for i in 0..N {
                // (m_i is inside the anchor box plus an i8: `as i32` is exact, and i32 → f64
                // is the cheaper conversion.)
                y[i] = f64::from(m[i] as i32) * l[i] + b[i];
            }
            let (cost, range_m) = model.exact_no_prior(&y);
            if cost > tt {
                continue;
            }
            // Walk membership: the D intervals where each m_i is the nearest n ≥ 0 meet
            // inside [0, walk_hi].
            let (mut lo, mut hi) = (0.0f64, walk_hi);
            for i in 0..N {
                // (Plain comparisons: nothing here is NaN.)
                let enter = y[i] - 0.5 * l[i];
                if m[i] > 0 && enter > lo {
                    lo = enter;
                }
                let leave = y[i] + 0.5 * l[i];
                if leave < hi {
                    hi = leave;
                }
            }
            if lo > hi + eps_m {
                continue;
            }
            if lo > hi - eps_m || s.len == FAST_CAP {
                return None;
            }
            let k = s.len;
            s.cost[k] = cost;
            s.range_m[k] = range_m;
            s.key[k] = m.iter().sum();
            s.diff[k] = e.d;
            s.len += 1;
            if cost < s.c1 {
                s.c2 = s.c1;
                s.c1 = cost;
            } else if cost < s.c2 {
                s.c2 = cost;
            } else {
                continue;
            }
            // T = max(c1 + W, c2) + slack (plain compare: nothing here is NaN).
            let e1 = s.c1 + window;
            tt = if e1 > s.c2 { e1 } else { s.c2 } + reach.slack;
            lim = (tt.sqrt() + anchor.r0) * reach.s_hi * (1.0 + 1e-12);
        }
        if exhausted || s.len == 0 {
            // (With every entry kept the list would hold every walk vector, but the
            // vectors above T are not counted, so that cannot be checked here.)
            return None;
        }
        Some(())
    }

    /// The scanned walk vectors inside the window c1 + W, in walk order (Σ n rises by one
    /// per step), ranked as the walk ranks them: (best, second cost, S). None when a cost
    /// lies within rounding of the window's edge or off-walk neighbours could matter.
    #[inline(always)]
    fn window_candidates<const N: usize>(
        &self,
        anchor: &Anchor<N>,
        model: &Given<N>,
        s: &Scanned,
        slack: f64,
    ) -> Option<(Cand<N>, f64, f64)> {
        let window = self.window;
        let edge = s.c1 + window;
        let mut ci = [0u8; FAST_CAP];
        let mut ck = [0i64; FAST_CAP];
        let mut nc = 0usize;
        for k in 0..s.len {
            if (s.cost[k] - edge).abs() <= slack {
                return None;
            }
            if s.cost[k] < edge {
                let key = s.key[k];
                let mut j = nc;
                while j > 0 && ck[j - 1] > key {
                    ci[j] = ci[j - 1];
                    ck[j] = ck[j - 1];
                    j -= 1;
                }
                ci[j] = k as u8;
                ck[j] = key;
                nc += 1;
            }
        }
        let cand = |k: usize| Cand {
            n: add_diff(&anchor.a, &s.diff[k]),
            cost: s.cost[k],
            chi2: s.cost[k],
            range_m: s.range_m[k],
        };
        let mut ib = 0usize;
        for j in 1..nc {
            if s.cost[ci[j] as usize] < s.cost[ci[ib] as usize] {
                ib = j;
            }
        }
        let best = cand(ci[ib] as usize);
        let (q, level) = model.q_bound((best.cost, best.chi2, best.range_m), window);
        if q.iter().any(|&x| x < level) {
            // Off-walk neighbours could matter: the walk's neighbour search decides.
            return None;
        }
        let (best, mut second, sum) = if nc == 1 {
            // `rank` over the best alone.
            (best, f64::INFINITY, 0.0)
        } else {
            let mut cands = [best; FAST_CAP];
            for j in 0..nc {
                cands[j] = cand(ci[j] as usize);
            }
            rank(&cands[..nc], &[], best)
        };
        if !second.is_finite() {
            // c2.max(best.cost), by a plain compare (neither is NaN).
            second = if s.c2 > best.cost { s.c2 } else { best.cost };
        }
        Some((best, second, sum))
    }
}

/// The walk's reach and the rounding allowances of one fast-path epoch.
struct ScanReach {
    /// The largest residue sigma, m.
    s_hi: f64,
    /// The walk's reach D̃ + min(L_max, 8σ_max), m.
    walk_hi: f64,
    /// Allowance on incremental costs (≲ 1e-14·Σ w·y²), with a margin.
    slack: f64,
    /// Allowance on incremental breakpoints (≲ 1e-11 m), with a margin, m.
    eps_m: f64,
}

/// The fast path's anchor: a lattice vector of small unconstrained cost near the
/// residues' range.
struct Anchor<const N: usize> {
    a: [i64; N],
    /// √c_u(a): the anchor's unconstrained cost (two-pass, prior left out), square-rooted.
    r0: f64,
    /// The mean of its ranges y_i, m.
    mean: f64,
}

/// The walk vectors [`MlResolver::scan_bucket`] keeps, as (cost, range, difference from
/// the anchor, Σ n) each, and the two smallest costs.
struct Scanned {
    cost: [f64; FAST_CAP],
    range_m: [f64; FAST_CAP],
    diff: [[i8; FAST_MAX_FREQS]; FAST_CAP],
    key: [i64; FAST_CAP],
    len: usize,
    c1: f64,
    c2: f64,
}

impl Scanned {
    /// No vector kept yet.
    const EMPTY: Scanned = Scanned {
        cost: [0.0; FAST_CAP],
        range_m: [0.0; FAST_CAP],
        diff: [[0i8; FAST_MAX_FREQS]; FAST_CAP],
        key: [0i64; FAST_CAP],
        len: 0,
        c1: f64::INFINITY,
        c2: f64::INFINITY,
    };
}

/// The walk's length 1 + Σ_i #{m ≥ 0 : B_i + (m + ½)L_i < walk_hi} = 1 + Σ_i max(⌈x_i⌉, 0),
/// x_i = (walk_hi − B_i)/L_i − ½. None when an x_i lies within 1e-9 of an integer (the
/// walk's incremental breakpoints could count it either way) or the walk is longer than
/// its near list.
#[inline(always)]
fn walk_length<const N: usize>(t: &FastTable, b: &[f64; N], walk_hi: f64) -> Option<i64> {
    let mut count = 1;
    let mut edge = false;
    for i in 0..N {
        let x = (walk_hi - b[i]) * t.inv_l[i] - 0.5;
        let k = rint_small(x);
        edge |= (k - x).abs() < 1e-9;
        let c = rint_to_int(x) + i64::from(k < x);
        count += c.max(0);
    }
    if edge || count > NEAR_CAP as i64 {
        return None;
    }
    Some(count)
}

/// The anchor ([`FastTable`]): the pair from the table, the other components rounded at
/// the pair's mean range. None when it falls outside the box the table was built for.
#[inline(always)]
fn anchor<const N: usize>(
    t: &FastTable,
    b: &[f64; N],
    l: &[f64; N],
    model: &Given<N>,
) -> Option<Anchor<N>> {
    let p = t.anchor_pair(b[1] - b[0]);
    let mut a = [0i64; N];
    a[0] = p[0];
    a[1] = p[1];
    let d_est = 0.5 * (p[0] as f64 * l[0] + b[0] + p[1] as f64 * l[1] + b[1]);
    for i in 2..N {
        a[i] = floor_i64((d_est - b[i]) * t.inv_l[i] + 0.5);
    }
    let mut ya = [0.0; N];
    let (mut swy, mut sy) = (0.0, 0.0);
    let mut outside = false;
    for i in 0..N {
        outside |= a[i] < t.a_lo[i] || a[i] > t.a_hi[i];
        ya[i] = a[i] as f64 * l[i] + b[i];
        swy += model.w[i] * ya[i];
        sy += ya[i];
    }
    if outside {
        return None;
    }
    // (Without a prior 1/Σw is the model's 1/W.)
    let ma = swy * model.inv_wt;
    let mut cu = 0.0;
    for i in 0..N {
        cu += model.w[i] * (ya[i] - ma) * (ya[i] - ma);
    }
    Some(Anchor {
        a,
        r0: cu.sqrt(),
        mean: sy * (1.0 / N as f64),
    })
}
