//! The closed-form track solution from six crossing times (SPEC B.2, corrected formulas).
//!
//! With t_XY = t_Y − t_X,
//!
//! ```text
//! P = 2·t_CA + t_AB − t_CD   (= 4·a·m/s)      Q = 2·t_CE + t_EF − t_CD   (= −4·b·l/s)
//! l = −4·Q·a²·b/(Q²·a² + P²·b²)               m = 4·P·b²·a/(Q²·a² + P²·b²)
//! ```
//!
//! Pair (1, 2), used when |l| ≥ |m|, fixes X0 (the `x0_m` argument) and gives
//!
//! ```text
//! Y0 = (m/l)·(X0 − b) − s²·(t_CD² − t_AB²)/(16·a·l²)
//! ```
//!
//! pair (2, 3), used when |m| > |l|, fixes Y0 (the `y0_m` argument) and gives
//!
//! ```text
//! X0 = (S + 2·(Y0 + a)·l)/(2·m),   S = s²·(t_EF² − t_CD²)/(−8·b·m)
//! ```
//!
//! and then, for both, R from channel 2 and the time t0 at which (X0, Y0) is passed:
//!
//! ```text
//! R  = √( s·t_CD²/4 + ((X0 − b)·m − (Y0 + a)·l)²/s )
//! t0 = (t_C + t_D)/2 + (l·(X0 − b) + m·(Y0 + a))/s
//! ```
//!
//! Both come from w_i = (X0 − c_ix)·m − (Y0 − c_iy)·l and s²·t_i²/4 = R²·s − w_i²: the
//! difference of two channels' equations is *linear* in the offset because w_1 − w_2 =
//! 2·a·l and w_2 − w_3 = −2·b·m are known once (l, m) are. The rule |m| > |l| keeps the
//! divisor (l or m) at least V_f/√2, so every direction works, tracks exactly along OX
//! (m = 0, pair 1–2) and exactly along OY (l = 0, pair 2–3) included.
//!
//! # What six times determine
//! - The mid-pulse times τ_i fix (l, m) *with sign*: the time order fixes the direction
//!   of travel (reversing it swaps every entry with its exit). P and Q are the mid-time
//!   differences 2(τ_1 − τ_2) and 2(τ_3 − τ_2).
//! - The durations fix the offset *with sign*: the durations alone only give |d_i|, the
//!   distance to each centre, but the known difference w_1 − w_2 (or w_2 − w_3) makes the
//!   pair's equation linear, so the side of each centre the track passes is determined;
//!   no mirror track gives the same six times.
//! - They give R (in metres of the picture plane, in the units of a and b) and the clock
//!   time of every point of the track.
//! - They do *not* determine the motion along the radio axis (that needs the radial
//!   velocity V_D: γ), the slant range, or anything about curvature (SPEC B.4).
//! - The closed form uses five combinations (τ_1, τ_2, τ_3 and two durations); the third
//!   duration is redundant. Its mismatch is [`ClosedForm::closure_s`]; the least-squares
//!   solution of [`crate::lsq`] uses all six times and turns the mismatch into a χ².

use crate::error::finite;
use crate::geometry::{BeamOffsets, Channel, CrossingTimes, PlaneVector, Track};
use crate::{Param, TransitError};

/// Which pair of channels the closed form took the track's offset from.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum ChannelPair {
    /// Channels 1 and 2 (centres differ along OY); X0 given, Y0 solved.
    OneTwo,
    /// Channels 2 and 3 (centres differ along OX); Y0 given, X0 solved.
    TwoThree,
}

impl ChannelPair {
    /// "1-2" or "2-3".
    pub fn name(self) -> &'static str {
        match self {
            ChannelPair::OneTwo => "1-2",
            ChannelPair::TwoThree => "2-3",
        }
    }
    /// The channel whose duration the closed form does not use.
    pub fn unused(self) -> Channel {
        match self {
            ChannelPair::OneTwo => Channel::Three,
            ChannelPair::TwoThree => Channel::One,
        }
    }
}

/// The closed-form solution of SPEC B.2.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ClosedForm {
    /// The channel pair used for the offset.
    pub pair: ChannelPair,
    /// P = 2·t_CA + t_AB − t_CD, s.
    pub p_s: f64,
    /// Q = 2·t_CE + t_EF − t_CD, s.
    pub q_s: f64,
    /// The solved track.
    pub track: Track,
    /// The reference point (X0, Y0) of the track, m: X0 given for pair 1–2, Y0 for 2–3.
    pub point_m: PlaneVector,
    /// Time at which the track passes `point_m`, s (clock of the measured times).
    pub t0_s: f64,
    /// Beam radius R, m.
    pub r_m: f64,
    /// Duration of the unused channel predicted by the solution, s.
    pub predicted_unused_duration_s: f64,
    /// Measured minus predicted duration of the unused channel, s (zero for times of an
    /// exact straight track through three equal circles).
    pub closure_s: f64,
}

