//! The pass search: an observer scanning an element set's motion over a site for the
//! rise, culmination and set of each pass.

use super::{failed, invalid, look_angles, norm, ElementSet, OrbitError, SiteFrame, StateVector};
use crate::Param;

/// Which point of the pass the radio axis is pointed at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pointing {
    /// The closest approach (least range) of the first pass found.
    Closest,
    /// A given instant, minutes after the epoch (the object must be above the horizon).
    Time {
        /// Minutes since the element set's epoch.
        minutes: f64,
    },
    /// The instant the object rises through this elevation in the first pass found.
    Elevation {
        /// Elevation, degrees (at most the pass's culmination).
        elevation_deg: f64,
    },
}

/// Where to look for a pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassSearch {
    /// Start, minutes after the epoch.
    pub start_min: f64,
    /// Length of the search, minutes.
    pub span_min: f64,
    /// Least culmination elevation of an accepted pass, degrees.
    pub min_peak_elevation_deg: f64,
}

/// A pass over the site.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassWindow {
    /// Rise (elevation 0), minutes after the epoch (the search start if already up).
    pub rise_min: f64,
    /// Set, minutes after the epoch (the search end if still up).
    pub set_min: f64,
    /// Culmination: the instant of the greatest elevation between rise and set, minutes
    /// after the epoch.
    pub culmination_min: f64,
    /// The greatest elevation, degrees (what `min_peak_elevation_deg` is compared with).
    pub culmination_elevation_deg: f64,
    /// Closest approach (least range between rise and set), minutes after the epoch.
    pub closest_min: f64,
    /// Elevation at the closest approach, degrees.
    pub closest_elevation_deg: f64,
    /// Range at the closest approach, m.
    pub closest_range_m: f64,
}

/// The step of the pass search's scan, minutes (15 s).
///
/// Elevation and range are smooth on this scale for every orbit SGP4 models (a LEO pass
/// above the horizon lasts minutes; a pass shorter than a step culminates below ~0.1°), so
/// each of their extrema lies within one step of a sampled local extremum.
pub const PASS_SCAN_STEP_MIN: f64 = 0.25;

/// The pass search stops refining an instant when its bracket is below this, minutes
/// (6 µs); elevation and range are then limited by their own rounding noise (see
/// [`Observer::find_pass`]).
const REFINE_TOLERANCE_MIN: f64 = 1e-7;

/// An elevation this close to 0 is on the horizon (a rise or set found by bisection),
/// degrees.
pub(super) const HORIZON_DEG: f64 = 1e-6;

/// The longest pass search, minutes (one year of 15 s samples: 2.1 million SGP4
/// evaluations, about 4 s in an unoptimised build, where 10 days take 0.1 s; an element
/// set is not meant to be propagated further from its epoch).
pub const PASS_SEARCH_MAX_SPAN_MIN: f64 = 527_040.0;

/// One sample of the pass search: time (minutes after the epoch), elevation (degrees) and
/// range (m).
#[derive(Debug, Clone, Copy)]
struct PassSample {
    t: f64,
    el: f64,
    r: f64,
}

/// The look of the object from a site over time.
#[derive(Debug, Clone)]
pub struct Observer {
    /// The element set.
    pub set: ElementSet,
    /// The site frame.
    pub frame: SiteFrame,
}

impl Observer {
    /// ENU state `minutes` after the epoch.
    pub fn enu(&self, minutes: f64) -> Result<StateVector, OrbitError> {
        Ok(self.frame.enu(&self.set.ecef(minutes)?))
    }
    pub(super) fn elevation(&self, minutes: f64) -> Result<f64, OrbitError> {
        Ok(look_angles(self.enu(minutes)?.position_m).1)
    }
    pub(super) fn range(&self, minutes: f64) -> Result<f64, OrbitError> {
        Ok(norm(self.enu(minutes)?.position_m))
    }
    fn sample(&self, minutes: f64) -> Result<PassSample, OrbitError> {
        let (_, el, r) = look_angles(self.enu(minutes)?.position_m);
        Ok(PassSample { t: minutes, el, r })
    }

