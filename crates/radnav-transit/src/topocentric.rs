//! From the picture plane to the station's frames (SPEC B.3).
//!
//! The station sits at a geodetic site (WGS84 latitude, longitude, height); its radio
//! axis points at azimuth Az (from north toward east) and elevation El. In the site's
//! east-north-up (ENU) frame the radio axis and the picture-plane axes are
//!
//! ```text
//! e_r = ( sin Az·cos El,  cos Az·cos El,  sin El)     (radio axis, toward the object)
//! e_x = ( cos Az,        −sin Az,         0     )     (OX: horizontal, increasing azimuth)
//! e_y = (−sin Az·sin El, −cos Az·sin El,  cos El)     (OY: increasing elevation)
//! ```
//!
//! (e_x × e_y = −e_r: seen from the station looking along the axis, OX is to the right
//! and OY up.) A picture-plane point (X, Y) at slant range D, moving with (l, m) and
//! radial velocity V_D (range rate, positive receding), is at
//!
//! ```text
//! position = D·normalize(e_r + (X/D)·e_x + (Y/D)·e_y)      (the measured range is kept)
//! velocity ≈ l·e_x + m·e_y + V_D·e_r
//! ```
//!
//! The frames themselves — the bearings, WGS84 → ECEF and the ENU ↔ ECEF rotation — are
//! done by the `sguaba` crate (its `Bearing`, `Wgs84` and
//! `RigidBodyTransform::ecef_to_enu_at`); the tests check them against the textbook
//! formulas written out independently. The public API returns plain typed vectors
//! ([`EnuVector`], [`EcefVector`]) so that callers need neither `sguaba` nor `uom`.
//!
//! ```
//! use radnav_transit::geometry::PlaneVector;
//! use radnav_transit::topocentric::{Site, Station};
//!
//! let site = Site { latitude_deg: 50.0, longitude_deg: 30.0, height_m: 0.0 };
//! let station = Station::new(site, 90.0, 30.0).unwrap(); // axis due east, 30° up
//! // On the axis at 400 km, moving along OX at 1 km/s, receding at 200 m/s.
//! let s = station
//!     .state(PlaneVector::new(0.0, 0.0), PlaneVector::new(1000.0, 0.0), 4.0e5, 200.0)
//!     .unwrap();
//! assert!((s.azimuth_rad.to_degrees() - 90.0).abs() < 1e-9);
//! assert!((s.elevation_rad.to_degrees() - 30.0).abs() < 1e-9);
//! // OX is horizontal toward increasing azimuth: at Az = 90° that is south.
//! assert!((s.velocity_enu_mps.y() + 1000.0).abs() < 1e-9);
//! ```

// Index loops read like the matrix algebra they implement.
#![allow(clippy::needless_range_loop)]

use crate::error::{finite, positive};
use crate::errors::sandwich;
use crate::geometry::{PlaneVector, Track, N_PARAMS};
use crate::{Param, TransitError};
use radnav_core::frame::{Frame, FrameVector};
use sguaba::math::RigidBodyTransform;
use sguaba::systems::{Ecef as SgEcef, Wgs84};
use sguaba::{Bearing, Coordinate, Vector};
use uom::si::angle::{degree, radian};
use uom::si::f64::{Angle, Length, Velocity};
use uom::si::length::meter;
use uom::si::velocity::meter_per_second;

sguaba::system!(
    /// The site's local east-north-up frame (sguaba's type, internal). It is the one ENU
    /// system of the crate: the station geometry and the orbit pass (`orbit::SiteFrame`)
    /// both transform through [`ecef_to_site_enu`].
    pub(crate) struct SiteEnu using ENU
);

