//! Echo signal model (SPEC B.5): beam amplitude patterns, transmit illumination and the
//! Rician envelope of the video detector, with reproducible random streams.
//!
//! Per channel i the detector output at sample k is the envelope
//!
//! ```text
//! y_i(t_k) = | A · g_T(θ_0) · g(θ_i(t_k)) + n_I + j·n_Q |,    n_I, n_Q ~ N(0, σ²)
//! ```
//!
//! with θ_i the angle between the object's direction and beam i's axis, θ_0 its angle
//! from the radio axis (the transmit beam's axis), g the receive amplitude pattern and
//! g_T the transmit one (g_T ≡ 1 by default: the transmit beam lights the zone evenly).
//! SNR = A/σ (peak amplitude over the noise standard deviation per quadrature
//! component).
//!
//! Patterns, both normalised to g(0) = 1, with θ_3dB the **full** half-power beam width
//! (so |g|² = ½ at θ = θ_3dB/2):
//!
//! * Gaussian: g(θ) = exp(−2·ln2·(θ/θ_3dB)²);
//! * Airy (uniformly lit circular aperture): g(θ) = 2·J₁(u)/u, u = u₃·θ/(θ_3dB/2), with
//!   u₃ = 1.616340 the root of (2·J₁(u)/u)² = ½. The sidelobes are signed (the amplitude
//!   changes sign across each null) as the field does.

use radnav_core::rng::{Domain, Stream, StreamId};
use rand::Rng;
use rand_distr::StandardNormal;

use crate::signal_error::{positive, SignalError};
use crate::Param;

/// u₃: the argument at which the Airy power pattern (2·J₁(u)/u)² falls to ½.
pub const AIRY_U_HALF_POWER: f64 = 1.616_339_948_310_395;

/// A receive (or transmit) amplitude pattern with its full 3 dB width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BeamPattern {
    /// g = exp(−2·ln2·(θ/θ_3dB)²).
    Gaussian {
        /// Full half-power width θ_3dB, radians.
        theta_3db_rad: f64,
    },
    /// g = 2·J₁(u)/u, u = u₃·θ/(θ_3dB/2).
    Airy {
        /// Full half-power width θ_3dB, radians.
        theta_3db_rad: f64,
    },
}

impl BeamPattern {
    /// A Gaussian pattern; errors on a width not positive and finite.
    pub fn gaussian(theta_3db_rad: f64) -> Result<Self, SignalError> {
        positive(Param::PatternWidth, theta_3db_rad)?;
        Ok(Self::Gaussian { theta_3db_rad })
    }
    /// An Airy pattern; errors on a width not positive and finite.
    pub fn airy(theta_3db_rad: f64) -> Result<Self, SignalError> {
        positive(Param::PatternWidth, theta_3db_rad)?;
        Ok(Self::Airy { theta_3db_rad })
    }
    /// Full half-power width, radians.
    pub fn theta_3db_rad(&self) -> f64 {
        match *self {
            Self::Gaussian { theta_3db_rad } | Self::Airy { theta_3db_rad } => theta_3db_rad,
        }
    }
    /// Amplitude g(θ) at the angle `theta_rad` from the axis (g(0) = 1).
    pub fn amplitude(&self, theta_rad: f64) -> f64 {
        match *self {
            Self::Gaussian { theta_3db_rad } => {
                let r = theta_rad / theta_3db_rad;
                (-2.0 * std::f64::consts::LN_2 * r * r).exp()
            }
            Self::Airy { theta_3db_rad } => {
                let u = AIRY_U_HALF_POWER * theta_rad / (0.5 * theta_3db_rad);
                airy_amplitude(u)
            }
        }
    }
}

/// 2·J₁(u)/u, with its limit 1 at u = 0.
pub fn airy_amplitude(u: f64) -> f64 {
    let u = u.abs();
    if u < 1e-6 {
        1.0 - u * u / 8.0
    } else {
        2.0 * bessel_j1(u) / u
    }
}

