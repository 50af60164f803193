//! Resolve one epoch with each of the three range-ambiguity resolvers (SPEC A.4).
//!
//! A range D is measured only modulo each half-wavelength L_i: the radar sees the
//! residues B_i = D mod L_i. A resolver finds the integers n_i with D = n_i·L_i + B_i.
//!
//! Run: `cargo run --example resolve_epoch`

use radnav_lander::prelude::*;
use radnav_lander::AmbiguityError;

/// The seed's printed half-wavelengths of f1, f2, f3, m.
const L: [f64; 3] = [2438.0, 1829.0, 1463.0];
/// The range bound D̃, m: no range beyond it is considered.
const MAX_RANGE_M: f64 = 7300.0;

fn show(name: &str, r: &Resolution) {
    println!(
        "{name:>4}: range {:8.2} m, n = {:?}, status {}, margin {:.3}",
        r.range_m,
        r.n(),
        r.status.as_str(),
        r.margin
    );
}

fn main() -> Result<(), AmbiguityError> {
    // The truth and its residues, with a little noise on each (1 m and less).
    let true_range_m: f64 = 5123.4;
    let noise_m: [f64; 3] = [0.8, -0.5, 0.3];
    let residues: Vec<f64> = L
        .iter()
        .zip(noise_m)
        .map(|(l, e)| (true_range_m + e).rem_euclid(*l))
        .collect();
    println!("true range {true_range_m} m, residues {residues:.2?} m");

    // seed: the pair (f1, f2) with the seed's k = 4 and margin Δ = 0.05. A prior (the
    // beam's previous range) breaks a tie that the margin test leaves open.
    let seed = SeedResolver::new(L[0], L[1], 4, MAX_RANGE_M, 0.05)?;
    let prior = Prior {
        range_m: true_range_m + 15.0,
        sigma_m: 20.0,
    };
    let r = seed.resolve(&Observation {
        residues_m: &residues[..2],
        sigmas_m: None,
        prior: Some(prior),
    })?;
    show("seed", &r);

    // crt: the robust Chinese remainder theorem on all three residues.
    let crt = CrtResolver::new(&L, MAX_RANGE_M)?;
    let r = crt.resolve(&Observation {
        residues_m: &residues,
        sigmas_m: None,
        prior: None,
    })?;
    show("crt", &r);

    // ml: maximum likelihood over the integer vectors, weighted by the residues' sigmas,
    // with an integrity test (the status is `fixed` only when the margin is convincing).
    let ml = MlResolver::new(&L, MAX_RANGE_M)?;
    let sigmas = [1.0; 3];
    let r = ml.resolve(&Observation {
        residues_m: &residues,
        sigmas_m: Some(&sigmas),
        prior: None,
    })?;
    show("ml", &r);

    // Bad input is an error that says what is wrong, never a panic.
    let e = crt
        .resolve(&Observation {
            residues_m: &[1.0, 2.0],
            sigmas_m: None,
            prior: None,
        })
        .unwrap_err();
    println!("two residues for three frequencies: {e}");
    Ok(())
}
