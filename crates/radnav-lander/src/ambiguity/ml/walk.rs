//! The `ml` reference search: the walk of D across [0, D̃ + e], the off-walk neighbours
//! of the walk vectors inside the decision window, the ranking and the integrity test
//! (module docs of [`super`]).

use super::cost::{Cand, Model};
use super::{MlResolution, MlResolver, EXTRA_CAP, MAX_ML_CANDIDATES, NEAR_CAP, NONE, S_CUTOFF};
use crate::ambiguity::{Observation, Resolution, Status, MAX_FREQS};

impl MlResolver {
    /// The walk, the off-walk neighbours and the integrity test (module docs).
    pub(super) fn solve<const N: usize, M: Model<N>>(
        &self,
        b: &[f64; N],
        model: &M,
        obs: &Observation<'_>,
    ) -> MlResolution {
        let mut l = [0.0; N];
        l.copy_from_slice(&self.l[..N]);
        let window = self.window;
        let walk_hi = self.max_range_m + self.l_max.min(8.0 * model.sigma_top());
        let walk = self.walk(b, &l, model, walk_hi);
        let near = window_costs(&walk, b, &l, model, window);
        let best = near.cands[near.ib];

        // --- Off-walk neighbours of the walk vectors inside the window.
        let (q, level) = model.q_bound((best.cost, best.chi2, best.range_m), window);
        let mut qs = q;
        qs.sort_by(f64::total_cmp);
        let one = qs[0] < level;
        let two = qs[0] + qs[1] < level;
        let three = N >= 3 && qs.iter().take(3).sum::<f64>() < level;
        let mut complete = !walk.overflow && !three;
        let nc = near.len;
        let (best, mut second, s, ne) = if one {
            self.neighbours(
                &near.cands[..nc],
                &near.enter[..nc],
                &near.leave[..nc],
                best,
                (&q, level, two),
                (b, &l, walk_hi),
                model,
                &mut complete,
            )
        } else {
            let (best, second, s) = rank(&near.cands[..nc], &[], best);
            (best, second, s, 0)
        };
        if !second.is_finite() {
            // Nothing else inside the window: the walk's runner-up (beyond the window,
            // incremental cost).
            second = walk.second_c.max(best.cost);
        }
        self.conclude(
            b,
            &l,
            model,
            obs,
            (best, second, s),
            complete,
            walk.count + ne,
        )
    }

    /// The walk of D over [0, walk_hi] with the nearest n ≥ 0 at each D (module docs):
    /// every walk vector's incremental cost, the best two, and the vectors inside the
    /// decision window of the running best (at most [`NEAR_CAP`]; `overflow` when more
    /// were inside it).
    #[inline(always)]
    fn walk<const N: usize, M: Model<N>>(
        &self,
        b: &[f64; N],
        l: &[f64; N],
        model: &M,
        walk_hi: f64,
    ) -> Walk<N> {
        let window = self.window;
        let mut n = [0i64; N];
        let mut y = *b;
        let mut next = [0.0; N];
        for i in 0..N {
            next[i] = b[i] + 0.5 * l[i];
        }
        let mut acc = model.init(&y);
        let mut w = Walk {
            near_c: [0.0f64; NEAR_CAP],
            near_n: [[0i64; N]; NEAR_CAP],
            near_in: [NONE; NEAR_CAP],
            near_out: [NONE; NEAR_CAP],
            near_len: 1,
            best_c: model.cost(&acc),
            second_c: f64::INFINITY,
            overflow: false,
            count: 1,
        };
        w.near_c[0] = w.best_c;
        // Index in the near list of the previous walk vector (NEAR_CAP: not there).
        let mut last = 0usize;
        loop {
            let mut j = 0;
            for i in 1..N {
                if next[i] < next[j] {
                    j = i;
                }
            }
            if next[j] >= walk_hi || w.count >= MAX_ML_CANDIDATES {
                break;
            }
            if last < NEAR_CAP {
                w.near_out[last] = j as u8;
            }
            let y_old = y[j];
            y[j] += l[j];
            n[j] += 1;
            next[j] += l[j];
            model.step(&mut acc, j, y_old);
            let c = model.cost(&acc);
            w.count += 1;
            if c < w.best_c {
                w.second_c = w.best_c;
                w.best_c = c;
            } else if c < w.second_c {
                w.second_c = c;
            }
            last = NEAR_CAP;
            if c < w.best_c + window {
                let slot = w.near_slot(c, window);
                if slot < NEAR_CAP {
                    w.near_c[slot] = c;
                    w.near_n[slot] = n;
                    w.near_in[slot] = j as u8;
                    w.near_out[slot] = NONE;
                    last = slot;
                }
            }
        }
        w
    }

