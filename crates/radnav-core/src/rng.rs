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
//! [`StreamLanes`] steps W streams side by side for their normal draws (the statistical
//! trial's lanes): the same numbers as each stream's own [`Stream::normal`], in less
//! time. The generator is rand_xoshiro's Xoshiro256++ written out (so that its state can
//! be laid out by lane) and the normal is rand_distr's ziggurat, replicated with its
//! tables for the lanes; tests check both against the crates, value for value.
//!
//! ```
//! use radnav_core::rng::{Stream, StreamId};
//! let mut a = Stream::new(42, 7, StreamId::RANGE_NOISE);
//! let mut b = Stream::new(42, 7, StreamId::RANGE_NOISE);
//! assert_eq!(a.next_u64(), b.next_u64());
//! let x = a.uniform();
//! assert!((0.0..1.0).contains(&x));
//! ```

use rand_core::RngCore;
use rand_distr::{Distribution, StandardNormal};

#[path = "ziggurat_tables.rs"]
mod ziggurat_tables;
use ziggurat_tables::{ZIG_NORM_F, ZIG_NORM_R, ZIG_NORM_X};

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

/// The part of radnav a stream belongs to: its tag is folded into the key first, so the
/// two systems' streams never coincide for equal (seed, run, stream id).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Domain(u64);

impl Domain {
    /// The lunar-landing radar (Part A): descents, trials, the ambiguity studies.
    pub const LANDER: Domain = Domain(0x5241_444E_4156_0001); // "RADNAV" tag
    /// The three-beam transit radar (Part B): echo noise and measurement noise per pass.
    /// Its tag is 0, which keeps the transit streams those of its SplitMix64 hash
    /// `mix(mix(mix(seed)^pass)^stream)` written out before the scheme was shared.
    pub const TRANSIT: Domain = Domain(0);
}

/// The 64-bit key of the triple (seed, run, stream) in the lander domain (see
/// [`stream_key_in`]).
pub fn stream_key(seed: u64, run: u64, stream: StreamId) -> u64 {
    stream_key_in(Domain::LANDER, seed, run, stream)
}

/// The 64-bit key of the triple (seed, run, stream) in `domain`: the domain's tag, then
/// each component, is folded in through a SplitMix64 step, so neighbouring seeds, runs or
/// streams give unrelated keys.
pub fn stream_key_in(domain: Domain, seed: u64, run: u64, stream: StreamId) -> u64 {
    let mut s = seed ^ domain.0;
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
    rng: Xoshiro,
}

/// Xoshiro256++ (Blackman & Vigna 2018) exactly as rand_xoshiro 0.7's
/// `Xoshiro256PlusPlus` (state from 32 little-endian seed bytes; the all-zero seed
/// replaced as there, by SplitMix64 from 0; `next_u32` the upper half), written out so
/// that [`StreamLanes`] can step W streams side by side. Test `xoshiro_equals_rand_xoshiro`.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Xoshiro {
    s: [u64; 4],
}

impl Xoshiro {
    fn from_seed(bytes: [u8; 32]) -> Self {
        let mut s = [0u64; 4];
        for (w, chunk) in s.iter_mut().zip(bytes.chunks_exact(8)) {
            let mut b = [0u8; 8];
            b.copy_from_slice(chunk);
            *w = u64::from_le_bytes(b);
        }
        if s == [0; 4] {
            // rand_xoshiro: `seed_from_u64(0)`, the state filled by SplitMix64 from 0
            let mut st = 0u64;
            s = std::array::from_fn(|_| splitmix64(&mut st));
        }
        Self { s }
    }

    #[inline(always)]
    fn step(s: &mut [u64; 4]) -> u64 {
        let r = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        r
    }
}

impl RngCore for Xoshiro {
    #[inline]
    fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }

    #[inline]
    fn next_u64(&mut self) -> u64 {
        Self::step(&mut self.s)
    }

    fn fill_bytes(&mut self, dest: &mut [u8]) {
        rand_core::impls::fill_bytes_via_next(self, dest);
    }
}

impl Stream {
    /// The stream of `stream` for run `run` of a scenario with seed `seed` (lander domain).
    pub fn new(seed: u64, run: u64, stream: StreamId) -> Self {
        Self::from_key(stream_key(seed, run, stream))
    }

