//! # radnav-examples
//!
//! Worked examples of the library API, one file each in `examples/`; each runs in about a
//! second from the repository root:
//!
//! * `cargo run --example resolve_epoch`: one epoch's residues through the three range
//!   ambiguity resolvers, `seed`, `crt` and `ml` (SPEC A.4);
//! * `cargo run --example descent_sink`: a descent of a built-in preset flown with a
//!   custom [`DescentSink`](radnav_lander::descent::DescentSink) that keeps its own
//!   statistics (SPEC A.2, A.3);
//! * `cargo run --example transit_pass`: a transit pass simulated and processed by the
//!   signal chain into a track solution (SPEC B.5–B.7).
//!
//! This library itself is empty: the crate exists to hold the examples.

#![forbid(unsafe_code)]
