//! A minimal hand-written SVG plot writer (no dependencies): stacked panels of polylines with
//! axes, ticks, tick labels, axis labels, a title and a legend; linear or logarithmic x axis.
//!
//! ```
//! use report::svg::{Axis, Figure, Panel, Series};
//! let mut p = Panel::new("|S|", Axis::log("frequency [Hz]"), Axis::linear("gain [dB]"));
//! p.push(Series::line("S", vec![1.0, 10.0, 100.0], vec![-40.0, -20.0, 3.0]));
//! let svg = Figure::new("Fig. 5 analogue").panel(p).render();
//! assert!(svg.starts_with("<svg") && svg.contains("polyline") && svg.trim_end().ends_with("</svg>"));
//! ```

use std::fmt::Write;

/// Colours cycled through by the series of a panel.
const PALETTE: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
];

const WIDTH: f64 = 760.0;
const PANEL_HEIGHT: f64 = 260.0;
const MARGIN_LEFT: f64 = 70.0;
const MARGIN_RIGHT: f64 = 150.0;
const MARGIN_TOP: f64 = 30.0;
const MARGIN_BOTTOM: f64 = 45.0;
/// Polylines are decimated to at most this many points per series (min/max per bucket keeps
/// the envelope), so a 120 000-sample trace stays a small file.
const MAX_POINTS: usize = 4000;

/// Scale of an axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Base-10 logarithmic (non-positive values are dropped).
    Log,
}

/// One axis: label, scale and optional fixed range.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Axis label (with units).
    pub label: String,
    /// Linear or log.
    pub scale: Scale,
    /// Fixed `(min, max)`; `None` = from the data.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis with range from the data.
    pub fn linear(label: &str) -> Self {
        Self {
            label: label.to_string(),
            scale: Scale::Linear,
            range: None,
        }
    }
    /// A log axis with range from the data.
    pub fn log(label: &str) -> Self {
        Self {
            scale: Scale::Log,
            ..Self::linear(label)
        }
    }
    /// The same axis with a fixed range.
    pub fn range(mut self, min: f64, max: f64) -> Self {
        self.range = Some((min, max));
        self
    }
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Polyline.
    Line,
    /// Dashed polyline.
    Dashed,
    /// Markers (small circles) only.
    Markers,
}

/// One data series.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// x values.
    pub x: Vec<f64>,
    /// y values (same length as `x`).
    pub y: Vec<f64>,
    /// Drawing style.
    pub style: Style,
}

impl Series {
    /// A solid line.
    pub fn line(label: &str, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            label: label.to_string(),
            x,
            y,
            style: Style::Line,
        }
    }
    /// A dashed line.
    pub fn dashed(label: &str, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            style: Style::Dashed,
            ..Self::line(label, x, y)
        }
    }
    /// Markers only.
    pub fn markers(label: &str, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            style: Style::Markers,
            ..Self::line(label, x, y)
        }
    }
}

/// One plot panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// x axis.
    pub x: Axis,
    /// y axis.
    pub y: Axis,
    /// Data.
    pub series: Vec<Series>,
    /// Horizontal reference lines `(y, label)` drawn dotted (e.g. a 0.3 µm criterion).
    pub hlines: Vec<(f64, String)>,
}

impl Panel {
    /// An empty panel.
    pub fn new(title: &str, x: Axis, y: Axis) -> Self {
        Self {
            title: title.to_string(),
            x,
            y,
            series: Vec::new(),
            hlines: Vec::new(),
        }
    }
    /// Adds a series.
    pub fn push(&mut self, s: Series) {
        self.series.push(s);
    }
    /// Adds a series (builder form).
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
    /// Adds a dotted horizontal reference line.
    pub fn hline(mut self, y: f64, label: &str) -> Self {
        self.hlines.push((y, label.to_string()));
        self
    }
}

/// A figure: a title and panels stacked vertically.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Figure {
    /// Figure title.
    pub title: String,
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// "Nice" linear ticks covering `[lo, hi]` (about 6).
fn linear_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = hi - lo;
    if span.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || !span.is_finite() {
        return vec![lo];
    }
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

