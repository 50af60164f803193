use super::*;
use crate::ambiguity::{AmbiguityError, Resolution, Status, MAX_FREQS as RES_MAX};
use crate::fastmath::{floor_exact as floor_fast, wrap_fast};
use crate::noise::NoiseParams;
use crate::noise::RangeNoise;
use crate::pattern::{Omega, SideVectors};
use crate::terrain::{HeightMap, Plane};

/// A private, SPEC A.4 (a)-literal seed resolver for these tests only (the library's
/// resolvers live in `ambiguity`; this one is an independent transcription of the
/// SPEC's steps 1–5).
struct SpecSeed {
    l: [f64; 2],
    k: i64,
    delta: f64,
    dmax: f64,
}

impl Resolver for SpecSeed {
    fn half_wavelengths_m(&self) -> &[f64] {
        &self.l
    }
    fn resolve(&self, obs: &Observation<'_>) -> Result<Resolution, AmbiguityError> {
        let [l1, l2] = self.l;
        let (b1, b2) = (obs.residues_m[0], obs.residues_m[1]);
        let k = self.k;
        let (x_lo, x_hi) = if k == -1 {
            (
                -((self.dmax / l1).floor() as i64),
                (self.dmax / l2).floor() as i64,
            )
        } else {
            (
                0,
                k * (self.dmax / l1).floor() as i64 + (self.dmax / l2).floor() as i64,
            )
        };
        // (|δ|, δ, x, n1, n2), best and second.
        let mut best: Option<(f64, f64, i64, i64, i64)> = None;
        let mut second: Option<(f64, f64, i64, i64, i64)> = None;
        for x in x_lo..=x_hi {
            let nbar = (x as f64 * l2 + b2 - b1) / (l1 + k as f64 * l2);
            let n1 = (nbar + 0.5).floor() as i64;
            let d = nbar - n1 as f64;
            let n2 = x - k * n1;
            if n1 < 0 || n2 < 0 || n1 as f64 * l1 + b1 > self.dmax {
                continue;
            }
            let c = (d.abs(), d, x, n1, n2);
            if best.map_or(true, |bb| c.0 < bb.0) {
                second = best;
                best = Some(c);
            } else if second.map_or(true, |s| c.0 < s.0) {
                second = Some(c);
            }
        }
        let mk = |n1: i64, n2: i64, status, margin| {
            let mut n = [0; RES_MAX];
            n[0] = n1;
            n[1] = n2;
            Resolution {
                range_m: n1 as f64 * l1 + b1,
                n,
                n_len: 2,
                status,
                margin,
            }
        };
        Ok(match (best, second) {
            (None, _) => mk(0, 0, Status::Failed, f64::NAN),
            (Some(b), None) => mk(b.3, b.4, Status::Fixed, f64::INFINITY),
            (Some(b), Some(s)) => {
                let margin = (b.1 - s.1).abs();
                if margin >= self.delta {
                    mk(b.3, b.4, Status::Fixed, margin)
                } else {
                    let d_last = obs.prior.map_or(0.0, |p| p.range_m);
                    let db = b.3 as f64 * l1 + b1;
                    let ds = s.3 as f64 * l1 + b1;
                    if (db - d_last).abs() <= (ds - d_last).abs() {
                        mk(b.3, b.4, Status::Prior, margin)
                    } else {
                        mk(s.3, s.4, Status::Prior, margin)
                    }
                }
            }
        })
    }
}

/// The engine's tests run the library's resolver ...
fn factory(p: &ResolverParams, l: &[f64]) -> Result<BoxedResolver, SimError> {
    standard_resolver(p, l)
}

/// ... and this independent transcription, as an oracle.
fn spec_factory(p: &ResolverParams, l: &[f64]) -> Result<BoxedResolver, SimError> {
    let (
        ResolverParams::Seed {
            k,
            delta,
            max_range_m,
        },
        [l1, l2],
    ) = (*p, l)
    else {
        return Err(SimError::param(Param::Resolver, "the oracle is seed-only"));
    };
    Ok(Box::new(SpecSeed {
        l: [*l1, *l2],
        k,
        delta,
        dmax: max_range_m,
    }))
}

