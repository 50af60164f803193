//! `success`: the failure probability of `seed`, `crt` and `ml` against σ_rel and against
//! altitude, Monte Carlo beside the SPEC A.4 formulas.

use super::{fmt_g, load_preset, seed_settings, Options};
use crate::table::Table;
use crate::{row, Assessment, Error, Study, StudyFile, StudyOption, Verdict};
use radnav_io::figures;
use radnav_io::svg::{palette, Plot, Series, Shape, Style};
use radnav_lander::ambiguity::probability::{
    bootstrap_success_lower_bound, pair_failure_probability,
};
use radnav_lander::ambiguity::{CrtResolver, MlResolver, Resolver, SeedResolver};
use radnav_lander::analysis::monte_carlo_failures;
use radnav_lander::noise::RangeNoise;
use serde_json::json;

const STUDY: &str = "lander/success";

/// One point of a sweep for one method.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The swept quantity: `sigma_rel` or `altitude_m`.
    pub x_kind: &'static str,
    /// Its value.
    pub x: f64,
    /// `seed`, `crt` or `ml`.
    pub method: &'static str,
    /// The frequencies the method resolves, e.g. `f1,f2`.
    pub frequencies: &'static str,
    /// The true range, m.
    pub range_m: f64,
    /// The first residue's σ, m.
    pub sigma_m: f64,
    /// Monte Carlo trials.
    pub trials: u64,
    /// Wrong integers (flagged or not).
    pub failures: u64,
    /// Epochs the resolver flagged.
    pub flagged: u64,
    /// Wrong integers the resolver did not flag.
    pub undetected_failures: u64,
    /// The Monte Carlo failure rate.
    pub p_fail_mc: f64,
    /// Its 95 % Clopper–Pearson interval, lower end.
    pub ci95_lo: f64,
    /// Its 95 % Clopper–Pearson interval, upper end.
    pub ci95_hi: f64,
    /// The SPEC A.4 formula.
    pub p_fail_formula: f64,
    /// `exact`, `upper bound` or `approximate`.
    pub formula_kind: &'static str,
}
row!(Row {
    x_kind,
    x,
    method,
    frequencies,
    range_m,
    sigma_m,
    trials,
    failures,
    flagged,
    undetected_failures,
    p_fail_mc,
    ci95_lo,
    ci95_hi,
    p_fail_formula,
    formula_kind,
});

impl Row {
    /// Whether the formula lies inside the Monte Carlo's 95 % interval.
    pub fn formula_inside_ci(&self) -> bool {
        self.p_fail_formula >= self.ci95_lo && self.p_fail_formula <= self.ci95_hi
    }
}

/// The smallest failure bound reported for `ml` (2ε): 1 − P_IB is not resolved below it.
const ML_BOUND_FLOOR: f64 = 2.0 * f64::EPSILON;

/// One method of the success study: the resolver and its formula.
struct Method {
    name: &'static str,
    resolver: Box<dyn Resolver>,
    /// "exact", "upper bound" or "approximate".
    formula_kind: &'static str,
    freqs: &'static str,
    color: &'static str,
    shape: Shape,
}

