//! The in-memory side of a simulated descent: error statistics by altitude band and the
//! points the figures need.

use crate::figures::{reproduction, Reproduction};
use radnav_core::bands::{Bands, Ends, Moments};
use radnav_lander::descent::{CycleRecord, Descent, DescentSink, SlotRecord};
use radnav_lander::noise::RangeNoise;
use serde_json::{json, Value};

/// Altitude band edges (m) of the summary statistics; the last band is open.
pub const BAND_EDGES_M: [f64; 9] = [
    0.0, 50.0, 100.0, 200.0, 600.0, 1000.0, 2000.0, 3000.0, 4000.0,
];

/// A band statistic as JSON: {n, mean, rms, max_abs}, nulls when empty.
pub(super) fn moments_json(m: &Moments) -> Value {
    if m.count() == 0 {
        return json!({"n": 0, "mean": null, "rms": null, "max_abs": null});
    }
    json!({"n": m.count(), "mean": m.mean(), "rms": m.rms(), "max_abs": m.max_abs()})
}

/// Statistics of one altitude band.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BandStats {
    /// Slots in the band.
    pub slots: u64,
    /// Resolved slots.
    pub resolved: u64,
    /// Wrong integers.
    pub resolution_errors: u64,
    /// Range error (range − true), correctly resolved slots, m.
    pub range_error_m: Moments,
    /// Relative range error, correctly resolved slots.
    pub range_error_rel: Moments,
    /// Range error against the geometric beam-axis range (range − axis range), correctly
    /// resolved slots, m: the pattern-mean error plus the beam pattern's bias.
    pub range_error_axis_m: Moments,
    /// The same relative to the axis range.
    pub range_error_axis_rel: Moments,
    /// The noise model's σ of the same slots (RMS is the expected range-error RMS), m.
    pub noise_sigma_m: Moments,
    /// Velocity error components, m/s.
    pub velocity_error_mps: [Moments; 3],
    /// θ_xy, θ_xz errors, degrees.
    pub angle_error_deg: [Moments; 2],
    /// Height error, m.
    pub height_error_m: Moments,
}

/// The summary's bands: [`BAND_EDGES_M`], open-ended (the top band has no upper edge).
pub(super) fn summary_bands() -> Bands {
    let mut edges = BAND_EDGES_M.to_vec();
    edges.push(f64::INFINITY);
    Bands::new(&edges, Ends::Open).expect("BAND_EDGES_M increase")
}

/// The (altitude, resolved range) points of one (older, newer) frequency pair.
pub(super) type PairPoints = ((usize, usize), Vec<(f64, f64)>);

/// Points kept for the figures (altitude, value).
#[derive(Debug, Default)]
pub(super) struct FigureData {
    pub(super) range: Vec<(f64, f64)>,
    /// Beam 1's pattern-mean true range.
    pub(super) truth: Vec<(f64, f64)>,
    /// Beam 1's geometric (beam-axis) true range.
    pub(super) axis_truth: Vec<(f64, f64)>,
    /// Resolved − pattern-mean range, correctly resolved slots.
    pub(super) error: Vec<(f64, f64)>,
    /// Resolved − beam-axis range, correctly resolved slots.
    pub(super) axis_error: Vec<(f64, f64)>,
    pub(super) rel_error_pct: Vec<(f64, f64)>,
    pub(super) axis_rel_error_pct: Vec<(f64, f64)>,
    pub(super) sigma: Vec<(f64, f64)>,
    pub(super) wrong_range: Vec<(f64, f64)>,
    pub(super) wrong_error: Vec<(f64, f64)>,
    /// Residues per frequency index.
    pub(super) residues: Vec<Vec<(f64, f64)>>,
    /// Resolved ranges per (older, newer) frequency pair; a slot resolved on its own
    /// (f4, or against the prediction) has older = newer.
    pub(super) by_pair: Vec<PairPoints>,
    /// (altitude, B1, B2) of every (f1, f2) pair the resolver was given.
    pub(super) f1f2: Vec<(f64, f64, f64)>,
    /// Each beam's latest residue (frequency, B).
    pub(super) last_residue: Vec<Option<(usize, f64)>>,
    pub(super) v_err: [Vec<(f64, f64)>; 3],
    pub(super) a_err: [Vec<(f64, f64)>; 2],
}

/// A [`DescentSink`] that keeps a descent's statistics and figure points in memory;
/// [`DescentRecorder::finish`] turns them into the summary and the figures. It writes no
/// file: [`super::SimulationOutput`] adds the CSV files and writes what it returns.
#[derive(Debug)]
pub struct DescentRecorder {
    pub(super) noise: RangeNoise,
    pub(super) reproduction: Reproduction,
    pub(super) bands: Vec<BandStats>,
    pub(super) overall: BandStats,
    pub(super) fig: FigureData,
    pub(super) band_of: Bands,
}

