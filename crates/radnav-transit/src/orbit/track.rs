//! The radar looking at a pass (step 4): the radio axis pointed at one point of it and
//! the object's antenna-frame motion.

use super::search::{bisect, HORIZON_DEG};
use super::{
    dot, failed, invalid, look_angles, norm, ElementSet, Observer, OrbitError, PassSearch,
    PassWindow, Pointing, SiteFrame, StateVector, PASS_SCAN_STEP_MIN,
};
use crate::topocentric::{Site, Station};
use crate::Param;

/// The radar looking at a pass: the radio axis pointed at one point of it, and the
/// object's antenna-frame motion (steps 1–4).
#[derive(Debug, Clone)]
pub struct OrbitTrack {
    observer: Observer,
    station: Station,
    /// Pointing instant, minutes after the epoch (t = 0 of the pass clock).
    pub pointing_min: f64,
    /// The pass searched for (None when pointing at a given time).
    pub pass: Option<PassWindow>,
    e_r: [f64; 3],
    e_x: [f64; 3],
    e_y: [f64; 3],
}

impl OrbitTrack {
    /// Point the radio axis at `pointing`, offset so that the object is at the
    /// picture-plane point `offset_m` = (X0, Y0) at that instant.
    pub fn new(
        set: ElementSet,
        site: Site,
        pointing: Pointing,
        search: &PassSearch,
        offset_m: [f64; 2],
    ) -> Result<Self, OrbitError> {
        let observer = Observer {
            set,
            frame: SiteFrame::new(site)?,
        };
        let (pointing_min, pass) = match pointing {
            Pointing::Time { minutes } => (minutes, None),
            Pointing::Closest => {
                let p = observer.find_pass(search)?;
                // At a rise or set the bisected elevation is 0 to ~1e-13°.
                if p.closest_elevation_deg < HORIZON_DEG {
                    return Err(OrbitError::NoPass(format!(
                        "the least range of {}'s pass ({:.2} to {:.2} min, culminating at {:.2} deg at {:.2} min) is on the horizon, at its rise or set: point at an elevation or a time instead",
                        observer.set.name(),
                        p.rise_min,
                        p.set_min,
                        p.culmination_elevation_deg,
                        p.culmination_min
                    )));
                }
                (p.closest_min, Some(p))
            }
            Pointing::Elevation { elevation_deg } => {
                if !(elevation_deg.is_finite() && elevation_deg > 0.0 && elevation_deg < 90.0) {
                    return Err(invalid(
                        Param::PointingElevation,
                        format!("must lie in (0, 90), got {elevation_deg}"),
                    ));
                }
                let p = observer.find_pass(search)?;
                if p.culmination_elevation_deg < elevation_deg {
                    return Err(OrbitError::NoPass(format!(
                        "the pass culminates at {:.2} deg, below the pointing elevation {elevation_deg} deg",
                        p.culmination_elevation_deg
                    )));
                }
                // The first crossing after the rise: scanned up to the culmination (where
                // the elevation is at least the target), then bisected.
                let step = PASS_SCAN_STEP_MIN;
                let mut lo = p.rise_min;
                if observer.elevation(lo)? >= elevation_deg {
                    return Err(OrbitError::NoPass(format!(
                        "{} is already above the pointing elevation {elevation_deg} deg at the search start ({lo} min): it does not rise through it in this window",
                        observer.set.name()
                    )));
                }
                let mut hi = (lo + step).min(p.culmination_min);
                while observer.elevation(hi)? < elevation_deg && hi < p.culmination_min {
                    lo = hi;
                    hi = (hi + step).min(p.culmination_min);
                }
                let t = bisect(|x| Ok(observer.elevation(x)? - elevation_deg), lo, hi)?;
                (t, Some(p))
            }
        };
        Self::at(observer, pointing_min, pass, offset_m)
    }

    /// Point the radio axis at the object's position `pointing_min` after the epoch
    /// (offset by `offset_m` as in [`OrbitTrack::new`]); `pass` is kept for reports.
    pub fn at_time(
        set: ElementSet,
        site: Site,
        pointing_min: f64,
        pass: Option<PassWindow>,
        offset_m: [f64; 2],
    ) -> Result<Self, OrbitError> {
        let observer = Observer {
            set,
            frame: SiteFrame::new(site)?,
        };
        Self::at(observer, pointing_min, pass, offset_m)
    }

    fn at(
        observer: Observer,
        pointing_min: f64,
        pass: Option<PassWindow>,
        offset_m: [f64; 2],
    ) -> Result<Self, OrbitError> {
        let site = observer.frame.site;
        let s = observer.enu(pointing_min)?;
        let r = s.position_m;
        let (_, el, range) = look_angles(r);
        if el <= 0.0 {
            return Err(OrbitError::NoPass(format!(
                "{} is below the horizon ({el:.3} deg) at {pointing_min} min after the epoch",
                observer.set.name()
            )));
        }
        for (k, v) in [(Param::OffsetX, offset_m[0]), (Param::OffsetY, offset_m[1])] {
            if !(v.is_finite() && v.abs() < 0.1 * range) {
                return Err(invalid(
                    k,
                    format!("must be finite and below 0.1 x range, got {v}"),
                ));
            }
        }
        // Fixed point: e_r = normalize(r − X0·e_x(e_r) − Y0·e_y(e_r)), so that
        // r = Z·e_r + X0·e_x + Y0·e_y with Z = r·e_r.
        let mut axis = r.map(|x| x / range);
        let mut station = station_along(site, axis)?;
        for _ in 0..50 {
            let (_, ex, ey) = axes(&station);
            let w = [0, 1, 2].map(|i| r[i] - offset_m[0] * ex[i] - offset_m[1] * ey[i]);
            let nw = norm(w);
            let next = w.map(|x| x / nw);
            let change = norm([0, 1, 2].map(|i| next[i] - axis[i]));
            axis = next;
            station = station_along(site, axis)?;
            if change < 1e-15 {
                break;
            }
        }
        let (e_r, e_x, e_y) = axes(&station);
        Ok(Self {
            observer,
            station,
            pointing_min,
            pass,
            e_r,
            e_x,
            e_y,
        })
    }

    /// The element set.
    pub fn set(&self) -> &ElementSet {
        &self.observer.set
    }
    /// The site.
    pub fn site(&self) -> Site {
        self.observer.frame.site
    }
    /// The station (radio axis and picture-plane axes, SPEC B.3).
    pub fn station(&self) -> &Station {
        &self.station
    }

    /// ENU state `t_s` seconds after the pointing instant.
    pub fn enu(&self, t_s: f64) -> Result<StateVector, OrbitError> {
        self.observer.enu(self.pointing_min + t_s / 60.0)
    }

    /// Antenna-frame state (components along e_x, e_y, e_r) `t_s` after the pointing
    /// instant.
    pub fn antenna(&self, t_s: f64) -> Result<StateVector, OrbitError> {
        let s = self.enu(t_s)?;
        let f = |v: [f64; 3]| [dot(v, self.e_x), dot(v, self.e_y), dot(v, self.e_r)];
        Ok(StateVector {
            position_m: f(s.position_m),
            velocity_mps: f(s.velocity_mps),
        })
    }
}

fn station_along(site: Site, u: [f64; 3]) -> Result<Station, OrbitError> {
    let (az, el, _) = look_angles(u);
    Station::new(site, az, el).map_err(|e| failed("radio axis", e.to_string()))
}

fn axes(st: &Station) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let (r, x, y) = st.axes();
    (r.to_array(), x.to_array(), y.to_array())
}