/// A point of the sweep: (x_kind, x, true range, σ per frequency).
type Point = (&'static str, f64, f64, Vec<f64>);

/// The preset's sweep: what every stage of the study reads.
struct Sweep {
    preset: String,
    /// The rotation half-wavelengths, m.
    l: Vec<f64>,
    /// The (f1, f2) pair.
    pair: [f64; 2],
    k: i64,
    delta: f64,
    dmax: f64,
    /// The pair's common step M, m.
    step: f64,
    /// Beam 1's x component (negative: toward the ground).
    ux: f64,
    /// The start altitude, m.
    h0: f64,
    /// Beam 1's slant range at the start altitude, where σ_rel is swept, m.
    d_ref: f64,
    noise: RangeNoise,
    switch: f64,
    sigma_rels: Vec<f64>,
    altitudes: Vec<f64>,
    methods: [Method; 3],
}

impl Sweep {
    /// The preset's sweep: its resolvers, noise model and points.
    fn new(opts: &Options) -> Result<Self, Error> {
        let (sc, params) = load_preset(&opts.preset, opts.seed)?;
        let l = params.schedule.rotation_half_wavelengths_m.clone();
        if l.len() < 2 {
            return Err(Error::unsuitable(
                STUDY,
                format!("preset {} has fewer than two rotation frequencies", sc.name),
            ));
        }
        let (k, delta, dmax) = seed_settings(&params);
        let pair = [l[0], l[1]];
        let methods = [
            Method {
                name: "seed",
                resolver: Box::new(SeedResolver::new(pair[0], pair[1], k, dmax, delta)?),
                // δ decides, but the printed L move its boundaries off ±M/2 and 4 of the 16
                // lattice points are empty: a little above the formula at moderate noise,
                // below it at high noise (docs/analysis-lander.md)
                formula_kind: "approximate",
                freqs: "f1,f2",
                color: palette::BLUE,
                shape: Shape::Circle,
            },
            Method {
                name: "crt",
                resolver: Box::new(CrtResolver::new(&pair, dmax)?),
                formula_kind: "exact",
                freqs: "f1,f2",
                color: palette::BLUISH_GREEN,
                shape: Shape::Square,
            },
            Method {
                name: "ml",
                resolver: Box::new(MlResolver::new(&l, dmax)?),
                formula_kind: "upper bound",
                freqs: if l.len() == 3 { "f1,f2,f3" } else { "rotation" },
                color: palette::VERMILLION,
                shape: Shape::TriangleUp,
            },
        ];
        let step = radnav_lander::ambiguity::crt::Ratios::find(&pair, dmax)?.step_m;
        let ux = params.beams.u(0).x();
        if ux.is_nan() || ux >= 0.0 {
            return Err(Error::unsuitable(
                STUDY,
                format!(
                    "beam 1 of preset {} does not point toward the ground",
                    sc.name
                ),
            ));
        }
        let h0 = params.trajectory.start_altitude_m;
        let d_ref = h0 / -ux;
        let sigma_rels = vec![
            0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.04, 0.05, 0.06, 0.08,
        ];
        let noise = params.noise.range;
        let switch = params.schedule.switch_range_m;
        let mut altitudes: Vec<f64> = [
            600.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0, 3500.0, 4000.0,
        ]
        .into_iter()
        .filter(|h| *h < h0)
        .collect();
        altitudes.push(h0);
        Ok(Sweep {
            preset: sc.name,
            l,
            pair,
            k,
            delta,
            dmax,
            step,
            ux,
            h0,
            d_ref,
            noise,
            switch,
            sigma_rels,
            altitudes,
            methods,
        })
    }

    /// The sweep's points: (x_kind, x, true range, σ per frequency).
    fn points(&self) -> Result<Vec<Point>, Error> {
        let mut points: Vec<Point> = Vec::new();
        for &s in &self.sigma_rels {
            points.push((
                "sigma_rel",
                s,
                self.d_ref,
                vec![s * self.d_ref; self.l.len()],
            ));
        }
        for &h in &self.altitudes {
            let d = self.slant(h);
            let sig: Vec<f64> = self.l.iter().map(|li| self.noise.sigma_m(d, *li)).collect();
            if sig.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
                return Err(Error::unsuitable(
                    STUDY,
                    format!(
                        "preset {}: the range-noise model gives σ = {:?} m at {d:.0} m; the \
                         study needs positive noise",
                        self.preset, sig
                    ),
                ));
            }
            points.push(("altitude_m", h, d, sig));
        }
        Ok(points)
    }

    /// The Monte Carlo of every method at every point, beside its formula.
    fn rows(&self, opts: &Options) -> Result<Vec<Row>, Error> {
        let mut rows = Vec::new();
        for (pi, (kind, x, d, sig)) in self.points()?.iter().enumerate() {
            for (mi, m) in self.methods.iter().enumerate() {
                let sig_m = &sig[..m.resolver.half_wavelengths_m().len()];
                let c = monte_carlo_failures(
                    m.resolver.as_ref(),
                    *d,
                    sig_m,
                    opts.trials,
                    opts.seed,
                    (pi * self.methods.len() + mi) as u64,
                )?;
                let (lo, hi) = c.ci95()?;
                rows.push(Row {
                    x_kind: kind,
                    x: *x,
                    method: m.name,
                    frequencies: m.freqs,
                    range_m: *d,
                    sigma_m: sig_m[0],
                    trials: c.trials,
                    failures: c.wrong,
                    flagged: c.flagged,
                    undetected_failures: c.wrong_fixed,
                    p_fail_mc: c.p_fail(),
                    ci95_lo: lo,
                    ci95_hi: hi,
                    p_fail_formula: self.formula(m, sig_m)?,
                    formula_kind: m.formula_kind,
                });
            }
        }
        Ok(rows)
    }

    /// A failure-probability figure over the points of `kind`: log10 of the probability,
    /// formulas as curves over `curve_x`, Monte Carlo as markers with their 95 % intervals.
    fn plot(
        &self,
        rows: &[Row],
        trials: u64,
        kind: &str,
        title: &str,
        x_label: &str,
        curve_x: Vec<f64>,
    ) -> Plot {
        let floor = -10.0;
        let lg = |p: f64| {
            if p > 0.0 {
                p.log10().max(floor - 1.0)
            } else {
                floor - 1.0
            }
        };
        let mut p = Plot::new(title, x_label, "log10 failure probability");
        p.subtitle = format!(
            "{}: formulas (lines) and Monte Carlo (markers, {} trials per point, bars: 95 % \
             Clopper–Pearson intervals)",
            self.preset, trials
        );
        // Formula curves.
        let curve = |m: &Method| -> Vec<(f64, f64)> {
            curve_x
                .iter()
                .filter_map(|&x| {
                    let sig: Vec<f64> = if kind == "sigma_rel" {
                        vec![x * self.d_ref; self.l.len()]
                    } else {
                        let d = self.slant(x);
                        self.l.iter().map(|li| self.noise.sigma_m(d, *li)).collect()
                    };
                    let n = m.resolver.half_wavelengths_m().len();
                    self.formula(m, &sig[..n]).ok().map(|f| (x, lg(f)))
                })
                .collect()
        };
        p.series.push(Series::new(
            "pair formula 2Q(M/(2√(σ1²+σ2²))), f1,f2: exact for crt, ≈ for seed",
            curve(&self.methods[1]),
            Style::Line,
            palette::BLACK,
        ));
        p.series.push(Series::new(
            "1 − P_IB (integer bootstrapping), f1,f2,f3: bound for ml",
            curve(&self.methods[2]),
            Style::Dashed,
            palette::VERMILLION,
        ));
        // Zero failures: only the 95 % upper bound is known (the same for every method
        // with the same trials), drawn once as a grey tick.
        let mut zero_ticks = Vec::new();
        let mut zero_count = 0usize;
        for m in &self.methods {
            let mut bars = Vec::new();
            let mut pts = Vec::new();
            for r in rows
                .iter()
                .filter(|r| r.x_kind == kind && r.method == m.name)
            {
                let (x, lo, hi, ph) = (r.x, r.ci95_lo, r.ci95_hi, r.p_fail_mc);
                if ph > 0.0 {
                    pts.push((x, lg(ph)));
                    bars.extend([(x, lg(lo).max(floor)), (x, lg(hi)), (f64::NAN, f64::NAN)]);
                } else {
                    zero_count += 1;
                    zero_ticks.extend([(x, lg(hi) - 0.3), (x, lg(hi)), (f64::NAN, f64::NAN)]);
                }
            }
            // Open markers of three shapes: seed and crt share the pair formula and often
            // a value, and both stay visible where they coincide.
            p.series.push(
                Series::new(
                    format!("{} Monte Carlo ({})", m.name, m.freqs),
                    pts,
                    Style::Markers,
                    m.color,
                )
                .with_shape(m.shape),
            );
            p.series.push(Series::new("", bars, Style::Line, m.color));
        }
        if zero_count > 0 {
            p.series.push(Series::new(
                format!(
                    "no failure in {} trials: 95 % upper bound ({zero_count} method·points)",
                    trials
                ),
                zero_ticks,
                Style::Line,
                palette::GREY,
            ));
        }
        p.y_range = Some((floor, 0.2));
        p
    }

    /// What was measured and how it differs from the seed and SPEC A.4, in sentences
    /// with the deciding numbers.
    fn sentences(&self, rows: &[Row], opts: &Options) -> (String, String) {
        let h0 = self.h0;
        let get = |kind: &str, x: f64, m: &str| -> Option<&Row> {
            rows.iter()
                .find(|r| r.x_kind == kind && r.method == m && r.x == x)
        };
        let crt_rows: Vec<&Row> = rows.iter().filter(|r| r.method == "crt").collect();
        let crt_inside = crt_rows.iter().filter(|r| r.formula_inside_ci()).count();
        let bound_violations: Vec<String> = rows
            .iter()
            .filter(|r| r.method != "crt" && r.ci95_lo > r.p_fail_formula)
            .map(|r| format!("{} at {} = {}", r.method, r.x_kind, r.x))
            .collect();
        let desc = |r: Option<&Row>| -> String {
            r.map_or("n/a".into(), |r| {
                format!(
                    "{} {}/{} = {} [{}, {}] vs formula {}",
                    r.method,
                    r.failures,
                    r.trials,
                    fmt_g(r.p_fail_mc),
                    fmt_g(r.ci95_lo),
                    fmt_g(r.ci95_hi),
                    fmt_g(r.p_fail_formula),
                )
            })
        };
        let s_hi = 0.05;
        let measured = format!(
            "At σ_rel = {s_hi} (D = {:.0} m, σ = {:.0} m per residue): {}; {}; {}. With the \
             preset's own noise at {:.0} m altitude: {}; {}; {}. Monte Carlo with {} trials \
             per point and method, seed {}.",
            self.d_ref,
            s_hi * self.d_ref,
            desc(get("sigma_rel", s_hi, "crt")),
            desc(get("sigma_rel", s_hi, "seed")),
            desc(get("sigma_rel", s_hi, "ml")),
            self.h0,
            desc(get("altitude_m", h0, "crt")),
            desc(get("altitude_m", h0, "seed")),
            desc(get("altitude_m", h0, "ml")),
            opts.trials,
            opts.seed
        );
        let difference = format!(
            "crt on (f1, f2): the exact pair formula lies inside the 95 % interval at {crt_inside} \
             of {} points (about 95 % are expected to). seed on (f1, f2): the formula is a bound, \
             not exact as the SPEC says — the scan's 12 candidates occupy only 12 of the 16 δ \
             lattice points, so some errors beyond M/2 still decide right. ml on (f1, f2, f3): 1 − P_IB \
             bounds its failures from above; counted here are wrong integers whether or not the \
             ratio test flagged them (`undetected_failures` are the unflagged ones). {} The \
             seed reports no failure curve; its trial (SPEC A.7.3) claims zero errors at \
             σ_rel = 0.01, where the formula gives {} per (f1, f2) resolution at {:.0} m — \
             too rare for {} trials, see `radnav lander montecarlo`.",
            crt_rows.len(),
            if bound_violations.is_empty() {
                "No Monte Carlo interval lies above its bound.".to_string()
            } else {
                format!(
                    "The bound is exceeded (interval entirely above it) at: {}.",
                    bound_violations.join(", ")
                )
            },
            fmt_g(
                get("altitude_m", h0, "crt").map_or(f64::NAN, |r| r.p_fail_formula)
            ),
            self.h0,
            opts.trials
        );
        (measured, difference)
    }

    /// 1 − P_IB for `ml` (an upper bound on its failures), the pair formula for the
    /// others, at the residues' σ `sig`.
    fn formula(&self, m: &Method, sig: &[f64]) -> Result<f64, Error> {
        Ok(if m.name == "ml" {
            // 1 − P_IB cannot be resolved below a few ulps of 1 in f64: report 2ε there,
            // still an upper bound.
            (1.0 - bootstrap_success_lower_bound(&self.l, sig, self.dmax)?).max(ML_BOUND_FLOOR)
        } else {
            pair_failure_probability(self.step, sig[0], sig[1])?
        })
    }

    /// Beam 1's slant range at altitude `h` over level ground (SPEC A.3).
    fn slant(&self, h: f64) -> f64 {
        h / -self.ux
    }
}