fn fmt_tick(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        format!("{v:.0e}")
    } else if (v - v.round()).abs() < 1e-9 * a.max(1.0) {
        format!("{}", v.round() as i64)
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Min/max-per-bucket decimation to at most `MAX_POINTS` points (keeps the envelope).
fn decimate(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= MAX_POINTS {
        return x.iter().zip(y).map(|(a, b)| (*a, *b)).collect();
    }
    let buckets = MAX_POINTS / 2;
    let mut out = Vec::with_capacity(MAX_POINTS);
    for b in 0..buckets {
        let (s, e) = (b * n / buckets, ((b + 1) * n / buckets).min(n));
        if s >= e {
            continue;
        }
        let (mut imin, mut imax) = (s, s);
        for i in s..e {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (i1, i2) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((x[i1], y[i1]));
        if i2 != i1 {
            out.push((x[i2], y[i2]));
        }
    }
    out
}

impl Figure {
    /// An empty figure.
    pub fn new(title: &str) -> Self {
        Self {
            title: title.to_string(),
            panels: Vec::new(),
        }
    }

    /// Adds a panel (builder form).
    pub fn panel(mut self, p: Panel) -> Self {
        self.panels.push(p);
        self
    }

    /// The SVG document.
    pub fn render(&self) -> String {
        let height = 30.0 + PANEL_HEIGHT * self.panels.len().max(1) as f64;
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height}" viewBox="0 0 {WIDTH} {height}" font-family="sans-serif" font-size="11">"#
        );
        let _ = writeln!(
            s,
            r#"<rect x="0" y="0" width="{WIDTH}" height="{height}" fill="white"/>"#
        );
        let _ = writeln!(
            s,
            r#"<text x="{}" y="18" text-anchor="middle" font-size="14" font-weight="bold">{}</text>"#,
            WIDTH / 2.0,
            esc(&self.title)
        );
        for (i, p) in self.panels.iter().enumerate() {
            render_panel(&mut s, p, 30.0 + PANEL_HEIGHT * i as f64);
        }
        s.push_str("</svg>\n");
        s
    }
}

