//! Altitude bands and streaming moments: what every per-band statistic of radnav shares
//! (the descent summary of `radnav lander simulate`, the descent study's range-error
//! bands, the statistical trial's band counters).
//!
//! One rule places a value in a band: band `i` holds `[edges[i], edges[i + 1])`. What
//! happens at the ends is the [`Ends`] of the bands: open ends take everything below the
//! first edge into the first band and everything from the last band's lower edge up into
//! the last band; closed ends take only `[first, last]`, the last edge into the last band.

use crate::stats::StatsError;

/// What the bands do with values outside their edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ends {
    /// Below the first edge: the first band; from the last band's lower edge up: the last
    /// band (its upper edge only labels it).
    Open,
    /// Outside `[first edge, last edge]`: no band; the last edge itself: the last band.
    Closed,
}

/// Bands between strictly increasing, finite edges.
#[derive(Debug, Clone, PartialEq)]
pub struct Bands {
    edges: Vec<f64>,
    ends: Ends,
}

impl Bands {
    /// Bands between consecutive `edges` (at least two, finite, strictly increasing;
    /// with open ends the last may be +∞, a top band without an upper edge).
    pub fn new(edges: &[f64], ends: Ends) -> Result<Self, StatsError> {
        let n = edges.len();
        let finite = |(i, e): (usize, &f64)| {
            e.is_finite() || (ends == Ends::Open && i == n - 1 && *e == f64::INFINITY)
        };
        if n < 2 || !edges.iter().enumerate().all(finite) || edges.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(StatsError::InvalidBands(format!(
                "need at least two finite, increasing edges, got {edges:?}"
            )));
        }
        Ok(Self {
            edges: edges.to_vec(),
            ends,
        })
    }

    /// `n` bands of `width` from 0, open-ended: the edges 0, width, …, n·width.
    pub fn uniform(width: f64, n: usize) -> Result<Self, StatsError> {
        let edges: Vec<f64> = (0..=n).map(|i| i as f64 * width).collect();
        Self::new(&edges, Ends::Open)
    }

    /// The number of bands.
    pub fn len(&self) -> usize {
        self.edges.len() - 1
    }

    /// Always false: there is at least one band.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The edges.
    pub fn edges(&self) -> &[f64] {
        &self.edges
    }

    /// Band `i`'s lower and upper edge.
    pub fn range(&self, i: usize) -> (f64, f64) {
        (self.edges[i], self.edges[i + 1])
    }

    /// The band of `x` (see [`Ends`]); `None` for NaN, and for a value outside closed
    /// ends.
    pub fn index(&self, x: f64) -> Option<usize> {
        if x.is_nan() {
            return None;
        }
        let last = self.len() - 1;
        match self.ends {
            Ends::Closed if !(x >= self.edges[0] && x <= self.edges[last + 1]) => None,
            // The number of edges at or below x, less one: the band whose lower edge is
            // the highest edge ≤ x.
            _ => Some(
                self.edges[..=last]
                    .partition_point(|e| *e <= x)
                    .saturating_sub(1),
            ),
        }
    }
}

/// Streaming moments of one quantity: count, sum, sum of squares and largest magnitude.
/// The sums add in arrival order, so the same values in the same order give the same
/// bits.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moments {
    n: u64,
    sum: f64,
    sum_sq: f64,
    max_abs: f64,
}

