//! The AVX2 builds of the trial's lane kernel ([`super::fast`]), picked at run time.
//!
//! Each wrapper compiles the kernel's own code with AVX2 enabled (4 f64 lanes per
//! instruction) and nothing else: FMA is not enabled, so every operation is the same
//! IEEE operation as in the baseline (SSE2) build and the counts are bit-identical
//! (tests `lanes_match_the_scalar_fast_path`, `generic_loops_match_the_scalar_fast_path`,
//! `flush_paths_agree`). This is the only place with `unsafe`: calling an AVX2 function,
//! sound once the CPU is known to have AVX2.

use super::fast::{LocalBeam, PfQueue, SlotObserver};
#[cfg(test)]
use super::{
    fast::{crt_lanes, seed_lanes},
    PairCrt,
};
use super::{FastGeom, Trial, TrialCounts, TrialError};
#[cfg(test)]
use crate::ambiguity::seed::BucketRows;

/// Whether to run the AVX2 builds: the CPU has AVX2 (and, in tests, the baseline build
/// is not being checked, see `FORCE_GENERIC`).
#[cfg(target_arch = "x86_64")]
#[inline]
fn use_avx2() -> bool {
    #[cfg(test)]
    if FORCE_GENERIC.with(|c| c.get()) {
        return false;
    }
    std::is_x86_feature_detected!("avx2")
}

#[cfg(test)]
thread_local! {
    /// Tests: run the baseline (SSE2) build on an AVX2 machine.
    pub(super) static FORCE_GENERIC: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Fly W descents in lock step by the kernel, in its AVX2 build when the CPU has AVX2.
#[inline]
pub(super) fn lanes<const W: usize, O: SlotObserver>(
    trial: &Trial,
    seed: u64,
    runs: &[u64; W],
    g: &[FastGeom; W],
    acc: &mut TrialCounts,
    obs: &mut O,
) -> Result<(), TrialError> {
    let noise = trial.descent.params().noise.range;
    #[cfg(target_arch = "x86_64")]
    if use_avx2() {
        // SAFETY: `lanes_avx2` only requires AVX2, which `use_avx2` has just detected on
        // this CPU at run time.
        return unsafe { lanes_avx2(trial, seed, runs, g, acc, noise, obs) };
    }
    trial.lanes_noise(seed, runs, g, acc, noise, obs)
}

/// The kernel ([`Trial::lanes_noise`]) compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn lanes_avx2<const W: usize, O: SlotObserver>(
    trial: &Trial,
    seed: u64,
    runs: &[u64; W],
    g: &[FastGeom; W],
    acc: &mut TrialCounts,
    noise: crate::noise::RangeNoise,
    obs: &mut O,
) -> Result<(), TrialError> {
    trial.lanes_noise(seed, runs, g, acc, noise, obs)
}

/// Evaluate the queued predictions ([`PfQueue::flush_generic`]), in its AVX2 build when
/// the CPU has AVX2.
#[inline]
pub(super) fn flush<const W: usize>(q: &mut PfQueue, loc: &mut [LocalBeam], table: &[[f64; 4]]) {
    #[cfg(target_arch = "x86_64")]
    if use_avx2() {
        // SAFETY: `flush_avx2` only requires AVX2, which `use_avx2` has just detected on
        // this CPU at run time.
        unsafe { flush_avx2::<W>(q, loc, table) };
        return;
    }
    q.flush_generic::<W>(loc, table);
}

/// [`PfQueue::flush_generic`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn flush_avx2<const W: usize>(q: &mut PfQueue, loc: &mut [LocalBeam], table: &[[f64; 4]]) {
    q.flush_generic::<W>(loc, table);
}

/// Tests: [`seed_lanes`] as the AVX2 kernel compiles it (inlined into AVX2 code) when
/// `avx2` and the CPU has it, else the baseline build.
#[cfg(test)]
pub(super) fn seed_lanes_as<const W: usize>(
    avx2: bool,
    t: &BucketRows,
    b1: &[f64; W],
    b2: &[f64; W],
    d_last: &[f64; W],
    n2: &mut [i64; W],
) -> u64 {
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn on_avx2<const W: usize>(
        t: &BucketRows,
        b1: &[f64; W],
        b2: &[f64; W],
        d_last: &[f64; W],
        n2: &mut [i64; W],
    ) -> u64 {
        seed_lanes(t, b1, b2, d_last, n2)
    }
    #[cfg(target_arch = "x86_64")]
    if avx2 && std::is_x86_feature_detected!("avx2") {
        // SAFETY: `on_avx2` only requires AVX2, which has just been detected on this CPU.
        return unsafe { on_avx2(t, b1, b2, d_last, n2) };
    }
    seed_lanes(t, b1, b2, d_last, n2)
}

/// Tests: [`crt_lanes`] as the AVX2 kernel compiles it, or the baseline build.
#[cfg(test)]
pub(super) fn crt_lanes_as<const W: usize>(
    avx2: bool,
    c: &PairCrt,
    b1: &[f64; W],
    b2: &[f64; W],
    n2: &mut [i64; W],
) -> u64 {
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn on_avx2<const W: usize>(
        c: &PairCrt,
        b1: &[f64; W],
        b2: &[f64; W],
        n2: &mut [i64; W],
    ) -> u64 {
        crt_lanes(c, b1, b2, n2)
    }
    #[cfg(target_arch = "x86_64")]
    if avx2 && std::is_x86_feature_detected!("avx2") {
        // SAFETY: `on_avx2` only requires AVX2, which has just been detected on this CPU.
        return unsafe { on_avx2(c, b1, b2, n2) };
    }
    crt_lanes(c, b1, b2, n2)
}
