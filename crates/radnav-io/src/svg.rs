//! A small, dependency-free SVG plot: axes, "nice" ticks, grid, axis labels with units,
//! title, legend; line and dot series. Points beyond a fixed axis range are drawn as
//! markers on the frame (and counted in the legend) instead of being dropped silently.
//!
//! The output is plain SVG 1.1 text using the generic `sans-serif` family: any browser or
//! viewer renders it without installed fonts.
//!
//! Every figure takes its colours from [`palette`] (Okabe–Ito, readable with the common
//! colour-vision deficiencies), and every point series has its own [`Shape`], so two
//! series differ by shape as well as by colour. Series are drawn in layers whatever their
//! order in [`Plot::series`]: dot clouds first, then lines, then markers, so that sparse
//! series (rare events, Monte Carlo points) are never buried under dense ones; open
//! marker shapes keep a marker visible when another lies on top of it.

use std::fmt::Write as _;

/// The colours of every radnav figure: the Okabe–Ito palette (M. Okabe and K. Ito,
/// "Color Universal Design", 2008), eight colours that stay distinct for readers with
/// protanopia, deuteranopia or tritanopia, and a few neutral greys for reference lines.
pub mod palette {
    /// Black.
    pub const BLACK: &str = "#000000";
    /// Orange.
    pub const ORANGE: &str = "#E69F00";
    /// Sky blue.
    pub const SKY_BLUE: &str = "#56B4E9";
    /// Bluish green.
    pub const BLUISH_GREEN: &str = "#009E73";
    /// Yellow (weak on white: used last).
    pub const YELLOW: &str = "#F0E442";
    /// Blue.
    pub const BLUE: &str = "#0072B2";
    /// Vermillion.
    pub const VERMILLION: &str = "#D55E00";
    /// Reddish purple.
    pub const REDDISH_PURPLE: &str = "#CC79A7";
    /// The eight Okabe–Ito colours.
    pub const OKABE_ITO: [&str; 8] = [
        BLACK,
        ORANGE,
        SKY_BLUE,
        BLUISH_GREEN,
        YELLOW,
        BLUE,
        VERMILLION,
        REDDISH_PURPLE,
    ];
    /// The order in which successive data series take their colours.
    pub const SERIES: [&str; 7] = [
        BLUE,
        VERMILLION,
        BLUISH_GREEN,
        ORANGE,
        REDDISH_PURPLE,
        SKY_BLUE,
        BLACK,
    ];
    /// Dark grey: reference lines (truth, model bounds).
    pub const DARK_GREY: &str = "#333333";
    /// Mid grey: secondary reference lines and upper bounds.
    pub const GREY: &str = "#777777";
    /// Light grey: raw signals behind their filtered versions.
    pub const LIGHT_GREY: &str = "#BBBBBB";
    /// The neutral greys, and the plot's own frame, grid and text colours.
    pub const NEUTRAL: [&str; 8] = [
        DARK_GREY, GREY, LIGHT_GREY, "#FFFFFF", "#E3E3E3", "#999999", "#444444", "#000000",
    ];

    /// True when `c` (a `#RRGGBB` or `#RGB` colour, any case, or a CSS name) is one of
    /// the palette's colours or neutral greys.
    pub fn contains(c: &str) -> bool {
        let c = c.trim().to_ascii_uppercase();
        let full = match c.as_str() {
            "BLACK" => "#000000".to_string(),
            "WHITE" => "#FFFFFF".to_string(),
            _ if c.len() == 4 && c.starts_with('#') => {
                let mut s = String::from("#");
                for ch in c[1..].chars() {
                    s.push(ch);
                    s.push(ch);
                }
                s
            }
            _ => c,
        };
        OKABE_ITO.iter().chain(&NEUTRAL).any(|p| *p == full)
    }

