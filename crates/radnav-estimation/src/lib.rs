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

pub use error::{EstimationError, Result};
/// The linear-algebra crate of the public API (re-exported so callers use the same version).
pub use nalgebra;
