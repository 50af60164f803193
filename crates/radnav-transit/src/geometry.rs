//! Picture-plane geometry and the forward model of the beam crossings (SPEC B.1).
//!
//! The picture plane is perpendicular to the radio axis at the object's slant range; OX is
//! horizontal toward increasing azimuth, OY toward increasing elevation. Each of the three
//! receive beams meets the plane in a circle of one radius R:
//!
//! ```text
//! channel 1 (entry A, exit B): centre ( b,  a)
//! channel 2 (entry C, exit D): centre ( b, −a)
//! channel 3 (entry E, exit F): centre (−b, −a)
//! ```
//!
//! A straight track X = X0 + l·t, Y = Y0 + m·t crosses circle i (centre c_i) during
//!
//! ```text
//! τ_i = t_ca + (c_i · u)/s,          u = (l, m), s = l² + m²   (mid-chord time)
//! d_i = p − c_i · n̂,                n̂ = (m, −l)/√s           (signed distance to c_i)
//! h_i = √(R² − d_i²)/√s                                     (half the chord's duration)
//! entry = τ_i − h_i,  exit = τ_i + h_i
//! ```
//!
//! where p is the track's signed offset from the origin O (p = (X·m − Y·l)/√s for any of
//! its points, so p > 0 when O lies to the left of the direction of travel) and t_ca the
//! time of its closest approach to O. In SPEC B.2's notation w_i = d_i·√s.
//!
//! This module is the forward model only; it knows nothing of the inverse in
//! [`crate::solve`], so that tests can check one against the other.

use crate::error::{finite, positive};
use crate::{Param, TransitError};
use core::ops::{Add, Mul, Sub};

/// A 2-vector in the picture plane (SPEC B.1): a point (m) or a velocity (m/s), with
/// components along OX and OY. A distinct type from the topocentric vectors of
/// [`crate::topocentric`], so that the frames cannot be mixed by mistake.
#[derive(Copy, Clone, Debug, PartialEq, Default)]
pub struct PlaneVector {
    /// Component along OX (horizontal, toward increasing azimuth).
    pub x: f64,
    /// Component along OY (toward increasing elevation).
    pub y: f64,
}

impl PlaneVector {
    /// The vector (x, y).
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }
    /// Scalar product.
    pub fn dot(self, o: Self) -> f64 {
        self.x * o.x + self.y * o.y
    }
    /// Euclidean norm.
    pub fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }
    /// The 2-D cross product (z component) `self.x·o.y − self.y·o.x`.
    pub fn cross(self, o: Self) -> f64 {
        self.x * o.y - self.y * o.x
    }
    /// True when both components are finite.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

impl Add for PlaneVector {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y)
    }
}
impl Sub for PlaneVector {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y)
    }
}
impl Mul<f64> for PlaneVector {
    type Output = Self;
    fn mul(self, s: f64) -> Self {
        Self::new(self.x * s, self.y * s)
    }
}

/// The beam offsets of SPEC B.1: `b` along OX, `a` along OY, metres in the picture plane
/// (both > 0). These are the instrument's known constants; the radius R is solved for.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct BeamOffsets {
    a_m: f64,
    b_m: f64,
}

impl BeamOffsets {
    /// Offsets `a` (along OY) and `b` (along OX), metres. Errors unless both are positive
    /// and finite.
    pub fn new(a_m: f64, b_m: f64) -> Result<Self, TransitError> {
        Ok(Self {
            a_m: positive(Param::BeamA, a_m)?,
            b_m: positive(Param::BeamB, b_m)?,
        })
    }
    /// Offset a along OY, m.
    pub fn a_m(self) -> f64 {
        self.a_m
    }
    /// Offset b along OX, m.
    pub fn b_m(self) -> f64 {
        self.b_m
    }
    /// Centre of a channel's circle, m (SPEC B.1).
    pub fn centre(self, ch: Channel) -> PlaneVector {
        match ch {
            Channel::One => PlaneVector::new(self.b_m, self.a_m),
            Channel::Two => PlaneVector::new(self.b_m, -self.a_m),
            Channel::Three => PlaneVector::new(-self.b_m, -self.a_m),
        }
    }
}

/// One of the three receive channels (SPEC B.1).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Channel 1: centre (b, a), entry A, exit B.
    One,
    /// Channel 2: centre (b, −a), entry C, exit D.
    Two,
    /// Channel 3: centre (−b, −a), entry E, exit F.
    Three,
}

