//! `signals`: the model signal and one noisy pass after the narrow, wide and dual filters (seed 001 Fig. 6).

use super::*;

const STUDY: &str = "transit/signals";

/// The track of the pass from one filter, beside the truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// `narrow`, `wide` or `dual`.
    pub filter: &'static str,
    /// Track speed, m/s.
    pub v_f_mps: f64,
    /// True track speed, m/s.
    pub v_f_true_mps: f64,
    /// Relative speed error.
    pub v_f_rel_err: f64,
    /// Heading μ, degrees.
    pub mu_deg: f64,
    /// True heading, degrees.
    pub mu_true_deg: f64,
    /// Heading error, degrees.
    pub mu_err_deg: f64,
    /// Beam radius R, m.
    pub r_m: f64,
    /// True beam radius, m.
    pub r_true_m: f64,
    /// Switches between the filters (dual only).
    pub switches: usize,
}
row!(Row {
    filter,
    v_f_mps,
    v_f_true_mps,
    v_f_rel_err,
    mu_deg,
    mu_true_deg,
    mu_err_deg,
    r_m,
    r_true_m,
    switches,
});

/// The filters of seed 001 Fig. 6's panels, in the seed's order.
const SIGNAL_FILTERS: [FilterKind; 3] = [FilterKind::Narrow, FilterKind::Wide, FilterKind::Dual];

/// Seed 001 Fig. 6: the model signal (noise-free, from the beam pattern and the true
/// track), and the noisy signal after the narrow filter, the wide filter and the two with
/// Wald's test, each with the crossings found and the true ones.
pub fn study(s: &Scenario, opts: &Options) -> Result<Study, Error> {
    use radnav_transit::chain::{process, ChainConfig};
    use radnav_transit::geometry::Channel;
    use radnav_transit::pass::{simulate_scenario, ScenarioPass};
    let sim = simulate_scenario(s, opts.seed, 0)?;
    let pass = ScenarioPass::from_scenario(s)?;
    let noise_free = |ch: Channel, t: f64| match &pass {
        ScenarioPass::Straight(p) => p.noise_free(ch, t),
        ScenarioPass::Orbit(p) => p.noise_free(ch, t),
    };
    let cfg = ChainConfig::from_scenario(s);
    let offsets = s.offsets()?;
    let refs = [
        &sim.channels[0][..],
        &sim.channels[1][..],
        &sim.channels[2][..],
    ];
    let n = sim.channels[0].len();
    let step = (n / 1500).max(1);
    let truth = &sim.truth;
    let mut model = Plot::new(
        "Model signal: beam pattern along the true track (noise-free)",
        "time t (s)",
        "envelope (signal units)",
    );
    model.subtitle = format!(
        "seed 001 Fig. 6 a — {}, peak {:.3}, threshold {} of it (dashed)",
        s.name, truth.peak, truth.threshold
    );
    for (c, (ch, colour)) in Channel::ALL.iter().zip([BLUE, GREEN, PURPLE]).enumerate() {
        let pts: Vec<(f64, f64)> = (0..n)
            .step_by(step)
            .map(|k| {
                let t = sim.t0_s + k as f64 * sim.dt_s;
                (t, noise_free(*ch, t))
            })
            .collect();
        model.series.push(Series::new(
            format!("channel {}", c + 1),
            pts,
            Style::Line,
            colour,
        ));
    }
    let t_end = sim.t0_s + (n.saturating_sub(1)) as f64 * sim.dt_s;
    let level = truth.threshold * truth.peak;
    model.series.push(Series::new(
        "threshold",
        vec![(sim.t0_s, level), (t_end, level)],
        Style::Dashed,
        GREY,
    ));
    let mut figures = vec![file(
        figures::SEED001_FIG6A_MODEL_SIGNAL.file,
        "Fig. 6 a — the model signal of the three channels, from the beam pattern and the true track, with the threshold.",
        model.to_svg(),
    )];
    let mut rows = Vec::new();
    let mut dual = None;
    for ((kind, panel), name) in SIGNAL_FILTERS.iter().zip(["b", "c", "d"]).zip([
        figures::SEED001_FIG6B_NARROW,
        figures::SEED001_FIG6C_WIDE,
        figures::SEED001_FIG6D_DUAL,
    ]) {
        let out = process(refs, sim.t0_s, sim.dt_s, offsets, *kind, &cfg)?;
        figures.push(file(
            name.file,
            &format!(
                "Fig. 6 {panel} — the noisy envelope (grey) and the {} filter's output (colour) per channel, the threshold (dashed), the crossings found (red) and the true crossings (black, dashed).",
                kind.name()
            ),
            processed_echoes_svg(&refs, sim.t0_s, sim.dt_s, &out, Some(&truth.times_s)),
        ));
        let tr = &out.track;
        rows.push(Row {
            filter: kind.name(),
            v_f_mps: tr.v_f_mps,
            v_f_true_mps: truth.v_f_mps,
            v_f_rel_err: tr.v_f_mps / truth.v_f_mps - 1.0,
            mu_deg: tr.mu_deg,
            mu_true_deg: truth.mu_deg,
            mu_err_deg: tr.mu_deg - truth.mu_deg,
            r_m: tr.r_m,
            r_true_m: truth.r_m,
            switches: out.switches(),
        });
        if *kind == FilterKind::Dual {
            dual = Some(out);
        }
    }
    let dual = dual.ok_or_else(|| Error::incomplete(STUDY, "the dual filter's panel"))?;
    let tr = &dual.track;
    let v_f_err = tr.v_f_mps / truth.v_f_mps - 1.0;
    let mu_err = tr.mu_deg - truth.mu_deg;
    let (a_m, b_m) = (truth.a_m, truth.b_m);
    let table = Table::of(&rows);
    Ok(Study {
        assessment: (Assessment::new(
            Verdict::NoClaim,
            format!(
                "Fig. 6 shows signals, no numbers; here the dual filter's track has V_f {:+.2} % and μ {mu_err:+.2}° from the truth",
                100.0 * v_f_err
            ),
        )),
        title: "Echo signals: model, and noisy after the narrow, wide and dual filters (seed 001 Fig. 6)".into(),
        seed_claim: "Seed 001 Fig. 6: a model signal, a real signal recorded at low sensitivity, and the same signal after the narrow filter, after the wide filter and after the two with the sequential test; the track is recovered from the filtered signal.".into(),
        measured: format!(
            "One simulated pass of {} (SNR {}, seed {}) at threshold {}: with the dual filter V_f {:.1} m/s against {:.1} m/s true ({:+.2} %), μ {:.2}° against {:.2}° ({mu_err:+.2}°), {} switches between the filters.",
            s.name,
            s.signal.snr,
            opts.seed,
            cfg.threshold,
            tr.v_f_mps,
            truth.v_f_mps,
            100.0 * v_f_err,
            tr.mu_deg,
            truth.mu_deg,
            dual.switches()
        ),
        difference: "The seed's Fig. 6 b is a real recording; here the noisy signal is simulated (Rician envelope, SPEC B.5) at the stated SNR, so only the shape of the processing can be compared.".into(),
        parameters: json!({
            "pass": 0,
            "threshold": cfg.threshold,
            "a_m": a_m,
            "b_m": b_m,
            "filters": SIGNAL_FILTERS.iter().map(|k| k.name()).collect::<Vec<_>>(),
        }),
        figures,
        tables: vec![file(
            "signals.csv",
            "The track of the pass from each filter beside the truth.",
            table.to_csv(),
        )],
        rows: table,
        ..Study::default()
    })
}
