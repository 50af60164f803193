//! The figures of a simulated descent, drawn from a [`DescentRecorder`]'s points.

use super::record::{DescentRecorder, PairPoints};
use crate::figures::{DescentFigure, Reproduction};
use crate::svg::{palette, Plot, Series, Shape, Style};
use radnav_lander::ambiguity::SeedResolver;
use radnav_lander::descent::{Descent, ResolverParams};
use radnav_lander::schedule::Schedule;

/// Keep the points with x in [lo, hi].
fn window(p: &[(f64, f64)], lo: f64, hi: f64) -> Vec<(f64, f64)> {
    p.iter()
        .copied()
        .filter(|q| q.0 >= lo && q.0 <= hi)
        .collect()
}

/// The mean of y in `bins` equal bins of x over [lo, hi] (bins with fewer than three
/// points left out, the line broken there), at the bins' centres.
fn binned_mean(p: &[(f64, f64)], lo: f64, hi: f64, bins: usize) -> Vec<(f64, f64)> {
    let width = (hi - lo) / bins as f64;
    if width.is_nan() || width <= 0.0 {
        return Vec::new();
    }
    let mut acc = vec![(0.0f64, 0usize); bins];
    for &(x, y) in p {
        if x >= lo && x <= hi && y.is_finite() {
            let b = (((x - lo) / width) as usize).min(bins - 1);
            acc[b].0 += y;
            acc[b].1 += 1;
        }
    }
    acc.iter()
        .enumerate()
        .map(|(b, &(sum, n))| {
            let x = lo + (b as f64 + 0.5) * width;
            if n >= 3 {
                (x, sum / n as f64)
            } else {
                (f64::NAN, f64::NAN)
            }
        })
        .collect()
}

/// The mean of y over all points (NaN when empty).
fn mean_y(p: &[(f64, f64)]) -> f64 {
    p.iter().map(|q| q.1).sum::<f64>() / p.len() as f64
}

/// A symmetric y-range covering every point given (resolution errors are plotted apart,
/// on the frame, so that they do not flatten the noise).
fn sym_range(p: &[(f64, f64)], extra: &[(f64, f64)]) -> (f64, f64) {
    let mut a: Vec<f64> = p
        .iter()
        .chain(extra)
        .map(|q| q.1.abs())
        .filter(|v| v.is_finite())
        .collect();
    if a.is_empty() {
        return (-1.0, 1.0);
    }
    a.sort_by(|x, y| x.total_cmp(y));
    let q = a[a.len() - 1].max(1e-12) * 1.05;
    (-q, q)
}

/// Why a figure is not written.
fn no_slots_between(lo: f64, hi: f64, span: Option<(f64, f64)>) -> String {
    match span {
        Some((a, b)) => format!(
            "no resolved slot between {lo:.0} and {hi:.0} m altitude: the descent's resolved \
             slots span {a:.0}–{b:.0} m"
        ),
        None => "no slot was resolved".into(),
    }
}

/// One drawn figure of a descent.
#[derive(Debug, Clone)]
pub struct DescentPlot {
    /// Which figure.
    pub kind: DescentFigure,
    /// Its file name ([`DescentFigure::name`] for the descent's reproduction).
    pub file: &'static str,
    /// The plot; [`Plot::to_svg`] draws it.
    pub plot: Plot,
}