    /// The first pass in `search` whose culmination (greatest elevation) is at or above
    /// `min_peak_elevation_deg`.
    ///
    /// The search window is scanned every [`PASS_SCAN_STEP_MIN`]; rise and set are refined
    /// by bisection on the elevation. Within a pass, every local maximum of the sampled
    /// elevation is refined by golden-section search over its two neighbouring steps and
    /// the highest is the culmination (a Molniya pass can have two), and likewise every
    /// local minimum of the sampled range for the closest approach. Both use the
    /// positions only: the least range is the minimum of the range itself, not a root of
    /// r·v with SGP4's velocity (which is not the derivative of SGP4's position to the
    /// precision a range rate near zero needs: on eccentric sets that root is up to
    /// 0.2 s from the least range). Each search stops at a bracket of 1e-7 min; what
    /// limits the instant is then the rounding noise δ of the range (~1e-5 m), at
    /// δt ≈ √(2δ/r̈): below 1 ms for LEO passes and for Molniya passes near perigee
    /// (checked against a least-squares fit of the range in the tests), more on the
    /// flat minima of high orbits, where the least range is ill-defined in time but its
    /// value is not. The culmination's elevation is good to ~1e-9° for the same reason.
    ///
    /// A pass already up at the search start, or still up at its end, is cut there
    /// (rise or set at the window's edge), and its culmination and closest approach are
    /// those within the window.
    pub fn find_pass(&self, search: &PassSearch) -> Result<PassWindow, OrbitError> {
        let PassSearch {
            start_min,
            span_min,
            min_peak_elevation_deg,
        } = *search;
        if !start_min.is_finite() {
            return Err(invalid(
                Param::SearchStart,
                format!("must be finite, got {start_min} min"),
            ));
        }
        if !(span_min.is_finite() && span_min > 0.0) {
            return Err(invalid(
                Param::SearchSpan,
                format!("must be positive and finite, got {span_min} min"),
            ));
        }
        if span_min > PASS_SEARCH_MAX_SPAN_MIN {
            return Err(invalid(
                Param::SearchSpan,
                format!(
                    "{span_min} min is longer than {PASS_SEARCH_MAX_SPAN_MIN} min (one year of 15 s samples)"
                ),
            ));
        }
        if !min_peak_elevation_deg.is_finite() {
            return Err(invalid(
                Param::MinPeakElevation,
                format!("must be finite, got {min_peak_elevation_deg}"),
            ));
        }
        let step = PASS_SCAN_STEP_MIN;
        let n = (span_min / step).ceil() as usize;
        let end = start_min + span_min;
        // The samples of the current above-horizon run, its rise first.
        let mut run: Vec<PassSample> = Vec::new();
        let mut prev: Option<PassSample> = None;
        let mut tried = Vec::new();
        for k in 0..=n {
            let t = (start_min + k as f64 * step).min(end);
            let s = self.sample(t)?;
            let up = s.el > 0.0;
            let prev_up = prev.is_some_and(|p| p.el > 0.0);
            if up && !prev_up {
                run.clear();
                if let Some(p) = prev {
                    let rise = bisect(|x| self.elevation(x), p.t, t)?;
                    run.push(self.sample(rise)?);
                }
            }
            if up {
                run.push(s);
            }
            let last = k == n;
            if (prev_up && !up) || (up && last) {
                if !up {
                    if let Some(p) = prev {
                        let set = bisect(|x| self.elevation(x), p.t, t)?;
                        run.push(self.sample(set)?);
                    }
                }
                let w = self.window(&run)?;
                if w.culmination_elevation_deg >= min_peak_elevation_deg {
                    return Ok(w);
                }
                tried.push(format!("{:.1}", w.culmination_elevation_deg));
            }
            prev = Some(s);
        }
        Err(OrbitError::NoPass(format!(
            "{} over ({}, {}) between {start_min} and {end} min after the epoch: no pass culminates at or above {min_peak_elevation_deg} deg (culminations found: [{}] deg)",
            self.set.name(),
            self.frame.site.latitude_deg,
            self.frame.site.longitude_deg,
            tried.join(", ")
        )))
    }