#[test]
fn library_seed_resolver_matches_the_spec_transcription() {
    for rate in [2.0, 50.0] {
        let mut p = paper(
            NoiseParams::default(),
            PatternParams::FiveDirection {
                omega: Omega::Uniform {
                    lo: 7f64.to_radians(),
                    hi: 8f64.to_radians(),
                },
                vectors: SideVectors::Unit,
            },
        );
        p.trajectory.descent_rate_mps = rate;
        let a = Descent::new(p.clone(), &factory).unwrap();
        let b = Descent::new(p, &spec_factory).unwrap();
        let (mut ca, mut cb) = (Collect::default(), Collect::default());
        let oa = a.run(5, 2, &mut ca).unwrap();
        let ob = b.run(5, 2, &mut cb).unwrap();
        assert_eq!(oa, ob);
        assert_eq!(ca.slots.len(), cb.slots.len());
        for (x, y) in ca.slots.iter().zip(&cb.slots) {
            // NaN margins compare unequal; compare the rest.
            assert_eq!(
                (x.range_m, x.n, x.status),
                (y.range_m, y.n, y.status),
                "slot {}",
                x.index
            );
        }
    }
}

/// A pair resolver that refuses a prior whose σ is not finite and positive (the
/// strict check of the `ml` resolver), around the library's seed.
struct StrictPrior(SeedResolver);

impl Resolver for StrictPrior {
    fn half_wavelengths_m(&self) -> &[f64] {
        self.0.half_wavelengths_m()
    }
    fn resolve(&self, obs: &Observation<'_>) -> Result<Resolution, AmbiguityError> {
        match obs.prior {
            Some(p) if !(p.sigma_m.is_finite() && p.sigma_m > 0.0) => Err(
                AmbiguityError::InvalidObservation(format!("prior sigma {} m", p.sigma_m)),
            ),
            _ => self.0.resolve(obs),
        }
    }
}

/// The engine gives a pair resolver a finite, positive prior σ for every noise model
/// (none, relative, absolute, SNR) and with dropout, so the seed resolver needs no
/// adapter for a NaN σ.
#[test]
fn pair_resolvers_get_a_finite_positive_prior_sigma() {
    let strict = |p: &ResolverParams, l: &[f64]| -> Result<BoxedResolver, SimError> {
        let (
            ResolverParams::Seed {
                k,
                delta,
                max_range_m,
            },
            [l1, l2],
        ) = (*p, l)
        else {
            return Err(SimError::param(Param::Resolver, "seed only"));
        };
        Ok(Box::new(StrictPrior(SeedResolver::new(
            *l1,
            *l2,
            k,
            max_range_m,
            delta,
        )?)))
    };
    for range in [
        RangeNoise::None,
        RangeNoise::Relative { sigma_rel: 0.03 },
        RangeNoise::Absolute { sigma_m: 0.5 },
        RangeNoise::Snr {
            snr_db_at_reference: 20.0,
            reference_range_m: 1000.0,
        },
    ] {
        let noise = NoiseParams {
            range,
            dropout_probability: 0.1,
            ..NoiseParams::default()
        };
        let mut p = paper(noise, PatternParams::Axis);
        p.trajectory.descent_rate_mps = 50.0;
        let d = Descent::new(p, &strict).unwrap();
        let out = d.run(3, 1, &mut ()).unwrap();
        assert!(out.pair_resolutions.iter().flatten().sum::<u64>() > 0);
    }
}

/// The preset `paper-2mps` with `noise` and `pattern`.
fn paper(noise: NoiseParams, pattern: PatternParams) -> DescentParams {
    DescentParams {
        pattern,
        noise,
        ..DescentParams::paper_2mps()
    }
}

#[derive(Default)]
struct Collect {
    slots: Vec<SlotRecord>,
    cycles: Vec<CycleRecord>,
}
impl DescentSink for Collect {
    fn slot(&mut self, r: &SlotRecord) {
        self.slots.push(*r);
    }
    fn cycle(&mut self, r: &CycleRecord) {
        self.cycles.push(*r);
    }
}

fn check_exact(params: DescentParams, expect_switch: bool) {
    check_exact_from(params, expect_switch, 1)
}