    /// Every colour an SVG text names in a `fill`, `stroke` or `stop-color` attribute
    /// (`none` excluded), for checks that a figure keeps to the palette.
    pub fn colours_in(svg: &str) -> Vec<String> {
        let mut out = Vec::new();
        for attr in ["fill=\"", "stroke=\"", "stop-color=\""] {
            let mut rest = svg;
            while let Some(i) = rest.find(attr) {
                // Skip "stroke-width=" and the like: the attribute must start a word.
                let ok = i == 0
                    || !rest.as_bytes()[i - 1].is_ascii_alphanumeric()
                        && rest.as_bytes()[i - 1] != b'-';
                let tail = &rest[i + attr.len()..];
                let end = tail.find('"').unwrap_or(tail.len());
                let v = &tail[..end];
                if ok && v != "none" && !v.starts_with("url(") && !out.iter().any(|o| o == v) {
                    out.push(v.to_string());
                }
                rest = &tail[end..];
            }
        }
        out
    }
}

/// The glyph of a point series (markers and dots).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A circle.
    Circle,
    /// A square.
    Square,
    /// A triangle pointing up.
    TriangleUp,
    /// A diamond.
    Diamond,
    /// A triangle pointing down.
    TriangleDown,
    /// A diagonal cross.
    Cross,
    /// An upright cross.
    Plus,
}

impl Shape {
    /// The shapes in the order successive point series take them.
    pub const ALL: [Shape; 7] = [
        Shape::Circle,
        Shape::Square,
        Shape::TriangleUp,
        Shape::Diamond,
        Shape::TriangleDown,
        Shape::Cross,
        Shape::Plus,
    ];

    /// The path of this glyph centred on (x, y) with half-size r (SVG path data).
    fn path(self, x: f64, y: f64, r: f64) -> String {
        match self {
            Shape::Circle => format!(
                "M{:.1} {y:.1}a{r:.1} {r:.1} 0 1 0 {:.1} 0a{r:.1} {r:.1} 0 1 0 {:.1} 0z",
                x - r,
                2.0 * r,
                -2.0 * r
            ),
            Shape::Square => {
                let s = 0.85 * r;
                format!(
                    "M{:.1} {:.1}h{:.1}v{:.1}h{:.1}z",
                    x - s,
                    y - s,
                    2.0 * s,
                    2.0 * s,
                    -2.0 * s
                )
            }
            Shape::TriangleUp => format!(
                "M{x:.1} {:.1}L{:.1} {:.1}L{:.1} {:.1}z",
                y - 1.15 * r,
                x + r,
                y + 0.7 * r,
                x - r,
                y + 0.7 * r
            ),
            Shape::TriangleDown => format!(
                "M{x:.1} {:.1}L{:.1} {:.1}L{:.1} {:.1}z",
                y + 1.15 * r,
                x + r,
                y - 0.7 * r,
                x - r,
                y - 0.7 * r
            ),
            Shape::Diamond => format!(
                "M{x:.1} {:.1}L{:.1} {y:.1}L{x:.1} {:.1}L{:.1} {y:.1}z",
                y - 1.2 * r,
                x + r,
                y + 1.2 * r,
                x - r
            ),
            Shape::Cross => {
                let s = 0.8 * r;
                format!(
                    "M{:.1} {:.1}l{:.1} {:.1}M{:.1} {:.1}l{:.1} {:.1}",
                    x - s,
                    y - s,
                    2.0 * s,
                    2.0 * s,
                    x - s,
                    y + s,
                    2.0 * s,
                    -2.0 * s
                )
            }
            Shape::Plus => format!(
                "M{:.1} {y:.1}h{:.1}M{x:.1} {:.1}v{:.1}",
                x - r,
                2.0 * r,
                y - r,
                2.0 * r
            ),
        }
    }

    /// True for the shapes drawn as strokes only (no area to fill).
    fn is_stroke_only(self) -> bool {
        matches!(self, Shape::Cross | Shape::Plus)
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A polyline (NaN breaks the line).
    Line,
    /// Dashed polyline.
    Dashed,
    /// Small dots.
    Dots,
    /// Larger, ringed markers (for rare events such as resolution errors).
    Markers,
}

/// One data series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: Style,
    /// CSS colour (one of [`palette`]).
    pub color: String,
    /// The glyph of a point series; `None` takes the next of [`Shape::ALL`] in the order
    /// of the plot's point series.
    pub shape: Option<Shape>,
}

