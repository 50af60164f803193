//! The truth trajectory of a descent (SPEC A.3).
//!
//! Positions and velocities are expressed in a ground frame [`Ground`] with +X up (along
//! the vertical of a level terrain), Y and Z horizontal, right-handed, origin on the datum
//! (altitude 0) below the start point. The instrument frame OXYZ (SPEC A.1) is tied to the
//! vehicle; its attitude relative to the ground is constant over a descent ([`Attitude`]).
//!
//! Motion (constant attitude):
//!
//! ```text
//! x(t) = h0 − v0·t + ½·a·t²        (altitude above the datum; a ≥ 0 decelerates the fall)
//! y(t) = y0 + v_y·t,  z(t) = z0 + v_z·t   (constant horizontal velocity)
//! ```
//!
//! The descent ends when x reaches the end altitude; a deceleration that would stop the
//! fall above it is rejected when the trajectory is built.

use crate::error::Param;
use crate::sim_error::SimError;
use radnav_core::frame::{Frame, FrameVector};
use radnav_core::InstrumentVector;

/// The ground frame: +X up, Y and Z horizontal, right-handed, origin on the datum below
/// the start point.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub struct Ground;

impl Frame for Ground {
    const NAME: &'static str = "ground";
}

/// A vector in the ground frame.
pub type GroundVector = FrameVector<Ground>;

/// A constant attitude: the rotation between the instrument frame and the ground frame.
///
/// Built from two tilt angles (a, b): the instrument's +X axis in ground coordinates is
/// normalize(1, tan a, tan b) (it leans toward ground +Y by a and toward +Z by b, the same
/// convention as the SPEC A.6 angles θ_xy, θ_xz); the instrument Y axis is ground Y made
/// orthogonal to it, Z completes the right-handed frame. a = b = 0 is the identity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude {
    /// Rows: the instrument axes X, Y, Z in ground coordinates.
    axes: [GroundVector; 3],
}

impl Default for Attitude {
    fn default() -> Self {
        Self::identity()
    }
}

impl Attitude {
    /// The instrument frame aligned with the ground frame.
    pub fn identity() -> Self {
        Self {
            axes: [
                GroundVector::new(1.0, 0.0, 0.0),
                GroundVector::new(0.0, 1.0, 0.0),
                GroundVector::new(0.0, 0.0, 1.0),
            ],
        }
    }

    /// The attitude with tilt angles `a_rad`, `b_rad` (|a|, |b| < 90°).
    pub fn from_tilt(a_rad: f64, b_rad: f64) -> Result<Self, SimError> {
        let lim = 89.0f64.to_radians();
        let bad = || {
            SimError::param(
                Param::Tilt,
                format!(
                    "attitude tilt must be finite and within ±89°, got ({}, {})°",
                    a_rad.to_degrees(),
                    b_rad.to_degrees()
                ),
            )
        };
        if !(a_rad.is_finite() && b_rad.is_finite()) || a_rad.abs() > lim || b_rad.abs() > lim {
            return Err(bad());
        }
        let x = GroundVector::new(1.0, a_rad.tan(), b_rad.tan())
            .normalize()
            .ok_or_else(bad)?;
        let ey = GroundVector::new(0.0, 1.0, 0.0);
        let y = (ey - x * ey.dot(x)).normalize().ok_or_else(bad)?;
        let z = x.cross(y);
        Ok(Self { axes: [x, y, z] })
    }

    /// An instrument-frame vector in ground coordinates.
    #[inline]
    pub fn to_ground(&self, v: InstrumentVector) -> GroundVector {
        self.axes[0] * v.x() + self.axes[1] * v.y() + self.axes[2] * v.z()
    }

    /// A ground-frame vector in instrument coordinates.
    #[inline]
    pub fn to_instrument(&self, v: GroundVector) -> InstrumentVector {
        InstrumentVector::new(
            v.dot(self.axes[0]),
            v.dot(self.axes[1]),
            v.dot(self.axes[2]),
        )
    }
}

/// Parameters of a descent trajectory (SPEC A.3). SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryParams {
    /// Start altitude above the datum, m.
    pub start_altitude_m: f64,
    /// Altitude at which the descent ends, m (0: the ground of a level datum).
    pub end_altitude_m: f64,
    /// Initial descent rate, m/s (> 0: falling).
    pub descent_rate_mps: f64,
    /// Constant deceleration of the fall, m/s² (≥ 0).
    pub deceleration_mps2: f64,
    /// Horizontal velocity (ground Y, Z), m/s.
    pub horizontal_velocity_mps: [f64; 2],
    /// Attitude tilt (a, b), radians (see [`Attitude::from_tilt`]).
    pub tilt_rad: [f64; 2],
}

impl Default for TrajectoryParams {
    /// The seed's 2 m/s vertical descent from 4500 m to the ground.
    fn default() -> Self {
        Self {
            start_altitude_m: 4500.0,
            end_altitude_m: 0.0,
            descent_rate_mps: 2.0,
            deceleration_mps2: 0.0,
            horizontal_velocity_mps: [0.0, 0.0],
            tilt_rad: [0.0, 0.0],
        }
    }
}

/// The instrument's state at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Time since the start, s.
    pub t_s: f64,
    /// Position in the ground frame, m (x = altitude above the datum).
    pub position_m: GroundVector,
    /// Velocity relative to the ground, ground frame, m/s.
    pub velocity_mps: GroundVector,
}

/// A validated descent trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trajectory {
    params: TrajectoryParams,
    attitude: Attitude,
    end_time_s: f64,
}