/// The ECEF → ENU transform of `site` (WGS84 geodetic latitude, longitude, height), or
/// `None` when the latitude is outside [−90, 90]. Callers check the inputs are finite and
/// name the failing field in their own error.
pub(crate) fn ecef_to_site_enu(site: Site) -> Option<RigidBodyTransform<SgEcef, SiteEnu>> {
    let wgs = Wgs84::builder()
        .latitude(Angle::new::<degree>(site.latitude_deg))?
        .longitude(Angle::new::<degree>(site.longitude_deg))
        .altitude(Length::new::<meter>(site.height_m))
        .build();
    // SAFETY: sguaba marks frame assertions unsafe (a frame-typing contract, not memory
    // safety); `SiteEnu` is by construction the ENU frame whose origin is this site, which
    // is what `ecef_to_enu_at` asserts.
    let ecef_to_enu = unsafe { RigidBodyTransform::<SgEcef, SiteEnu>::ecef_to_enu_at(&wgs) };
    Some(ecef_to_enu)
}

/// The station's local east-north-up frame (SPEC B.3): x east, y north, z up, origin at
/// the site.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub struct Enu;
impl Frame for Enu {
    const NAME: &'static str = "enu";
}

/// The Earth-centred, Earth-fixed frame (WGS84).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub struct Ecef;
impl Frame for Ecef {
    const NAME: &'static str = "ecef";
}

/// A vector in the station's ENU frame.
pub type EnuVector = FrameVector<Enu>;
/// A vector in ECEF.
pub type EcefVector = FrameVector<Ecef>;

/// A geodetic site: WGS84 latitude and longitude (degrees) and height above the
/// ellipsoid (m).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Site {
    /// Geodetic latitude, degrees in [−90, 90].
    pub latitude_deg: f64,
    /// Longitude, degrees (east positive).
    pub longitude_deg: f64,
    /// Height above the WGS84 ellipsoid, m.
    pub height_m: f64,
}

/// The station: site and radio-axis direction, with the frames set up.
#[derive(Clone, Debug)]
pub struct Station {
    site: Site,
    azimuth_rad: f64,
    elevation_rad: f64,
    e_r: EnuVector,
    e_x: EnuVector,
    e_y: EnuVector,
    ecef_to_enu: RigidBodyTransform<SgEcef, SiteEnu>,
}

/// The object's state in the station's frames.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct TopocentricState {
    /// Position relative to the site, ENU, m.
    pub position_enu_m: EnuVector,
    /// Velocity, ENU, m/s.
    pub velocity_enu_mps: EnuVector,
    /// Azimuth of the object from north toward east, radians in [0, 2π).
    pub azimuth_rad: f64,
    /// Elevation of the object above the horizontal plane, radians.
    pub elevation_rad: f64,
    /// Range from the site, m (equals the slant range D).
    pub range_m: f64,
    /// Position, ECEF, m.
    pub position_ecef_m: EcefVector,
    /// Velocity, ECEF, m/s (Earth-fixed frame; no Earth-rotation term is added).
    pub velocity_ecef_mps: EcefVector,
}

fn enu_of(v: Vector<SiteEnu>) -> EnuVector {
    let c = v.to_cartesian();
    EnuVector::new(
        c[0].get::<meter>(),
        c[1].get::<meter>(),
        c[2].get::<meter>(),
    )
}

fn bearing(az_rad: f64, el_rad: f64) -> Result<Bearing<SiteEnu>, TransitError> {
    Bearing::<SiteEnu>::builder()
        .azimuth(Angle::new::<radian>(az_rad))
        .elevation(Angle::new::<radian>(el_rad))
        .map(|b| b.build())
        .ok_or_else(|| TransitError::OutOfRange {
            param: Param::AxisElevation,
            value: el_rad.to_degrees(),
            min: -90.0,
            max: 90.0,
        })
}