impl Series {
    /// A series.
    pub fn new(
        label: impl Into<String>,
        points: Vec<(f64, f64)>,
        style: Style,
        color: &str,
    ) -> Self {
        Self {
            label: label.into(),
            points,
            style,
            color: color.to_string(),
            shape: None,
        }
    }

    /// The same series drawn with glyph `shape`.
    pub fn with_shape(mut self, shape: Shape) -> Self {
        self.shape = Some(shape);
        self
    }

    /// True when the series has at least one finite point.
    pub fn has_data(&self) -> bool {
        self.points
            .iter()
            .any(|p| p.0.is_finite() && p.1.is_finite())
    }
}

/// A 2-D plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    /// Title (top).
    pub title: String,
    /// Second title line (smaller), e.g. the scenario.
    pub subtitle: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Fixed x range, or automatic.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range, or automatic.
    pub y_range: Option<(f64, f64)>,
    /// The series, drawn in order.
    pub series: Vec<Series>,
    /// Canvas size, px.
    pub width: f64,
    /// Canvas size, px.
    pub height: f64,
    /// Draw at most this many points per dot series (uniform thinning, stated in the
    /// legend).
    pub max_dots: usize,
}

impl Plot {
    /// An empty plot with labels.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            subtitle: String::new(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_range: None,
            y_range: None,
            series: Vec::new(),
            width: 900.0,
            height: 560.0,
            max_dots: 12_000,
        }
    }

    /// True when no series has a finite point: such a plot says nothing and is not
    /// written (the caller states why instead).
    pub fn is_empty(&self) -> bool {
        !self.series.iter().any(Series::has_data)
    }

    /// The glyph each series is drawn with: its own, or the next unused one of
    /// [`Shape::ALL`] in the order of the point series (lines get `None`).
    pub fn shapes(&self) -> Vec<Option<Shape>> {
        let taken: Vec<Shape> = self.series.iter().filter_map(|s| s.shape).collect();
        let mut free = Shape::ALL
            .iter()
            .copied()
            .filter(|s| !taken.contains(s))
            .cycle();
        self.series
            .iter()
            .map(|s| match s.style {
                Style::Line | Style::Dashed => None,
                Style::Dots | Style::Markers => s.shape.or_else(|| free.next()),
            })
            .collect()
    }
}

/// "Nice" tick positions covering [lo, hi] with about `n` intervals.
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> (Vec<f64>, f64) {
    let span = (hi - lo).abs().max(1e-300);
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() * step;
    let mut t = Vec::new();
    let mut k = 0.0;
    while first + k * step <= hi + step * 1e-9 && t.len() < 100 {
        let v = first + k * step;
        t.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
        k += 1.0;
    }
    (t, step)
}

/// The label of tick `v` on an axis spanning `span` with the ticks of
/// [`nice_ticks`]`(…, 10)` (for hand-drawn figures that reuse the plot's conventions).
pub fn fmt_tick_label(v: f64, span: f64) -> String {
    let (_, step) = nice_ticks(0.0, span.abs(), 10);
    fmt_tick(v, step)
}