/// Bessel function J₁(x): power series for |x| < 12, the Hankel asymptotic expansion
/// (four terms each of P and Q) beyond; absolute error below 1e-9 on the range used.
pub fn bessel_j1(x: f64) -> f64 {
    let ax = x.abs();
    let v = if ax < 12.0 {
        // J1(x) = Σ (−1)^k (x/2)^(2k+1) / (k! (k+1)!)
        let h = 0.5 * ax;
        let h2 = h * h;
        let mut term = h;
        let mut sum = term;
        for k in 0..60 {
            let kf = k as f64;
            term *= -h2 / ((kf + 1.0) * (kf + 2.0));
            sum += term;
            if term.abs() < 1e-17 * sum.abs().max(1e-300) {
                break;
            }
        }
        sum
    } else {
        // J1(x) ≈ √(2/(πx)) [P cos χ − Q sin χ], χ = x − 3π/4, μ = 4.
        let mu = 4.0;
        let z = 8.0 * ax;
        let p = 1.0 - (mu - 1.0) * (mu - 9.0) / (2.0 * z * z)
            + (mu - 1.0) * (mu - 9.0) * (mu - 25.0) * (mu - 49.0) / (24.0 * z.powi(4))
            - (mu - 1.0) * (mu - 9.0) * (mu - 25.0) * (mu - 49.0) * (mu - 81.0) * (mu - 121.0)
                / (720.0 * z.powi(6));
        let q = (mu - 1.0) / z - (mu - 1.0) * (mu - 9.0) * (mu - 25.0) / (6.0 * z.powi(3))
            + (mu - 1.0) * (mu - 9.0) * (mu - 25.0) * (mu - 49.0) * (mu - 81.0)
                / (120.0 * z.powi(5));
        let chi = ax - 0.75 * std::f64::consts::PI;
        (2.0 / (std::f64::consts::PI * ax)).sqrt() * (p * chi.cos() - q * chi.sin())
    };
    if x < 0.0 {
        -v
    } else {
        v
    }
}

/// How the transmit beam lights the zone.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Illumination {
    /// Evenly (g_T ≡ 1), the default of SPEC B.5: the detection contours are then the
    /// receive beams' circles.
    #[default]
    Even,
    /// A transmit pattern centred on the radio axis: g_T(θ_0). The product g_T·g is no
    /// longer centred on beam i's axis, so the contours at one threshold are not circles
    /// of one radius about the beam centres — a bias of the B.2 solution to study.
    Pattern(BeamPattern),
}

/// The echo model of one radar: receive pattern, illumination, peak amplitude and noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EchoModel {
    /// Receive amplitude pattern (the same for the three beams).
    pub receive: BeamPattern,
    /// Transmit illumination.
    pub transmit: Illumination,
    /// Peak amplitude A (the echo on a beam axis, with g_T = 1).
    pub amplitude: f64,
    /// Noise standard deviation σ per quadrature component.
    pub noise_sigma: f64,
}

impl EchoModel {
    /// A model with amplitude A = `snr`·`noise_sigma`. Errors on a non-positive SNR or σ.
    pub fn new(
        receive: BeamPattern,
        transmit: Illumination,
        snr: f64,
        noise_sigma: f64,
    ) -> Result<Self, SignalError> {
        positive(Param::Snr, snr)?;
        positive(Param::NoiseSigma, noise_sigma)?;
        Ok(Self {
            receive,
            transmit,
            amplitude: snr * noise_sigma,
            noise_sigma,
        })
    }
    /// SNR = A/σ.
    pub fn snr(&self) -> f64 {
        self.amplitude / self.noise_sigma
    }
    /// Noise-free amplitude A·g_T(θ_0)·g(θ_i).
    pub fn noise_free(&self, theta_beam_rad: f64, theta_axis_rad: f64) -> f64 {
        let gt = match self.transmit {
            Illumination::Even => 1.0,
            Illumination::Pattern(p) => p.amplitude(theta_axis_rad),
        };
        self.amplitude * gt * self.receive.amplitude(theta_beam_rad)
    }
    /// One envelope sample |s + n_I + j·n_Q| of the noise-free amplitude `s`.
    pub fn envelope<R: Rng + ?Sized>(&self, s: f64, rng: &mut R) -> f64 {
        let ni: f64 = rng.sample(StandardNormal);
        let nq: f64 = rng.sample(StandardNormal);
        let i = s + self.noise_sigma * ni;
        let q = self.noise_sigma * nq;
        i.hypot(q)
    }
}

/// Random streams of the simulation, one per purpose, so that changing one use (e.g. more
/// samples in channel 1) does not shift the others. They are radnav's one stream scheme
/// ([`radnav_core::rng`]) in the transit domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum TransitStream {
    /// Envelope noise of channel 1.
    Channel1 = 1,
    /// Envelope noise of channel 2.
    Channel2 = 2,
    /// Envelope noise of channel 3.
    Channel3 = 3,
    /// Measurement noise of the slant range and radial velocity.
    RangeDoppler = 4,
}

impl TransitStream {
    /// The stream's id in [`Domain::TRANSIT`].
    pub fn id(self) -> StreamId {
        StreamId(self as u64)
    }
}

/// The generator of `stream` in pass `pass` of the run seeded `seed`:
/// [`Stream::in_domain`] of the transit domain. Deterministic, independent of the
/// platform and of thread scheduling (never `thread_rng`).
pub fn stream_rng(seed: u64, pass: u64, stream: TransitStream) -> Stream {
    Stream::in_domain(Domain::TRANSIT, seed, pass, stream.id())
}