impl DescentRecorder {
    /// Every descent figure, or why it cannot be drawn.
    pub(super) fn figures(
        &self,
        descent: &Descent,
        tag: &str,
    ) -> Vec<(DescentFigure, Result<Plot, String>)> {
        let fr = Frame::new(self, descent, tag);
        let (top, lo_zoom) = (fr.top, fr.lo_zoom);
        vec![
            (DescentFigure::Residues, fr.residues()),
            (
                DescentFigure::FractionalParts,
                self.fractional_parts(descent, tag, &|k, e| fr.title(k, e)),
            ),
            (DescentFigure::Range, fr.range()),
            (DescentFigure::RangeByPair, fr.range_by_pair()),
            (
                DescentFigure::RangeError,
                fr.range_error(DescentFigure::RangeError, "", 0.0, top.max(1.0)),
            ),
            (
                DescentFigure::RangeErrorTop,
                fr.range_error(
                    DescentFigure::RangeErrorTop,
                    &format!(" ({lo_zoom:.0}–{top:.0} m)"),
                    lo_zoom,
                    top.max(1.0),
                ),
            ),
            (
                DescentFigure::RangeErrorLow,
                fr.range_error(DescentFigure::RangeErrorLow, "", 0.0, 200.0),
            ),
            (DescentFigure::RelativeRangeError, fr.relative_range_error()),
            (DescentFigure::VelocityError, fr.velocity_error()),
            (DescentFigure::AngleError, fr.angle_error()),
        ]
    }

    /// Seed 000 Fig. 3: the fractional parts δ = n̄1 − ⌊n̄1 + ½⌋ of formula (8) for every
    /// scan index x, for each (f1, f2) pair resolved within 50 m of 4000 m altitude (or
    /// of the top of a lower descent), with the candidate the scan ranks first.
    fn fractional_parts(
        &self,
        descent: &Descent,
        tag: &str,
        title: &dyn Fn(DescentFigure, &str) -> String,
    ) -> Result<Plot, String> {
        let p = descent.params();
        let ResolverParams::Seed {
            k,
            delta,
            max_range_m,
        } = p.processing.resolver
        else {
            return Err("the resolver is not the seed's scan: it has no fractional parts".into());
        };
        let l = &p.schedule.rotation_half_wavelengths_m;
        if l.len() < 2 {
            return Err("fewer than two rotation frequencies: no (f1, f2) pair".into());
        }
        let (l1, l2) = (l[0], l[1]);
        let scan = SeedResolver::new(l1, l2, k, max_range_m, delta).map_err(|e| e.to_string())?;
        let top = self.fig.f1f2.iter().map(|q| q.0).fold(f64::NAN, f64::max);
        let h_ref = 4000.0f64.min(top - 50.0);
        let pairs: Vec<&(f64, f64, f64)> = self
            .fig
            .f1f2
            .iter()
            .filter(|q| (q.0 - h_ref).abs() <= 50.0)
            .collect();
        if pairs.is_empty() {
            return Err("no (f1, f2) pair was resolved near 4000 m".into());
        }
        let (x_lo, x_hi) = scan.x_range();
        let den = l1 + k as f64 * l2;
        let mut admissible = Vec::new();
        let mut other = Vec::new();
        let mut best = Vec::new();
        for &&(_, b1, b2) in &pairs {
            for x in x_lo..=x_hi {
                // Formula (8) of the seed (SPEC A.4 (a) step 2).
                let n1_bar = (x as f64 * l2 + b2 - b1) / den;
                let n1 = (n1_bar + 0.5).floor();
                let d = n1_bar - n1;
                let n2 = x as f64 - k as f64 * n1;
                if n1 < 0.0 || n2 < 0.0 || n1 * l1 + b1 > max_range_m {
                    other.push((x as f64, d));
                } else {
                    admissible.push((x as f64, d));
                }
            }
            if let Some(c) = scan.scan(b1, b2).best {
                best.push((c.x as f64, c.delta));
            }
        }
        let mut plot = Plot::new(
            title(
                DescentFigure::FractionalParts,
                &format!(" ({h_ref:.0} ± 50 m)"),
            ),
            "scan index x = k·n1 + n2",
            "fractional part δ = n̄1 − round(n̄1)",
        );
        plot.subtitle = format!(
            "{tag}; n̄1 = (x·L2 + B2 − B1)/(L1 + k·L2) for {} (f1, f2) pairs, k = {k}, L1 = {l1} m, L2 = {l2} m, D̃ = {max_range_m} m",
            pairs.len()
        );
        plot.x_range = Some((x_lo as f64 - 0.5, x_hi as f64 + 0.5));
        plot.y_range = Some((-0.5, 0.5));
        plot.series.push(
            Series::new(
                "δ of an admissible candidate",
                admissible,
                Style::Dots,
                palette::BLUE,
            )
            .with_shape(Shape::Circle),
        );
        plot.series.push(
            Series::new(
                "δ of an inadmissible candidate (n1 < 0, n2 < 0 or range above D̃)",
                other,
                Style::Dots,
                palette::LIGHT_GREY,
            )
            .with_shape(Shape::Square),
        );
        plot.series.push(
            Series::new(
                "the candidate ranked first",
                best,
                Style::Markers,
                palette::VERMILLION,
            )
            .with_shape(Shape::Diamond),
        );
        Ok(plot)
    }
}