impl Channel {
    /// The three channels in order.
    pub const ALL: [Channel; 3] = [Channel::One, Channel::Two, Channel::Three];

    /// The channel's number, 1–3.
    pub fn number(self) -> u8 {
        self.index() as u8 + 1
    }
    /// 0-based index.
    pub fn index(self) -> usize {
        match self {
            Channel::One => 0,
            Channel::Two => 1,
            Channel::Three => 2,
        }
    }
    /// Letter of the entry time (A, C, E).
    pub fn entry_letter(self) -> char {
        ['A', 'C', 'E'][self.index()]
    }
    /// Letter of the exit time (B, D, F).
    pub fn exit_letter(self) -> char {
        ['B', 'D', 'F'][self.index()]
    }
}

/// The three beams' cross-sections in the picture plane: offsets and the common radius R
/// (SPEC B.1; R = D·ρ for an angular radius ρ at the detection threshold).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Beams {
    /// Offsets a, b.
    pub offsets: BeamOffsets,
    radius_m: f64,
}

impl Beams {
    /// Beams of radius `radius_m` (> 0) at `offsets`.
    pub fn new(offsets: BeamOffsets, radius_m: f64) -> Result<Self, TransitError> {
        Ok(Self {
            offsets,
            radius_m: positive(Param::BeamRadius, radius_m)?,
        })
    }
    /// The common radius R, m.
    pub fn radius_m(self) -> f64 {
        self.radius_m
    }
}

/// A straight track in the picture plane (SPEC B.1), stored as its velocity (l, m), its
/// signed offset p from the origin and the time t_ca of its closest approach to the origin.
///
/// The point of closest approach is p·n̂ with n̂ = (m, −l)/√s; the position at time t is
/// p·n̂ + (t − t_ca)·(l, m).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Track {
    velocity_mps: PlaneVector,
    offset_m: f64,
    t_ca_s: f64,
}

impl Track {
    /// The track through `point_m` at time `time_s` with velocity `velocity_mps`.
    /// Errors on a zero or non-finite velocity, or a non-finite point or time.
    pub fn through(
        point_m: PlaneVector,
        time_s: f64,
        velocity_mps: PlaneVector,
    ) -> Result<Self, TransitError> {
        finite(Param::TrackPointX, point_m.x)?;
        finite(Param::TrackPointY, point_m.y)?;
        finite(Param::TrackTime, time_s)?;
        let s = check_velocity(velocity_mps)?;
        let offset_m = point_m.cross(velocity_mps) / s.sqrt();
        let t_ca_s = time_s - point_m.dot(velocity_mps) / s;
        Ok(Self {
            velocity_mps,
            offset_m,
            t_ca_s,
        })
    }

    /// The track with signed offset `offset_m` from the origin, closest to the origin at
    /// `t_ca_s`, with velocity `velocity_mps`.
    pub fn from_offset(
        offset_m: f64,
        t_ca_s: f64,
        velocity_mps: PlaneVector,
    ) -> Result<Self, TransitError> {
        finite(Param::TrackOffset, offset_m)?;
        finite(Param::TrackTca, t_ca_s)?;
        check_velocity(velocity_mps)?;
        Ok(Self {
            velocity_mps,
            offset_m,
            t_ca_s,
        })
    }