    /// The stream of `stream` for run `run` with seed `seed` in `domain`.
    pub fn in_domain(domain: Domain, seed: u64, run: u64, stream: StreamId) -> Self {
        Self::from_key(stream_key_in(domain, seed, run, stream))
    }

    /// The stream of a 64-bit key: the Xoshiro256++ state filled by SplitMix64 from it,
    /// as rand_xoshiro's `Xoshiro256PlusPlus::seed_from_u64(key)` (test
    /// `from_key_equals_seed_from_u64`). For keys derived from data rather than from a
    /// (seed, run, stream) triple, e.g. a digest of the samples a bootstrap resamples.
    pub fn from_key(key: u64) -> Self {
        let mut s = key;
        let mut bytes = [0u8; 32];
        for chunk in bytes.chunks_exact_mut(8) {
            chunk.copy_from_slice(&splitmix64(&mut s).to_le_bytes());
        }
        Self {
            rng: Xoshiro::from_seed(bytes),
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

/// A stream is a `rand` generator too, so `rand_distr` distributions sample from it; its
/// outputs are the stream's own (`next_u64`, and `next_u32` its upper half).
impl RngCore for Stream {
    #[inline]
    fn next_u32(&mut self) -> u32 {
        self.rng.next_u32()
    }

    #[inline]
    fn next_u64(&mut self) -> u64 {
        self.rng.next_u64()
    }

    fn fill_bytes(&mut self, dest: &mut [u8]) {
        self.rng.fill_bytes(dest);
    }
}

/// ⌊·⌋ of the ziggurat's first draw: the layer i (low 8 bits) and u ∈ [−1, 1) from the
/// upper 52 bits (rand_distr: `(bits >> 12).into_float_with_exponent(1) - 3.0`).
#[inline(always)]
fn zig_layer(bits: u64) -> (usize, f64) {
    const EXP_2_TO_4: u64 = 1024 << 52; // biased exponent 1 + 1023: [2, 4)
    (
        (bits & 0xff) as usize,
        f64::from_bits((bits >> 12) | EXP_2_TO_4) - 3.0,
    )
}

/// rand_distr's `StandardNormal` (utils::ziggurat with the normal's pdf and tail),
/// continued after a first draw `bits` whose fast test failed: the same operations in
/// the same order, so the value and the stream's state afterwards are rand_distr's.
#[inline(never)]
fn zig_continue(rng: &mut Xoshiro, mut bits: u64) -> f64 {
    loop {
        let (i, u) = zig_layer(bits);
        let x = u * ZIG_NORM_X[i];
        let test_x = x.abs();
        if test_x < ZIG_NORM_X[i + 1] {
            return x;
        }
        if i == 0 {
            return zig_tail(rng, u);
        }
        let r = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        if ZIG_NORM_F[i + 1] + (ZIG_NORM_F[i] - ZIG_NORM_F[i + 1]) * r < (-x * x / 2.0).exp() {
            return x;
        }
        bits = rng.next_u64();
    }
}

/// The normal's tail beyond R (rand_distr's `zero_case`, Open01 draws).
fn zig_tail(rng: &mut Xoshiro, u: f64) -> f64 {
    let open01 = |rng: &mut Xoshiro| {
        const EXP_1_TO_2: u64 = 1023 << 52;
        f64::from_bits((rng.next_u64() >> 12) | EXP_1_TO_2) - (1.0 - f64::EPSILON / 2.0)
    };
    let mut x = 1.0f64;
    let mut y = 0.0f64;
    while -2.0 * y < x * x {
        let x_ = open01(rng);
        let y_ = open01(rng);
        x = x_.ln() / ZIG_NORM_R;
        y = y_.ln();
    }
    if u < 0.0 {
        x - ZIG_NORM_R
    } else {
        ZIG_NORM_R - x
    }
}

/// W streams stepped side by side for their normal draws: row by row, lane w's value is
/// the next `normal()` of stream w, bit for bit (test `lanes_equal_the_streams`). The
/// xoshiro steps and the ziggurat's fast test (≈ 99 % of draws) run as flat loops over
/// the lanes, which LLVM vectorises (two lanes on SSE2, four on AVX2, picked at run
/// time, no FMA: the same operations); a lane whose first draw fails the fast test
/// finishes it by the scalar ziggurat (`zig_continue`). At most 64 lanes (a compile-time
/// check: the slow lanes are a 64-bit mask).
#[derive(Debug, Clone)]
pub struct StreamLanes<const W: usize> {
    /// s[k][w]: word k of lane w's state.
    s: [[u64; W]; 4],
}

impl<const W: usize> StreamLanes<W> {
    /// The lanes of `streams` (their states as they are).
    pub fn new(streams: &[Stream; W]) -> Self {
        const { assert!(W <= 64, "StreamLanes has at most 64 lanes") };
        Self {
            s: std::array::from_fn(|k| std::array::from_fn(|w| streams[w].rng.s[k])),
        }
    }

    /// Lane w's stream in its current state.
    pub fn stream(&self, w: usize) -> Stream {
        Stream {
            rng: Xoshiro {
                s: std::array::from_fn(|k| self.s[k][w % W]),
            },
        }
    }

    /// Fill `out` row by row: `out[j][w]` = lane w's next normal draw.
    pub fn fill_normals(&mut self, out: &mut [[f64; W]]) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { self.fill_normals_avx2(out) };
            return;
        }
        self.fill_normals_generic(out);
    }

    /// [`Self::fill_normals`] compiled for AVX2 (integer and IEEE operations as on
    /// SSE2; no FMA).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn fill_normals_avx2(&mut self, out: &mut [[f64; W]]) {
        self.fill_normals_generic(out);
    }