impl Moments {
    /// Add one value.
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        self.sum += x;
        self.sum_sq += x * x;
        self.max_abs = self.max_abs.max(x.abs());
    }

    /// Count.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// Mean (NaN when empty).
    pub fn mean(&self) -> f64 {
        self.sum / self.n as f64
    }

    /// Root mean square (NaN when empty).
    pub fn rms(&self) -> f64 {
        (self.sum_sq / self.n as f64).sqrt()
    }

    /// Largest |x| (NaN when empty).
    pub fn max_abs(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.max_abs
        }
    }

    /// The standard error of the mean, √(variance / n) (NaN with fewer than two values).
    pub fn std_error(&self) -> f64 {
        if self.n < 2 {
            return f64::NAN;
        }
        let n = self.n as f64;
        let var = (self.sum_sq - self.sum * self.sum / n).max(0.0) / (n - 1.0);
        (var / n).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The highest edge ≤ x, by a linear scan: the rule written the plain way.
    fn by_scan(b: &Bands, x: f64) -> Option<usize> {
        let e = b.edges();
        let n = b.len();
        match b.ends {
            Ends::Closed if !(x >= e[0] && x <= e[n]) => None,
            _ => Some(e[..n].iter().rposition(|v| x >= *v).unwrap_or(0)),
        }
    }

    #[test]
    fn a_value_goes_to_the_band_of_the_highest_edge_at_or_below_it() {
        let open = Bands::new(&[0.0, 50.0, 100.0, 200.0], Ends::Open).unwrap();
        let closed = Bands::new(&[0.0, 50.0, 100.0, 200.0], Ends::Closed).unwrap();
        for (x, o, c) in [
            (-1.0, Some(0), None),
            (0.0, Some(0), Some(0)),
            (49.999, Some(0), Some(0)),
            (50.0, Some(1), Some(1)),
            (199.0, Some(2), Some(2)),
            (200.0, Some(2), Some(2)),
            (1e9, Some(2), None),
            (f64::NAN, None, None),
        ] {
            assert_eq!(open.index(x), o, "open {x}");
            assert_eq!(closed.index(x), c, "closed {x}");
        }
        for x in [-3.0, 0.0, 12.0, 50.0, 75.0, 150.0, 200.0, 250.0] {
            assert_eq!(open.index(x), by_scan(&open, x), "{x}");
            assert_eq!(closed.index(x), by_scan(&closed, x), "{x}");
        }
    }

    #[test]
    fn bad_edges_are_refused() {
        for e in [&[0.0][..], &[0.0, 0.0], &[1.0, 0.0], &[0.0, f64::NAN]] {
            assert!(Bands::new(e, Ends::Open).is_err(), "{e:?}");
        }
        let top = [0.0, 1.0, f64::INFINITY];
        assert_eq!(Bands::new(&top, Ends::Open).unwrap().index(1e300), Some(1));
        assert!(Bands::new(&top, Ends::Closed).is_err());
    }

    /// Uniform bands place a value where ⌊x / width⌋ does, at and a few ulps around every
    /// edge (the trial's hot path divides instead of searching).
    #[test]
    fn uniform_bands_agree_with_division() {
        let (w, n) = (500.0, 10);
        let b = Bands::uniform(w, n).unwrap();
        for i in 0..=n {
            let edge = i as f64 * w;
            let mut x = edge;
            let mut down = edge;
            for _ in 0..64 {
                for v in [x, down] {
                    let div = ((v.max(0.0) / w) as usize).min(n - 1);
                    assert_eq!(b.index(v), Some(div), "{v:e}");
                }
                x = f64::from_bits(x.to_bits() + 1);
                down = if down > 0.0 {
                    f64::from_bits(down.to_bits() - 1)
                } else {
                    -f64::from_bits((-down).to_bits() + 1)
                };
            }
        }
    }

    #[test]
    fn moments_of_a_few_values() {
        let mut m = Moments::default();
        assert!(m.mean().is_nan() && m.rms().is_nan() && m.max_abs().is_nan());
        for x in [1.0, -3.0, 2.0] {
            m.push(x);
        }
        assert_eq!(m.count(), 3);
        assert_eq!(m.mean(), 0.0);
        assert_eq!(m.rms(), (14.0f64 / 3.0).sqrt());
        assert_eq!(m.max_abs(), 3.0);
        assert!((m.std_error() - (7.0f64 / 3.0).sqrt()).abs() < 1e-15);
    }
}
