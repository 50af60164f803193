//! Portable, named random streams.
//!
//! Every random number in radnav's results comes from a [`Stream`]: a Xoshiro256++
//! generator whose 256-bit state is filled by SplitMix64 from a key that mixes
//! (scenario seed, run index, stream id). The same triple gives the same numbers on every
//! machine, on 1 or 16 threads, whatever else was drawn before — a Monte Carlo run draws
//! its own streams from its run index, never from a shared generator. `thread_rng` and
//! `StdRng` (whose algorithm may change between versions) are never used for results.
//!
//! Streams are identified by a [`StreamId`] so that turning one effect on or off (say,
//! beam dropout) does not shift the numbers drawn for another (say, range noise).
//!
//! ```
//! use radnav_core::rng::{Stream, StreamId};
//! let mut a = Stream::new(42, 7, StreamId::RANGE_NOISE);
//! let mut b = Stream::new(42, 7, StreamId::RANGE_NOISE);
//! assert_eq!(a.next_u64(), b.next_u64());
//! let x = a.uniform();
//! assert!((0.0..1.0).contains(&x));
//! ```

use rand_core::{RngCore, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// The name of a random stream: one per independent random effect.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StreamId(pub u64);

impl StreamId {
    /// Per-beam beam-width draws (SPEC A.3, ω per beam and run).
    pub const BEAM_PATTERN: StreamId = StreamId(1);
    /// Range (residue) noise ε (SPEC A.3).
    pub const RANGE_NOISE: StreamId = StreamId(2);
    /// Range-rate noise (SPEC A.3).
    pub const RANGE_RATE_NOISE: StreamId = StreamId(3);
    /// Beam dropout (SPEC A.3).
    pub const DROPOUT: StreamId = StreamId(4);
}

/// One step of SplitMix64 (Steele, Lea & Flood 2014): advances `state` and returns a
/// well-mixed 64-bit value.
#[inline]
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The 64-bit key of the triple (seed, run, stream): each component is folded in through
/// a SplitMix64 step, so neighbouring seeds, runs or streams give unrelated keys.
pub fn stream_key(seed: u64, run: u64, stream: StreamId) -> u64 {
    let mut s = seed ^ 0x5241_444E_4156_0001; // "RADNAV" tag
    let a = splitmix64(&mut s);
    let mut s = a ^ run;
    let b = splitmix64(&mut s);
    let mut s = b ^ stream.0;
    splitmix64(&mut s)
}

/// A named, portable random stream (Xoshiro256++ seeded by SplitMix64 from
/// [`stream_key`]).
#[derive(Debug, Clone)]
pub struct Stream {
    rng: Xoshiro256PlusPlus,
}

impl Stream {
    /// The stream of `stream` for run `run` of a scenario with seed `seed`.
    pub fn new(seed: u64, run: u64, stream: StreamId) -> Self {
        let mut s = stream_key(seed, run, stream);
        let mut bytes = [0u8; 32];
        for chunk in bytes.chunks_exact_mut(8) {
            chunk.copy_from_slice(&splitmix64(&mut s).to_le_bytes());
        }
        Self {
            rng: Xoshiro256PlusPlus::from_seed(bytes),
        }
    }

    /// The next raw 64-bit output.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.rng.next_u64()
    }

    /// A uniform draw in [0, 1) with 53 random bits: (x >> 11)·2⁻⁵³.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform draw in [lo, hi).
    #[inline]
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A standard normal draw N(0, 1) (rand_distr's ziggurat `StandardNormal`).
    #[inline]
    pub fn normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng)
    }

    /// True with probability `p` (p ≤ 0: never, p ≥ 1: always).
    #[inline]
    pub fn bernoulli(&mut self, p: f64) -> bool {
        self.uniform() < p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Value stability: these exact numbers must never change, or every published
    /// result's reproduction breaks. The u64 and uniform values were reproduced by an independent
    /// Python implementation of SplitMix64 + Xoshiro256++; SplitMix64's first output for
    /// state 0 is the published reference 0xE220A8397B1DCDAF. The normals pin rand_distr's
    /// ziggurat as locked.)
    #[test]
    fn value_stability() {
        let mut s = 0u64;
        assert_eq!(splitmix64(&mut s), 0xE220_A839_7B1D_CDAF);
        let mut st = Stream::new(1, 0, StreamId::RANGE_NOISE);
        let got: Vec<u64> = (0..3).map(|_| st.next_u64()).collect();
        assert_eq!(got, EXPECTED_U64);
        let mut st = Stream::new(2026, 5, StreamId::RANGE_RATE_NOISE);
        let u: Vec<f64> = (0..2).map(|_| st.uniform()).collect();
        assert_eq!(u, EXPECTED_UNIFORM);
        let n: Vec<f64> = (0..3).map(|_| st.normal()).collect();
        assert_eq!(n, EXPECTED_NORMAL);
    }

    const EXPECTED_U64: [u64; 3] = [
        4255949686084950858,
        8113017190363680719,
        11899690890247633407,
    ];
    const EXPECTED_UNIFORM: [f64; 2] = [0.5572072659079187, 0.7629564993298946];
    const EXPECTED_NORMAL: [f64; 3] = [-0.5388256827029885, -2.600444472845157, 0.8768637562282388];

    #[test]
    fn streams_differ_and_repeat() {
        let a: Vec<u64> = {
            let mut s = Stream::new(9, 1, StreamId::DROPOUT);
            (0..4).map(|_| s.next_u64()).collect()
        };
        let b: Vec<u64> = {
            let mut s = Stream::new(9, 1, StreamId::DROPOUT);
            (0..4).map(|_| s.next_u64()).collect()
        };
        assert_eq!(a, b);
        for (seed, run, id) in [(10, 1, 4), (9, 2, 4), (9, 1, 3)] {
            let mut s = Stream::new(seed, run, StreamId(id));
            let c: Vec<u64> = (0..4).map(|_| s.next_u64()).collect();
            assert_ne!(a, c, "({seed}, {run}, {id}) repeats (9, 1, 4)");
        }
    }

    #[test]
    fn moments_are_right() {
        let mut s = Stream::new(3, 0, StreamId::RANGE_NOISE);
        let n = 200_000;
        let (mut m, mut v, mut um) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let x = s.normal();
            m += x;
            v += x * x;
            um += s.uniform();
        }
        let (m, v, um) = (m / n as f64, v / n as f64, um / n as f64);
        // 5σ bounds: σ(mean) = 1/√n ≈ 0.0022, σ(var) ≈ √(2/n) ≈ 0.0032, σ(U mean) ≈ 0.00065.
        assert!(m.abs() < 0.012, "mean {m}");
        assert!((v - 1.0).abs() < 0.016, "variance {v}");
        assert!((um - 0.5).abs() < 0.0033, "uniform mean {um}");
    }
}
