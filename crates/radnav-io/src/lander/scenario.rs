//! Scenario files (TOML, versioned) for the landing-radar descent (SPEC A.2, A.3).
//!
//! Every key is required and every key is checked: an unknown key (including a key with
//! the wrong unit suffix, `slope_rad` for `slope_deg`), a missing key, a value of the wrong
//! type or an impossible value is a [`ScenarioError`] that names the file, the line and
//! the key. The presets in `scenarios/` at the repository root are complete examples;
//! `radnav lander preset NAME` prints one.

use crate::lander::heightmap::load_height_map_csv;
use radnav_lander::beams::BeamSet;
use radnav_lander::descent::{DescentParams, ProcessingParams, ResolverParams, SurfaceMethod};
use radnav_lander::noise::{NoiseParams, RangeNoise};
use radnav_lander::pattern::{Omega, PatternParams, SideVectors};
use radnav_lander::schedule::ScheduleParams;
use radnav_lander::sim_error::SimError;
use radnav_lander::terrain::{Plane, Terrain};
use radnav_lander::trajectory::TrajectoryParams;
use radnav_lander::Param;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The scenario-file format version this radnav reads and writes.
pub const SCENARIO_VERSION: u32 = 1;

/// The speed of light, m/s (radnav-core's): the bound of every speed in a scenario.
pub use radnav_core::SPEED_OF_LIGHT_MPS;
/// The largest start altitude, m (10 000 km).
pub const MAX_ALTITUDE_M: f64 = 1e7;
/// The largest carrier frequency, MHz (1 THz).
pub const MAX_CARRIER_MHZ: f64 = 1e6;
/// The largest SNR magnitude at the reference range, dB.
pub const MAX_SNR_DB: f64 = 300.0;
/// The largest deceleration of the fall, m/s².
pub const MAX_DECELERATION_MPS2: f64 = 1e6;

/// A scenario error: where (file, line, key) and what.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{file}:{line}: {key}: {message}", line = .line.map_or("?".to_string(), |l| l.to_string()))]
pub struct ScenarioError {
    /// The file (or `preset:NAME`).
    pub file: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// The dotted key (`noise.range.sigma_rel`), or `(file)` for the whole file.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

/// The scenario file's key of a library parameter: where a user changes it. Parameters
/// whose library name ([`Param::name`]) is already their key, and those that no scenario
/// key sets (a resolver's `sigma_rel`, a trial's thread count), keep the library's name.
pub fn scenario_key(param: Param) -> &'static str {
    match param {
        Param::Beams => "instrument.psi_deg",
        Param::PatternOmega | Param::PatternOmegaRange => "pattern.omega_min_deg",
        Param::SlotS => "instrument.slot_ms",
        Param::RotationHalfWavelengths | Param::HalfWavelengths => {
            "instrument.rotation_half_wavelengths_m"
        }
        Param::FinalHalfWavelength => "instrument.final_half_wavelength_m",
        Param::SwitchRange => "instrument.switch_range_m",
        Param::Tilt => "trajectory.tilt_deg",
        Param::TerrainSlope => "terrain.slope_deg",
        Param::ResolverMethod => "processing.resolver.method",
        Param::MaxRange | Param::UnambiguousRange => "processing.resolver.max_range_m",
        Param::K => "processing.resolver.k",
        Param::Delta => "processing.resolver.delta",
        Param::FailureRate => "processing.resolver.failure_rate",
        // The trajectory, terrain origin and spacing, noise, resolver and surface
        // parameters: the library's name is the file's key.
        other => other.name(),
    }
}

/// A library error of a scenario's descent or trial as a user reads it: a value error as
/// `key: reason` with the parameter's scenario key ([`scenario_key`]), any other error
/// as the library words it, with its nested sources (`ambiguity resolver: invalid
/// observation: …`).
pub fn scenario_message(e: &radnav_lander::Error) -> String {
    match e.invalid_parameter() {
        Some((param, reason)) => format!("{}: {reason}", scenario_key(param)),
        None => radnav_core::error_chain::text(e),
    }
}

