//! The ambiguity timing epochs shared by `criterion/ambiguity.rs`, `drivers/ambiguity_cpu_time.rs`
//! and `drivers/ml_driver.rs`: 4096 noisy epochs on the seed's
//! printed half-wavelengths, D uniform on [0, 7300] m, σ = 1 %·D + 1 m on every residue,
//! and a prior D + 20 m·z (σ 20 m). The same seed (42) and draw order everywhere, so the
//! three tools time the same epochs.

use radnav_lander::ambiguity::Prior;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// The seed's printed half-wavelengths, m.
pub const L: [f64; 3] = [2438.0, 1829.0, 1463.0];
/// The number of epochs.
pub const N: usize = 4096;

/// One epoch: residues, their sigmas, a prior.
pub struct Epoch {
    /// The residues b_i, m, one per half-wavelength of [`L`].
    pub b: [f64; 3],
    /// Their sigmas, m.
    pub sigma: [f64; 3],
    /// The prior on the range.
    pub prior: Prior,
}

/// The [`N`] epochs.
pub fn epochs() -> Vec<Epoch> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    (0..N)
        .map(|_| {
            let d: f64 = rng.random_range(0.0..7300.0);
            let s = 0.01 * d + 1.0;
            let mut b = [0.0; 3];
            for (bi, li) in b.iter_mut().zip(L) {
                let e: f64 = StandardNormal.sample(&mut rng);
                *bi = (d + s * e).rem_euclid(li).min(li * (1.0 - f64::EPSILON));
            }
            let e: f64 = StandardNormal.sample(&mut rng);
            Epoch {
                b,
                sigma: [s; 3],
                prior: Prior {
                    range_m: d + 20.0 * e,
                    sigma_m: 20.0,
                },
            }
        })
        .collect()
}