/// The y-axis label every descent figure shares.
const ALT: &str = "true altitude (m)";

/// What the descent figures share: the recorder's points, the descent, the caption tag
/// and the quantities several figures state.
struct Frame<'a> {
    rec: &'a DescentRecorder,
    descent: &'a Descent,
    tag: &'a str,
    /// The altitudes of the resolved slots, lowest and highest.
    span: Option<(f64, f64)>,
    /// The top of the descent, m.
    top: f64,
    /// The lower edge of the top-500-m zoom, m.
    lo_zoom: f64,
    /// "x.xx % below/above": where the beam-axis range lies against the pattern mean.
    bias_pct: String,
    /// The subtitle's note on the two truths.
    truth_note: String,
    /// −σ of the noise model (the lower dashed line).
    neg: Vec<(f64, f64)>,
}

impl<'a> Frame<'a> {
    fn new(rec: &'a DescentRecorder, descent: &'a Descent, tag: &'a str) -> Self {
        let f = &rec.fig;
        let span = f.range.iter().chain(&f.wrong_range).map(|p| p.0).fold(
            None,
            |acc: Option<(f64, f64)>, a| {
                Some(acc.map_or((a, a), |(lo, hi)| (lo.min(a), hi.max(a))))
            },
        );
        let top = f
            .truth
            .iter()
            .map(|p| p.0)
            .fold(descent.params().trajectory.start_altitude_m, f64::max);
        // The pattern bias the error figures state: mean (pattern-mean − axis)/axis range.
        let bias_pct = {
            let e = mean_y(&f.axis_rel_error_pct) - mean_y(&f.rel_error_pct);
            if e.is_finite() {
                format!(
                    "{:.2} % {}",
                    e.abs(),
                    if e >= 0.0 { "below" } else { "above" }
                )
            } else {
                "n/a".into()
            }
        };
        let truth_note = format!(
            "errors against the beam-pattern-mean range; the geometric beam-axis range lies {bias_pct} it"
        );
        Self {
            rec,
            descent,
            tag,
            span,
            top,
            lo_zoom: (top - 500.0).max(0.0),
            bias_pct,
            truth_note,
            neg: f.sigma.iter().map(|p| (p.0, -p.1)).collect(),
        }
    }

    /// A figure's title: its name's title, `extra`, and the seed figure it reproduces.
    fn title(&self, kind: DescentFigure, extra: &str) -> String {
        let n = kind.name(self.rec.reproduction);
        let mut t = format!("{}{extra}", n.title);
        if let Some(s) = n.seed_reference() {
            t.push_str(&format!(" ({s})"));
        }
        t
    }