/// The whole scenario file. Field names are the TOML keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Format version (1).
    pub version: u32,
    /// Short name.
    pub name: String,
    /// One-line description.
    pub description: String,
    /// The scenario seed of the random streams.
    pub seed: u64,
    /// The radar.
    pub instrument: Instrument,
    /// The truth motion.
    pub trajectory: TrajectoryFile,
    /// The ground.
    pub terrain: TerrainFile,
    /// The beam pattern.
    pub pattern: PatternFile,
    /// Noise and dropout.
    pub noise: NoiseFile,
    /// Processing choices.
    pub processing: ProcessingFile,
}

/// `[instrument]` (SPEC A.1, A.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Instrument {
    /// ψ_i, degrees, one per beam.
    pub psi_deg: Vec<f64>,
    /// φ_i, degrees, one per beam.
    pub phi_deg: Vec<f64>,
    /// Carrier frequency, MHz.
    pub carrier_mhz: f64,
    /// Slot length, ms.
    pub slot_ms: f64,
    /// Half-wavelengths of the rotation frequencies, m.
    pub rotation_half_wavelengths_m: Vec<f64>,
    /// Half-wavelength of the final frequency f4, m.
    pub final_half_wavelength_m: f64,
    /// Switch range, m.
    pub switch_range_m: f64,
}

/// `[trajectory]` (SPEC A.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryFile {
    /// m.
    pub start_altitude_m: f64,
    /// m.
    pub end_altitude_m: f64,
    /// m/s, > 0 falling.
    pub descent_rate_mps: f64,
    /// m/s², ≥ 0.
    pub deceleration_mps2: f64,
    /// Ground Y, Z, m/s.
    pub horizontal_velocity_mps: [f64; 2],
    /// Tilt of the instrument +X axis toward ground Y and Z, degrees.
    pub tilt_deg: [f64; 2],
}

/// `[terrain]` (SPEC A.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TerrainFile {
    /// A plane through the datum origin; slope_deg = [θ_xy, θ_xz] of its normal.
    Plane {
        /// Degrees.
        slope_deg: [f64; 2],
    },
    /// A height map from a CSV file (path relative to the scenario file).
    Heightmap {
        /// CSV path.
        file: String,
        /// Node spacing, m.
        spacing_m: f64,
        /// Position (y0, z0) of the first node, m.
        origin_m: [f64; 2],
    },
}

/// `[pattern]` (SPEC A.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PatternFile {
    /// The axis direction only.
    Axis {},
    /// The seed's five directions; ω uniform per beam and run in [min, max] (equal for a
    /// fixed ω).
    FiveDirection {
        /// Degrees.
        omega_min_deg: f64,
        /// Degrees.
        omega_max_deg: f64,
        /// `unit` or `seed-literal`.
        side_vectors: SideVectorsFile,
    },
}

/// How the side vectors are formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SideVectorsFile {
    /// Unit e1, e2.
    Unit,
    /// The seed's unnormalised e1, e2.
    SeedLiteral,
}

/// `[noise]` (SPEC A.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseFile {
    /// σ_v, m/s.
    pub range_rate_sigma_mps: f64,
    /// Per-slot probability of a lost return.
    pub dropout_probability: f64,
    /// `[noise.range]`.
    pub range: RangeNoiseFile,
}

/// `[noise.range]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
pub enum RangeNoiseFile {
    /// No range noise.
    None {},
    /// ε = D·ξ, ξ ~ N(0, σ_rel²).
    Relative {
        /// Dimensionless.
        sigma_rel: f64,
    },
    /// ε ~ N(0, σ²).
    Absolute {
        /// m.
        sigma_m: f64,
    },
    /// Phase noise from a 1/D² SNR.
    Snr {
        /// dB.
        snr_db_at_reference: f64,
        /// m.
        reference_range_m: f64,
    },
}

/// `[processing]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcessingFile {
    /// Propagate ranges to a common epoch.
    pub propagate_to_epoch: bool,
    /// `seed`, `seed-literal` or `lsq`.
    pub surface_method: SurfaceMethodFile,
    /// Remove the beam pattern's bias from the estimates' inputs (SPEC A.3).
    pub calibrate_pattern: bool,
    /// `[processing.resolver]`.
    pub resolver: ResolverFile,
}

