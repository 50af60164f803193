//! # radnav-estimation
//!
//! Fixed-size Kalman filters, Wald's sequential test, IMM and an RTS smoother
//! (SPEC B.6). Being built; see the issues.