impl Trajectory {
    /// Check the parameters and build the trajectory. Errors name the offending parameter.
    pub fn new(params: TrajectoryParams) -> Result<Self, SimError> {
        let p = params;
        let check = |ok: bool, param: Param, what: &str, v: f64| {
            if ok {
                Ok(())
            } else {
                Err(SimError::param(param, format!("{what}, got {v}")))
            }
        };
        let s = p.start_altitude_m;
        let e = p.end_altitude_m;
        check(
            s.is_finite() && s > 0.0,
            Param::StartAltitude,
            "must be finite and > 0",
            s,
        )?;
        check(
            e.is_finite() && e >= 0.0,
            Param::EndAltitude,
            "must be finite and ≥ 0",
            e,
        )?;
        check(
            s > e,
            Param::StartAltitude,
            "must be above the end altitude",
            s,
        )?;
        let v = p.descent_rate_mps;
        check(
            v.is_finite() && v > 0.0,
            Param::DescentRate,
            "must be finite and > 0 (falling)",
            v,
        )?;
        let a = p.deceleration_mps2;
        check(
            a.is_finite() && a >= 0.0,
            Param::Deceleration,
            "must be finite and ≥ 0",
            a,
        )?;
        for h in p.horizontal_velocity_mps {
            check(
                h.is_finite(),
                Param::HorizontalVelocity,
                "must be finite",
                h,
            )?;
        }
        let drop = p.start_altitude_m - p.end_altitude_m;
        let a = p.deceleration_mps2;
        let v0 = p.descent_rate_mps;
        let end_time_s = if a == 0.0 {
            drop / v0
        } else {
            let disc = v0 * v0 - 2.0 * a * drop;
            if disc <= 0.0 {
                return Err(SimError::param(
                    Param::Deceleration,
                    format!(
                        "{a} m/s² stops the fall {:.3} m above the end altitude",
                        drop - v0 * v0 / (2.0 * a)
                    ),
                ));
            }
            // Smaller root of ½·a·t² − v0·t + drop = 0, written to avoid cancellation.
            2.0 * drop / (v0 + disc.sqrt())
        };
        let attitude = Attitude::from_tilt(p.tilt_rad[0], p.tilt_rad[1])?;
        Ok(Self {
            params,
            attitude,
            end_time_s,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &TrajectoryParams {
        &self.params
    }

    /// The (constant) attitude.
    pub fn attitude(&self) -> &Attitude {
        &self.attitude
    }

    /// Time at which the end altitude is reached, s.
    pub fn end_time_s(&self) -> f64 {
        self.end_time_s
    }

    /// The state at time `t_s` (s since the start).
    #[inline]
    pub fn state(&self, t_s: f64) -> State {
        let p = &self.params;
        let x =
            p.start_altitude_m - p.descent_rate_mps * t_s + 0.5 * p.deceleration_mps2 * t_s * t_s;
        let vx = -p.descent_rate_mps + p.deceleration_mps2 * t_s;
        let [vy, vz] = p.horizontal_velocity_mps;
        State {
            t_s,
            position_m: GroundVector::new(x, vy * t_s, vz * t_s),
            velocity_mps: GroundVector::new(vx, vy, vz),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;

    #[test]
    fn seed_descent_lasts_2250_s() {
        let t = Trajectory::new(TrajectoryParams::default()).unwrap();
        assert_abs_diff_eq!(t.end_time_s(), 2250.0, epsilon = 1e-12);
        let s = t.state(1000.0);
        assert_abs_diff_eq!(s.position_m.x(), 2500.0, epsilon = 1e-12);
        assert_eq!(s.velocity_mps, GroundVector::new(-2.0, 0.0, 0.0));
    }

    #[test]
    fn deceleration_end_time_and_rejection() {
        let p = TrajectoryParams {
            descent_rate_mps: 50.0,
            deceleration_mps2: 0.2,
            ..Default::default()
        };
        let t = Trajectory::new(p).unwrap();
        let s = t.state(t.end_time_s());
        assert_abs_diff_eq!(s.position_m.x(), 0.0, epsilon = 1e-8);
        assert!(s.velocity_mps.x() < 0.0);
        let stop = TrajectoryParams {
            descent_rate_mps: 2.0,
            deceleration_mps2: 0.01,
            ..Default::default()
        };
        let e = Trajectory::new(stop).unwrap_err().to_string();
        assert!(e.contains("stops the fall"), "{e}");
        for bad in [
            TrajectoryParams {
                descent_rate_mps: 0.0,
                ..Default::default()
            },
            TrajectoryParams {
                end_altitude_m: 5000.0,
                ..Default::default()
            },
            TrajectoryParams {
                start_altitude_m: f64::NAN,
                ..Default::default()
            },
            TrajectoryParams {
                deceleration_mps2: -1.0,
                ..Default::default()
            },
        ] {
            assert!(Trajectory::new(bad).is_err(), "{bad:?}");
        }
    }

    proptest! {
        #[test]
        fn attitude_round_trips(a in -1.2..1.2f64, b in -1.2..1.2f64,
                                v in proptest::array::uniform3(-10.0..10.0f64)) {
            let att = Attitude::from_tilt(a, b).unwrap();
            let vi = InstrumentVector::from_array(v);
            let back = att.to_instrument(att.to_ground(vi));
            prop_assert!((back - vi).norm() < 1e-12);
            // Orthonormal: norms kept.
            prop_assert!((att.to_ground(vi).norm() - vi.norm()).abs() < 1e-12);
            // +X leans as documented.
            let x = att.to_ground(InstrumentVector::new(1.0, 0.0, 0.0));
            prop_assert!((x.y().atan2(x.x()) - a).abs() < 1e-12);
            prop_assert!((x.z().atan2(x.x()) - b).abs() < 1e-12);
        }
    }
}