/// The surface estimator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SurfaceMethodFile {
    /// Seed, corrected.
    Seed,
    /// Seed, printed list.
    SeedLiteral,
    /// Least squares.
    Lsq,
}

/// `[processing.resolver]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ResolverFile {
    /// SPEC A.4 (a).
    Seed {
        /// k ≥ −1.
        k: i64,
        /// Δ > 0.
        delta: f64,
        /// D̃, m.
        max_range_m: f64,
    },
    /// SPEC A.4 (c), joint over the beam's latest residues with the predicted prior.
    Ml {
        /// D̃, m.
        max_range_m: f64,
        /// Integrity-test failure rate, in (0, 1).
        failure_rate: f64,
        /// σ of the predicted slant-range rate, m/s (> 0).
        prior_rate_sigma_mps: f64,
    },
}

/// 1-based line of byte offset `pos` in `text`.
fn line_of(text: &str, pos: usize) -> usize {
    text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&c| c == b'\n')
        .count()
        + 1
}

/// The table header (`noise.range`) in force at byte offset `pos`, "" for the top level.
fn table_at(text: &str, pos: usize) -> String {
    let mut table = String::new();
    let mut offset = 0;
    for raw in text.split_inclusive('\n') {
        if offset > pos {
            break;
        }
        let l = raw.trim();
        if l.starts_with('[') && !l.starts_with("[[") {
            if let Some(end) = l.find(']') {
                table = l[1..end].trim().to_string();
            }
        }
        offset += raw.len();
    }
    table
}

/// The 1-based line of the dotted key `path` (`noise.range.sigma_rel`; a table name finds
/// its header), scanning tables and `key = value` lines.
pub fn locate_key(text: &str, path: &str) -> Option<usize> {
    let mut table = String::new();
    for (i, raw) in text.lines().enumerate() {
        let l = raw.trim();
        if l.starts_with('#') || l.is_empty() {
            continue;
        }
        if l.starts_with('[') {
            if let Some(end) = l.find(']') {
                table = l[1..end].trim().to_string();
                if table == path {
                    return Some(i + 1);
                }
            }
            continue;
        }
        if let Some(eq) = l.find('=') {
            let key = l[..eq].trim();
            let full = if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            };
            if full == path {
                return Some(i + 1);
            }
        }
    }
    None
}

/// Extract the name in backticks after `prefix` in a serde message (`unknown field `x``).
fn backticked_after<'a>(msg: &'a str, prefix: &str) -> Option<&'a str> {
    let start = msg.find(prefix)? + prefix.len();
    let rest = &msg[start..];
    let a = rest.find('`')?;
    let b = rest[a + 1..].find('`')?;
    Some(&rest[a + 1..a + 1 + b])
}

