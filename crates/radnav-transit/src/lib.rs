//! # radnav-transit — Part B: the three-beam transit radar
//!
//! Geometry of the picture plane, the track solution from beam-crossing times, the echo
//! model and the crossing-time estimators (SPEC B.1–B.7). Being built; see the issues.