impl Station {
    /// Set up the station at `site` with the radio axis at `azimuth_deg` (from north
    /// toward east) and `elevation_deg` (in [−90, 90]).
    pub fn new(site: Site, azimuth_deg: f64, elevation_deg: f64) -> Result<Self, TransitError> {
        finite(Param::SiteLatitude, site.latitude_deg)?;
        finite(Param::SiteLongitude, site.longitude_deg)?;
        finite(Param::SiteHeight, site.height_m)?;
        finite(Param::AxisAzimuth, azimuth_deg)?;
        finite(Param::AxisElevation, elevation_deg)?;
        if !(-90.0..=90.0).contains(&site.latitude_deg) {
            return Err(TransitError::OutOfRange {
                param: Param::SiteLatitude,
                value: site.latitude_deg,
                min: -90.0,
                max: 90.0,
            });
        }
        if !(-90.0..=90.0).contains(&elevation_deg) {
            return Err(TransitError::OutOfRange {
                param: Param::AxisElevation,
                value: elevation_deg,
                min: -90.0,
                max: 90.0,
            });
        }
        let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        let half_pi = core::f64::consts::FRAC_PI_2;
        let e_r = enu_of(bearing(az, el)?.to_unit_vector());
        let e_x = enu_of(bearing(az + half_pi, 0.0)?.to_unit_vector());
        // ∂e_r/∂El: the bearing (Az, El + 90°), written within [−90°, 90°].
        let e_y = if el <= 0.0 {
            enu_of(bearing(az, el + half_pi)?.to_unit_vector())
        } else {
            enu_of(bearing(az + core::f64::consts::PI, half_pi - el)?.to_unit_vector())
        };
        let ecef_to_enu = ecef_to_site_enu(site).ok_or(TransitError::OutOfRange {
            param: Param::SiteLatitude,
            value: site.latitude_deg,
            min: -90.0,
            max: 90.0,
        })?;
        Ok(Self {
            site,
            azimuth_rad: az,
            elevation_rad: el,
            e_r,
            e_x,
            e_y,
            ecef_to_enu,
        })
    }

    /// The site.
    pub fn site(&self) -> Site {
        self.site
    }
    /// Radio-axis azimuth and elevation, radians.
    pub fn axis_rad(&self) -> (f64, f64) {
        (self.azimuth_rad, self.elevation_rad)
    }
    /// (e_r, e_x, e_y) in ENU.
    pub fn axes(&self) -> (EnuVector, EnuVector, EnuVector) {
        (self.e_r, self.e_x, self.e_y)
    }

    /// ENU position → ECEF position (sguaba).
    pub fn enu_to_ecef(&self, p: EnuVector) -> EcefVector {
        let c = Coordinate::<SiteEnu>::origin()
            + sguaba::vector!(e = Length::new::<meter>(p.x()), n = Length::new::<meter>(p.y()), u = Length::new::<meter>(p.z()); in SiteEnu);
        let e = self.ecef_to_enu.inverse_transform(c).to_cartesian();
        EcefVector::new(
            e[0].get::<meter>(),
            e[1].get::<meter>(),
            e[2].get::<meter>(),
        )
    }

    /// ENU vector (e.g. a velocity) → ECEF components (rotation only, sguaba).
    pub fn enu_vector_to_ecef(&self, v: EnuVector) -> EcefVector {
        let sv = sguaba::vector!(
            e = Velocity::new::<meter_per_second>(v.x()),
            n = Velocity::new::<meter_per_second>(v.y()),
            u = Velocity::new::<meter_per_second>(v.z());
            in SiteEnu
        );
        let e = self.ecef_to_enu.inverse_transform(sv).to_cartesian();
        EcefVector::new(
            e[0].get::<meter_per_second>(),
            e[1].get::<meter_per_second>(),
            e[2].get::<meter_per_second>(),
        )
    }

