//! # radnav-core
//!
//! Shared foundations of radnav: typed reference frames and 3-vectors, physical
//! constants, random streams, special functions, integer helpers and streaming
//! statistics.
//!
//! Everything here is SI: metres, seconds, radians, metres per second.

#![deny(clippy::undocumented_unsafe_blocks)]

pub mod frame;
pub mod integer;
pub mod rng;
pub mod special;
pub mod stats;

pub use frame::{FrameVector, Instrument, InstrumentVector};

/// Speed of light in vacuum, m/s (SPEC: c = 299 792 458 m/s).
pub const SPEED_OF_LIGHT_MPS: f64 = 299_792_458.0;