/// A tick label with as many decimals as the step needs (2.5 → one, 0.25 → two, 250 → none),
/// so that no two ticks print alike and none is rounded to a neighbour's value.
fn fmt_tick(v: f64, step: f64) -> String {
    let mut dec = 0usize;
    while dec < 12 {
        let scaled = step.abs() * 10f64.powi(dec as i32);
        if (scaled - scaled.round()).abs() <= 1e-6 * scaled.max(1.0) {
            break;
        }
        dec += 1;
    }
    let mut s = format!("{v:.dec$}");
    if dec > 0 {
        s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0".into()
    } else {
        s
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn auto_range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 0.0 {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return (lo - d, hi + d);
    }
    let pad = 0.03 * (hi - lo);
    (lo - pad, hi + pad)
}

impl Plot {
    /// Render to SVG text.
    pub fn to_svg(&self) -> String {
        self.render("plot", None)
    }

    /// Plots stacked top to bottom in one SVG document, as wide as the widest; each
    /// panel is a nested `<svg>` with its own clip path (`plot-0`, `plot-1`, …), so the
    /// ids stay unique in the combined document.
    pub fn stack(plots: &[Plot]) -> String {
        let mut body = String::new();
        let mut y = 0.0;
        let mut width: f64 = 0.0;
        for (k, p) in plots.iter().enumerate() {
            body.push_str(&p.render(&format!("plot-{k}"), Some(y)));
            y += p.rendered_height();
            width = width.max(p.width);
        }
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{y}\" viewBox=\"0 0 {width} {y}\">\n{body}</svg>\n"
        )
    }

    /// Rows of legend entries below the x-axis label.
    fn legend_rows(&self) -> usize {
        let (ml, mr) = (84.0, 24.0);
        let entry_w = |label: &str| 44.0 + label.chars().count() as f64 * 6.4;
        let mut legend_rows = 0usize;
        let mut flow = f64::INFINITY;
        for s in self.series.iter().filter(|s| !s.label.is_empty()) {
            // Room for the notes appended below ("1 in k shown", "off scale").
            let ew = entry_w(&s.label) + 150.0;
            if flow + ew > self.width - ml - mr {
                legend_rows += 1;
                flow = 0.0;
            }
            flow += ew;
        }
        legend_rows
    }

    /// The drawn height: [`Plot::height`] and the legend's rows.
    fn rendered_height(&self) -> f64 {
        self.height + self.legend_rows() as f64 * 18.0
    }

    /// The SVG of the plot with clip path `clip_id`; `at_y`: nested in a stack at that
    /// height. Drawn in stages: the header, the grid and axes, the series (dot clouds,
    /// then lines, then markers), the frame, the legend.
    fn render(&self, clip_id: &str, at_y: Option<f64>) -> String {
        let fr = self.frame();
        let mut o = String::new();
        self.write_header(&mut o, &fr, at_y);
        self.write_axes(&mut o, &fr);
        let Frame { ml, mt, pw, ph, .. } = fr;
        // Data, clipped to the plot area.
        let _ = writeln!(
            o,
            r#"<defs><clipPath id="{clip_id}"><rect x="{ml}" y="{mt}" width="{pw}" height="{ph}"/></clipPath></defs>"#
        );
        let shapes = self.shapes();
        // (layer, svg) per series: 0 dot clouds, 1 lines, 2 markers (drawn in that order).
        let mut layers: Vec<(u8, String)> = Vec::new();
        let mut legend: Vec<(String, &Series, Option<Shape>)> = Vec::new();
        for (s, shape) in self.series.iter().zip(&shapes) {
            let (layer, g, label) = self.series_svg(s, *shape, &fr, clip_id);
            layers.push((layer, g));
            if !s.label.is_empty() {
                legend.push((label, s, *shape));
            }
        }
        for layer in 0..3u8 {
            for (_, g) in layers.iter().filter(|(l, _)| *l == layer) {
                o.push_str(g);
            }
        }
        let _ = writeln!(
            o,
            r#"<rect x="{ml}" y="{mt}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
        );
        Self::write_legend(&mut o, &fr, &legend);
        o.push_str("</svg>\n");
        o
    }

    /// The canvas, the margins and the data ranges.
    fn frame(&self) -> Frame {
        let (w, h) = (self.width, self.height);
        let (ml, mr) = (84.0, 24.0);
        let mt = if self.subtitle.is_empty() { 44.0 } else { 62.0 };
        // The legend sits below the x-axis label, entries flowing left to right.
        let extra = self.legend_rows() as f64 * 18.0;
        let h = h + extra;
        let mb = 60.0 + extra;
        let (pw, ph) = (w - ml - mr, h - mt - mb);
        let (x0, x1) = self.x_range.unwrap_or_else(|| {
            auto_range(
                self.series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.0)),
            )
        });
        let (y0, y1) = self.y_range.unwrap_or_else(|| {
            auto_range(
                self.series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.1)),
            )
        });
        Frame {
            w,
            h,
            ml,
            mr,
            mt,
            pw,
            ph,
            x0,
            x1,
            y0,
            y1,
        }
    }

    /// The `<svg>` element, the background, the title and the subtitle.
    fn write_header(&self, o: &mut String, fr: &Frame, at_y: Option<f64>) {
        let Frame { w, h, .. } = *fr;
        let at = at_y.map_or(String::new(), |y| format!(r#"x="0" y="{y}" "#));
        let _ = writeln!(
            o,
            r#"<svg {at}xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif">"#
        );
        let _ = writeln!(o, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        let _ = writeln!(
            o,
            r#"<text x="{}" y="24" font-size="17" text-anchor="middle" font-weight="bold">{}</text>"#,
            w / 2.0,
            esc(&self.title)
        );
        if !self.subtitle.is_empty() {
            let _ = writeln!(
                o,
                r##"<text x="{}" y="44" font-size="12" text-anchor="middle" fill="#444">{}</text>"##,
                w / 2.0,
                esc(&self.subtitle)
            );
        }
    }

    /// The grid, the ticks and their labels, the zero line and the axis labels.
    fn write_axes(&self, o: &mut String, fr: &Frame) {
        let Frame {
            ml,
            mt,
            pw,
            ph,
            x0,
            x1,
            y0,
            y1,
            ..
        } = *fr;
        let (sx, sy) = (|x| fr.sx(x), |y| fr.sy(y));
        let (xt, xs) = nice_ticks(x0, x1, 8);
        let (yt, ys) = nice_ticks(y0, y1, 7);
        for &t in &xt {
            let x = sx(t);
            let _ = writeln!(
                o,
                "<line x1=\"{x:.2}\" y1=\"{mt}\" x2=\"{x:.2}\" y2=\"{}\" stroke=\"#e3e3e3\"/>\n<line x1=\"{x:.2}\" y1=\"{}\" x2=\"{x:.2}\" y2=\"{}\" stroke=\"black\"/>\n<text x=\"{x:.2}\" y=\"{}\" font-size=\"12\" text-anchor=\"middle\">{}</text>",
                mt + ph,
                mt + ph,
                mt + ph + 5.0,
                mt + ph + 19.0,
                fmt_tick(t, xs)
            );
        }
        for &t in &yt {
            let y = sy(t);
            let _ = writeln!(
                o,
                "<line x1=\"{ml}\" y1=\"{y:.2}\" x2=\"{}\" y2=\"{y:.2}\" stroke=\"#e3e3e3\"/>\n<line x1=\"{}\" y1=\"{y:.2}\" x2=\"{ml}\" y2=\"{y:.2}\" stroke=\"black\"/>\n<text x=\"{}\" y=\"{:.2}\" font-size=\"12\" text-anchor=\"end\">{}</text>",
                ml + pw,
                ml - 5.0,
                ml - 8.0,
                y + 4.0,
                fmt_tick(t, ys)
            );
        }
        if y0 < 0.0 && y1 > 0.0 {
            let y = sy(0.0);
            let _ = writeln!(
                o,
                "<line x1=\"{ml}\" y1=\"{y:.2}\" x2=\"{}\" y2=\"{y:.2}\" stroke=\"#999\"/>",
                ml + pw
            );
        }
        let _ = writeln!(
            o,
            r#"<text x="{}" y="{}" font-size="14" text-anchor="middle">{}</text>"#,
            ml + pw / 2.0,
            mt + ph + 40.0,
            esc(&self.x_label)
        );
        let _ = writeln!(
            o,
            r#"<text x="20" y="{}" font-size="14" text-anchor="middle" transform="rotate(-90 20 {})">{}</text>"#,
            mt + ph / 2.0,
            mt + ph / 2.0,
            esc(&self.y_label)
        );
    }

    /// One series' SVG, its layer (0 dot clouds, 1 lines, 2 markers) and its legend
    /// label (with the notes on thinned and off-scale points).
    fn series_svg(
        &self,
        s: &Series,
        shape: Option<Shape>,
        fr: &Frame,
        clip_id: &str,
    ) -> (u8, String, String) {
        let Frame {
            mt,
            ph,
            x0,
            x1,
            y0,
            y1,
            ..
        } = *fr;
        let (sx, sy) = (|x| fr.sx(x), |y| fr.sy(y));
        let mut g = String::new();
        let inside = |p: &(f64, f64)| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1;
        let finite: Vec<&(f64, f64)> = s
            .points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let off: Vec<&&(f64, f64)> = finite
            .iter()
            .filter(|p| !inside(p) && p.0 >= x0 && p.0 <= x1)
            .collect();
        let mut label = s.label.clone();
        let layer = match s.style {
            Style::Line | Style::Dashed => {
                let dash = if s.style == Style::Dashed {
                    r#" stroke-dasharray="6 4""#
                } else {
                    ""
                };
                let mut d = String::new();
                let mut pen = false;
                for p in &s.points {
                    if p.0.is_finite() && p.1.is_finite() {
                        let _ = write!(
                            d,
                            "{}{:.2} {:.2} ",
                            if pen { "L" } else { "M" },
                            sx(p.0),
                            sy(p.1)
                        );
                        pen = true;
                    } else {
                        pen = false;
                    }
                }
                let _ = writeln!(
                    g,
                    r#"<path clip-path="url(#{clip_id})" d="{d}" fill="none" stroke="{}" stroke-width="1.6"{dash}/>"#,
                    s.color
                );
                1
            }
            Style::Dots | Style::Markers => {
                let shape = shape.unwrap_or(Shape::Circle);
                let pts: Vec<&&(f64, f64)> = finite.iter().filter(|p| inside(p)).collect();
                let stride = if s.style == Style::Dots && pts.len() > self.max_dots {
                    pts.len().div_ceil(self.max_dots)
                } else {
                    1
                };
                if stride > 1 {
                    let _ = write!(label, " (1 in {stride} of {} shown)", pts.len());
                }
                if s.style == Style::Dots {
                    // Small filled glyphs; circles as zero-length strokes with round
                    // caps (compact for large clouds, drawn by every renderer).
                    let mut d = String::new();
                    match shape {
                        Shape::Circle => {
                            for p in pts.iter().step_by(stride) {
                                let _ = write!(d, "M{:.1} {:.1}h0", sx(p.0), sy(p.1));
                            }
                            let _ = writeln!(
                                g,
                                r#"<path d="{d}" stroke="{}" stroke-width="2.8" stroke-linecap="round" fill="none"/>"#,
                                s.color
                            );
                        }
                        _ => {
                            for p in pts.iter().step_by(stride) {
                                d.push_str(&shape.path(sx(p.0), sy(p.1), 2.0));
                            }
                            let fill = if shape.is_stroke_only() {
                                "none"
                            } else {
                                s.color.as_str()
                            };
                            let _ = writeln!(
                                g,
                                r#"<path d="{d}" fill="{fill}" stroke="{}" stroke-width="{}"/>"#,
                                s.color,
                                if shape.is_stroke_only() { 1.2 } else { 0.3 }
                            );
                        }
                    }
                } else {
                    let mut d = String::new();
                    for p in &pts {
                        d.push_str(&shape.path(sx(p.0), sy(p.1), 4.5));
                    }
                    let _ = writeln!(
                        g,
                        r#"<path d="{d}" fill="none" stroke="{}" stroke-width="1.8"/>"#,
                        s.color
                    );
                }
                // Off-scale points: triangles on the frame.
                for p in &off {
                    let (x, up) = (sx(p.0), p.1 > y1);
                    let y = if up { mt + 1.0 } else { mt + ph - 1.0 };
                    let dy = if up { 8.0 } else { -8.0 };
                    let _ = writeln!(
                        g,
                        r#"<path d="M{:.1} {:.1} l-4 {dy} h8 z" fill="{}"/>"#,
                        x, y, s.color
                    );
                }
                if !off.is_empty() {
                    let _ = write!(label, " ({} off scale, ▲▼ on the frame)", off.len());
                }
                if s.style == Style::Dots {
                    0
                } else {
                    2
                }
            }
        };
        (layer, g, label)
    }

    /// The legend below the x-axis label, entries flowing left to right.
    fn write_legend(o: &mut String, fr: &Frame, legend: &[(String, &Series, Option<Shape>)]) {
        let Frame {
            w, ml, mr, mt, ph, ..
        } = *fr;
        let entry_w = |label: &str| 44.0 + label.chars().count() as f64 * 6.4;
        if !legend.is_empty() {
            let (mut flow_x, mut y) = (f64::INFINITY, mt + ph + 44.0);
            for (label, s, shape) in legend {
                let ew = entry_w(label);
                if flow_x + ew > w - mr {
                    flow_x = ml;
                    y += 18.0;
                }
                let lx = flow_x;
                flow_x += ew;
                match s.style {
                    Style::Line | Style::Dashed => {
                        let dash = if s.style == Style::Dashed {
                            r#" stroke-dasharray="6 4""#
                        } else {
                            ""
                        };
                        let _ = writeln!(
                            o,
                            r#"<line x1="{}" y1="{:.1}" x2="{}" y2="{:.1}" stroke="{}" stroke-width="2"{dash}/>"#,
                            lx + 8.0,
                            y - 4.0,
                            lx + 30.0,
                            y - 4.0,
                            s.color
                        );
                    }
                    Style::Dots | Style::Markers => {
                        let shape = shape.unwrap_or(Shape::Circle);
                        let filled = s.style == Style::Dots && !shape.is_stroke_only();
                        let _ = writeln!(
                            o,
                            r#"<path d="{}" fill="{}" stroke="{}" stroke-width="1.6"/>"#,
                            shape.path(lx + 19.0, y - 4.0, if filled { 3.2 } else { 4.5 }),
                            if filled { s.color.as_str() } else { "none" },
                            s.color
                        );
                    }
                }
                let _ = writeln!(
                    o,
                    r#"<text x="{}" y="{:.1}" font-size="12">{}</text>"#,
                    lx + 36.0,
                    y,
                    esc(label)
                );
            }
        }
    }
}

/// A plot's geometry: the canvas size, the margins (left, right, top), the plot area and
/// the data ranges on the axes.
#[derive(Debug, Clone, Copy)]
struct Frame {
    w: f64,
    h: f64,
    ml: f64,
    mr: f64,
    mt: f64,
    pw: f64,
    ph: f64,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Frame {
    /// The canvas x of data x.
    fn sx(&self, x: f64) -> f64 {
        self.ml + (x - self.x0) / (self.x1 - self.x0) * self.pw
    }

    /// The canvas y of data y.
    fn sy(&self, y: f64) -> f64 {
        self.mt + self.ph - (y - self.y0) / (self.y1 - self.y0) * self.ph
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stack_nests_each_panel_with_its_own_clip_path() {
        let mut a = Plot::new("a", "x", "y");
        a.series.push(Series::new(
            "s",
            vec![(0.0, 1.0), (1.0, 2.0)],
            Style::Line,
            palette::BLUE,
        ));
        let b = a.clone();
        let svg = Plot::stack(&[a.clone(), b]);
        assert_eq!(svg.matches("<svg ").count(), 3);
        assert!(svg.contains("id=\"plot-0\"") && svg.contains("id=\"plot-1\""));
        assert!(svg.contains("url(#plot-1)") && !svg.contains("id=\"plot\""));
        let h = a.rendered_height();
        assert!(svg.contains(&format!("<svg x=\"0\" y=\"{h}\" ")), "{svg}");
        assert!(svg.contains(&format!("height=\"{}\"", 2.0 * h)));
    }

    #[test]
    fn ticks_are_nice() {
        let (t, s) = nice_ticks(0.0, 4500.0, 10);
        assert_eq!(s, 500.0);
        assert_eq!(t.first(), Some(&0.0));
        assert_eq!(t.last(), Some(&4500.0));
        let (t, s) = nice_ticks(-0.013, 0.021, 7);
        assert_eq!(s, 0.005);
        assert_eq!(fmt_tick(t[0], s), "-0.01");
        // A step of 2.5 needs one decimal: 2.5 and 7.5 must not print as 2 and 8.
        let (t, s) = nice_ticks(0.0, 13.0, 6);
        assert_eq!(s, 2.5);
        let labels: Vec<String> = t.iter().map(|&v| fmt_tick(v, s)).collect();
        assert_eq!(labels, ["0", "2.5", "5", "7.5", "10", "12.5"]);
        assert_eq!(fmt_tick(-0.0001, 0.25), "0");
        assert_eq!(fmt_tick(1250.0, 250.0), "1250");
    }

    #[test]
    fn svg_has_labels_legend_and_off_scale_markers() {
        let mut p = Plot::new("Range error", "altitude (m)", "error (m)");
        p.y_range = Some((-10.0, 10.0));
        p.series.push(Series::new(
            "error",
            vec![(1.0, 1.0), (2.0, -3.0), (3.0, 50.0)],
            Style::Dots,
            palette::BLUE,
        ));
        p.series.push(Series::new(
            "truth",
            vec![(1.0, 0.0), (3.0, 0.0)],
            Style::Line,
            palette::BLACK,
        ));
        let svg = p.to_svg();
        assert!(svg.starts_with("<svg"));
        assert!(
            svg.contains("altitude (m)")
                && svg.contains("error (m)")
                && svg.contains("Range error")
        );
        assert!(svg.contains("1 off scale"), "{svg}");
        assert!(svg.trim_end().ends_with("</svg>"));
    }

    #[test]
    fn the_palette_is_okabe_ito_and_a_plot_uses_nothing_else() {
        assert_eq!(
            palette::OKABE_ITO,
            [
                "#000000", "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00",
                "#CC79A7"
            ]
        );
        assert!(palette::contains("#d55e00") && palette::contains("#999"));
        // The red and green of the usual default palette are not in it.
        assert!(!palette::contains("#d62728") && !palette::contains("#2ca02c"));
        let mut p = Plot::new("t", "x", "y");
        for (k, c) in palette::SERIES.iter().enumerate() {
            let style = [Style::Dots, Style::Markers, Style::Line][k % 3];
            p.series.push(Series::new(
                format!("s{k}"),
                vec![(k as f64, 1.0), (k as f64 + 0.5, 2.0)],
                style,
                c,
            ));
        }
        let svg = p.to_svg();
        let used = palette::colours_in(&svg);
        assert!(used.len() >= palette::SERIES.len(), "{used:?}");
        for c in &used {
            assert!(palette::contains(c), "{c} is not a palette colour");
        }
        // A colour outside the palette is seen.
        p.series[0].color = "#d62728".into();
        assert!(palette::colours_in(&p.to_svg()).contains(&"#d62728".to_string()));
    }

    #[test]
    fn point_series_differ_by_shape_and_markers_are_drawn_over_dots() {
        let mut p = Plot::new("t", "x", "y");
        let pts = vec![(1.0, 1.0), (2.0, 2.0)];
        p.series.push(Series::new(
            "rare",
            pts.clone(),
            Style::Markers,
            palette::VERMILLION,
        ));
        p.series.push(Series::new(
            "cloud",
            pts.clone(),
            Style::Dots,
            palette::BLUE,
        ));
        p.series.push(Series::new(
            "other",
            pts.clone(),
            Style::Markers,
            palette::BLUISH_GREEN,
        ));
        p.series.push(
            Series::new("fixed", pts, Style::Markers, palette::ORANGE).with_shape(Shape::Circle),
        );
        let shapes = p.shapes();
        // A fixed shape is not handed out again; the others are all different.
        assert_eq!(shapes[3], Some(Shape::Circle));
        let mut seen: Vec<Shape> = shapes.iter().flatten().copied().collect();
        seen.sort_by_key(|s| Shape::ALL.iter().position(|a| a == s));
        seen.dedup();
        assert_eq!(seen.len(), 4, "{shapes:?}");
        let svg = p.to_svg();
        // The markers listed before the dot cloud are drawn after it (on top).
        let at = |c: &str| svg.find(&format!("stroke=\"{c}\"")).unwrap();
        assert!(at(palette::BLUE) < at(palette::VERMILLION), "{svg}");
    }

    #[test]
    fn a_plot_without_finite_points_is_empty() {
        let mut p = Plot::new("t", "x", "y");
        assert!(p.is_empty());
        p.series.push(Series::new(
            "nan",
            vec![(f64::NAN, 1.0)],
            Style::Dots,
            palette::BLUE,
        ));
        p.series
            .push(Series::new("none", vec![], Style::Line, palette::BLACK));
        assert!(p.is_empty());
        p.series[1].points.push((0.0, 0.0));
        assert!(!p.is_empty());
    }
}
