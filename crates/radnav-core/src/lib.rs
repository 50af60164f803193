//! # radnav-core
//!
//! Shared foundations of radnav: typed reference frames and 3-vectors, physical
//! constants, random streams, special functions, integer helpers, altitude bands and
//! streaming statistics.
//!
//! Everything here is SI: metres, seconds, radians, metres per second.

#![deny(clippy::undocumented_unsafe_blocks)]

pub mod bands;
pub mod error_chain;
pub mod frame;
pub mod integer;
pub mod linalg;
pub mod rng;
pub mod special;
pub mod stats;

pub use bands::{Bands, Ends, Moments};
pub use frame::{Frame, FrameVector, Instrument, InstrumentVector};
pub use rng::{Stream, StreamId};
/// The crate's one error type: the statistics functions' (the only fallible ones).
pub use stats::StatsError as Error;
pub use stats::{clopper_pearson, StatsError, Welford};

/// The names most programs need, for a glob import: the typed frame vectors, the named
/// random streams and the binomial interval.
///
/// ```
/// use radnav_core::prelude::*;
///
/// let v = InstrumentVector::new(-2.0, 0.0, 0.0);
/// assert_eq!(v.norm(), 2.0);
/// let (lo, hi) = clopper_pearson(0, 100, 0.95)?;
/// assert!(lo == 0.0 && hi < 0.04);
/// # Ok::<(), radnav_core::Error>(())
/// ```
pub mod prelude {
    pub use crate::frame::{FrameVector, Instrument, InstrumentVector};
    pub use crate::rng::{Stream, StreamId};
    pub use crate::stats::{clopper_pearson, Welford};
}

/// Speed of light in vacuum, m/s (SPEC: c = 299 792 458 m/s).
pub const SPEED_OF_LIGHT_MPS: f64 = 299_792_458.0;