    /// The integrity test on the ranked candidates and the answer (shared by the walk and
    /// the fast path, so that both decide with the same operations).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn conclude<const N: usize, M: Model<N>>(
        &self,
        b: &[f64; N],
        l: &[f64; N],
        model: &M,
        obs: &Observation<'_>,
        (best, second, s): (Cand<N>, f64, f64),
        complete: bool,
        candidates: usize,
    ) -> MlResolution {
        let p_wrong = s / (1.0 + s);
        let mut yb = [0.0; N];
        for i in 0..N {
            yb[i] = best.n[i] as f64 * l[i] + b[i];
        }
        let chi2_data = model.data_chi2(&yb);
        // The fit test guards every decision: with a prior too (unless the caller turned
        // that off), a best vector whose reconstructions disagree beyond their sigmas is
        // no claim (`resolve_with` then asks the residues alone).
        let fit_ok = chi2_data <= self.chi2_max || (obs.prior.is_some() && !self.prior_fit_test);
        // (a backstop: with the accepted sigmas and ranges every cost is finite; a
        // non-finite one never makes a claim)
        let finite = best.cost.is_finite() && best.range_m.is_finite() && !second.is_nan();
        let fixed = complete && fit_ok && s <= self.s_max && finite;
        let (status, range_m) = if fixed {
            (Status::Fixed, best.range_m)
        } else if let Some(p) = obs.prior {
            (Status::Held, p.range_m)
        } else {
            (Status::Failed, best.range_m)
        };
        let mut nn = [0i64; MAX_FREQS];
        nn[..N].copy_from_slice(&best.n);
        MlResolution {
            resolution: Resolution {
                range_m,
                n: nn,
                n_len: N,
                status,
                margin: second - best.cost,
            },
            cost_best: best.cost,
            cost_second: second,
            p_wrong,
            chi2_best: chi2_data,
            fit_ok,
            complete,
            best_range_m: best.range_m,
            candidates,
        }
    }

    /// The off-walk ±1 (±1±1, ±2) neighbours of the window's walk vectors, then the
    /// ranking over all of them: (best, second cost, S, neighbours evaluated).
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn neighbours<const N: usize, M: Model<N>>(
        &self,
        cands: &[Cand<N>],
        near_in: &[u8],
        near_out: &[u8],
        best: Cand<N>,
        (q, level, two): (&[f64; N], f64, bool),
        (b, l, walk_hi): (&[f64; N], &[f64; N], f64),
        model: &M,
        complete: &mut bool,
    ) -> (Cand<N>, f64, f64, usize) {
        let nc = cands.len();
        let mut complete_here = *complete;
        let mut extra = [Cand {
            n: [0i64; N],
            cost: f64::INFINITY,
            chi2: f64::INFINITY,
            range_m: 0.0,
        }; EXTRA_CAP];
        let mut ne = 0usize;
        let push = |m: [i64; N], extra: &mut [Cand<N>; EXTRA_CAP], ne: &mut usize| -> bool {
            if m.iter().any(|&x| x < 0) || self.is_walk_vector(&m, b, l, walk_hi) {
                return true;
            }
            if extra[..*ne].iter().any(|c| c.n == m) {
                return true;
            }
            if *ne == EXTRA_CAP {
                return false;
            }
            let mut ym = [0.0; N];
            for i in 0..N {
                ym[i] = m[i] as f64 * l[i] + b[i];
            }
            let (cost, chi2, range_m) = model.exact(&ym);
            extra[*ne] = Cand {
                n: m,
                cost,
                chi2,
                range_m,
            };
            *ne += 1;
            true
        };
        for k in 0..nc {
            let a = cands[k].n;
            for jj in 0..N {
                for s in [-1i64, 1] {
                    // a − e_in and a + e_out are the walk's own neighbours.
                    if (s == -1 && near_in[k] as usize == jj)
                        || (s == 1 && near_out[k] as usize == jj)
                    {
                        continue;
                    }
                    if q[jj] >= level {
                        continue;
                    }
                    let mut m = a;
                    m[jj] += s;
                    complete_here &= push(m, &mut extra, &mut ne);
                    if two && 9.0 * q[jj] < level {
                        m[jj] += s;
                        complete_here &= push(m, &mut extra, &mut ne);
                    }
                }
                if two {
                    for kk in jj + 1..N {
                        if q[jj] + q[kk] >= level {
                            continue;
                        }
                        for (s1, s2) in [(-1i64, -1i64), (-1, 1), (1, -1), (1, 1)] {
                            let mut m = a;
                            m[jj] += s1;
                            m[kk] += s2;
                            complete_here &= push(m, &mut extra, &mut ne);
                        }
                    }
                }
            }
        }
        *complete = complete_here;
        let (best, second, s) = rank(cands, &extra[..ne], best);
        (best, second, s, ne)
    }

    /// Whether `m` is a vector the walk visits: the D intervals on which each m_i is the
    /// nearest (n ≥ 0) integer meet inside [0, walk_hi].
    #[inline]
    fn is_walk_vector<const N: usize>(
        &self,
        m: &[i64; N],
        b: &[f64; N],
        l: &[f64; N],
        walk_hi: f64,
    ) -> bool {
        let (mut lo, mut hi) = (0.0f64, walk_hi);
        for i in 0..N {
            let mi = m[i] as f64;
            if m[i] > 0 {
                lo = lo.max(b[i] + (mi - 0.5) * l[i]);
            }
            hi = hi.min(b[i] + (mi + 0.5) * l[i]);
        }
        lo <= hi
    }
}