    /// Residues on every frequency (seed 000 Fig. 1).
    fn residues(&self) -> Result<Plot, String> {
        let f = &self.rec.fig;
        let (tag, alt) = (self.tag, ALT);
        let descent = self.descent;
        let mut p = Plot::new(
            self.title(DescentFigure::Residues, ""),
            alt,
            "residue B = (D + ε) mod L (m)",
        );
        p.subtitle = format!(
            "{tag}; all beams; while the range is below a half-wavelength the residue is the range itself, so the frequencies coincide there"
        );
        for (k, pts) in f.residues.iter().enumerate() {
            if pts.is_empty() {
                continue;
            }
            p.series.push(Series::new(
                format!(
                    "{} (L = {} m)",
                    Schedule::label(k),
                    descent.schedule().half_wavelength_m(k)
                ),
                pts.clone(),
                Style::Dots,
                palette::SERIES[k % palette::SERIES.len()],
            ));
        }
        if p.is_empty() {
            Err("no residue was measured".to_string())
        } else {
            Ok(p)
        }
    }

    /// Resolved range (seed 000 Fig. 4; Fig. 7 at 50 m/s).
    fn range(&self) -> Result<Plot, String> {
        let f = &self.rec.fig;
        let (tag, top, span, alt) = (self.tag, self.top, self.span, ALT);
        let bias_pct = &self.bias_pct;
        if f.range.is_empty() && f.wrong_range.is_empty() {
            Err(no_slots_between(0.0, top, span))
        } else {
            let mut p = Plot::new(self.title(DescentFigure::Range, ""), alt, "slant range (m)");
            p.subtitle = format!("{tag}; all beams");
            p.series.push(
                Series::new(
                    "resolved range",
                    f.range.clone(),
                    Style::Dots,
                    palette::BLUE,
                )
                .with_shape(Shape::Circle),
            );
            p.series.push(Series::new(
                "true range, beam-pattern mean (beam 1)",
                f.truth.clone(),
                Style::Line,
                palette::BLACK,
            ));
            p.series.push(Series::new(
                format!("true range, geometric beam axis (beam 1; {bias_pct} the pattern mean)"),
                f.axis_truth.clone(),
                Style::Dashed,
                palette::BLACK,
            ));
            p.series.push(
                Series::new(
                    format!("wrong resolutions ({})", f.wrong_range.len()),
                    f.wrong_range.clone(),
                    Style::Markers,
                    palette::VERMILLION,
                )
                .with_shape(Shape::Diamond),
            );
            Ok(p)
        }
    }

    /// Resolved range over the top 500 m by frequency pair (seed 000 Fig. 5).
    fn range_by_pair(&self) -> Result<Plot, String> {
        let f = &self.rec.fig;
        let (tag, top, span, alt) = (self.tag, self.top, self.span, ALT);
        let (r, lo_zoom) = (self.rec.reproduction, self.lo_zoom);
        let extra = if r == Reproduction::Seed2mps {
            String::new()
        } else {
            format!(" ({lo_zoom:.0}–{top:.0} m)")
        };
        let mut p = Plot::new(
            self.title(DescentFigure::RangeByPair, &extra),
            alt,
            "slant range (m)",
        );
        p.subtitle = format!(
            "{tag}; all beams; colour: the frequency pair a range was resolved from (older first)"
        );
        p.x_range = Some((lo_zoom, top.max(lo_zoom + 1.0)));
        // The seed's colours by hue (f1,f2 red, f2,f3 green, f3,f1 blue), from the
        // colour-blind-safe palette.
        let colour = |key: (usize, usize)| match key {
            (0, 1) => palette::VERMILLION,
            (1, 2) => palette::BLUISH_GREEN,
            (2, 0) => palette::BLUE,
            _ => palette::REDDISH_PURPLE,
        };
        let mut pairs: Vec<&PairPoints> = f.by_pair.iter().collect();
        pairs.sort_by_key(|(k, _)| *k);
        for (key, pts) in pairs {
            let w = window(pts, lo_zoom, top);
            if w.is_empty() {
                continue;
            }
            let label = if key.0 == key.1 {
                format!("{} alone", Schedule::label(key.1))
            } else {
                format!("{},{}", Schedule::label(key.0), Schedule::label(key.1))
            };
            p.series
                .push(Series::new(label, w, Style::Dots, colour(*key)));
        }
        if p.is_empty() {
            Err(no_slots_between(lo_zoom, top, span))
        } else {
            p.series.push(Series::new(
                "true range, beam-pattern mean (beam 1)",
                window(&f.truth, lo_zoom, top),
                Style::Line,
                palette::BLACK,
            ));
            p.series.push(Series::new(
                "true range, geometric beam axis (beam 1)",
                window(&f.axis_truth, lo_zoom, top),
                Style::Dashed,
                palette::BLACK,
            ));
            p.series.push(
                Series::new(
                    "wrong resolutions",
                    window(&f.wrong_range, lo_zoom, top),
                    Style::Markers,
                    palette::BLACK,
                )
                .with_shape(Shape::Diamond),
            );
            Ok(p)
        }
    }