    /// The state of an object at picture-plane point `point_m` moving with `velocity_mps`,
    /// at slant range `range_m` (> 0) with radial velocity `radial_velocity_mps`
    /// (SPEC B.3).
    pub fn state(
        &self,
        point_m: PlaneVector,
        velocity_mps: PlaneVector,
        range_m: f64,
        radial_velocity_mps: f64,
    ) -> Result<TopocentricState, TransitError> {
        let d = positive(Param::SlantRange, range_m)?;
        finite(Param::RadialVelocity, radial_velocity_mps)?;
        for (param, v) in [
            (Param::TrackPointX, point_m.x),
            (Param::TrackPointY, point_m.y),
            (Param::L, velocity_mps.x),
            (Param::M, velocity_mps.y),
        ] {
            finite(param, v)?;
        }
        let dir = (self.e_r + self.e_x * (point_m.x / d) + self.e_y * (point_m.y / d))
            .normalize()
            .ok_or_else(|| TransitError::Topocentric("no line of sight".into()))?;
        let position = dir * d;
        let velocity =
            self.e_x * velocity_mps.x + self.e_y * velocity_mps.y + self.e_r * radial_velocity_mps;
        let c = Coordinate::<SiteEnu>::origin()
            + sguaba::vector!(e = Length::new::<meter>(position.x()), n = Length::new::<meter>(position.y()), u = Length::new::<meter>(position.z()); in SiteEnu);
        let b = c
            .bearing_from_origin()
            .ok_or_else(|| TransitError::Topocentric("object at the site".into()))?;
        let azimuth_rad = b
            .azimuth()
            .get::<radian>()
            .rem_euclid(2.0 * core::f64::consts::PI);
        Ok(TopocentricState {
            position_enu_m: position,
            velocity_enu_mps: velocity,
            azimuth_rad,
            elevation_rad: b.elevation().get::<radian>(),
            range_m: d,
            position_ecef_m: self.enu_to_ecef(position),
            velocity_ecef_mps: self.enu_vector_to_ecef(velocity),
        })
    }

    /// ∂(position_enu, velocity_enu)/∂(X, Y, l, m, D, V_D), analytic (6×6, rows x, y, z of
    /// position then of velocity).
    pub fn state_jacobian(&self, point_m: PlaneVector, range_m: f64) -> [[f64; 6]; 6] {
        let d = range_m;
        let v = self.e_r * d + self.e_x * point_m.x + self.e_y * point_m.y;
        let n = v.norm();
        let u = v * (1.0 / n);
        // position = D·v/|v|: ∂/∂w = (D/|v|)(I − u uᵀ) ∂v/∂w, plus u for ∂D.
        let proj = |e: EnuVector| (e - u * u.dot(e)) * (d / n);
        let cols = [
            (proj(self.e_x), EnuVector::zero()),
            (proj(self.e_y), EnuVector::zero()),
            (EnuVector::zero(), self.e_x),
            (EnuVector::zero(), self.e_y),
            (u + proj(self.e_r), EnuVector::zero()),
            (EnuVector::zero(), self.e_r),
        ];
        let mut j = [[0.0; 6]; 6];
        for (c, (dp, dv)) in cols.iter().enumerate() {
            let (p, q) = (dp.to_array(), dv.to_array());
            for r in 0..3 {
                j[r][c] = p[r];
                j[3 + r][c] = q[r];
            }
        }
        j
    }

    /// The state of `track` at time `t_s`, with slant range and radial velocity.
    pub fn track_state(
        &self,
        track: &Track,
        t_s: f64,
        range_m: f64,
        radial_velocity_mps: f64,
    ) -> Result<TopocentricState, TransitError> {
        finite(Param::Epoch, t_s)?;
        self.state(
            track.point_at(t_s),
            track.velocity_mps(),
            range_m,
            radial_velocity_mps,
        )
    }