/// Run the study.
pub fn study(opts: &Options) -> Result<Study, Error> {
    if opts.trials == 0 {
        return Err(Error::option(StudyOption::Trials, "must be at least 1"));
    }
    let sw = Sweep::new(opts)?;
    let rows = sw.rows(opts)?;
    let dense = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
        (0..=n)
            .map(|i| lo + (hi - lo) * i as f64 / n as f64)
            .collect()
    };
    let fig_sigma = sw.plot(
        &rows,
        opts.trials,
        "sigma_rel",
        &format!(
            "Ambiguity failure probability against relative range noise, D = {:.0} m",
            sw.d_ref
        ),
        "σ_rel (range noise / range)",
        dense(sw.sigma_rels[0], sw.sigma_rels[sw.sigma_rels.len() - 1], 80),
    );
    let fig_alt = sw.plot(
        &rows,
        opts.trials,
        "altitude_m",
        &format!(
            "Ambiguity failure probability against altitude, {} noise model",
            sw.preset
        ),
        "altitude (m), level ground (beam 1 slant range = altitude / sin ψ)",
        dense(sw.altitudes[0], sw.h0, 80),
    );

    let (measured, difference) = sw.sentences(&rows, opts);
    let table = Table::of(&rows);
    Ok(Study {
        assessment: Assessment::new(
            Verdict::NoClaim,
            "the seed gives no failure curve; SPEC A.4's formula is set beside the Monte Carlo",
        ),
        name: "success".into(),
        system: "lander".into(),
        title: "Ambiguity failure probability against noise and altitude: formula and Monte Carlo"
            .into(),
        figures: vec![
            StudyFile {
                name: figures::SUCCESS_SIGMA_REL.file.into(),
                caption: format!(
                    "Failure probability of seed, crt (f1, f2) and ml (f1, f2, f3) against \
                     σ_rel at D = {:.0} m: SPEC A.4 formulas (lines) and Monte Carlo \
                     (markers, 95 % intervals).",
                    sw.d_ref
                ),
                contents: fig_sigma.to_svg(),
            },
            StudyFile {
                name: figures::SUCCESS_ALTITUDE.file.into(),
                caption: format!(
                    "Failure probability against altitude with the {} noise model \
                     (level ground, beam 1): formulas and Monte Carlo.",
                    sw.preset
                ),
                contents: fig_alt.to_svg(),
            },
        ],
        tables: vec![StudyFile {
            name: "success.csv".into(),
            caption: "Monte Carlo failure counts with 95 % Clopper–Pearson intervals beside \
                      the SPEC A.4 formulas."
                .into(),
            contents: table.to_csv(),
        }],
        rows: table,
        seed_claim: "Seed 000 gives no failure curve; SPEC A.4 gives P_s = 2Φ(M/(2√(σ1² + \
                     σ2²))) − 1 for pairwise rounding, exact for crt on two frequencies and \
                     for the seed's scan where δ decides, and the seed's trial (SPEC A.7.3) \
                     claims zero resolution errors at σ_rel = 0.01."
            .into(),
        measured,
        difference,
        parameters: json!({
            "preset": sw.preset,
            "seed": opts.seed,
            "trials_per_point": opts.trials,
            "pair_half_wavelengths_m": sw.pair,
            "rotation_half_wavelengths_m": sw.l,
            "pair_step_m": sw.step,
            "k": sw.k,
            "delta": sw.delta,
            "max_range_m": sw.dmax,
            "sigma_rel_sweep_range_m": sw.d_ref,
            "altitudes_m": sw.altitudes,
            "switch_range_m": sw.switch,
            "noise_model": format!("{:?}", sw.noise),
            "ml_failure_rate": radnav_lander::ambiguity::ml::DEFAULT_FAILURE_RATE,
            "ml_bound_floor": ML_BOUND_FLOOR,
            "truth": "fixed true range per point; residue errors independent N(0, σ_i²); no prior",
        }),
    })
}