impl ClosedForm {
    /// l, m/s.
    pub fn l_mps(&self) -> f64 {
        self.track.velocity_mps().x
    }
    /// m, m/s.
    pub fn m_mps(&self) -> f64 {
        self.track.velocity_mps().y
    }
    /// V_f = √(l² + m²), m/s.
    pub fn v_f_mps(&self) -> f64 {
        self.track.speed_mps()
    }
    /// μ = atan2(m, l), radians.
    pub fn mu_rad(&self) -> f64 {
        self.track.heading_rad()
    }
}

/// The inclination γ = arccos(V_f/√(V_f² + V_D²)) of the track to the picture plane
/// (SPEC B.2), radians in [0, π/2]; V_D is the radial velocity (its sign is not kept).
pub fn inclination_rad(v_f_mps: f64, v_d_mps: f64) -> Result<f64, TransitError> {
    finite(Param::PictureSpeed, v_f_mps)?;
    finite(Param::RadialVelocity, v_d_mps)?;
    let v = v_f_mps.hypot(v_d_mps);
    if v == 0.0 {
        return Err(TransitError::BadVelocity {
            l_mps: v_f_mps,
            m_mps: 0.0,
        });
    }
    Ok((v_f_mps.abs() / v).clamp(0.0, 1.0).acos())
}

/// The closed form of SPEC B.2 (corrected). `x0_m` is the X0 used with pair 1–2,
/// `y0_m` the Y0 used with pair 2–3 (see the module docs for the choice).
///
/// Errors: non-finite X0/Y0; P = Q = 0 (the three chords share one mid-time, which no
/// finite velocity gives); a solution that is not finite; a solved track that misses the
/// unused channel's circle (its measured duration cannot come from this track).
pub fn closed_form(
    offsets: BeamOffsets,
    times: CrossingTimes,
    x0_m: f64,
    y0_m: f64,
) -> Result<ClosedForm, TransitError> {
    finite(Param::ReferenceX, x0_m)?;
    finite(Param::ReferenceY, y0_m)?;
    let (a, b) = (offsets.a_m(), offsets.b_m());
    let t = times.to_array();
    let (ta, tb, tc, td, te, tf) = (t[0], t[1], t[2], t[3], t[4], t[5]);
    let (t_ab, t_cd, t_ef) = (tb - ta, td - tc, tf - te);
    let p = 2.0 * (ta - tc) + t_ab - t_cd;
    let q = 2.0 * (te - tc) + t_ef - t_cd;
    let den = q * q * a * a + p * p * b * b;
    if den.is_nan() || den <= 0.0 || !den.is_finite() {
        return Err(TransitError::Inconsistent(format!(
            "P = {p} s and Q = {q} s: the three pulses share one mid-time, which no finite velocity gives"
        )));
    }
    let l = -4.0 * q * a * a * b / den;
    let m = 4.0 * p * b * b * a / den;
    let s = l * l + m * m;
    let (pair, x0, y0) = if m.abs() > l.abs() {
        let big_s = s * s * (t_ef * t_ef - t_cd * t_cd) / (-8.0 * b * m);
        let x0 = (big_s + 2.0 * (y0_m + a) * l) / (2.0 * m);
        (ChannelPair::TwoThree, x0, y0_m)
    } else {
        let y0 = (m / l) * (x0_m - b) - s * s * (t_cd * t_cd - t_ab * t_ab) / (16.0 * a * l * l);
        (ChannelPair::OneTwo, x0_m, y0)
    };
    let w2 = (x0 - b) * m - (y0 + a) * l;
    let r = (s * t_cd * t_cd / 4.0 + w2 * w2 / s).sqrt();
    let t0 = 0.5 * (tc + td) + (l * (x0 - b) + m * (y0 + a)) / s;
    if ![l, m, x0, y0, r, t0].iter().all(|v| v.is_finite()) || r <= 0.0 {
        return Err(TransitError::Inconsistent(format!(
            "the closed form gives no finite solution (l = {l}, m = {m}, X0 = {x0}, Y0 = {y0}, R = {r}, t0 = {t0})"
        )));
    }
    let point = PlaneVector::new(x0, y0);
    let track = Track::through(point, t0, PlaneVector::new(l, m))?;
    let unused = pair.unused();
    let d = track.signed_distance_m(offsets.centre(unused));
    let h2 = r * r - d * d;
    let measured = times.duration_s(unused);
    if h2 < 0.0 {
        return Err(TransitError::Inconsistent(format!(
            "the track fitted to channels {} misses channel {} (distance {:.6e} m > R = {:.6e} m), yet channel {} lasted {:.6e} s",
            pair.name(),
            unused.number(),
            d.abs(),
            r,
            unused.number(),
            measured
        )));
    }
    let predicted = 2.0 * h2.sqrt() / s.sqrt();
    Ok(ClosedForm {
        pair,
        p_s: p,
        q_s: q,
        track,
        point_m: point,
        t0_s: t0,
        r_m: r,
        predicted_unused_duration_s: predicted,
        closure_s: measured - predicted,
    })
}