    /// Picture-plane velocity (l, m), m/s.
    pub fn velocity_mps(&self) -> PlaneVector {
        self.velocity_mps
    }
    /// Signed offset p of the track from the origin, m (positive when the origin is to the
    /// left of the direction of travel).
    pub fn offset_m(&self) -> f64 {
        self.offset_m
    }
    /// Time of closest approach to the origin, s.
    pub fn t_ca_s(&self) -> f64 {
        self.t_ca_s
    }
    /// s = l² + m², m²/s².
    pub fn speed_squared(&self) -> f64 {
        self.velocity_mps.dot(self.velocity_mps)
    }
    /// V_f = √(l² + m²), m/s (SPEC B.2).
    pub fn speed_mps(&self) -> f64 {
        self.velocity_mps.norm()
    }
    /// μ = atan2(m, l), the track's angle to OX, radians in (−π, π] (SPEC B.2).
    pub fn heading_rad(&self) -> f64 {
        self.velocity_mps.y.atan2(self.velocity_mps.x)
    }
    /// Unit normal n̂ = (m, −l)/√s (the offset's direction).
    pub fn normal(&self) -> PlaneVector {
        let v = self.speed_mps();
        PlaneVector::new(self.velocity_mps.y / v, -self.velocity_mps.x / v)
    }
    /// Position at time `t_s`, m.
    pub fn point_at(&self, t_s: f64) -> PlaneVector {
        self.normal() * self.offset_m + self.velocity_mps * (t_s - self.t_ca_s)
    }
    /// Time at which the track passes the foot of the perpendicular from `point_m`, s
    /// (for a point of the track: the time it is passed).
    pub fn time_at(&self, point_m: PlaneVector) -> f64 {
        self.t_ca_s + point_m.dot(self.velocity_mps) / self.speed_squared()
    }
    /// Signed distance d = p − c·n̂ of the track from the point `c`, m (positive when `c`
    /// lies to the left of the direction of travel).
    pub fn signed_distance_m(&self, c: PlaneVector) -> f64 {
        self.offset_m - c.dot(self.normal())
    }
    /// The track's point with abscissa `x_m`, or `None` when the track is parallel to OY.
    pub fn point_at_x(&self, x_m: f64) -> Option<PlaneVector> {
        let PlaneVector { x: l, y: m } = self.velocity_mps;
        if l == 0.0 {
            return None;
        }
        // X·m − Y·l = p·√s.
        Some(PlaneVector::new(
            x_m,
            (x_m * m - self.offset_m * self.speed_mps()) / l,
        ))
    }
    /// The track's point with ordinate `y_m`, or `None` when the track is parallel to OX.
    pub fn point_at_y(&self, y_m: f64) -> Option<PlaneVector> {
        let PlaneVector { x: l, y: m } = self.velocity_mps;
        if m == 0.0 {
            return None;
        }
        Some(PlaneVector::new(
            (y_m * l + self.offset_m * self.speed_mps()) / m,
            y_m,
        ))
    }
}

fn check_velocity(v: PlaneVector) -> Result<f64, TransitError> {
    let s = v.dot(v);
    if v.is_finite() && s > 0.0 && s.is_finite() {
        Ok(s)
    } else {
        Err(TransitError::BadVelocity {
            l_mps: v.x,
            m_mps: v.y,
        })
    }
}

/// The six crossing times t_A … t_F, seconds on any common clock (SPEC B.2). Constructed
/// only through [`CrossingTimes::new`], which checks them.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct CrossingTimes {
    times_s: [f64; 6],
}

impl CrossingTimes {
    /// Times `[t_A, t_B, t_C, t_D, t_E, t_F]`, s. Errors on a non-finite time or a channel
    /// whose exit precedes its entry (a zero duration — a tangent track — is accepted).
    pub fn new(times_s: [f64; 6]) -> Result<Self, TransitError> {
        if let Some((i, &t)) = times_s.iter().enumerate().find(|(_, t)| !t.is_finite()) {
            return Err(TransitError::NonFiniteTime {
                crossing: letter(i),
                value: t,
            });
        }
        for ch in Channel::ALL {
            let (e, x) = (times_s[2 * ch.index()], times_s[2 * ch.index() + 1]);
            if x < e {
                return Err(TransitError::ExitBeforeEntry {
                    channel: ch.number(),
                    entry: ch.entry_letter(),
                    exit: ch.exit_letter(),
                    entry_s: e,
                    exit_s: x,
                });
            }
        }
        Ok(Self { times_s })
    }
    /// The times as `[t_A, …, t_F]`.
    pub fn to_array(self) -> [f64; 6] {
        self.times_s
    }
    /// Entry time of a channel, s.
    pub fn entry_s(self, ch: Channel) -> f64 {
        self.times_s[2 * ch.index()]
    }
    /// Exit time of a channel, s.
    pub fn exit_s(self, ch: Channel) -> f64 {
        self.times_s[2 * ch.index() + 1]
    }
    /// Duration of a channel's pulse, s (t_AB, t_CD, t_EF).
    pub fn duration_s(self, ch: Channel) -> f64 {
        self.exit_s(ch) - self.entry_s(ch)
    }
    /// Mid-pulse time of a channel, s.
    pub fn midpoint_s(self, ch: Channel) -> f64 {
        0.5 * (self.entry_s(ch) + self.exit_s(ch))
    }
}

