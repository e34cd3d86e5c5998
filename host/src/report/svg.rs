//! Line plots as inline SVG: axes with ticks and units, a legend, mean ± SD bands.

use maud::{html, Markup};
use std::fmt::Write;

pub const COLORS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf",
];

#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// ± this around `y` (an SD band).
    pub band: Option<Vec<f64>>,
    pub color: &'static str,
    pub dashed: bool,
}

impl Series {
    pub fn new(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>, color: &'static str) -> Self {
        Series {
            name: name.into(),
            x,
            y,
            band: None,
            color,
            dashed: false,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Plot {
    pub id: String,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

/// Tick positions covering [lo, hi] at a 1-2-5 step: at most [`MAX_TICKS`], each computed from
/// its index (not by adding steps, which stop moving where the step is below the values'
/// resolution); none where the range is not finite or has no width at the values' resolution.
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = hi - lo;
    if !(lo.is_finite() && hi.is_finite() && span.is_finite()) || span <= resolution(lo, hi) {
        return Vec::new();
    }
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.0)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil();
    let last = (hi / step + 1e-9).floor();
    if !(first.is_finite() && last.is_finite()) || last - first > MAX_TICKS as f64 {
        return Vec::new();
    }
    (0..=(last - first) as usize)
        .map(|k| {
            let t = (first + k as f64) * step;
            if t.abs() < step * 1e-9 {
                0.0
            } else {
                t
            }
        })
        .collect()
}

/// The most ticks an axis gets.
const MAX_TICKS: usize = 12;

/// The smallest width a range [lo, hi] can have that its values can tell apart (with room to
/// spare), and at least 1e-12.
fn resolution(lo: f64, hi: f64) -> f64 {
    (lo.abs().max(hi.abs()) * 1e-9).max(1e-12)
}

/// [lo, hi] widened where it has no width at the values' resolution (a constant series), so the
/// plot has an axis: by `rel` of the range (or of the values' magnitude), at least `abs`.
fn widen(lo: f64, hi: f64, rel: f64, abs: f64) -> (f64, f64) {
    let pad = ((hi - lo) * rel).max(lo.abs().max(hi.abs()) * rel).max(abs);
    if hi - lo <= resolution(lo, hi) {
        (lo - pad, hi + pad)
    } else {
        (
            (lo - (hi - lo) * rel).min(lo),
            (hi + (hi - lo) * rel).max(hi),
        )
    }
}

fn label(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// A coordinate as written in the SVG: one decimal.
fn n1(v: f64) -> String {
    format!("{v:.1}")
}

impl Plot {
    /// The plot as an `<svg>` element, or None when no series has a finite point. Every text
    /// (title, labels, series names) goes in through maud, escaped.
    pub fn svg(&self) -> Option<Markup> {
        let (w, h) = (690.0, 340.0);
        let (ml, mr, mt, mb) = (70.0, 180.0, 30.0, 46.0);
        let (pw, ph) = (w - ml - mr, h - mt - mb);
        let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
        let mut ys = (f64::INFINITY, f64::NEG_INFINITY);
        for s in &self.series {
            for (i, (&x, &y)) in s.x.iter().zip(&s.y).enumerate() {
                if !(x.is_finite() && y.is_finite()) {
                    continue;
                }
                let b = s
                    .band
                    .as_ref()
                    .and_then(|b| b.get(i))
                    .copied()
                    .unwrap_or(0.0);
                let b = if b.is_finite() { b } else { 0.0 };
                xs = (xs.0.min(x), xs.1.max(x));
                ys = (ys.0.min(y - b), ys.1.max(y + b));
            }
        }
        if !xs.0.is_finite() {
            return None;
        }
        if xs.1 - xs.0 <= resolution(xs.0, xs.1) {
            xs = widen(xs.0, xs.1, 0.05, 0.5);
        }
        ys = widen(ys.0, ys.1, 0.05, 1e-6);
        let px = |x: f64| ml + (x - xs.0) / (xs.1 - xs.0) * pw;
        let py = |y: f64| mt + ph - (y - ys.0) / (ys.1 - ys.0) * ph;
        let dash = |s: &Series| s.dashed.then_some("6 4");
        // Each series' line, and its band's outline, as path data (numbers only).
        let paths: Vec<(Option<String>, String)> = self
            .series
            .iter()
            .map(|s| {
                let pts: Vec<(usize, f64, f64)> =
                    s.x.iter()
                        .zip(&s.y)
                        .enumerate()
                        .filter(|(_, (x, y))| x.is_finite() && y.is_finite())
                        .map(|(i, (&x, &y))| (i, x, y))
                        .collect();
                let step = |k: usize| if k == 0 { "M" } else { "L" };
                let band = s.band.as_ref().map(|b| {
                    let half =
                        |i: usize| b.get(i).copied().filter(|v| v.is_finite()).unwrap_or(0.0);
                    let mut d = String::new();
                    for (k, &(i, x, y)) in pts.iter().enumerate() {
                        let _ = write!(d, "{}{:.1},{:.1}", step(k), px(x), py(y + half(i)));
                    }
                    for &(i, x, y) in pts.iter().rev() {
                        let _ = write!(d, "L{:.1},{:.1}", px(x), py(y - half(i)));
                    }
                    d + "Z"
                });
                let mut d = String::new();
                for (k, &(_, x, y)) in pts.iter().enumerate() {
                    let _ = write!(d, "{}{:.1},{:.1}", step(k), px(x), py(y));
                }
                (band, d)
            })
            .collect();
        let clip = format!("{}-clip", self.id);
        let legend_x = ml + pw + 12.0;
        let legend_y = |k: usize| mt + 10.0 + k as f64 * 18.0;
        Some(html! {
            svg.plot id=(self.id) xmlns="http://www.w3.org/2000/svg" viewBox=(format!("0 0 {w} {h}"))
                width=(w) height=(h) role="img" aria-label=(self.title) {
                text x=(ml) y="18" class="title" { (self.title) }
                @for t in ticks(xs.0, xs.1) {
                    line.grid x1=(n1(px(t))) y1=(mt) x2=(n1(px(t))) y2=(n1(mt + ph)) {}
                    text.tick x=(n1(px(t))) y=(n1(mt + ph + 16.0)) text-anchor="middle" { (label(t)) }
                }
                @for t in ticks(ys.0, ys.1) {
                    line.grid x1=(ml) y1=(n1(py(t))) x2=(n1(ml + pw)) y2=(n1(py(t))) {}
                    text.tick x=(n1(ml - 6.0)) y=(n1(py(t) + 4.0)) text-anchor="end" { (label(t)) }
                }
                rect.frame x=(ml) y=(mt) width=(pw) height=(ph) {}
                text.axis x=(n1(ml + pw / 2.0)) y=(n1(h - 8.0)) text-anchor="middle" { (self.x_label) }
                text.axis transform=(format!("translate(16 {:.1}) rotate(-90)", mt + ph / 2.0))
                    text-anchor="middle" { (self.y_label) }
                clipPath id=(clip) { rect x=(ml) y=(mt) width=(pw) height=(ph) {} }
                g clip-path=(format!("url(#{clip})")) {
                    @for (s, (band, d)) in self.series.iter().zip(&paths) {
                        @if let Some(b) = band {
                            path.band d=(b) fill=(s.color) fill-opacity="0.18" stroke="none" {}
                        }
                        path.series d=(d) fill="none" stroke=(s.color) stroke-width="1.8"
                            stroke-dasharray=[dash(s)] { title { (s.name) } }
                    }
                }
                // The legend, right of the plot.
                @for (k, s) in self.series.iter().enumerate() {
                    line x1=(legend_x) y1=(legend_y(k)) x2=(n1(legend_x + 20.0)) y2=(legend_y(k))
                        stroke=(s.color) stroke-width="2.5" stroke-dasharray=[dash(s)] {}
                    text.legend x=(n1(legend_x + 26.0)) y=(n1(legend_y(k) + 4.0)) { (s.name) }
                }
                @if self.series.iter().any(|s| s.band.is_some()) {
                    text.legend x=(n1(legend_x)) y=(n1(legend_y(self.series.len()) + 4.0)) {
                        "bands: ± 1 SD"
                    }
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(ticks(0.0, 100.0), vec![0.0, 20.0, 40.0, 60.0, 80.0, 100.0]);
        let t = ticks(-0.37, 1.21);
        assert!(
            t.first().is_some_and(|&v| v >= -0.37) && t.len() >= 3,
            "{t:?}"
        );
    }

    #[test]
    fn a_constant_series_of_any_magnitude_gets_an_axis_and_ends() {
        for v in [0.0, 1.0, -3e10, 3e10, 1e17, 1e300, -1e308, f64::MAX] {
            let (lo, hi) = widen(v, v, 0.05, 1e-6);
            assert!(lo < hi, "{v}: {lo}..{hi}");
            let t = ticks(lo, hi);
            assert!(t.len() <= MAX_TICKS + 1, "{v}: {} ticks", t.len());
            assert!(t.iter().all(|x| (lo..=hi).contains(x)), "{v}: {t:?}");
        }
        // A range with no width, or not finite, has no ticks; and still ends.
        assert!(ticks(3e10, 3e10).is_empty());
        assert!(ticks(-f64::MAX, f64::MAX).is_empty());
        assert!(ticks(0.0, f64::INFINITY).is_empty());
        assert!(ticks(f64::NAN, 1.0).is_empty());
        // A range that is narrow next to its values gets ticks still.
        let t = ticks(3e10, 3e10 + 100.0);
        assert!(t.len() >= 3, "{t:?}");
    }

    #[test]
    fn a_plot_without_finite_points_is_not_drawn() {
        let mut p = Plot {
            id: "p".into(),
            title: "t".into(),
            x_label: "x (s)".into(),
            y_label: "y (N)".into(),
            series: vec![Series::new(
                "a",
                vec![0.0, 1.0],
                vec![f64::NAN, f64::NAN],
                COLORS[0],
            )],
        };
        assert!(p.svg().is_none());
        p.series[0].y = vec![1.0, 2.0];
        let svg = p.svg().expect("drawn").into_string();
        assert!(
            svg.contains("x (s)") && svg.contains("y (N)") && svg.contains(r#"class="series""#)
        );
        // Every text is escaped: a label cannot open an element or leave its attribute.
        p.title = "<script>alert(1)</script>".into();
        p.id = "a\" onload=\"alert(1)".into();
        p.series[0].name = "</title><script>alert(2)</script>".into();
        let svg = p.svg().expect("drawn").into_string();
        assert!(
            !svg.contains("<script") && !svg.contains("\" onload"),
            "{svg}"
        );
        assert!(svg.contains("&lt;script&gt;alert(1)"), "{svg}");
    }
}