    /// The pass of one above-horizon run of samples (rise first, set last).
    fn window(&self, run: &[PassSample]) -> Result<PassWindow, OrbitError> {
        let (first, last) = match (run.first(), run.last()) {
            (Some(a), Some(b)) => (*a, *b),
            _ => return Err(failed("pass search", "an empty pass")),
        };
        let (culmination_min, culmination_elevation_deg) =
            best_extremum(run, |s| s.el, |x| Ok(-self.elevation(x)?), Extremum::Max)?;
        let (closest_min, closest_range_m) =
            best_extremum(run, |s| s.r, |x| self.range(x), Extremum::Min)?;
        Ok(PassWindow {
            rise_min: first.t,
            set_min: last.t,
            culmination_min,
            culmination_elevation_deg,
            closest_min,
            closest_elevation_deg: self.elevation(closest_min)?,
            closest_range_m,
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Extremum {
    Max,
    Min,
}

/// The best extremum of a sampled smooth function over a run of samples: every sampled
/// local extremum (the run's ends included, compared with their one neighbour) refined
/// by golden-section search of `cost` (the function, negated for a maximum) over the
/// neighbouring steps, then to its stationary point ([`stationary_point`]); the instant
/// and the function's value there.
fn best_extremum(
    run: &[PassSample],
    value: impl Fn(&PassSample) -> f64,
    cost: impl Fn(f64) -> Result<f64, OrbitError>,
    kind: Extremum,
) -> Result<(f64, f64), OrbitError> {
    let sign = if kind == Extremum::Max { -1.0 } else { 1.0 };
    let c = |i: usize| sign * value(&run[i]);
    let mut best: Option<(f64, f64)> = None; // (cost, t)
    for i in 0..run.len() {
        let left_ok = i == 0 || c(i) <= c(i - 1);
        let right_ok = i + 1 == run.len() || c(i) <= c(i + 1);
        if !(left_ok && right_ok) {
            continue;
        }
        let lo = run[i.saturating_sub(1)].t;
        let hi = run[(i + 1).min(run.len() - 1)].t;
        let (t, f) = golden_min(&cost, lo, hi, (run[i].t, c(i)))?;
        let (t, f) = stationary_point(&cost, t, run[0].t, run[run.len() - 1].t)?.unwrap_or((t, f));
        if best.is_none_or(|(bf, _)| f < bf) {
            best = Some((f, t));
        }
    }
    let (f, t) = best.ok_or_else(|| failed("pass search", "no extremum in a pass"))?;
    Ok((t, sign * f))
}

/// A root of `f` in [lo, hi] (signs differ or one is zero), 100 halvings.
pub(super) fn bisect(
    f: impl Fn(f64) -> Result<f64, OrbitError>,
    mut lo: f64,
    mut hi: f64,
) -> Result<f64, OrbitError> {
    let neg_lo = f(lo)? < 0.0;
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if (f(mid)? < 0.0) == neg_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Central-difference step of [`stationary_point`], minutes (0.1 s).
const STATIONARY_STEP_MIN: f64 = 0.1 / 60.0;
/// The step of its curvature estimate, minutes (1 s).
const CURVATURE_STEP_MIN: f64 = 1.0 / 60.0;

/// The stationary point of `f` near `t` (a golden-section minimum) by Newton steps on the
/// central difference of `f` itself, (f(t + h) − f(t − h))/2h with h = 0.1 s, and its
/// curvature over 1 s, all evaluated inside [lo, hi] (the pass); None within 1 s of an
/// end, where the curvature is not positive or where the steps do not settle within 1 s
/// of `t`.
///
/// The golden-section search alone is limited by the rounding noise δ of `f`
/// (δt ≈ √(2δ/f̈)); the difference's root by δ/(2h·f̈) and by its truncation,
/// h²·|f⃛|/(6 f̈), both below a microsecond on LEO and Molniya passes.
fn stationary_point(
    f: impl Fn(f64) -> Result<f64, OrbitError>,
    t: f64,
    lo: f64,
    hi: f64,
) -> Result<Option<(f64, f64)>, OrbitError> {
    let (h, big) = (STATIONARY_STEP_MIN, CURVATURE_STEP_MIN);
    let inside = |x: f64| x - big >= lo && x + big <= hi;
    let mut x = t;
    for _ in 0..8 {
        if !inside(x) {
            return Ok(None);
        }
        let f0 = f(x)?;
        let slope = (f(x + h)? - f(x - h)?) / (2.0 * h);
        let curvature = (f(x + big)? + f(x - big)? - 2.0 * f0) / (big * big);
        if !(curvature > 0.0 && slope.is_finite()) {
            return Ok(None);
        }
        let dx = -slope / curvature;
        x += dx;
        if (x - t).abs() > big || !x.is_finite() {
            return Ok(None);
        }
        if dx.abs() < REFINE_TOLERANCE_MIN {
            return Ok(if inside(x) { Some((x, f(x)?)) } else { None });
        }
    }
    Ok(None)
}

/// The minimum of `f` on [lo, hi] by golden-section search, started from a known point
/// `inside` = (t, f(t)) of the bracket (a sample), to a bracket of
/// [`REFINE_TOLERANCE_MIN`]: the instant and f there. `f` is taken to be unimodal on the
/// bracket; the result is never worse than `inside` (nor than the ends, which a minimum at
/// an end converges to).
fn golden_min(
    f: impl Fn(f64) -> Result<f64, OrbitError>,
    mut lo: f64,
    mut hi: f64,
    inside: (f64, f64),
) -> Result<(f64, f64), OrbitError> {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut best = inside;
    let mut keep = |t: f64, v: f64| {
        if v < best.1 {
            best = (t, v);
        }
    };
    let mut a = hi - g * (hi - lo);
    let mut b = lo + g * (hi - lo);
    let (mut fa, mut fb) = (f(a)?, f(b)?);
    keep(a, fa);
    keep(b, fb);
    for _ in 0..200 {
        if hi - lo <= REFINE_TOLERANCE_MIN {
            break;
        }
        if fa < fb {
            hi = b;
            b = a;
            fb = fa;
            a = hi - g * (hi - lo);
            fa = f(a)?;
            keep(a, fa);
        } else {
            lo = a;
            a = b;
            fa = fb;
            b = lo + g * (hi - lo);
            fb = f(b)?;
            keep(b, fb);
        }
    }
    for t in [lo, hi] {
        let v = f(t)?;
        keep(t, v);
    }
    Ok(best)
}