/// Angle between two non-zero 3-vectors, radians: atan2(|a×b|, a·b) (accurate at small
/// angles, unlike acos of the dot product).
pub fn angle_between(a: [f64; 3], b: [f64; 3]) -> f64 {
    let c = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let cn = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    cn.atan2(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_is_half_power_at_half_width() {
        let g = BeamPattern::gaussian(0.02).unwrap();
        assert!((g.amplitude(0.0) - 1.0).abs() < 1e-15);
        let a = g.amplitude(0.01);
        assert!((a * a - 0.5).abs() < 1e-14, "{a}");
    }

    #[test]
    fn airy_is_half_power_at_half_width_and_has_its_first_null() {
        let g = BeamPattern::airy(0.02).unwrap();
        assert!((g.amplitude(0.0) - 1.0).abs() < 1e-12);
        let a = g.amplitude(0.01);
        assert!((a * a - 0.5).abs() < 1e-9, "{a}");
        // First null of J1 at u = 3.831706.
        let theta_null = 3.831_705_970_207_512 / AIRY_U_HALF_POWER * 0.01;
        assert!(g.amplitude(theta_null).abs() < 1e-9);
    }

    #[test]
    fn bessel_j1_matches_tabulated_values() {
        // Abramowitz & Stegun table 9.1 and scipy.special.j1.
        for (x, v) in [
            (1.0, 0.440_050_585_744_933_5),
            (2.0, 0.576_724_807_756_873_4),
            (5.0, -0.327_579_137_591_465_2),
            (7.5, 0.135_248_427_579_705_5),
            (10.0, 0.043_472_746_168_861_44),
            (20.0, 0.066_833_124_175_850_05),
        ] {
            assert!(
                (bessel_j1(x) - v).abs() < 1e-9,
                "J1({x}) = {} vs {v}",
                bessel_j1(x)
            );
            assert!((bessel_j1(-x) + v).abs() < 1e-9);
        }
    }

    #[test]
    fn envelope_statistics_are_rician() {
        // Noise only: Rayleigh, E|n| = σ√(π/2); strong signal: mean ≈ √(s² + σ²)… to first
        // order s, variance ≈ σ².
        let m = EchoModel::new(
            BeamPattern::gaussian(0.02).unwrap(),
            Illumination::Even,
            10.0,
            2.0,
        )
        .unwrap();
        let mut rng = stream_rng(1, 0, TransitStream::Channel1);
        let n = 200_000;
        let mean0: f64 = (0..n).map(|_| m.envelope(0.0, &mut rng)).sum::<f64>() / n as f64;
        let rayleigh = 2.0 * (std::f64::consts::PI / 2.0).sqrt();
        assert!(
            (mean0 - rayleigh).abs() < 0.01 * rayleigh,
            "{mean0} vs {rayleigh}"
        );
        // E[y²] = s² + 2σ² exactly for a Rician envelope.
        let s = 20.0;
        let m2: f64 = (0..n).map(|_| m.envelope(s, &mut rng).powi(2)).sum::<f64>() / n as f64;
        let want = s * s + 2.0 * 4.0;
        assert!((m2 - want).abs() < 0.01 * want, "{m2} vs {want}");
    }

    /// The transit streams are those of the SplitMix64 hash they were keyed by before the
    /// scheme was shared with the lander, `mix(mix(mix(seed)^pass)^stream)` seeding
    /// Xoshiro256++, so every simulated pass keeps its numbers.
    #[test]
    fn streams_keep_their_hash_keys() {
        use rand::SeedableRng;
        use rand_xoshiro::Xoshiro256PlusPlus;
        fn mix(mut z: u64) -> u64 {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        for (seed, pass) in [(0u64, 0u64), (1, 0), (7, 3), (u64::MAX, 1 << 40)] {
            for stream in [
                TransitStream::Channel1,
                TransitStream::Channel2,
                TransitStream::Channel3,
                TransitStream::RangeDoppler,
            ] {
                let h = mix(mix(mix(seed) ^ pass) ^ (stream as u64));
                let mut old = Xoshiro256PlusPlus::seed_from_u64(h);
                let mut new = stream_rng(seed, pass, stream);
                for _ in 0..50 {
                    assert_eq!(new.next_u64(), old.random::<u64>());
                }
            }
        }
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: u64 = stream_rng(7, 3, TransitStream::Channel2).random();
        let b: u64 = stream_rng(7, 3, TransitStream::Channel2).random();
        let c: u64 = stream_rng(7, 4, TransitStream::Channel2).random();
        let d: u64 = stream_rng(7, 3, TransitStream::Channel3).random();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }

    #[test]
    fn angle_between_small_angles() {
        let t = angle_between([0.0, 0.0, 1.0], [1e-9, 0.0, 1.0]);
        assert!((t - 1e-9).abs() < 1e-22);
        assert!(BeamPattern::gaussian(-1.0).is_err());
        assert!(BeamPattern::airy(f64::NAN).is_err());
    }
}