    /// Covariance of (position_enu, velocity_enu) of `track` at `t_s` from the covariance
    /// `cov_theta` of θ = (l, m, p, R, t_ca) and independent errors of the slant range and
    /// radial velocity (`sigma_range_m`, `sigma_radial_velocity_mps`, ≥ 0), by the
    /// Jacobian: Cov = F·Cov(z)·Fᵀ with z = (X(t), Y(t), l, m, D, V_D).
    pub fn track_state_covariance(
        &self,
        track: &Track,
        t_s: f64,
        cov_theta: &[[f64; N_PARAMS]; N_PARAMS],
        range_m: f64,
        sigma_range_m: f64,
        sigma_radial_velocity_mps: f64,
    ) -> Result<[[f64; 6]; 6], TransitError> {
        positive(Param::SlantRange, range_m)?;
        for (param, value) in [
            (Param::SigmaRange, sigma_range_m),
            (Param::SigmaRadialVelocity, sigma_radial_velocity_mps),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(TransitError::Negative { param, value });
            }
        }
        let h = plane_state_jacobian(track, t_s);
        let c4 = sandwich(&h, cov_theta);
        let mut cz = [[0.0; 6]; 6];
        for i in 0..4 {
            for j in 0..4 {
                cz[i][j] = c4[i][j];
            }
        }
        cz[4][4] = sigma_range_m * sigma_range_m;
        cz[5][5] = sigma_radial_velocity_mps * sigma_radial_velocity_mps;
        let f = self.state_jacobian(track.point_at(t_s), range_m);
        Ok(sandwich(&f, &cz))
    }
}

