//! SGP4 propagation and the frames (steps 1–3): TEME state, GMST, TEME ↔ ECEF, and the
//! site's ENU frame and look angles.

use sguaba::math::RigidBodyTransform;
use sguaba::systems::Ecef as SgEcef;
use sguaba::Coordinate;
use uom::si::f64::{Length, Velocity};
use uom::si::length::meter;
use uom::si::velocity::meter_per_second;

use super::{
    invalid, norm, ElementSet, OrbitError, StateVector, EARTH_ROTATION_RAD_S,
    MINUTES_PER_JULIAN_YEAR,
};
use crate::topocentric::{ecef_to_site_enu, Site, SiteEnu};
use crate::Param;

impl ElementSet {
    /// The UTC instant `minutes` after the epoch, ISO 8601 (None if out of range).
    pub fn utc_at(&self, minutes: f64) -> Option<String> {
        self.elements
            .minutes_since_epoch_to_datetime(&sgp4::MinutesSinceEpoch(minutes))
            .ok()
            .map(|d| format!("{}Z", d.format("%Y-%m-%dT%H:%M:%S%.6f")))
    }

    /// SGP4 state in TEME `minutes` after the epoch (step 1), m and m/s.
    pub fn teme(&self, minutes: f64) -> Result<StateVector, OrbitError> {
        if !minutes.is_finite() {
            return Err(invalid(
                Param::PropagationTime,
                format!("must be finite, got {minutes} min"),
            ));
        }
        let p = self
            .constants
            .propagate_afspc_compatibility_mode(sgp4::MinutesSinceEpoch(minutes))
            .map_err(|e| OrbitError::Propagation {
                object: self.name(),
                minutes,
                message: e.to_string(),
            })?;
        // SGP4 can return a non-finite state for elements that parse but do not describe
        // an orbit it can propagate (found by the `elements` fuzz target): no claim.
        if !p.position.iter().chain(&p.velocity).all(|x| x.is_finite()) {
            return Err(OrbitError::Propagation {
                object: self.name(),
                minutes,
                message: "the propagated state is not finite (elements outside SGP4's domain)"
                    .to_string(),
            });
        }
        Ok(StateVector {
            position_m: p.position.map(|x| x * 1e3),
            velocity_mps: p.velocity.map(|x| x * 1e3),
        })
    }

    /// IAU-82 GMST of the UTC instant `minutes` after the epoch, radians in [0, 2π): of its
    /// UT1 instant, UTC + [`ElementSet::ut1_minus_utc_s`].
    pub fn gmst_rad(&self, minutes: f64) -> f64 {
        let ut1_min = minutes + self.ut1_minus_utc_s / 60.0;
        sgp4::iau_epoch_to_sidereal_time(self.elements.epoch() + ut1_min / MINUTES_PER_JULIAN_YEAR)
    }

    /// ECEF (pseudo-Earth-fixed) state `minutes` after the epoch (steps 1–2).
    pub fn ecef(&self, minutes: f64) -> Result<StateVector, OrbitError> {
        Ok(teme_to_ecef(self.teme(minutes)?, self.gmst_rad(minutes)))
    }
}

/// TEME → ECEF at sidereal angle `gmst_rad` (step 2 of the module docs).
pub fn teme_to_ecef(s: StateVector, gmst_rad: f64) -> StateVector {
    let (sn, c) = gmst_rad.sin_cos();
    let rot = |v: [f64; 3]| [c * v[0] + sn * v[1], -sn * v[0] + c * v[1], v[2]];
    let r = rot(s.position_m);
    let v = rot(s.velocity_mps);
    let w = EARTH_ROTATION_RAD_S;
    StateVector {
        position_m: r,
        // v − ω × r with ω = (0, 0, w): ω × r = (−w·y, w·x, 0).
        velocity_mps: [v[0] + w * r[1], v[1] - w * r[0], v[2]],
    }
}

/// ECEF → TEME, the inverse of [`teme_to_ecef`].
pub fn ecef_to_teme(s: StateVector, gmst_rad: f64) -> StateVector {
    let (sn, c) = gmst_rad.sin_cos();
    let rot_t = |v: [f64; 3]| [c * v[0] - sn * v[1], sn * v[0] + c * v[1], v[2]];
    let r = s.position_m;
    let w = EARTH_ROTATION_RAD_S;
    let v = [
        s.velocity_mps[0] - w * r[1],
        s.velocity_mps[1] + w * r[0],
        s.velocity_mps[2],
    ];
    StateVector {
        position_m: rot_t(r),
        velocity_mps: rot_t(v),
    }
}

/// The site's frame (step 3): the WGS84 site and its ECEF → ENU transform (the ENU system of
/// [`Station`](crate::topocentric::Station), built by the topocentric module).
#[derive(Debug, Clone)]
pub struct SiteFrame {
    pub(super) site: Site,
    ecef_to_enu: RigidBodyTransform<SgEcef, SiteEnu>,
}

impl SiteFrame {
    /// The frame at `site` (latitude in [−90, 90], all finite).
    pub fn new(site: Site) -> Result<Self, OrbitError> {
        for (k, v) in [
            (Param::SiteLatitude, site.latitude_deg),
            (Param::SiteLongitude, site.longitude_deg),
            (Param::SiteHeight, site.height_m),
        ] {
            if !v.is_finite() {
                return Err(invalid(k, format!("must be finite, got {v}")));
            }
        }
        let ecef_to_enu = ecef_to_site_enu(site).ok_or_else(|| {
            invalid(
                Param::SiteLatitude,
                format!("{} is outside [-90, 90]", site.latitude_deg),
            )
        })?;
        Ok(Self { site, ecef_to_enu })
    }

    /// The site.
    pub fn site(&self) -> Site {
        self.site
    }

    /// An ECEF state → the site's ENU (position relative to the site; velocity rotated).
    pub fn enu(&self, s: &StateVector) -> StateVector {
        let [x, y, z] = s.position_m.map(Length::new::<meter>);
        let c = sguaba::coordinate!(x = x, y = y, z = z; in SgEcef);
        let p = self.ecef_to_enu.transform(c);
        let pe = (p - Coordinate::<SiteEnu>::origin()).to_cartesian();
        let [vx, vy, vz] = s.velocity_mps.map(Velocity::new::<meter_per_second>);
        let v = sguaba::vector!(x = vx, y = vy, z = vz; in SgEcef);
        let ve = self.ecef_to_enu.transform(v).to_cartesian();
        StateVector {
            position_m: pe.map(|l| l.get::<meter>()),
            velocity_mps: ve.map(|l| l.get::<meter_per_second>()),
        }
    }
}

/// Azimuth (from north toward east, [0, 360)), elevation and range of an ENU position.
pub fn look_angles(enu_m: [f64; 3]) -> (f64, f64, f64) {
    let [e, n, u] = enu_m;
    let az = e.atan2(n).to_degrees().rem_euclid(360.0);
    let el = u.atan2(e.hypot(n)).to_degrees();
    (az, el, norm(enu_m))
}