/// Every range from cycle `from` on is exact, velocity and angles to 1e-9.
fn check_exact_from(params: DescentParams, expect_switch: bool, from: u64) {
    let d = Descent::new(params, &factory).unwrap();
    let mut c = Collect::default();
    let out = d.run(7, 0, &mut c).unwrap();
    assert_eq!(out.resolution_errors(), 0);
    let nb = d.params().beams.len();
    for r in &c.slots {
        if r.cycle == 0 {
            assert_eq!(r.status, SlotStatus::First, "{r:?}");
            continue;
        }
        assert!(
            matches!(r.status, SlotStatus::Fixed | SlotStatus::Prior),
            "{r:?}"
        );
        if r.cycle < from {
            continue;
        }
        let (got, want) = (r.range_m.unwrap(), r.true_range_m.unwrap());
        assert!(
            (got - want).abs() < 1e-9 * want.max(1.0),
            "slot {}: {got} vs {want}",
            r.index
        );
        assert!((r.range_rate_mps.unwrap() - r.true_range_rate_mps.unwrap()).abs() < 1e-12);
    }
    assert_eq!(out.status_counts[SlotStatus::First.index()], nb as u64);
    assert_eq!(out.switch.is_some(), expect_switch);
    for cy in c.cycles.iter().filter(|cy| cy.cycle >= from) {
        let v = cy.velocity_mps.unwrap();
        assert!(
            (v - cy.true_velocity_mps).norm() < 1e-9,
            "cycle {}: {v:?}",
            cy.cycle
        );
        let s = cy.surface.unwrap();
        let (txy, txz) = cy.true_angles_rad().unwrap();
        assert!(
            (s.theta_xy_rad - txy).abs() < 1e-9,
            "cycle {} θxy {} vs {}",
            cy.cycle,
            s.theta_xy_rad,
            txy
        );
        assert!(
            (s.theta_xz_rad - txz).abs() < 1e-9,
            "cycle {} θxz",
            cy.cycle
        );
        let h = cy.true_height_m.unwrap();
        assert!(
            (s.height_m - h).abs() < 1e-9 * h.max(1.0),
            "cycle {} h {} vs {h}",
            cy.cycle,
            s.height_m
        );
    }
}

#[test]
fn noise_free_level_descent_is_exact() {
    let p = paper(NoiseParams::none(), PatternParams::Axis);
    let d = Descent::new(p.clone(), &factory).unwrap();
    assert_eq!(d.slot_count(), 54_889);
    check_exact(p, true);
}

#[test]
fn noise_free_sloped_moving_tilted_descent_is_exact() {
    for method in [SurfaceMethod::Seed, SurfaceMethod::Lsq] {
        let mut p = paper(NoiseParams::none(), PatternParams::Axis);
        p.terrain = Terrain::Plane(Plane::from_slope(0.08, -0.05).unwrap());
        p.trajectory.horizontal_velocity_mps = [1.5, -0.7];
        p.trajectory.tilt_rad = [0.03, 0.02];
        p.trajectory.descent_rate_mps = 20.0;
        p.processing.surface_method = method;
        check_exact(p, true);
    }
}

#[test]
fn without_propagation_a_moving_descent_is_not_exact() {
    // The seed treats the four ranges as simultaneous; at 50 m/s that shows.
    let mut p = paper(NoiseParams::none(), PatternParams::Axis);
    p.trajectory.descent_rate_mps = 50.0;
    p.terrain = Terrain::Plane(Plane::from_slope(0.1, 0.0).unwrap());
    p.processing.propagate_to_epoch = false;
    let d = Descent::new(p, &factory).unwrap();
    let mut c = Collect::default();
    d.run(1, 0, &mut c).unwrap();
    let worst = c.cycles[1..]
        .iter()
        .map(|cy| (cy.surface.unwrap().theta_xy_rad - cy.true_angles_rad().unwrap().0).abs())
        .fold(0.0, f64::max);
    assert!(worst > 1e-4, "worst θxy error {worst}");
}

#[test]
fn noisy_paper_descent_has_the_noise_scale() {
    let p = paper(
        NoiseParams::default(),
        PatternParams::FiveDirection {
            omega: Omega::Uniform {
                lo: 7f64.to_radians(),
                hi: 8f64.to_radians(),
            },
            vectors: SideVectors::Unit,
        },
    );
    let d = Descent::new(p, &factory).unwrap();
    let mut c = Collect::default();
    let out = d.run(11, 0, &mut c).unwrap();
    assert_eq!(out.omega_rad.len(), 4);
    // Relative range error of correctly resolved slots above 600 m: σ ≈ 0.01.
    let (mut ss, mut n) = (0.0, 0u64);
    for r in c
        .slots
        .iter()
        .filter(|r| r.altitude_m > 600.0 && !r.resolution_error)
    {
        if let (Some(got), Some(t)) = (r.range_m, r.true_range_m) {
            ss += ((got - t) / t).powi(2);
            n += 1;
        }
    }
    let rel = (ss / n as f64).sqrt();
    assert!((rel - 0.01).abs() < 0.0005, "relative RMS {rel}");
    let sw = out.switch.unwrap();
    assert!(
        !sw.early && sw.altitude_m < 600.0 && sw.altitude_m > 500.0,
        "{sw:?}"
    );
    // Below the switch every slot is on f4.
    assert!(c
        .slots
        .iter()
        .filter(|r| r.cycle >= sw.cycle)
        .all(|r| r.freq == 3));
    // Resolution errors are rare (the seed's method fails now and then, SPEC A.7).
    assert!(
        out.resolution_errors() < 50,
        "{} errors",
        out.resolution_errors()
    );
    // Same seed, same numbers; another seed, others.
    let again = d.run(11, 0, &mut ()).unwrap();
    assert_eq!(again, out);
    let other = d.run(12, 0, &mut ()).unwrap();
    assert_ne!(other.omega_rad, out.omega_rad);
}

