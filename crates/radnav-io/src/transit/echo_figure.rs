//! The processed-echo figure of `radnav transit process --plot` and of seed 001 Fig. 6 b–d:
//! the three channels' envelopes before and after a filter, with the crossings.

use radnav_transit::chain::ChainOutput;
use std::fmt::Write as _;

/// A hand-written SVG: per channel a panel with the raw samples (grey), the processed
/// signal (colour), the threshold (dashed), the crossings found (red) and, given
/// `true_times` (t_A … t_F of the truth), the true crossings (black, dashed); each panel
/// has its envelope scale on the left, the time axis runs under the last panel.
pub fn processed_echoes_svg(
    raw: &[&[f64]; 3],
    t0: f64,
    dt: f64,
    out: &ChainOutput,
    true_times: Option<&[f64; 6]>,
) -> String {
    let (w, ph, gap) = (1000.0, 200.0, 14.0);
    let (left, right, top0) = (70.0, 20.0, 56.0);
    let h = top0 + 3.0 * ph + 2.0 * gap + 56.0;
    let n = raw[0].len();
    let t_end = t0 + (n.saturating_sub(1)) as f64 * dt;
    let ymax = raw
        .iter()
        .flat_map(|c| c.iter())
        .fold(out.peak, |a, &b| a.max(b))
        .max(1e-300);
    // One envelope scale for the three panels, from 0 to the largest sample.
    let (yticks, ystep) = crate::svg::nice_ticks(0.0, ymax, 4);
    let ytop = yticks.last().copied().unwrap_or(ymax).max(ymax);
    let x_of = |t: f64| left + (t - t0) / (t_end - t0).max(1e-300) * (w - left - right);
    let step = (n / 2000).max(1);
    let colours = [
        crate::svg::palette::BLUE,
        crate::svg::palette::BLUISH_GREEN,
        crate::svg::palette::REDDISH_PURPLE,
    ];
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for c in 0..3 {
        let top = top0 + c as f64 * (ph + gap);
        let y_of = |v: f64| top + ph - (v / ytop).clamp(-0.05, 1.05) * ph;
        let _ = writeln!(
            s,
            r#"<rect x="{left}" y="{top}" width="{}" height="{ph}" fill="none" stroke="black" stroke-width="0.5"/>"#,
            w - left - right
        );
        for &v in &yticks {
            let y = y_of(v);
            let _ = writeln!(
                s,
                "<line x1=\"{}\" y1=\"{y:.1}\" x2=\"{left}\" y2=\"{y:.1}\" stroke=\"black\" stroke-width=\"0.8\"/><text x=\"{}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"end\">{}</text>",
                left - 5.0,
                left - 8.0,
                y + 4.0,
                crate::svg::fmt_tick_label(v, ystep * 10.0)
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" font-size="12">channel {} ({})</text>"#,
            left + 5.0,
            top + 14.0,
            c + 1,
            out.filter.name()
        );
        for (series, colour, width) in [
            (raw[c], crate::svg::palette::LIGHT_GREY, 0.6),
            (&out.channels[c].samples[..], colours[c], 1.2),
        ] {
            let mut pts = String::new();
            for k in (0..series.len()).step_by(step) {
                let _ = write!(
                    pts,
                    "{:.1},{:.1} ",
                    x_of(t0 + k as f64 * dt),
                    y_of(series[k])
                );
            }
            let _ = writeln!(
                s,
                r#"<polyline fill="none" stroke="{colour}" stroke-width="{width}" points="{pts}"/>"#
            );
        }
        let yl = y_of(out.threshold_level);
        let _ = writeln!(
            s,
            r#"<line x1="{left}" y1="{yl:.1}" x2="{}" y2="{yl:.1}" stroke="black" stroke-dasharray="4 3" stroke-width="0.8"/>"#,
            w - right
        );
        // The crossings as found, where the trace meets the threshold (the reported times
        // have the calibration's bias removed), and the true ones.
        for k in [2 * c, 2 * c + 1] {
            let x = x_of(out.measured_times_s[k]);
            let _ = writeln!(
                s,
                r#"<line x1="{x:.1}" y1="{top}" x2="{x:.1}" y2="{}" stroke="{}" stroke-width="1"/>"#,
                top + ph,
                crate::svg::palette::VERMILLION
            );
            if let Some(tt) = true_times {
                let x = x_of(tt[k]);
                let _ = writeln!(
                    s,
                    r#"<line x1="{x:.1}" y1="{top}" x2="{x:.1}" y2="{}" stroke="black" stroke-dasharray="3 3" stroke-width="1"/>"#,
                    top + ph
                );
            }
        }
    }
    let mid = top0 + 1.5 * ph + gap;
    let _ = writeln!(
        s,
        r#"<text x="16" y="{mid}" font-size="12" text-anchor="middle" transform="rotate(-90 16 {mid})">envelope (signal units)</text>"#
    );
    // Time axis under the last panel, and a title saying what is drawn.
    let bottom = top0 + 3.0 * ph + 2.0 * gap;
    let (ticks, _) = crate::svg::nice_ticks(t0, t_end, 10);
    for t in ticks {
        let x = x_of(t);
        let _ = writeln!(
            s,
            r#"<line x1="{x:.1}" y1="{bottom}" x2="{x:.1}" y2="{}" stroke="black" stroke-width="0.8"/><text x="{x:.1}" y="{}" font-size="11" text-anchor="middle">{}</text>"#,
            bottom + 5.0,
            bottom + 17.0,
            crate::svg::fmt_tick_label(t, t_end - t0)
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" font-size="12" text-anchor="middle">time t (s)</text>"#,
        left + (w - left - right) / 2.0,
        bottom + 33.0
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="22" font-size="15" text-anchor="middle" font-weight="bold">Envelope per channel after the {} filter</text>"#,
        w / 2.0,
        out.filter.name()
    );
    let _ = writeln!(
        s,
        r##"<text x="{}" y="42" font-size="12" text-anchor="middle" fill="#444">raw samples (grey), {} filter (colour), threshold (dashed), crossings found (red){}</text>"##,
        w / 2.0,
        out.filter.name(),
        if true_times.is_some() {
            ", true crossings (black, dashed)"
        } else {
            ""
        }
    );
    s.push_str("</svg>\n");
    s
}