/// The walk's outcome ([`MlResolver::walk`]).
struct Walk<const N: usize> {
    /// Incremental cost, vector and entering / leaving components of the walk vectors
    /// kept inside the window (the first `near_len`).
    near_c: [f64; NEAR_CAP],
    near_n: [[i64; N]; NEAR_CAP],
    near_in: [u8; NEAR_CAP],
    near_out: [u8; NEAR_CAP],
    near_len: usize,
    /// The smallest and second smallest incremental cost over the whole walk.
    best_c: f64,
    second_c: f64,
    /// Whether more vectors than [`NEAR_CAP`] were inside the window.
    overflow: bool,
    /// Walk vectors visited.
    count: usize,
}

impl<const N: usize> Walk<N> {
    /// The near-list slot for a walk vector of cost `c` inside the window (NEAR_CAP:
    /// none). A full list first drops the entries the improved best has pushed out of
    /// the window; still full, it marks the overflow and replaces its worst entry when
    /// `c` is below it (so the best vector stays in the list).
    #[inline(always)]
    fn near_slot(&mut self, c: f64, window: f64) -> usize {
        if self.near_len == NEAR_CAP {
            let mut k = 0;
            for i in 0..self.near_len {
                if self.near_c[i] < self.best_c + window {
                    self.near_c[k] = self.near_c[i];
                    self.near_n[k] = self.near_n[i];
                    self.near_in[k] = self.near_in[i];
                    self.near_out[k] = self.near_out[i];
                    k += 1;
                }
            }
            self.near_len = k;
        }
        if self.near_len < NEAR_CAP {
            self.near_len += 1;
            return self.near_len - 1;
        }
        // Full of candidates inside the window: not decidable here.
        self.overflow = true;
        let mut w = 0;
        for i in 1..NEAR_CAP {
            if self.near_c[i] > self.near_c[w] {
                w = i;
            }
        }
        if c < self.near_c[w] {
            w
        } else {
            NEAR_CAP
        }
    }
}

/// The walk vectors inside the final window, with their exact costs ([`window_costs`]).
struct Near<const N: usize> {
    cands: [Cand<N>; NEAR_CAP],
    /// Their entering and leaving components (the walk's own neighbours).
    enter: [u8; NEAR_CAP],
    leave: [u8; NEAR_CAP],
    len: usize,
    /// Index of the best by exact cost.
    ib: usize,
}

/// The exact costs of the walk vectors inside the window of the walk's best.
#[inline(always)]
fn window_costs<const N: usize, M: Model<N>>(
    walk: &Walk<N>,
    b: &[f64; N],
    l: &[f64; N],
    model: &M,
    window: f64,
) -> Near<N> {
    let mut near = Near {
        cands: [Cand {
            n: [0i64; N],
            cost: f64::INFINITY,
            chi2: f64::INFINITY,
            range_m: 0.0,
        }; NEAR_CAP],
        enter: [NONE; NEAR_CAP],
        leave: [NONE; NEAR_CAP],
        len: 0,
        ib: 0,
    };
    for k in 0..walk.near_len {
        if walk.near_c[k] >= walk.best_c + window {
            continue;
        }
        let mut yk = [0.0; N];
        for i in 0..N {
            yk[i] = walk.near_n[k][i] as f64 * l[i] + b[i];
        }
        let (cost, chi2, range_m) = model.exact(&yk);
        let nc = near.len;
        near.cands[nc] = Cand {
            n: walk.near_n[k],
            cost,
            chi2,
            range_m,
        };
        near.enter[nc] = walk.near_in[k];
        near.leave[nc] = walk.near_out[k];
        if cost < near.cands[near.ib].cost {
            near.ib = nc;
        }
        near.len += 1;
    }
    near
}

/// Best, second-best cost and S = Σ_{a ≠ best} exp(−Δc/2) over the candidates inside
/// the window (`best` is the walk's best; a neighbour can only tie it within rounding).
pub(super) fn rank<const N: usize>(
    cands: &[Cand<N>],
    extra: &[Cand<N>],
    best: Cand<N>,
) -> (Cand<N>, f64, f64) {
    let mut best = best;
    for c in extra {
        if c.cost < best.cost {
            best = *c;
        }
    }
    let mut s = 0.0;
    let mut second = f64::INFINITY;
    for c in cands.iter().chain(extra) {
        if c.n == best.n {
            continue;
        }
        let d = c.cost - best.cost;
        if d < S_CUTOFF {
            s += (-0.5 * d).exp();
        }
        if c.cost < second {
            second = c.cost;
        }
    }
    (best, second, s)
}