    /// Range error between altitudes `lo` and `hi`, with ±1σ of the noise model and the
    /// mean error against the geometric beam-axis range.
    fn range_error(
        &self,
        kind: DescentFigure,
        extra: &str,
        lo: f64,
        hi: f64,
    ) -> Result<Plot, String> {
        let f = &self.rec.fig;
        let (tag, span, alt, truth_note) = (self.tag, self.span, ALT, &self.truth_note);
        let e = window(&f.error, lo, hi);
        let wrong = window(&f.wrong_error, lo, hi);
        if e.is_empty() && wrong.is_empty() {
            return Err(no_slots_between(lo, hi, span));
        }
        let mut p = Plot::new(
            self.title(kind, extra),
            alt,
            "resolved range − true range (m)",
        );
        p.subtitle = format!("{tag}; all beams; {truth_note}");
        let s = window(&f.sigma, lo, hi);
        let bins = 60;
        let m_pattern = binned_mean(&f.error, lo, hi, bins);
        let m_axis = binned_mean(&f.axis_error, lo, hi, bins);
        p.y_range = Some(sym_range(&e, &[s.clone(), m_axis.clone()].concat()));
        p.x_range = Some((lo, hi));
        p.series.push(
            Series::new(
                "resolved − pattern-mean range (correctly resolved)",
                e,
                Style::Dots,
                palette::BLUE,
            )
            .with_shape(Shape::Circle),
        );
        p.series.push(Series::new(
            "its mean (altitude bins)",
            m_pattern,
            Style::Line,
            palette::BLACK,
        ));
        p.series.push(Series::new(
            "mean of resolved − geometric beam-axis range",
            m_axis,
            Style::Line,
            palette::ORANGE,
        ));
        p.series.push(Series::new(
            "±1σ of the noise model",
            s,
            Style::Dashed,
            palette::GREY,
        ));
        p.series.push(Series::new(
            "",
            window(&self.neg, lo, hi),
            Style::Dashed,
            palette::GREY,
        ));
        p.series.push(
            Series::new(
                format!("resolution errors ({})", wrong.len()),
                wrong,
                Style::Markers,
                palette::VERMILLION,
            )
            .with_shape(Shape::Diamond),
        );
        Ok(p)
    }

    /// Relative range error against altitude.
    fn relative_range_error(&self) -> Result<Plot, String> {
        let f = &self.rec.fig;
        let (tag, top, span, alt) = (self.tag, self.top, self.span, ALT);
        let truth_note = &self.truth_note;
        if f.rel_error_pct.is_empty() {
            Err(no_slots_between(0.0, top, span))
        } else {
            let mut p = Plot::new(
                self.title(DescentFigure::RelativeRangeError, ""),
                alt,
                "(resolved − true) / true range (%)",
            );
            p.subtitle = format!("{tag}; correctly resolved slots, all beams; {truth_note}");
            let m_axis = binned_mean(&f.axis_rel_error_pct, 0.0, top, 60);
            p.y_range = Some(sym_range(&f.rel_error_pct, &m_axis));
            p.series.push(
                Series::new(
                    "relative to the pattern-mean range",
                    f.rel_error_pct.clone(),
                    Style::Dots,
                    palette::BLUE,
                )
                .with_shape(Shape::Circle),
            );
            p.series.push(Series::new(
                "its mean (altitude bins)",
                binned_mean(&f.rel_error_pct, 0.0, top, 60),
                Style::Line,
                palette::BLACK,
            ));
            p.series.push(Series::new(
                "mean relative to the geometric beam-axis range",
                m_axis,
                Style::Line,
                palette::ORANGE,
            ));
            Ok(p)
        }
    }