impl Scenario {
    /// Parse and check a scenario from its text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, ScenarioError> {
        let err = |line, key: String, message: String| ScenarioError {
            file: file.to_string(),
            line,
            key,
            message,
        };
        // The version first, so that a future file gets a clear message.
        let raw: toml::Table = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| line_of(text, s.start));
            let key = key_of_line(text, line).unwrap_or_else(|| "(file)".into());
            err(
                line,
                key,
                format!("not valid TOML: {}", e.message().trim().replace('\n', "; ")),
            )
        })?;
        match raw.get("version") {
            None => {
                return Err(err(
                    Some(1),
                    "version".into(),
                    "missing key (this radnav reads version 1)".into(),
                ))
            }
            Some(toml::Value::Integer(v)) if *v == SCENARIO_VERSION as i64 => {}
            Some(v) => {
                return Err(err(
                    locate_key(text, "version"),
                    "version".into(),
                    format!(
                        "unsupported version {v} (this radnav reads version {SCENARIO_VERSION})"
                    ),
                ))
            }
        }
        let sc: Scenario = toml::from_str(text).map_err(|e| {
            let msg = e.message().trim().replace('\n', "; ");
            let pos = e.span().map_or(0, |s| s.start);
            let table = table_at(text, pos);
            let join = |k: &str| {
                if table.is_empty() {
                    k.to_string()
                } else {
                    format!("{table}.{k}")
                }
            };
            if let Some(k) = backticked_after(&msg, "unknown field") {
                let key = join(k);
                let line = locate_key(text, &key).or(e.span().map(|s| line_of(text, s.start)));
                let hint = unit_hint(k, &msg);
                err(line, key, format!("unknown key{hint} ({msg})"))
            } else if let Some(k) = backticked_after(&msg, "missing field") {
                let key = join(k);
                let line = e.span().map(|s| line_of(text, s.start));
                err(
                    line,
                    key,
                    "missing key (every key is required; see `radnav lander preset paper-2mps`)"
                        .to_string(),
                )
            } else if let Some(k) = backticked_after(&msg, "unknown variant") {
                let line = e.span().map(|s| line_of(text, s.start));
                let key = key_of_line(text, line).map_or_else(|| join("?"), |k| join(&k));
                err(line, key, format!("unknown value `{k}` ({msg})"))
            } else {
                let line = e.span().map(|s| line_of(text, s.start));
                let key = key_of_line(text, line).map_or_else(|| join("(table)"), |k| join(&k));
                err(line, key, msg)
            }
        })?;
        sc.check_values(text, file)?;
        Ok(sc)
    }

    /// Read and check a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: file.clone(),
            line: None,
            key: "(file)".into(),
            message: format!("cannot read: {e}"),
        })?;
        Self::parse(&text, &file)
    }

    /// The checks serde cannot make (each value's domain), with the key's line.
    fn check_values(&self, text: &str, file: &str) -> Result<(), ScenarioError> {
        let fail = |key: &str, message: String| {
            Err(ScenarioError {
                file: file.to_string(),
                line: locate_key(text, key),
                key: key.to_string(),
                message,
            })
        };
        let i = &self.instrument;
        if i.psi_deg.len() != i.phi_deg.len() {
            return fail(
                "instrument.psi_deg",
                format!(
                    "{} values but phi_deg has {} (one per beam)",
                    i.psi_deg.len(),
                    i.phi_deg.len()
                ),
            );
        }
        if i.psi_deg.len() < 3 {
            return fail(
                "instrument.psi_deg",
                format!("{} beam(s), at least 3 needed", i.psi_deg.len()),
            );
        }
        for (key, vals) in [
            ("instrument.psi_deg", &i.psi_deg),
            ("instrument.phi_deg", &i.phi_deg),
        ] {
            if let Some(v) = vals.iter().find(|v| !v.is_finite()) {
                return fail(key, format!("must be finite, got {v}"));
            }
        }
        if let Some(v) = i.psi_deg.iter().find(|v| !(0.0 < **v && **v < 90.0)) {
            return fail(
                "instrument.psi_deg",
                format!("each ψ must be in (0, 90)°, got {v}"),
            );
        }
        if !(i.carrier_mhz.is_finite() && i.carrier_mhz > 0.0) {
            return fail(
                "instrument.carrier_mhz",
                format!("must be finite and > 0, got {}", i.carrier_mhz),
            );
        }
        if i.carrier_mhz > MAX_CARRIER_MHZ {
            return fail(
                "instrument.carrier_mhz",
                format!(
                    "at most {MAX_CARRIER_MHZ:e} MHz (1 THz), got {}",
                    fmt_num(i.carrier_mhz)
                ),
            );
        }
        if self.noise.range_rate_sigma_mps.abs() >= SPEED_OF_LIGHT_MPS {
            return fail(
                "noise.range_rate_sigma_mps",
                format!(
                    "must be below the speed of light, got {}",
                    fmt_num(self.noise.range_rate_sigma_mps)
                ),
            );
        }
        if let RangeNoiseFile::Snr {
            snr_db_at_reference,
            ..
        } = self.noise.range
        {
            if snr_db_at_reference.abs() > MAX_SNR_DB {
                return fail(
                    "noise.range.snr_db_at_reference",
                    format!(
                        "must lie in [−{MAX_SNR_DB}, {MAX_SNR_DB}] dB, got {}",
                        fmt_num(snr_db_at_reference)
                    ),
                );
            }
        }
        match self.processing.resolver {
            ResolverFile::Seed {
                k,
                delta,
                max_range_m,
            } => {
                if k < -1 {
                    return fail("processing.resolver.k", format!("must be ≥ −1, got {k}"));
                }
                if !(delta.is_finite() && delta > 0.0 && delta < 1.0) {
                    return fail(
                        "processing.resolver.delta",
                        format!("must be in (0, 1), got {delta}"),
                    );
                }
                if !(max_range_m.is_finite() && max_range_m > 0.0) {
                    return fail(
                        "processing.resolver.max_range_m",
                        format!("must be finite and > 0, got {max_range_m}"),
                    );
                }
            }
            ResolverFile::Ml {
                max_range_m,
                failure_rate,
                prior_rate_sigma_mps,
            } => {
                if !(max_range_m.is_finite() && max_range_m > 0.0) {
                    return fail(
                        "processing.resolver.max_range_m",
                        format!("must be finite and > 0, got {max_range_m}"),
                    );
                }
                if !(failure_rate > 0.0 && failure_rate < 1.0) {
                    return fail(
                        "processing.resolver.failure_rate",
                        format!("must be in (0, 1), got {failure_rate}"),
                    );
                }
                if !(prior_rate_sigma_mps.is_finite() && prior_rate_sigma_mps > 0.0) {
                    return fail(
                        "processing.resolver.prior_rate_sigma_mps",
                        format!("must be finite and > 0, got {prior_rate_sigma_mps}"),
                    );
                }
            }
        }
        // Equal rotation half-wavelengths: a pair of equal moduli carries no information
        // beyond one half-wavelength, so every resolution with that pair would be a guess.
        let l = &i.rotation_half_wavelengths_m;
        for a in 0..l.len() {
            for b in a + 1..l.len() {
                let (x, y) = (l[a], l[b]);
                if x.is_finite() && y.is_finite() && (x - y).abs() <= 1e-9 * x.abs().max(y.abs()) {
                    return fail(
                        "instrument.rotation_half_wavelengths_m",
                        format!(
                            "half-wavelengths {} and {} are equal ({x} m): a pair of equal \
                             moduli cannot tell ranges one half-wavelength apart, so every \
                             resolution with that pair would be a guess; give distinct values",
                            a + 1,
                            b + 1
                        ),
                    );
                }
            }
        }
        // Speeds and altitudes with a physical bound (the Doppler model and the f64
        // residues have no meaning beyond them).
        let t = &self.trajectory;
        for (key, v, limit, what) in [
            (
                "trajectory.descent_rate_mps",
                t.descent_rate_mps,
                SPEED_OF_LIGHT_MPS,
                "below the speed of light",
            ),
            (
                "trajectory.horizontal_velocity_mps",
                t.horizontal_velocity_mps[0].hypot(t.horizontal_velocity_mps[1]),
                SPEED_OF_LIGHT_MPS,
                "below the speed of light (as a magnitude)",
            ),
            (
                "trajectory.start_altitude_m",
                t.start_altitude_m,
                MAX_ALTITUDE_M,
                "at most 1e7 m (10 000 km)",
            ),
            (
                "trajectory.deceleration_mps2",
                t.deceleration_mps2,
                MAX_DECELERATION_MPS2,
                "at most 1e6 m/s²",
            ),
        ] {
            if v.is_finite() && v.abs() >= limit {
                return fail(key, format!("must be {what}, got {}", fmt_num(v)));
            }
        }
        if let PatternFile::FiveDirection {
            omega_min_deg,
            omega_max_deg,
            ..
        } = self.pattern
        {
            for (key, w) in [
                ("pattern.omega_min_deg", omega_min_deg),
                ("pattern.omega_max_deg", omega_max_deg),
            ] {
                if !(w.is_finite() && (0.0..45.0).contains(&w)) {
                    return fail(key, format!("must be in [0, 45)°, got {}", fmt_num(w)));
                }
            }
            if omega_max_deg < omega_min_deg {
                return fail(
                    "pattern.omega_max_deg",
                    format!("must be ≥ omega_min_deg ({omega_min_deg}), got {omega_max_deg}"),
                );
            }
        }
        Ok(())
    }

    /// The descent parameters (SI), with heightmap files read relative to `base_dir`.
    /// `text`/`file` locate errors that the simulation's own checks raise.
    pub fn to_params(
        &self,
        text: &str,
        file: &str,
        base_dir: &Path,
    ) -> Result<DescentParams, ScenarioError> {
        let at = |key: &str, message: String| ScenarioError {
            file: file.to_string(),
            line: locate_key(text, key),
            key: key.to_string(),
            message,
        };
        let from_sim = |e: SimError| match (e.invalid_parameter(), &e) {
            (Some((param, reason)), _) => at(scenario_key(param), reason.to_string()),
            (None, SimError::InvalidHeightMap(m)) => at("terrain.file", format!("height map: {m}")),
            (None, other) => at("(file)", radnav_core::error_chain::text(other)),
        };
        let i = &self.instrument;
        let angles: Vec<(f64, f64)> = i
            .psi_deg
            .iter()
            .zip(&i.phi_deg)
            .map(|(p, f)| (p.to_radians(), f.to_radians()))
            .collect();
        let beams = BeamSet::new(&angles).map_err(|e| at("instrument.psi_deg", e.to_string()))?;
        let schedule = ScheduleParams {
            slot_s: i.slot_ms * 1e-3,
            rotation_half_wavelengths_m: i.rotation_half_wavelengths_m.clone(),
            final_half_wavelength_m: Some(i.final_half_wavelength_m),
            switch_range_m: i.switch_range_m,
        };
        let t = &self.trajectory;
        let trajectory = TrajectoryParams {
            start_altitude_m: t.start_altitude_m,
            end_altitude_m: t.end_altitude_m,
            descent_rate_mps: t.descent_rate_mps,
            deceleration_mps2: t.deceleration_mps2,
            horizontal_velocity_mps: t.horizontal_velocity_mps,
            tilt_rad: [t.tilt_deg[0].to_radians(), t.tilt_deg[1].to_radians()],
        };
        let terrain = match &self.terrain {
            TerrainFile::Plane { slope_deg } => Terrain::Plane(
                Plane::from_slope(slope_deg[0].to_radians(), slope_deg[1].to_radians())
                    .map_err(from_sim)?,
            ),
            TerrainFile::Heightmap {
                file: csv,
                spacing_m,
                origin_m,
            } => {
                let path: PathBuf = base_dir.join(csv);
                let (heights, ny, nz) =
                    load_height_map_csv(&path, csv).map_err(|e| at("terrain.file", e))?;
                Terrain::HeightMap(
                    radnav_lander::terrain::HeightMap::new(heights, ny, nz, *spacing_m, *origin_m)
                        .map_err(from_sim)?,
                )
            }
        };
        let pattern = match &self.pattern {
            PatternFile::Axis {} => PatternParams::Axis,
            PatternFile::FiveDirection {
                omega_min_deg,
                omega_max_deg,
                side_vectors,
            } => {
                let (lo, hi) = (omega_min_deg.to_radians(), omega_max_deg.to_radians());
                PatternParams::FiveDirection {
                    omega: if lo == hi {
                        Omega::Fixed(lo)
                    } else {
                        Omega::Uniform { lo, hi }
                    },
                    vectors: match side_vectors {
                        SideVectorsFile::Unit => SideVectors::Unit,
                        SideVectorsFile::SeedLiteral => SideVectors::SeedLiteral,
                    },
                }
            }
        };
        let n = &self.noise;
        let noise = NoiseParams {
            range: match n.range {
                RangeNoiseFile::None {} => RangeNoise::None,
                RangeNoiseFile::Relative { sigma_rel } => RangeNoise::Relative { sigma_rel },
                RangeNoiseFile::Absolute { sigma_m } => RangeNoise::Absolute { sigma_m },
                RangeNoiseFile::Snr {
                    snr_db_at_reference,
                    reference_range_m,
                } => RangeNoise::Snr {
                    snr_db_at_reference,
                    reference_range_m,
                },
            },
            range_rate_sigma_mps: n.range_rate_sigma_mps,
            dropout_probability: n.dropout_probability,
        };
        let pr = &self.processing;
        let processing = ProcessingParams {
            resolver: match pr.resolver {
                ResolverFile::Seed {
                    k,
                    delta,
                    max_range_m,
                } => ResolverParams::Seed {
                    k,
                    delta,
                    max_range_m,
                },
                ResolverFile::Ml {
                    max_range_m,
                    failure_rate,
                    prior_rate_sigma_mps,
                } => ResolverParams::Ml {
                    max_range_m,
                    failure_rate,
                    prior_rate_sigma_mps,
                },
            },
            propagate_to_epoch: pr.propagate_to_epoch,
            surface_method: match pr.surface_method {
                SurfaceMethodFile::Seed => SurfaceMethod::Seed,
                SurfaceMethodFile::SeedLiteral => SurfaceMethod::SeedLiteral,
                SurfaceMethodFile::Lsq => SurfaceMethod::Lsq,
            },
            estimate: true,
            calibrate_pattern: pr.calibrate_pattern,
        };
        let params = DescentParams {
            beams,
            schedule,
            trajectory,
            terrain,
            pattern,
            noise,
            processing,
        };
        // Run the simulation's own checks now, so that their errors carry the key's line.
        radnav_lander::trajectory::Trajectory::new(params.trajectory).map_err(from_sim)?;
        radnav_lander::schedule::Schedule::new(&params.schedule, params.beams.len())
            .map_err(from_sim)?;
        params.pattern.validate().map_err(from_sim)?;
        params.noise.validate().map_err(from_sim)?;
        self.check_start_range(&params, text, file)?;
        Ok(params)
    }

    /// The resolver's range bound must cover the ranges at the start of the descent: the
    /// largest beam-axis range from the start position over the terrain (beams that miss
    /// are left out).
    fn check_start_range(
        &self,
        params: &DescentParams,
        text: &str,
        file: &str,
    ) -> Result<(), ScenarioError> {
        let max_range_m = match self.processing.resolver {
            ResolverFile::Seed { max_range_m, .. } | ResolverFile::Ml { max_range_m, .. } => {
                max_range_m
            }
        };
        let start_range_m = start_range_m(params);
        if let Some(d) = start_range_m {
            if d > max_range_m {
                let key = "processing.resolver.max_range_m";
                return Err(ScenarioError {
                    file: file.to_string(),
                    line: locate_key(text, key),
                    key: key.to_string(),
                    message: format!(
                        "{max_range_m} m is below the start range {d:.1} m (the longest beam \
                         range at trajectory.start_altitude_m = {} m): the resolver could \
                         not return the true range; raise {key} or lower \
                         trajectory.start_altitude_m",
                        self.trajectory.start_altitude_m
                    ),
                });
            }
        }
        Ok(())
    }
}