/// The letter A–F of time index 0–5.
pub fn letter(i: usize) -> char {
    ['A', 'B', 'C', 'D', 'E', 'F']
        .get(i)
        .copied()
        .unwrap_or('?')
}

/// Forward model (SPEC B.1): the crossing times of `track` through `beams`.
///
/// Errors with [`TransitError::MissesBeam`] (naming the channel) when the track does not
/// meet a circle; a tangent track gives a zero duration.
pub fn crossing_times(beams: &Beams, track: &Track) -> Result<CrossingTimes, TransitError> {
    let s = track.speed_squared();
    let v = s.sqrt();
    let r = beams.radius_m();
    let mut out = [0.0; 6];
    for ch in Channel::ALL {
        let c = beams.offsets.centre(ch);
        let d = track.signed_distance_m(c);
        let h2 = r * r - d * d;
        if h2 < 0.0 {
            return Err(TransitError::MissesBeam {
                channel: ch.number(),
                distance_m: d.abs(),
                radius_m: r,
            });
        }
        let tau = track.time_at(c);
        let h = h2.sqrt() / v;
        out[2 * ch.index()] = tau - h;
        out[2 * ch.index() + 1] = tau + h;
    }
    CrossingTimes::new(out)
}

/// Number of track parameters in [`crossing_jacobian`]: (l, m, p, R, t_ca).
pub const N_PARAMS: usize = 5;