    /// Velocity error components against altitude.
    fn velocity_error(&self) -> Result<Plot, String> {
        let f = &self.rec.fig;
        let (tag, alt) = (self.tag, ALT);
        let descent = self.descent;
        let comp = ["x", "y", "z"];
        let colors = [palette::BLUE, palette::VERMILLION, palette::BLUISH_GREEN];
        let shapes = [Shape::Circle, Shape::Square, Shape::TriangleUp];
        let mut p = Plot::new(
            self.title(DescentFigure::VelocityError, ""),
            alt,
            "estimated − true velocity (m/s)",
        );
        let v = &self.rec.overall.velocity_error_mps;
        let calibrated = descent.params().processing.calibrate_pattern;
        p.subtitle = format!(
            "{tag}; least squares over each cycle's range rates (SPEC A.5); mean errors x {:+.4}, y {:+.4}, z {:+.4} m/s",
            v[0].mean(),
            v[1].mean(),
            v[2].mean(),
        );
        let all_v: Vec<(f64, f64)> = f.v_err.iter().flatten().copied().collect();
        p.y_range = Some(sym_range(&all_v, &[]));
        for k in [1, 2, 0] {
            p.series.push(
                Series::new(
                    format!("v{} error", comp[k]),
                    f.v_err[k].clone(),
                    Style::Dots,
                    colors[k],
                )
                .with_shape(shapes[k]),
            );
        }
        if v[0].count() > 0 {
            let (lo, hi) = f.v_err[0]
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
                    (a.min(q.0), b.max(q.0))
                });
            p.series.push(Series::new(
                format!(
                    "vx mean error {:+.4} ± {:.4} m/s: {}",
                    v[0].mean(),
                    v[0].std_error(),
                    if calibrated {
                        "noise (pattern calibration on)"
                    } else {
                        "the beam pattern's −0.68 % range-rate bias, uncorrected (calibrate_pattern = false)"
                    }
                ),
                vec![(lo, v[0].mean()), (hi, v[0].mean())],
                Style::Line,
                palette::BLACK,
            ));
        }
        if all_v.is_empty() {
            Err("no cycle had a velocity solution".to_string())
        } else {
            Ok(p)
        }
    }

    /// Surface-angle errors against altitude.
    fn angle_error(&self) -> Result<Plot, String> {
        let f = &self.rec.fig;
        let (tag, alt) = (self.tag, ALT);
        let mut p = Plot::new(
            self.title(DescentFigure::AngleError, ""),
            alt,
            "estimated − true angle (deg)",
        );
        p.subtitle = format!("{tag}; normal from the cycle's four ranges (SPEC A.6)");
        let all_a: Vec<(f64, f64)> = f.a_err.iter().flatten().copied().collect();
        p.y_range = Some(sym_range(&all_a, &[]));
        p.series.push(
            Series::new("θxy error", f.a_err[0].clone(), Style::Dots, palette::BLUE)
                .with_shape(Shape::Circle),
        );
        p.series.push(
            Series::new(
                "θxz error",
                f.a_err[1].clone(),
                Style::Dots,
                palette::VERMILLION,
            )
            .with_shape(Shape::Square),
        );
        if all_a.is_empty() {
            Err("no cycle had a surface estimate with a true normal".to_string())
        } else {
            Ok(p)
        }
    }
}