/// Check the closed form's redundant duration: error when |closure| exceeds
/// `max_relative` times the mean of the three durations. The message names the channel
/// and both durations.
pub fn check_closure(
    sol: &ClosedForm,
    times: CrossingTimes,
    max_relative: f64,
) -> Result<(), TransitError> {
    let mean = Channel::ALL
        .iter()
        .map(|&c| times.duration_s(c))
        .sum::<f64>()
        / 3.0;
    let rel = sol.closure_s.abs() / mean;
    if rel > max_relative || !rel.is_finite() {
        let ch = sol.pair.unused();
        return Err(TransitError::Inconsistent(format!(
            "channel {} lasted {:.9e} s but the track from channels {} predicts {:.9e} s (mismatch {:.3e} of the mean duration, tolerance {:.1e})",
            ch.number(),
            times.duration_s(ch),
            sol.pair.name(),
            sol.predicted_unused_duration_s,
            rel,
            max_relative
        )));
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::geometry::{crossing_times, Beams};
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn solve_track(a: f64, b: f64, r: f64, track: Track, x0: f64, y0: f64) -> ClosedForm {
        let off = BeamOffsets::new(a, b).unwrap();
        let beams = Beams::new(off, r).unwrap();
        let times = crossing_times(&beams, &track).unwrap();
        closed_form(off, times, x0, y0).unwrap()
    }

    fn assert_recovers(a: f64, b: f64, r: f64, truth: Track, x0: f64, y0: f64, tol: f64) {
        let sol = solve_track(a, b, r, truth, x0, y0);
        let v = truth.velocity_mps();
        let scale = truth.speed_mps();
        assert!(
            (sol.l_mps() - v.x).abs() <= tol * scale,
            "l {} vs {}",
            sol.l_mps(),
            v.x
        );
        assert!(
            (sol.m_mps() - v.y).abs() <= tol * scale,
            "m {} vs {}",
            sol.m_mps(),
            v.y
        );
        assert_relative_eq!(sol.r_m, r, max_relative = tol);
        // The reference point lies on the true track and is passed at t0.
        let len = a.max(b).max(r);
        assert!(truth.signed_distance_m(sol.point_m).abs() <= tol * len);
        assert!((truth.time_at(sol.point_m) - sol.t0_s).abs() <= tol * len / scale);
        assert!((sol.track.offset_m() - truth.offset_m()).abs() <= tol * len);
        assert!(sol.closure_s.abs() <= tol * len / scale);
        match sol.pair {
            ChannelPair::OneTwo => assert_eq!(sol.point_m.x, x0),
            ChannelPair::TwoThree => assert_eq!(sol.point_m.y, y0),
        }
    }

    #[test]
    fn contract_example_along_ox() {
        let tr = Track::through(
            PlaneVector::new(0.0, 0.0),
            0.0,
            PlaneVector::new(1000.0, 0.0),
        )
        .unwrap();
        let sol = solve_track(300.0, 400.0, 800.0, tr, 0.0, 0.0);
        assert_eq!(sol.pair, ChannelPair::OneTwo);
        assert_relative_eq!(sol.l_mps(), 1000.0, max_relative = 1e-12);
        assert!(sol.m_mps().abs() < 1e-9);
        assert_relative_eq!(sol.r_m, 800.0, max_relative = 1e-12);
        assert!(sol.point_m.y.abs() < 1e-9);
        assert!(sol.t0_s.abs() < 1e-12);
    }

    #[test]
    fn exact_axis_directions() {
        for (l, m) in [
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, 1.0),
            (0.0, -1.0),
            (1.0, 1.0),
            (-1.0, 1.0),
        ] {
            for (a, b, r) in [
                (300.0f64, 400.0, 800.0),
                (1000.0, 200.0, 1500.0),
                (5.0, 50.0, 80.0),
            ] {
                let v = PlaneVector::new(l * 7000.0, m * 7000.0);
                let tr = Track::from_offset(0.1 * a.min(b), 12.0, v).unwrap();
                assert_recovers(a, b, r, tr, 0.0, 0.0, 1e-9);
                assert_recovers(a, b, r, tr, -0.3 * b, 0.2 * a, 1e-9);
            }
        }
    }

    #[test]
    fn no_finite_velocity_is_an_error() {
        let off = BeamOffsets::new(300.0, 400.0).unwrap();
        let t = CrossingTimes::new([0.0, 1.0, 0.0, 1.0, 0.0, 1.0]).unwrap();
        let e = closed_form(off, t, 0.0, 0.0).unwrap_err();
        assert!(e.to_string().contains("mid-time"), "{e}");
    }

    #[test]
    fn impossible_durations_are_flagged() {
        let off = BeamOffsets::new(300.0, 400.0).unwrap();
        let beams = Beams::new(off, 800.0).unwrap();
        let tr = Track::from_offset(50.0, 0.0, PlaneVector::new(1000.0, 100.0)).unwrap();
        let mut t = crossing_times(&beams, &tr).unwrap().to_array();
        // Stretch channel 3 by 10 %: no straight track through equal circles does that.
        let mid = 0.5 * (t[4] + t[5]);
        let half = 0.5 * (t[5] - t[4]) * 1.1;
        t[4] = mid - half;
        t[5] = mid + half;
        let times = CrossingTimes::new(t).unwrap();
        let sol = closed_form(off, times, 0.0, 0.0).unwrap();
        assert!(sol.closure_s > 0.0);
        let e = check_closure(&sol, times, 1e-3).unwrap_err();
        assert!(e.to_string().contains("channel 3"), "{e}");
        // Exact times pass the same check.
        let exact = crossing_times(&beams, &tr).unwrap();
        let sol = closed_form(off, exact, 0.0, 0.0).unwrap();
        check_closure(&sol, exact, 1e-9).unwrap();
    }

    #[test]
    fn inclination() {
        assert_relative_eq!(
            inclination_rad(1.0, 1.0).unwrap(),
            core::f64::consts::FRAC_PI_4
        );
        assert_eq!(inclination_rad(5.0, 0.0).unwrap(), 0.0);
        assert!(inclination_rad(0.0, 0.0).is_err());
        assert!(inclination_rad(f64::NAN, 0.0).is_err());
    }

    /// A random track that hits all three beams: direction anywhere on the circle,
    /// offset within the band where every circle is crossed with some margin.
    pub(crate) fn arb_case() -> impl Strategy<Value = (f64, f64, f64, Track, f64, f64)> {
        (
            1.0f64..2000.0,
            0.2f64..5.0,
            1.05f64..3.0,
            -core::f64::consts::PI..core::f64::consts::PI,
            -0.9f64..0.9,
            10.0f64..20000.0,
            -100.0f64..100.0,
            -1.0f64..1.0,
            -1.0f64..1.0,
        )
            .prop_map(|(a, ratio, rf, mu, frac, v, tca, fx, fy)| {
                let b = a * ratio;
                let r = rf * a.hypot(b);
                let u = PlaneVector::new(mu.cos(), mu.sin());
                let n = PlaneVector::new(u.y, -u.x);
                // Offsets p with |p − c_i·n̂| < R for every centre.
                let off = BeamOffsets::new(a, b).unwrap();
                let proj: Vec<f64> = Channel::ALL.iter().map(|&c| off.centre(c).dot(n)).collect();
                let lo = proj.iter().cloned().fold(f64::MIN, f64::max) - r;
                let hi = proj.iter().cloned().fold(f64::MAX, f64::min) + r;
                let p = 0.5 * (lo + hi) + 0.5 * frac * (hi - lo);
                let tr = Track::from_offset(p, tca, u * v).unwrap();
                (a, b, r, tr, fx * b, fy * a)
            })
    }

    proptest! {
        #[test]
        fn closed_form_round_trip((a, b, r, tr, x0, y0) in arb_case()) {
            assert_recovers(a, b, r, tr, x0, y0, 1e-8);
        }
    }
}