impl DescentRecorder {
    /// A recorder for `descent`. The figures are named after the seed figures they
    /// reproduce when the descent is a seed's ([`crate::figures::reproduction`]).
    pub fn new(descent: &Descent) -> Self {
        Self {
            noise: descent.params().noise.range,
            reproduction: reproduction(descent.params()),
            bands: vec![BandStats::default(); BAND_EDGES_M.len()],
            overall: BandStats::default(),
            fig: FigureData::default(),
            band_of: summary_bands(),
        }
    }

    /// The statistics over the whole descent.
    pub fn overall(&self) -> &BandStats {
        &self.overall
    }
}

impl DescentSink for DescentRecorder {
    fn slot(&mut self, r: &SlotRecord) {
        let alt = r.altitude_m;
        let b = self.band_of.index(alt).unwrap_or(0);
        let sigma = r
            .true_range_m
            .map(|d| self.noise.sigma_m(d, r.half_wavelength_m));
        for st in [&mut self.bands[b], &mut self.overall] {
            st.slots += 1;
            if let (Some(range), Some(truth)) = (r.range_m, r.true_range_m) {
                st.resolved += 1;
                if r.resolution_error {
                    st.resolution_errors += 1;
                } else {
                    st.range_error_m.push(range - truth);
                    st.range_error_rel.push((range - truth) / truth);
                    if let Some(axis) = r.axis_range_m {
                        st.range_error_axis_m.push(range - axis);
                        st.range_error_axis_rel.push((range - axis) / axis);
                    }
                    if let Some(s) = sigma {
                        st.noise_sigma_m.push(s);
                    }
                }
            }
        }
        let fig = &mut self.fig;
        if r.beam == 0 {
            if let Some(t) = r.true_range_m {
                fig.truth.push((alt, t));
                if let Some(s) = sigma {
                    fig.sigma.push((alt, s));
                }
            }
            if let Some(a) = r.axis_range_m {
                fig.axis_truth.push((alt, a));
            }
        }
        if let (Some(range), Some(truth)) = (r.range_m, r.true_range_m) {
            if r.resolution_error {
                fig.wrong_range.push((alt, range));
                fig.wrong_error.push((alt, range - truth));
            } else {
                fig.range.push((alt, range));
                fig.error.push((alt, range - truth));
                fig.rel_error_pct
                    .push((alt, 100.0 * (range - truth) / truth));
                if let Some(axis) = r.axis_range_m {
                    fig.axis_error.push((alt, range - axis));
                    fig.axis_rel_error_pct
                        .push((alt, 100.0 * (range - axis) / axis));
                }
            }
        }
        if let Some(range) = r.range_m {
            let key = (r.paired_with.unwrap_or(r.freq), r.freq);
            match fig.by_pair.iter_mut().find(|(k, _)| *k == key) {
                Some((_, v)) => v.push((alt, range)),
                None => fig.by_pair.push((key, vec![(alt, range)])),
            }
        }
        if let Some(b) = r.residue_m {
            if fig.residues.len() <= r.freq {
                fig.residues.resize(r.freq + 1, Vec::new());
            }
            fig.residues[r.freq].push((alt, b));
            if fig.last_residue.len() <= r.beam {
                fig.last_residue.resize(r.beam + 1, None);
            }
            // The seed pairs a beam's consecutive residues, older first (SPEC A.4 (a)).
            if r.freq == 1 && r.paired_with == Some(0) {
                if let Some((0, b1)) = fig.last_residue[r.beam] {
                    fig.f1f2.push((alt, b1, b));
                }
            }
            fig.last_residue[r.beam] = Some((r.freq, b));
        }
    }

    fn cycle(&mut self, c: &CycleRecord) {
        let alt = c.altitude_m;
        let b = self.band_of.index(alt).unwrap_or(0);
        let tv = c.true_velocity_mps.to_array();
        let ve = c.velocity_mps.map(|v| {
            let v = v.to_array();
            [v[0] - tv[0], v[1] - tv[1], v[2] - tv[2]]
        });
        let ae = match (c.surface, c.true_angles_rad()) {
            (Some(s), Some((a, b))) => Some([
                (s.theta_xy_rad - a).to_degrees(),
                (s.theta_xz_rad - b).to_degrees(),
            ]),
            _ => None,
        };
        let he = match (c.surface, c.true_height_m) {
            (Some(s), Some(h)) => Some(s.height_m - h),
            _ => None,
        };
        for st in [&mut self.bands[b], &mut self.overall] {
            if let Some(e) = ve {
                for (m, x) in st.velocity_error_mps.iter_mut().zip(e) {
                    m.push(x);
                }
            }
            if let Some(e) = ae {
                for (m, x) in st.angle_error_deg.iter_mut().zip(e) {
                    m.push(x);
                }
            }
            if let Some(e) = he {
                st.height_error_m.push(e);
            }
        }
        if let Some(e) = ve {
            for (k, x) in e.iter().enumerate() {
                self.fig.v_err[k].push((alt, *x));
            }
        }
        if let Some(e) = ae {
            for (k, x) in e.iter().enumerate() {
                self.fig.a_err[k].push((alt, *x));
            }
        }
    }
}