fn render_panel(s: &mut String, p: &Panel, top: f64) {
    let (x0, x1) = (MARGIN_LEFT, WIDTH - MARGIN_RIGHT);
    let (y0, y1) = (top + MARGIN_TOP, top + PANEL_HEIGHT - MARGIN_BOTTOM);
    let tx = |v: f64, a: &Axis| -> Option<f64> {
        match a.scale {
            Scale::Linear => v.is_finite().then_some(v),
            Scale::Log => (v > 0.0 && v.is_finite()).then(|| v.log10()),
        }
    };
    // data ranges in transformed coordinates
    let range = |a: &Axis, pick: &dyn Fn(&Series) -> &Vec<f64>, extra: &[f64]| -> (f64, f64) {
        if let Some((lo, hi)) = a.range {
            if let (Some(l), Some(h)) = (tx(lo, a), tx(hi, a)) {
                return (l, h);
            }
        }
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for v in p
            .series
            .iter()
            .flat_map(|se| pick(se).iter())
            .chain(extra.iter())
            .filter_map(|&v| tx(v, a))
        {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if !lo.is_finite() {
            return (0.0, 1.0);
        }
        if hi - lo < 1e-12 {
            return (lo - 1.0, hi + 1.0);
        }
        if a.scale == Scale::Linear {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        } else {
            (lo, hi)
        }
    };
    let hl: Vec<f64> = p.hlines.iter().map(|h| h.0).collect();
    let (xl, xh) = range(&p.x, &|se: &Series| &se.x, &[]);
    let (yl, yh) = range(&p.y, &|se: &Series| &se.y, &hl);
    let px = |v: f64| x0 + (v - xl) / (xh - xl) * (x1 - x0);
    let py = |v: f64| y1 - (v - yl) / (yh - yl) * (y1 - y0);
    let clip_y = |v: f64| v.clamp(yl - 0.02 * (yh - yl), yh + 0.02 * (yh - yl));

    let _ = writeln!(
        s,
        r##"<text x="{}" y="{}" text-anchor="middle" font-size="12">{}</text>"##,
        (x0 + x1) / 2.0,
        top + 18.0,
        esc(&p.title)
    );
    let _ = writeln!(
        s,
        r##"<rect x="{x0}" y="{y0}" width="{}" height="{}" fill="none" stroke="black"/>"##,
        x1 - x0,
        y1 - y0
    );
    // x ticks
    let xticks: Vec<(f64, String)> = match p.x.scale {
        Scale::Linear => linear_ticks(xl, xh)
            .into_iter()
            .map(|v| (v, fmt_tick(v)))
            .collect(),
        Scale::Log => {
            let mut t = Vec::new();
            for dec in (xl.floor() as i32)..=(xh.ceil() as i32) {
                for m in 1..10 {
                    let v = (m as f64).log10() + dec as f64;
                    if v >= xl - 1e-9 && v <= xh + 1e-9 {
                        let label = if m == 1 {
                            fmt_tick(10f64.powi(dec))
                        } else {
                            String::new()
                        };
                        t.push((v, label));
                    }
                }
            }
            t
        }
    };
    for (v, label) in &xticks {
        let x = px(*v);
        let major = !label.is_empty();
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{y0}" x2="{x:.1}" y2="{y1}" stroke="{}" stroke-width="0.5"/>"##,
            if major { "#cccccc" } else { "#eeeeee" }
        );
        if major {
            let _ = writeln!(
                s,
                r##"<text x="{x:.1}" y="{}" text-anchor="middle">{}</text>"##,
                y1 + 14.0,
                esc(label)
            );
        }
    }
    let ylin = |v: f64| v; // y is linear or log; ticks in transformed units
    let yticks: Vec<(f64, String)> = match p.y.scale {
        Scale::Linear => linear_ticks(yl, yh)
            .into_iter()
            .map(|v| (ylin(v), fmt_tick(v)))
            .collect(),
        Scale::Log => ((yl.floor() as i32)..=(yh.ceil() as i32))
            .map(|d| d as f64)
            .filter(|v| *v >= yl - 1e-9 && *v <= yh + 1e-9)
            .map(|v| (v, fmt_tick(10f64.powf(v))))
            .collect(),
    };
    for (v, label) in &yticks {
        let y = py(*v);
        let _ = writeln!(
            s,
            r##"<line x1="{x0}" y1="{y:.1}" x2="{x1}" y2="{y:.1}" stroke="#cccccc" stroke-width="0.5"/>"##
        );
        let _ = writeln!(
            s,
            r##"<text x="{}" y="{:.1}" text-anchor="end">{}</text>"##,
            x0 - 4.0,
            y + 4.0,
            esc(label)
        );
    }
    let _ = writeln!(
        s,
        r##"<text x="{}" y="{}" text-anchor="middle">{}</text>"##,
        (x0 + x1) / 2.0,
        y1 + 30.0,
        esc(&p.x.label)
    );
    let _ = writeln!(
        s,
        r##"<text x="{}" y="{}" text-anchor="middle" transform="rotate(-90 {} {})">{}</text>"##,
        x0 - 48.0,
        (y0 + y1) / 2.0,
        x0 - 48.0,
        (y0 + y1) / 2.0,
        esc(&p.y.label)
    );
    for (v, label) in &p.hlines {
        if let Some(t) = tx(*v, &p.y) {
            let y = py(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x0}" y1="{y:.1}" x2="{x1}" y2="{y:.1}" stroke="black" stroke-dasharray="2,3"/>"##
            );
            let _ = writeln!(
                s,
                r##"<text x="{}" y="{:.1}" font-size="9">{}</text>"##,
                x0 + 4.0,
                y - 3.0,
                esc(label)
            );
        }
    }
    for (i, se) in p.series.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let pts: Vec<(f64, f64)> = decimate(&se.x, &se.y)
            .into_iter()
            .filter_map(|(x, y)| Some((tx(x, &p.x)?, tx(y, &p.y)?)))
            .filter(|(x, _)| *x >= xl - 1e-9 && *x <= xh + 1e-9)
            .map(|(x, y)| (px(x), py(clip_y(y))))
            .collect();
        match se.style {
            Style::Markers => {
                for (x, y) in &pts {
                    let _ = writeln!(
                        s,
                        r##"<circle cx="{x:.1}" cy="{y:.1}" r="2.5" fill="{color}"/>"##
                    );
                }
            }
            Style::Line | Style::Dashed => {
                let mut d = String::new();
                for (x, y) in &pts {
                    let _ = write!(d, "{x:.1},{y:.1} ");
                }
                let dash = if se.style == Style::Dashed {
                    r#" stroke-dasharray="6,3""#
                } else {
                    ""
                };
                let _ = writeln!(
                    s,
                    r##"<polyline fill="none" stroke="{color}" stroke-width="1.2"{dash} points="{}"/>"##,
                    d.trim_end()
                );
            }
        }
        let ly = y0 + 12.0 + 14.0 * i as f64;
        let _ = writeln!(
            s,
            r##"<line x1="{}" y1="{ly}" x2="{}" y2="{ly}" stroke="{color}" stroke-width="2"/>"##,
            x1 + 8.0,
            x1 + 24.0
        );
        let _ = writeln!(
            s,
            r##"<text x="{}" y="{}">{}</text>"##,
            x1 + 28.0,
            ly + 4.0,
            esc(&se.label)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice_and_cover_the_range() {
        assert_eq!(
            linear_ticks(0.0, 60.0),
            vec![0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
        );
        assert_eq!(fmt_tick(0.25), "0.25");
        assert_eq!(fmt_tick(1000.0), "1000");
    }

    #[test]
    fn long_series_are_decimated_and_escaped() {
        let x: Vec<f64> = (0..100_000).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|v| (v * 0.01).sin()).collect();
        let svg = Figure::new("a < b & c")
            .panel(
                Panel::new("p", Axis::linear("t [s]"), Axis::linear("e [µm]"))
                    .with(Series::line("e", x, y)),
            )
            .render();
        assert!(svg.contains("a &lt; b &amp; c"));
        assert!(svg.len() < 200_000, "{}", svg.len());
    }
}