/// Jacobian of the six crossing times with respect to θ = (l, m, p, R, t_ca): row k is
/// ∂t_k/∂θ (t_A … t_F), analytic (SPEC B.1 forward model; checked against finite
/// differences in the tests).
///
/// Errors when the track misses a beam or is tangent to one (the derivative of a chord's
/// duration is infinite there).
pub fn crossing_jacobian(
    beams: &Beams,
    track: &Track,
) -> Result<[[f64; N_PARAMS]; 6], TransitError> {
    let PlaneVector { x: l, y: m } = track.velocity_mps();
    let s = track.speed_squared();
    let v = s.sqrt();
    let r = beams.radius_m();
    let mut j = [[0.0; N_PARAMS]; 6];
    for ch in Channel::ALL {
        let c = beams.offsets.centre(ch);
        // τ = t_ca + k/s with k = c·u.
        let k = c.x * l + c.y * m;
        let dtau = [
            c.x / s - 2.0 * k * l / (s * s),
            c.y / s - 2.0 * k * m / (s * s),
            0.0,
            0.0,
            1.0,
        ];
        // d = p − g/v with g = c_x·m − c_y·l.
        let g = c.x * m - c.y * l;
        let d = track.offset_m() - g / v;
        let dd = [
            (c.y * v + g * l / v) / s,
            -(c.x * v - g * m / v) / s,
            1.0,
            0.0,
            0.0,
        ];
        let h2 = r * r - d * d;
        if h2 <= 0.0 {
            return Err(TransitError::MissesBeam {
                channel: ch.number(),
                distance_m: d.abs(),
                radius_m: r,
            });
        }
        // h = H/v with H = √(R² − d²).
        let hh = h2.sqrt();
        let dh_dd = -d / (hh * v);
        let dh = [
            dh_dd * dd[0] - hh * l / (v * s),
            dh_dd * dd[1] - hh * m / (v * s),
            dh_dd * dd[2],
            r / (hh * v),
            0.0,
        ];
        for p in 0..N_PARAMS {
            j[2 * ch.index()][p] = dtau[p] - dh[p];
            j[2 * ch.index() + 1][p] = dtau[p] + dh[p];
        }
    }
    Ok(j)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn beams() -> Beams {
        Beams::new(BeamOffsets::new(300.0, 400.0).unwrap(), 800.0).unwrap()
    }

    #[test]
    fn track_along_ox_matches_chord_geometry() {
        // The contract-check example: along OX through the origin at 1000 m/s.
        let t = Track::through(
            PlaneVector::new(0.0, 0.0),
            0.0,
            PlaneVector::new(1000.0, 0.0),
        )
        .unwrap();
        let ct = crossing_times(&beams(), &t).unwrap().to_array();
        let h = (800.0f64.powi(2) - 300.0f64.powi(2)).sqrt();
        let want = [
            (400.0 - h) / 1000.0,
            (400.0 + h) / 1000.0,
            (400.0 - h) / 1000.0,
            (400.0 + h) / 1000.0,
            (-400.0 - h) / 1000.0,
            (-400.0 + h) / 1000.0,
        ];
        for k in 0..6 {
            assert_relative_eq!(ct[k], want[k], epsilon = 1e-15, max_relative = 1e-13);
        }
    }

    #[test]
    fn track_point_parametrisations_agree() {
        let v = PlaneVector::new(-300.0, 700.0);
        let p0 = PlaneVector::new(120.0, -50.0);
        let t = Track::through(p0, 3.0, v).unwrap();
        let q = t.point_at(3.0);
        assert_relative_eq!(q.x, p0.x, epsilon = 1e-12);
        assert_relative_eq!(q.y, p0.y, epsilon = 1e-12);
        assert_relative_eq!(t.time_at(p0), 3.0, epsilon = 1e-14);
        let px = t.point_at_x(120.0).unwrap();
        assert_relative_eq!(px.y, -50.0, epsilon = 1e-12);
        let py = t.point_at_y(-50.0).unwrap();
        assert_relative_eq!(py.x, 120.0, epsilon = 1e-12);
        // The origin is at distance |p| and on the side the sign says.
        let foot = t.point_at(t.t_ca_s());
        assert_relative_eq!(foot.norm(), t.offset_m().abs(), epsilon = 1e-12);
        assert_relative_eq!(t.signed_distance_m(PlaneVector::default()), t.offset_m());
        // p > 0 ⇔ the origin is to the left of travel: cross(v, O − foot) > 0.
        assert!(v.cross(PlaneVector::default() - foot) * t.offset_m() > 0.0);
    }

    #[test]
    fn missing_a_beam_is_an_error_naming_it() {
        // Along OX high above: misses channels 2 and 3 (centres at y = −300).
        let t = Track::through(
            PlaneVector::new(0.0, 600.0),
            0.0,
            PlaneVector::new(1.0, 0.0),
        )
        .unwrap();
        let e = crossing_times(&beams(), &t).unwrap_err();
        assert!(
            matches!(e, TransitError::MissesBeam { channel: 2, .. }),
            "{e}"
        );
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(BeamOffsets::new(0.0, 1.0).is_err());
        assert!(BeamOffsets::new(1.0, -1.0).is_err());
        assert!(BeamOffsets::new(f64::NAN, 1.0).is_err());
        assert!(Beams::new(BeamOffsets::new(1.0, 1.0).unwrap(), 0.0).is_err());
        assert!(Track::through(PlaneVector::default(), 0.0, PlaneVector::default()).is_err());
        let e = CrossingTimes::new([0.0, 1.0, 0.5, 0.4, 0.0, 1.0]).unwrap_err();
        assert!(e.to_string().contains("channel 2"), "{e}");
        assert!(e.to_string().contains("t_D"), "{e}");
        let e = CrossingTimes::new([0.0, 1.0, 0.5, f64::INFINITY, 0.0, 1.0]).unwrap_err();
        assert!(e.to_string().contains("t_D"), "{e}");
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let b = beams();
        let base = [640.0, -410.0, 37.0, 800.0, 2.5];
        let make = |th: [f64; 5]| {
            let bb = Beams::new(b.offsets, th[3]).unwrap();
            let tr = Track::from_offset(th[2], th[4], PlaneVector::new(th[0], th[1])).unwrap();
            (bb, tr)
        };
        let (bb, tr) = make(base);
        let j = crossing_jacobian(&bb, &tr).unwrap();
        for p in 0..N_PARAMS {
            let step = 1e-5 * base[p].abs().max(1.0);
            let mut hi = base;
            hi[p] += step;
            let mut lo = base;
            lo[p] -= step;
            let (b1, t1) = make(hi);
            let (b0, t0) = make(lo);
            let th = crossing_times(&b1, &t1).unwrap().to_array();
            let tl = crossing_times(&b0, &t0).unwrap().to_array();
            for k in 0..6 {
                let fd = (th[k] - tl[k]) / (2.0 * step);
                assert_relative_eq!(j[k][p], fd, epsilon = 1e-9, max_relative = 1e-6);
            }
        }
    }
}