/// The longest beam-axis range from the start position over the terrain, m (`None` when
/// every beam misses).
pub fn start_range_m(params: &DescentParams) -> Option<f64> {
    let tr = radnav_lander::trajectory::Trajectory::new(params.trajectory).ok()?;
    let p0 = tr.state(0.0).position_m;
    (0..params.beams.len())
        .filter_map(|b| {
            let q = tr.attitude().to_ground(params.beams.u(b));
            params.terrain.range(p0, q)
        })
        .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.max(d))))
}

/// A number for a message: plain for ordinary magnitudes, in exponent form (`1e300`,
/// `1e-9`) for very large or very small ones.
pub fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-4..1e9).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The key named on a given line, if the line is `key = value`.
fn key_of_line(text: &str, line: Option<usize>) -> Option<String> {
    let l = text.lines().nth(line?.checked_sub(1)?)?.trim();
    if l.starts_with('[') || l.starts_with('#') {
        return None;
    }
    Some(l[..l.find('=')?].trim().to_string())
}

/// A hint when an unknown key looks like a known key with another unit.
fn unit_hint(key: &str, msg: &str) -> String {
    const UNITS: [(&str, &str); 6] = [
        ("_rad", "_deg"),
        ("_km", "_m"),
        ("_ft", "_m"),
        ("_s", "_ms"),
        ("_hz", "_mhz"),
        ("_kmh", "_mps"),
    ];
    for (wrong, right) in UNITS {
        if let Some(stem) = key.strip_suffix(wrong) {
            let want = format!("{stem}{right}");
            if msg.contains(&format!("`{want}`")) {
                return format!(" — wrong unit? the key is `{want}`");
            }
        }
    }
    String::new()
}