/// ∂(X(t), Y(t), l, m)/∂θ, θ = (l, m, p, R, t_ca), for the track position
/// X(t) = p·m/v + (t − t_ca)·l, Y(t) = −p·l/v + (t − t_ca)·m (v = √(l² + m²)).
pub fn plane_state_jacobian(track: &Track, t_s: f64) -> [[f64; N_PARAMS]; 4] {
    let PlaneVector { x: l, y: m } = track.velocity_mps();
    let p = track.offset_m();
    let v = l.hypot(m);
    let v3 = v * v * v;
    let dt = t_s - track.t_ca_s();
    [
        [
            -p * m * l / v3 + dt,
            p * (1.0 / v - m * m / v3),
            m / v,
            0.0,
            -l,
        ],
        [
            -p * (1.0 / v - l * l / v3),
            p * l * m / v3 + dt,
            -l / v,
            0.0,
            -m,
        ],
        [1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn site() -> Site {
        Site {
            latitude_deg: 50.45,
            longitude_deg: 30.52,
            height_m: 180.0,
        }
    }

    /// Textbook WGS84 geodetic → ECEF, written here as the independent oracle.
    fn ecef_oracle(lat_deg: f64, lon_deg: f64, h: f64) -> [f64; 3] {
        let a = 6_378_137.0;
        let f = 1.0 / 298.257_223_563;
        let e2 = f * (2.0 - f);
        let (lat, lon) = (lat_deg.to_radians(), lon_deg.to_radians());
        let n = a / (1.0 - e2 * lat.sin().powi(2)).sqrt();
        [
            (n + h) * lat.cos() * lon.cos(),
            (n + h) * lat.cos() * lon.sin(),
            (n * (1.0 - e2) + h) * lat.sin(),
        ]
    }

    /// Textbook ENU → ECEF rotation (columns east, north, up).
    fn enu_to_ecef_oracle(lat_deg: f64, lon_deg: f64, v: [f64; 3]) -> [f64; 3] {
        let (la, lo) = (lat_deg.to_radians(), lon_deg.to_radians());
        let east = [-lo.sin(), lo.cos(), 0.0];
        let north = [-la.sin() * lo.cos(), -la.sin() * lo.sin(), la.cos()];
        let up = [la.cos() * lo.cos(), la.cos() * lo.sin(), la.sin()];
        core::array::from_fn(|i| east[i] * v[0] + north[i] * v[1] + up[i] * v[2])
    }

    #[test]
    fn axes_match_the_formulas_and_are_orthonormal() {
        for (az, el) in [
            (0.0, 0.0),
            (30.0, 45.0),
            (200.0, 80.0),
            (300.0, -20.0),
            (10.0, 90.0),
        ] {
            let st = Station::new(site(), az, el).unwrap();
            let (er, ex, ey) = st.axes();
            let (a, e) = (f64::to_radians(az), f64::to_radians(el));
            let want_r = [a.sin() * e.cos(), a.cos() * e.cos(), e.sin()];
            let want_x = [a.cos(), -a.sin(), 0.0];
            let want_y = [-a.sin() * e.sin(), -a.cos() * e.sin(), e.cos()];
            for i in 0..3 {
                assert!(
                    (er.to_array()[i] - want_r[i]).abs() < 1e-12,
                    "{az} {el} e_r"
                );
                assert!(
                    (ex.to_array()[i] - want_x[i]).abs() < 1e-12,
                    "{az} {el} e_x"
                );
                assert!(
                    (ey.to_array()[i] - want_y[i]).abs() < 1e-12,
                    "{az} {el} e_y"
                );
            }
            assert!((ex.cross(ey) + er).norm() < 1e-12);
        }
    }

    #[test]
    fn on_axis_object_has_the_axis_bearing_and_oracle_ecef() {
        let st = Station::new(site(), 123.0, 37.0).unwrap();
        let s = st
            .state(
                PlaneVector::default(),
                PlaneVector::new(100.0, 0.0),
                5.0e5,
                -300.0,
            )
            .unwrap();
        assert_relative_eq!(s.azimuth_rad.to_degrees(), 123.0, epsilon = 1e-9);
        assert_relative_eq!(s.elevation_rad.to_degrees(), 37.0, epsilon = 1e-9);
        assert_relative_eq!(s.position_enu_m.norm(), 5.0e5, max_relative = 1e-12);
        let o = ecef_oracle(50.45, 30.52, 180.0);
        let d = enu_to_ecef_oracle(50.45, 30.52, s.position_enu_m.to_array());
        for i in 0..3 {
            assert!(
                (s.position_ecef_m.to_array()[i] - (o[i] + d[i])).abs() < 1e-3,
                "ecef {i}"
            );
        }
        let vv = enu_to_ecef_oracle(50.45, 30.52, s.velocity_enu_mps.to_array());
        for i in 0..3 {
            assert!(
                (s.velocity_ecef_mps.to_array()[i] - vv[i]).abs() < 1e-9,
                "vel {i}"
            );
        }
        // Velocity: l along e_x, V_D along e_r.
        let (er, ex, _) = st.axes();
        assert_relative_eq!(s.velocity_enu_mps.dot(ex), 100.0, epsilon = 1e-9);
        assert_relative_eq!(s.velocity_enu_mps.dot(er), -300.0, epsilon = 1e-9);
    }

    #[test]
    fn offsets_move_the_bearing_the_right_way() {
        let st = Station::new(site(), 40.0, 30.0).unwrap();
        let d = 1.0e5;
        let s0 = st
            .state(PlaneVector::default(), PlaneVector::new(1.0, 0.0), d, 0.0)
            .unwrap();
        let sx = st
            .state(
                PlaneVector::new(100.0, 0.0),
                PlaneVector::new(1.0, 0.0),
                d,
                0.0,
            )
            .unwrap();
        let sy = st
            .state(
                PlaneVector::new(0.0, 100.0),
                PlaneVector::new(1.0, 0.0),
                d,
                0.0,
            )
            .unwrap();
        assert!(sx.azimuth_rad > s0.azimuth_rad);
        assert!((sx.elevation_rad - s0.elevation_rad).abs() < 1e-6);
        assert!(sy.elevation_rad > s0.elevation_rad);
        // Small-angle check: ΔEl ≈ Y/D.
        assert_relative_eq!(
            sy.elevation_rad - s0.elevation_rad,
            100.0 / d,
            max_relative = 1e-4
        );
        assert_relative_eq!(sx.range_m, d);
    }

    #[test]
    fn bad_station_inputs_are_errors() {
        assert!(Station::new(
            Site {
                latitude_deg: 91.0,
                ..site()
            },
            0.0,
            0.0
        )
        .is_err());
        assert!(Station::new(site(), 0.0, 95.0).is_err());
        assert!(Station::new(site(), f64::NAN, 10.0).is_err());
        let st = Station::new(site(), 0.0, 10.0).unwrap();
        assert!(st
            .state(PlaneVector::default(), PlaneVector::default(), 0.0, 0.0)
            .is_err());
        assert!(st
            .state(
                PlaneVector::default(),
                PlaneVector::default(),
                1e5,
                f64::NAN
            )
            .is_err());
    }

    #[test]
    fn state_jacobian_matches_finite_differences() {
        let st = Station::new(site(), 77.0, 52.0).unwrap();
        let z0 = [800.0, -450.0, 3000.0, -1500.0, 4.0e5, 250.0];
        let f = |z: [f64; 6]| {
            let s = st
                .state(
                    PlaneVector::new(z[0], z[1]),
                    PlaneVector::new(z[2], z[3]),
                    z[4],
                    z[5],
                )
                .unwrap();
            let (p, v) = (s.position_enu_m.to_array(), s.velocity_enu_mps.to_array());
            [p[0], p[1], p[2], v[0], v[1], v[2]]
        };
        let j = st.state_jacobian(PlaneVector::new(z0[0], z0[1]), z0[4]);
        for c in 0..6 {
            let h = 1e-4 * z0[c].abs();
            let mut hi = z0;
            hi[c] += h;
            let mut lo = z0;
            lo[c] -= h;
            let (a, b) = (f(hi), f(lo));
            for r in 0..6 {
                let fd = (a[r] - b[r]) / (2.0 * h);
                assert!(
                    (j[r][c] - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                    "{r},{c}: {} vs {fd}",
                    j[r][c]
                );
            }
        }
    }

    #[test]
    fn plane_state_jacobian_matches_finite_differences() {
        let th = [640.0, -410.0, 37.0, 800.0, 2.5];
        let t = 3.1;
        let f = |th: [f64; 5]| {
            let tr = Track::from_offset(th[2], th[4], PlaneVector::new(th[0], th[1])).unwrap();
            let p = tr.point_at(t);
            [p.x, p.y, th[0], th[1]]
        };
        let tr = Track::from_offset(th[2], th[4], PlaneVector::new(th[0], th[1])).unwrap();
        let h = plane_state_jacobian(&tr, t);
        for c in 0..N_PARAMS {
            let step = 1e-6 * th[c].abs();
            let mut hi = th;
            hi[c] += step;
            let mut lo = th;
            lo[c] -= step;
            let (a, b) = (f(hi), f(lo));
            for r in 0..4 {
                let fd = (a[r] - b[r]) / (2.0 * step);
                assert!((h[r][c] - fd).abs() < 1e-6 * (1.0 + fd.abs()), "{r},{c}");
            }
        }
    }

    /// Monte Carlo of the whole chain — noisy times → closed form → ENU state, with noisy
    /// slant range and radial velocity — against the Jacobian covariance: standard
    /// deviations of all six state components within 10 %.
    #[test]
    fn state_covariance_matches_monte_carlo() {
        use crate::errors::closed_form_param_covariance;
        use crate::geometry::{crossing_times, BeamOffsets, Beams, Channel, CrossingTimes};
        use crate::solve::closed_form;
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        use rand_xoshiro::Xoshiro256PlusPlus;

        let off = BeamOffsets::new(300.0, 400.0).unwrap();
        let beams = Beams::new(off, 800.0).unwrap();
        let truth = Track::from_offset(40.0, 3.0, PlaneVector::new(900.0, -300.0)).unwrap();
        let exact = crossing_times(&beams, &truth).unwrap();
        let dur = Channel::ALL
            .iter()
            .map(|&c| exact.duration_s(c))
            .sum::<f64>()
            / 3.0;
        let sigma_t = 1e-5 * dur;
        let (d, vd) = (3.0e5, 150.0);
        let st = Station::new(site(), 60.0, 40.0).unwrap();
        let epoch = 3.4;
        let cf = closed_form(off, exact, 0.0, 0.0).unwrap();
        let cov_th = closed_form_param_covariance(off, &cf, [sigma_t; 6]).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x7a5e_b003);
        let te = exact.to_array();
        // Timing errors alone, then with range and range-rate errors on top.
        for (sd, svd) in [(0.0, 0.0), (5.0, 0.5)] {
            let cov = st
                .track_state_covariance(&cf.track, epoch, &cov_th, d, sd, svd)
                .unwrap();
            let nt = Normal::new(0.0, sigma_t).unwrap();
            let (nd, nv) = (
                Normal::new(0.0, sd).unwrap(),
                Normal::new(0.0, svd).unwrap(),
            );
            let draws = 4000;
            let mut samples = Vec::with_capacity(draws);
            for _ in 0..draws {
                let t: [f64; 6] = core::array::from_fn(|k| te[k] + nt.sample(&mut rng));
                let sol = closed_form(off, CrossingTimes::new(t).unwrap(), 0.0, 0.0).unwrap();
                let s = st
                    .track_state(
                        &sol.track,
                        epoch,
                        d + nd.sample(&mut rng),
                        vd + nv.sample(&mut rng),
                    )
                    .unwrap();
                let (p, v) = (s.position_enu_m.to_array(), s.velocity_enu_mps.to_array());
                samples.push([p[0], p[1], p[2], v[0], v[1], v[2]]);
            }
            for i in 0..6 {
                let mean = samples.iter().map(|s| s[i]).sum::<f64>() / draws as f64;
                let var =
                    samples.iter().map(|s| (s[i] - mean).powi(2)).sum::<f64>() / (draws - 1) as f64;
                let ratio = var.sqrt() / cov[i][i].sqrt();
                assert!(
                    (ratio - 1.0).abs() < 0.1,
                    "σ_D {sd}, component {i}: MC/Jacobian σ ratio {ratio}"
                );
            }
        }
    }

    proptest! {
        /// ENU → ECEF by sguaba agrees with the textbook formulas anywhere on Earth, and
        /// the object's bearing round-trips through its direction vector.
        #[test]
        fn frames_agree_with_oracle(
            lat in -89.0f64..89.0, lon in -180.0f64..180.0, h in -100.0f64..5000.0,
            az in 0.0f64..360.0, el in -10.0f64..89.0,
            x in -2000.0f64..2000.0, y in -2000.0f64..2000.0, d in 1.0e4f64..2.0e6,
        ) {
            let st = Station::new(Site { latitude_deg: lat, longitude_deg: lon, height_m: h }, az, el).unwrap();
            let s = st.state(PlaneVector::new(x, y), PlaneVector::new(10.0, 20.0), d, 5.0).unwrap();
            let o = ecef_oracle(lat, lon, h);
            let dp = enu_to_ecef_oracle(lat, lon, s.position_enu_m.to_array());
            for i in 0..3 {
                prop_assert!((s.position_ecef_m.to_array()[i] - (o[i] + dp[i])).abs() < 1e-3);
            }
            let p = s.position_enu_m;
            let el_back = (p.z() / p.norm()).asin();
            let az_back = p.x().atan2(p.y()).rem_euclid(2.0 * core::f64::consts::PI);
            prop_assert!((s.elevation_rad - el_back).abs() < 1e-9);
            let daz = (s.azimuth_rad - az_back).abs();
            prop_assert!(daz.min(2.0 * core::f64::consts::PI - daz) * el_back.cos() < 1e-9);
        }
    }
}
