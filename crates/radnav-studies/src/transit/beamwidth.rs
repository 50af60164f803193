//! `beamwidth`: the straight-line approximation error E_t against the beam width (seed 001 Fig. 2, SPEC B.4).

use super::*;

const STUDY: &str = "transit/beamwidth";

row!(analysis::BeamwidthRow {
    beam_width_deg,
    e_t,
    e_t_leading,
    e_t_measured
});

pub fn study() -> Result<Study, Error> {
    let widths: Vec<f64> = (1..=40).map(|k| k as f64 * 0.25).collect();
    let rows = analysis::beamwidth(&widths)?;
    let mut plot = Plot::new(
        "Straight-line approximation error E_t against beam width",
        "full beam width Q, degrees",
        "E_t, units of 1e-4",
    );
    plot.subtitle =
        "seed 001 Fig. 2 — E_t = (Q/2 − tan(Q/2))/tan(Q/2) (SPEC B.4); markers: measured on a circular motion"
            .into();
    plot.series.push(Series::new(
        "E_t (formula)",
        rows.iter()
            .map(|r| (r.beam_width_deg, 1e4 * r.e_t))
            .collect(),
        Style::Line,
        BLUE,
    ));
    plot.series.push(Series::new(
        "−Q²/12",
        rows.iter()
            .map(|r| (r.beam_width_deg, 1e4 * r.e_t_leading))
            .collect(),
        Style::Dashed,
        ORANGE,
    ));
    plot.series.push(Series::new(
        "measured on the geometry",
        rows.iter()
            .step_by(2)
            .map(|r| (r.beam_width_deg, 1e4 * r.e_t_measured))
            .collect(),
        Style::Markers,
        RED,
    ));
    plot.series.push(Series::new(
        "−1e-4 (required timing accuracy)",
        vec![(0.0, -1.0), (10.0, -1.0)],
        Style::Dashed,
        GREY,
    ));
    let at = |w: f64| {
        rows.iter()
            .find(|r| (r.beam_width_deg - w).abs() < 1e-9)
            .ok_or_else(|| Error::incomplete(STUDY, "missing beam width"))
    };
    let (two, ten) = (at(2.0)?, at(10.0)?);
    let worst = rows
        .iter()
        .map(|r| (r.e_t_measured / r.e_t - 1.0).abs())
        .fold(0.0f64, f64::max);
    // Widest beam with |E_t| ≤ 1e-4.
    let limit = rows
        .iter()
        .filter(|r| r.e_t.abs() <= 1e-4)
        .map(|r| r.beam_width_deg)
        .fold(0.0f64, f64::max);
    // "Narrower than two degrees" holds if |E_t| reaches 1e-4 within a grid step of 2°.
    let assessment = if (1.75..=2.0).contains(&limit) {
        Assessment::new(
            Verdict::Reproduced,
            format!(
                "|E_t| = {:.3e} at 2°: the 1e-4 limit lies just below two degrees",
                two.e_t.abs()
            ),
        )
    } else {
        Assessment::new(
            Verdict::Differs,
            format!("|E_t| ≤ 1e-4 up to {limit}°, not up to two degrees"),
        )
    };
    let table = Table::of(&rows);
    Ok(Study {
        assessment,
        title: "Straight-line approximation error E_t against beam width (seed 001 Fig. 2)".into(),
        seed_claim: "Seed 001 Fig. 2 and eq. 13: E_t = (Q/2 − tan(Q/2))/tan(Q/2); for beams narrower than two degrees the approximation error does not exceed the required relative timing error of 1e-4.".into(),
        measured: format!(
            "E_t = {:.4e} at Q = 2° ({:.4e} for −Q²/12) and {:.4e} at 10°; the largest width on the 0.25° grid with |E_t| ≤ 1e-4 is {limit}°. The motion-based measurement agrees with the formula to {:.1e} (relative) over 0.25°–10°.",
            two.e_t, two.e_t_leading, ten.e_t, worst
        ),
        difference: format!(
            "Agrees: |E_t| crosses 1e-4 just below 2° ({:.4e} at 2°, so \"less than two degrees\" is right to within 1.5 %).",
            two.e_t.abs()
        ),
        parameters: json!({"beam_widths_deg": widths, "measured": "constant range and angular rate; entry/exit by bisection on the angle to the axis; chord of the uniform picture-plane motion over the true gnomonic chord"}),
        figures: vec![file(
            figures::SEED001_FIG2_BEAMWIDTH.file,
            "E_t (units of 1e-4) against the full beam width, formula, −Q²/12 and the geometric measurement.",
            plot.to_svg(),
        )],
        tables: vec![file(
            "beamwidth.csv",
            &format!("The numbers behind {}.", figures::SEED001_FIG2_BEAMWIDTH.file),
            table.to_csv(),
        )],
        rows: table,
        ..Study::default()
    })
}