    /// The portable loops (also what the tests compare on every machine).
    #[inline(always)]
    fn fill_normals_generic(&mut self, out: &mut [[f64; W]]) {
        for row in out.iter_mut() {
            let mut bits = [0u64; W];
            {
                let [s0, s1, s2, s3] = &mut self.s;
                for w in 0..W {
                    bits[w] = s0[w]
                        .wrapping_add(s3[w])
                        .rotate_left(23)
                        .wrapping_add(s0[w]);
                    let t = s1[w] << 17;
                    s2[w] ^= s0[w];
                    s3[w] ^= s1[w];
                    s1[w] ^= s2[w];
                    s0[w] ^= s3[w];
                    s2[w] ^= t;
                    s3[w] = s3[w].rotate_left(45);
                }
            }
            // the lanes whose fast test failed, as a bit mask (W ≤ 64)
            let mut slow = 0u64;
            for w in 0..W {
                let (i, u) = zig_layer(bits[w]);
                let x = u * ZIG_NORM_X[i];
                row[w] = x;
                // (never NaN: u and the table are finite)
                slow |= u64::from(x.abs() >= ZIG_NORM_X[i + 1]) << (w % 64);
            }
            if slow != 0 {
                Self::finish_slow(&mut self.s, row, &bits, slow);
            }
        }
    }