#[test]
fn dropout_and_misses_are_survived() {
    let mut p = paper(NoiseParams::default(), PatternParams::Axis);
    p.noise.dropout_probability = 0.1;
    p.trajectory.descent_rate_mps = 50.0;
    let d = Descent::new(p, &factory).unwrap();
    let mut c = Collect::default();
    let out = d.run(3, 0, &mut c).unwrap();
    let frac = out.status_counts[SlotStatus::Dropout.index()] as f64 / out.slots as f64;
    assert!((frac - 0.1).abs() < 0.02, "dropout fraction {frac}");
    assert!(
        c.cycles
            .iter()
            .filter(|cy| cy.velocity_mps.is_some())
            .count()
            > c.cycles.len() / 2
    );
    // A steep slope on a tilted lander: some beams miss, nothing panics.
    let mut p = paper(NoiseParams::default(), PatternParams::Axis);
    p.terrain = Terrain::Plane(Plane::from_slope(1.4, 0.0).unwrap());
    p.trajectory.descent_rate_mps = 50.0;
    let d = Descent::new(p, &factory).unwrap();
    let out = d.run(3, 0, &mut ()).unwrap();
    assert!(out.status_counts[SlotStatus::Miss.index()] > 0);
}

#[test]
fn endless_descent_is_refused() {
    let mut p = paper(NoiseParams::none(), PatternParams::Axis);
    p.trajectory.descent_rate_mps = 1e-300;
    let e = Descent::new(p, &factory).unwrap_err().to_string();
    assert!(
        e.contains("trajectory.descent_rate_mps") && e.contains("2^53"),
        "{e}"
    );
}

#[test]
fn height_map_descent_runs() {
    // A 2 km square with a 30 m crater-like dip below the landing point.
    let (ny, nz, dsp) = (81, 81, 25.0);
    let mut h = Vec::with_capacity(ny * nz);
    for i in 0..ny {
        for j in 0..nz {
            let (y, z) = (-1000.0 + i as f64 * dsp, -1000.0 + j as f64 * dsp);
            let r2 = (y * y + z * z) / (200.0f64 * 200.0);
            h.push(-30.0 * (-r2).exp());
        }
    }
    let hm = HeightMap::new(h, ny, nz, dsp, [-1000.0, -1000.0]).unwrap();
    let mut p = paper(NoiseParams::none(), PatternParams::Axis);
    p.terrain = Terrain::HeightMap(hm);
    p.trajectory.start_altitude_m = 1500.0;
    p.trajectory.end_altitude_m = 10.0;
    p.trajectory.descent_rate_mps = 50.0;
    let d = Descent::new(p, &factory).unwrap();
    let mut c = Collect::default();
    let out = d.run(3, 0, &mut c).unwrap();
    assert_eq!(out.resolution_errors(), 0);
    let last = c.cycles.last().unwrap();
    // Near the bottom of the dip the normal is nearly vertical and the true height is
    // the altitude minus the dip depth.
    assert!((last.true_height_m.unwrap() - (last.altitude_m + 30.0)).abs() < 1.0);
    assert!(c
        .slots
        .iter()
        .filter(|r| r.cycle > 0)
        .all(|r| (r.range_m.unwrap() - r.true_range_m.unwrap()).abs() < 1e-6));
}

#[test]
fn fast_helpers_match_std() {
    for v in [
        -3.5,
        -2.5,
        -0.5,
        -0.49,
        0.0,
        0.49,
        0.5,
        1.5,
        2.5,
        1e9 + 0.5,
        -7.2,
        7.2,
    ] {
        assert_eq!(round_fast(v), v.round() as i64, "{v}");
        assert_eq!(floor_fast(v), v.floor(), "{v}");
    }
    for x in [0.0, 1.0, 799.9999, 800.0, 4257.3, -10.0, 7299.0, 1e-300] {
        for l in [800.0, 1463.0, 2438.0] {
            let a = wrap_fast(x, l, 1.0 / l);
            assert!((0.0..l).contains(&a), "{x} {l} {a}");
            let b = wrap(x, l);
            let d = (a - b).abs();
            assert!(d < 1e-9 || (l - d).abs() < 1e-9, "{x} {l}: {a} vs {b}");
        }
    }
}

