//! # radnav-estimation
//!
//! Fixed-size estimation building blocks for radnav (SPEC B.6, B.7), generic over the state
//! dimension `N` and measurement dimension `M` (compile-time constants, nalgebra stack
//! matrices, no allocation per step):
//!
//! * [`kalman`]: the linear Kalman filter (Joseph-form update, positive-definiteness checked,
//!   innovation, its variance, NIS and log-likelihood every step) and the constant-velocity
//!   model of SPEC B.6, [`kalman::constant_velocity`];
//! * [`sprt`]: Wald's sequential test choosing between a narrow-band and a wide-band filter,
//!   and the [`sprt::DualFilter`] that runs both over a channel with a decision log;
//! * [`imm`]: the interacting multiple model estimator (Blom & Bar-Shalom) over the same
//!   models;
//! * [`smoother`]: the Rauch–Tung–Striebel smoother;
//! * [`crossing`]: threshold crossing times (step, linear, Lagrange) with hysteresis and a
//!   variance per crossing.
//!
//! ```
//! use radnav_estimation::kalman::{constant_velocity, KalmanFilter};
//! use nalgebra::{Matrix2, Vector2};
//! let model = constant_velocity(0.01, 1.0, 0.1).unwrap();
//! let mut kf = KalmanFilter::new(model, Vector2::zeros(), Matrix2::identity()).unwrap();
//! let inn = kf.step_scalar(1.0).unwrap();
//! assert_eq!(inn.z[0], 1.0); // first innovation from x0 = 0
//! ```

#![forbid(unsafe_code)]

pub mod crossing;
pub mod error;
pub mod imm;
pub mod kalman;
pub mod smoother;
pub mod sprt;

/// The crate's one error type.
pub use error::EstimationError as Error;
pub use error::{EstimationError, Param, Result};
pub use imm::Imm;
pub use kalman::{constant_velocity, Innovation, KalmanFilter, LinearModel};
pub use smoother::{rts_smooth, Smoothed};
pub use sprt::{DualFilter, WaldTest, WaldThresholds};

/// The names most programs need, for a glob import: the linear model and the Kalman
/// filter, the dual filter with Wald's test, the IMM and the RTS smoother. The crate's
/// `Result` and `Error` stay out of it, so that it glob-imports beside other preludes.
///
/// ```
/// use radnav_estimation::prelude::*;
///
/// let model = constant_velocity(0.01, 1.0, 0.1)?;
/// let x0 = nalgebra::SVector::<f64, 2>::zeros();
/// let p0 = nalgebra::SMatrix::<f64, 2, 2>::identity();
/// let mut kf = KalmanFilter::new(model, x0, p0)?;
/// kf.step(&nalgebra::SVector::<f64, 1>::new(1.0))?;
/// assert!(kf.state()[0] > 0.0);
/// # Ok::<(), radnav_estimation::Error>(())
/// ```
pub mod prelude {
    pub use crate::imm::Imm;
    pub use crate::kalman::{constant_velocity, KalmanFilter, LinearModel};
    pub use crate::smoother::rts_smooth;
    pub use crate::sprt::{DualFilter, WaldTest, WaldThresholds};
    pub use nalgebra;
}
/// The linear-algebra crate of the public API (re-exported so callers use the same version).
pub use nalgebra;