    /// The lanes of a row whose first draw failed the fast test (the set bits of
    /// `slow`): finished by the scalar ziggurat on the lane's state (out of line: ≈ 1 %
    /// of draws).
    #[cold]
    #[inline(never)]
    fn finish_slow(s: &mut [[u64; W]; 4], row: &mut [f64; W], bits: &[u64; W], slow: u64) {
        let mut mask = slow;
        while mask != 0 {
            let w = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            if w >= W {
                break;
            }
            let mut g = Xoshiro {
                s: [s[0][w], s[1][w], s[2][w], s[3][w]],
            };
            row[w] = zig_continue(&mut g, bits[w]);
            for (sk, gk) in s.iter_mut().zip(g.s) {
                sk[w] = gk;
            }
        }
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

    #[test]
    fn from_key_equals_seed_from_u64() {
        use rand_core::SeedableRng;
        use rand_xoshiro::Xoshiro256PlusPlus;
        for key in [0u64, 1, 5, 0x9e37_79b9_7f4a_7c15, u64::MAX] {
            let mut a = Stream::from_key(key);
            let mut b = Xoshiro256PlusPlus::seed_from_u64(key);
            for _ in 0..100 {
                assert_eq!(a.next_u64(), b.next_u64());
            }
        }
    }

    #[test]
    fn domains_separate_the_streams() {
        let id = StreamId(1);
        assert_eq!(
            stream_key(3, 4, id),
            stream_key_in(Domain::LANDER, 3, 4, id)
        );
        assert_ne!(
            stream_key_in(Domain::LANDER, 3, 4, id),
            stream_key_in(Domain::TRANSIT, 3, 4, id)
        );
    }

    #[test]
    fn xoshiro_equals_rand_xoshiro() {
        use rand_core::SeedableRng;
        use rand_xoshiro::Xoshiro256PlusPlus;
        let mut seeds = vec![[0u8; 32], [1u8; 32]];
        let mut k = 5u64;
        for _ in 0..6 {
            let mut b = [0u8; 32];
            for c in b.chunks_exact_mut(8) {
                c.copy_from_slice(&splitmix64(&mut k).to_le_bytes());
            }
            seeds.push(b);
        }
        for seed in seeds {
            let mut a = Xoshiro::from_seed(seed);
            let mut b = Xoshiro256PlusPlus::from_seed(seed);
            for _ in 0..1000 {
                assert_eq!(a.next_u64(), b.next_u64());
            }
            assert_eq!(a.next_u32(), b.next_u32());
            let (mut x, mut y) = ([0u8; 13], [0u8; 13]);
            a.fill_bytes(&mut x);
            b.fill_bytes(&mut y);
            assert_eq!(x, y);
        }
    }

    /// The replica (first draw + [`zig_continue`]) against rand_distr's `StandardNormal`
    /// on the same generator: every value and the state after it, over enough draws to
    /// take the slow branch and the tail many times (counted).
    #[test]
    fn ziggurat_replica_equals_rand_distr() {
        let n = if cfg!(debug_assertions) {
            300_000
        } else {
            3_000_000
        };
        let mut a = Stream::new(11, 3, StreamId::RANGE_NOISE).rng;
        let mut b = a.clone();
        let (mut slow, mut tail) = (0u64, 0u64);
        for _ in 0..n {
            let want: f64 = StandardNormal.sample(&mut b);
            let bits = a.next_u64();
            let (i, u) = zig_layer(bits);
            let x = u * ZIG_NORM_X[i];
            let got = if x.abs() < ZIG_NORM_X[i + 1] {
                x
            } else {
                slow += 1;
                tail += u64::from(i == 0);
                zig_continue(&mut a, bits)
            };
            assert_eq!(got.to_bits(), want.to_bits());
            assert_eq!(a, b);
        }
        // ≈ 1.2 % slow first draws, ≈ 0.026 % tails (layer 0 and |u| > R/x₀)
        assert!(slow as f64 > 0.005 * n as f64, "{slow} slow draws");
        assert!(tail > 20, "{tail} tails");
    }

    fn check_lanes<const W: usize>(rows: usize, generic: bool) {
        let mut streams: [Stream; W] =
            std::array::from_fn(|w| Stream::new(7, w as u64, StreamId::RANGE_NOISE));
        let mut lanes = StreamLanes::new(&streams);
        let mut out = vec![[0.0f64; W]; rows];
        // in two calls, to check that the state carries over
        let (a, b) = out.split_at_mut(rows / 3);
        for part in [a, b] {
            if generic {
                lanes.fill_normals_generic(part);
            } else {
                lanes.fill_normals(part);
            }
        }
        for row in &out {
            for (x, st) in row.iter().zip(streams.iter_mut()) {
                assert_eq!(x.to_bits(), st.normal().to_bits());
            }
        }
        for (w, st) in streams.iter_mut().enumerate() {
            assert_eq!(lanes.stream(w).next_u64(), st.next_u64());
        }
    }

    #[test]
    fn lanes_equal_the_streams() {
        let rows = if cfg!(debug_assertions) {
            20_000
        } else {
            200_000
        };
        check_lanes::<16>(rows, false);
        check_lanes::<16>(rows, true);
        check_lanes::<64>(rows / 8, false);
        check_lanes::<8>(rows, false);
        check_lanes::<8>(rows, true);
        check_lanes::<4>(rows, false);
        check_lanes::<3>(rows / 4, true);
        check_lanes::<1>(rows / 4, false);
    }
}