#[test]
fn pattern_calibration_removes_the_velocity_bias() {
    let five = PatternParams::FiveDirection {
        omega: Omega::Fixed(7.5f64.to_radians()),
        vectors: SideVectors::Unit,
    };
    let mean_vx_err = |calibrate: bool| {
        let mut p = paper(NoiseParams::none(), five);
        p.trajectory.descent_rate_mps = 50.0;
        p.processing.calibrate_pattern = calibrate;
        let d = Descent::new(p, &factory).unwrap();
        let mut c = Collect::default();
        d.run(1, 0, &mut c).unwrap();
        let e: Vec<f64> = c.cycles[1..]
            .iter()
            .map(|cy| cy.velocity_mps.unwrap().x() - cy.true_velocity_mps.x())
            .collect();
        let h: Vec<f64> = c.cycles[1..]
            .iter()
            .map(|cy| cy.surface.unwrap().height_m / cy.true_height_m.unwrap() - 1.0)
            .collect();
        (
            e.iter().sum::<f64>() / e.len() as f64,
            h.iter().sum::<f64>() / h.len() as f64,
        )
    };
    let (raw_v, raw_h) = mean_vx_err(false);
    // −0.68 % of the −50 m/s fall: +0.342 m/s; the height +0.78 %.
    assert!(
        (raw_v - 50.0 * 0.8 * (1.0 - 7.5f64.to_radians().cos())).abs() < 1e-6,
        "{raw_v}"
    );
    assert!((raw_h - 0.0078).abs() < 0.0003, "{raw_h}");
    let (cal_v, cal_h) = mean_vx_err(true);
    assert!(cal_v.abs() < 1e-9 && cal_h.abs() < 1e-9, "{cal_v} {cal_h}");
}

fn ml_params() -> ResolverParams {
    ResolverParams::Ml {
        max_range_m: 7300.0,
        failure_rate: 0.005,
        prior_rate_sigma_mps: 0.5,
    }
}

#[test]
fn ml_noise_free_descent_is_exact() {
    let mut p = paper(NoiseParams::none(), PatternParams::Axis);
    p.processing.resolver = ml_params();
    p.terrain = Terrain::Plane(Plane::from_slope(0.05, -0.03).unwrap());
    p.trajectory.descent_rate_mps = 20.0;
    p.trajectory.horizontal_velocity_mps = [0.5, -0.3];
    // The joint range is a weighted mean with the prediction and the older residues
    // carried by the predicted rate: exact once velocity and normal are (from the
    // second cycle with ranges on).
    check_exact_from(p, true, 2);
}

#[test]
fn ml_noisy_descent_resolves_and_beats_one_frequency() {
    let mut p = paper(NoiseParams::default(), PatternParams::Axis);
    p.processing.resolver = ml_params();
    let d = Descent::new(p, &factory).unwrap();
    let mut c = Collect::default();
    let out = d.run(21, 0, &mut c).unwrap();
    assert_eq!(out.resolution_errors(), 0, "{:?}", out.pair_errors);
    let held = out.status_counts[SlotStatus::Held.index()];
    assert!(held < out.slots / 100, "{held} held");
    // The joint range averages up to three residues and the prior: its error is well
    // below the single residue's 1 % above the switch.
    let (mut ss, mut n) = (0.0, 0u64);
    for r in c
        .slots
        .iter()
        .filter(|r| r.altitude_m > 700.0 && r.status == SlotStatus::Fixed)
    {
        let t = r.true_range_m.unwrap();
        ss += ((r.range_m.unwrap() - t) / t).powi(2);
        n += 1;
    }
    let rel = (ss / n as f64).sqrt();
    assert!(rel < 0.0075 && rel > 0.002, "relative RMS {rel}");
    assert!(!out.switch.unwrap().early);
}

#[test]
fn bad_parameters_are_errors() {
    let mut p = paper(NoiseParams::default(), PatternParams::Axis);
    p.noise.range = RangeNoise::Relative { sigma_rel: 2.0 };
    assert!(Descent::new(p, &factory)
        .unwrap_err()
        .to_string()
        .contains("noise.range.sigma_rel"));
    let mut p = paper(NoiseParams::default(), PatternParams::Axis);
    p.trajectory.descent_rate_mps = -1.0;
    assert!(Descent::new(p, &factory).is_err());
}
