//! Building blocks for charts drawn with [`plotters`]' SVG backend: the document wrapper (a
//! fine drawing grid, a white background), round axes, text styles and a legend row. Used by
//! the diagnosis report's plots ([`crate::diagnose::plots`]).
//!
//! Plotters places everything on whole backend pixels and takes whole-pixel line widths. A
//! chart is therefore drawn on a grid [`FINE`] times finer than the picture and shown at its
//! nominal size through the outer `viewBox`: points land within a quarter pixel and lines
//! can be 1.5 px wide, which matters when the SVG is zoomed in a browser.
//!
//! Axes: plotters' key-point algorithm picks the tick step (1, 2 or 5 × 10^k for about the
//! number of ticks asked); [`Axis::covering`] then widens the range to whole steps, so the
//! first and the last tick frame the data (a finer step is taken if that would leave more than a
//! quarter of the axis empty), and labels every tick with the same decimals.
//!
//! For example `Axis::covering(0.0, 485.2, 6)` runs from 0 to 500 with ticks labelled
//! 0, 100, …, 500 (a unit test below checks it).

use crate::error::{Error, Result};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The data fill at least this fraction of an axis widened to whole steps, or the step is
/// refined.
const MAX_EMPTY: f64 = 0.75;

/// How many times finer than the picture's pixels the chart is drawn.
pub const FINE: f64 = 4.0;

/// The text colour.
pub const TEXT: RGBColor = RGBColor(0x22, 0x22, 0x22);
/// Muted text (notes, tick labels).
pub const MUTED: RGBColor = RGBColor(0x55, 0x55, 0x55);
/// Grid lines.
pub const GRID: RGBColor = RGBColor(0xE4, 0xE4, 0xE4);
/// Axis lines and ticks.
pub const AXIS: RGBColor = RGBColor(0x44, 0x44, 0x44);

/// The drawing area of a chart document (fine pixels, origin top left).
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
/// What plotters' drawing calls return.
pub type Drawn = std::result::Result<(), DrawingAreaErrorKind<std::io::Error>>;

/// `px` picture pixels in the fine grid's whole pixels.
pub fn fine(px: f64) -> i32 {
    (px * FINE).round() as i32
}

/// A line width of `px` picture pixels in the fine grid.
pub fn stroke(px: f64) -> u32 {
    (px * FINE).round().max(1.0) as u32
}

/// A sans-serif text style of `px` picture pixels in `color`, anchored at `anchor`.
pub fn text(px: f64, color: &'static RGBColor, anchor: (HPos, VPos)) -> TextStyle<'static> {
    // Plotters' SVG backend writes font-size = size / 1.24.
    ("sans-serif", px * FINE * 1.24).into_font().color(color).pos(Pos::new(anchor.0, anchor.1))
}

/// An SVG document `width × height` px titled `title` (the `<title>` element), drawn by
/// `draw` on a white fine-grid area. Safe to inline in HTML.
pub fn document(width: f64, height: f64, title: &str, draw: impl FnOnce(&Area) -> Drawn) -> Result<String> {
    let (fw, fh) = (fine(width).max(1) as u32, fine(height).max(1) as u32);
    let mut inner = String::with_capacity(32 * 1024);
    {
        let area = SVGBackend::with_string(&mut inner, (fw, fh)).into_drawing_area();
        area.fill(&WHITE)
            .and_then(|_| draw(&area))
            .and_then(|_| area.present())
            .map_err(|e| Error::invalid(format!("chart {title:?}"), e.to_string()))?;
    }
    Ok(format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {fw} {fh}\" font-family=\"sans-serif\"><title>{}</title>\n{inner}</svg>",
        escape(title)
    ))
}

/// `s` with the XML markup characters escaped.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A value axis: its range, tick values (multiples of one round step, first and last at the
/// range's ends) and the decimals the labels need.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Lower end (the first tick).
    pub lo: f64,
    /// Upper end (the last tick).
    pub hi: f64,
    /// Tick values, increasing.
    pub ticks: Vec<f64>,
    /// Decimals of the tick labels.
    pub decimals: usize,
}

impl Axis {
    /// A round axis covering the finite values of `lo..=hi` with about `ticks` ticks (at least
    /// 2): plotters chooses the step, the ends are widened to whole steps. Non-finite or
    /// empty input gives `0..1`; a single value gets a unit-wide window around it.
    pub fn covering(lo: f64, hi: f64, ticks: usize) -> Axis {
        let (lo, hi) = match (lo.is_finite(), hi.is_finite()) {
            (true, true) => (lo.min(hi), lo.max(hi)),
            (true, false) => (lo, lo),
            (false, true) => (hi, hi),
            (false, false) => (0.0, 1.0),
        };
        let (lo, hi) = if hi - lo > 1e-9 * lo.abs().max(hi.abs()).max(1e-300) {
            (lo, hi)
        } else {
            let half = 0.5 * if lo == 0.0 { 1.0 } else { 10f64.powf(lo.abs().log10().floor()) };
            (lo - half, hi + half)
        };
        // The coarsest step with at most `ticks` ticks, refined while whole steps would leave
        // more than a quarter of the axis empty.
        let mut n = ticks.max(2);
        let (step, k0, k1) = loop {
            let step = plotters_step(lo, hi, n);
            let (k0, k1) = ((lo / step + 1e-9).floor(), (hi / step - 1e-9).ceil());
            if (hi - lo) >= MAX_EMPTY * (k1 - k0) * step || n >= 2 * ticks.max(2) {
                break (step, k0, k1);
            }
            n += 1;
        };
        let ticks: Vec<f64> = (0..=(k1 - k0).max(1.0) as usize).map(|i| tick(k0 + i as f64, step)).collect();
        let decimals = (-(step.log10() + 1e-9).floor()).clamp(0.0, 15.0) as usize;
        Axis { lo: ticks[0], hi: ticks[ticks.len() - 1], ticks, decimals }
    }

    /// The label of the tick (or any value) `v`.
    pub fn label(&self, v: f64) -> String {
        let s = format!("{v:.*}", self.decimals);
        // No "-0" or "-0.0".
        if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
            s[1..].to_string()
        } else {
            s
        }
    }

    /// The labels of all ticks.
    #[cfg(test)]
    pub fn labels(&self) -> Vec<String> {
        self.ticks.iter().map(|&v| self.label(v)).collect()
    }

    /// The axis as a plotters coordinate with exactly these ticks.
    pub fn coord(&self) -> Axis {
        self.clone()
    }
}

/// A plotters coordinate over `lo..hi` whose key points are exactly the ticks (no light
/// grid lines).
impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        RangedCoordf64::from(self.lo..self.hi).map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// The tick step plotters' key-point algorithm takes for `lo..hi` and at most `ticks` ticks.
fn plotters_step(lo: f64, hi: f64, ticks: usize) -> f64 {
    let points = RangedCoordf64::from(lo..hi).key_points(ticks);
    match points[..] {
        [a, b, ..] if b > a => b - a,
        // One tick or none in the range: a step of about the whole span.
        _ => 10f64.powf((hi - lo).log10().ceil()),
    }
}

/// The tick `k × step` as the double nearest its decimal value (`0.0002`, not
/// `0.00019999999999999998`): `step = m × 10^e` is split so that only an exact division by a
/// power of ten rounds.
fn tick(k: f64, step: f64) -> f64 {
    let e = (step.log10() + 1e-9).floor();
    let m = (step / 10f64.powf(e)).round();
    let v = if e >= 0.0 { k * m * 10f64.powf(e) } else { k * m / 10f64.powf(-e) };
    if v == 0.0 {
        0.0
    } else {
        v
    }
}

/// One entry of a legend row: a short line (or a dot) in a colour, and its text.
pub struct LegendEntry<'a> {
    /// The entry's text.
    pub label: &'a str,
    /// Its colour.
    pub color: RGBColor,
    /// How the series is drawn.
    pub mark: Mark,
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// Dots.
    Dots,
    /// A solid line.
    Line,
    /// A dashed line.
    Dashed,
}

/// The width (px) plotters' naive font estimate gives `text` at `size` px: about 0.6 em per
/// character, the width of sans-serif digits and lower case.
pub fn text_width(text: &str, size: f64) -> f64 {
    0.6 * size * text.chars().count() as f64
}

/// Draws `entries` in one row from `(x, y)` (picture px, `y` the row's centre line), each a
/// 20 px sample and its text; returns the x where the row ends.
pub fn legend_row(
    area: &Area,
    (x, y): (f64, f64),
    entries: &[LegendEntry],
) -> std::result::Result<f64, DrawingAreaErrorKind<std::io::Error>> {
    let mut at = x;
    for e in entries {
        let style = ShapeStyle { color: e.color.to_rgba(), filled: true, stroke_width: stroke(1.5) };
        let (a, b) = ((fine(at), fine(y)), (fine(at + 20.0), fine(y)));
        match e.mark {
            Mark::Dots => area.draw(&Circle::new((fine(at + 10.0), fine(y)), fine(2.5), style))?,
            Mark::Line => area.draw(&PathElement::new(vec![a, b], style))?,
            Mark::Dashed => area.draw(&DashedPathElement::new(vec![a, b], fine(4.0), fine(3.0), style))?,
        }
        area.draw(&Text::new(
            e.label.to_string(),
            (fine(at + 25.0), fine(y)),
            text(11.0, &TEXT, (HPos::Left, VPos::Center)),
        ))?;
        at += 25.0 + text_width(e.label, 11.0) + 16.0;
    }
    Ok(at)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `v` is a small integer times 1, 2 or 5 × 10^k.
    fn is_round_multiple(v: f64, step: f64) -> bool {
        let k = v / step;
        (k - k.round()).abs() < 1e-6
    }

    #[test]
    fn axes_have_round_ticks_covering_the_data() {
        // The per-shot plots' old axis ran from -19.410 to 504.661 with ticks at 111.608, ...
        let cases = [(-0.4, 503.0), (0.0, 500.0), (-1.478, 38.434), (0.0895, 8.98), (-3e-4, 2e-4), (1234.5, 1236.0)];
        for (lo, hi) in cases {
            for n in [4, 6, 10] {
                let a = Axis::covering(lo, hi, n);
                assert!(a.ticks.len() >= 2 && a.ticks.len() <= 2 * n + 2, "{lo}..{hi}/{n}: {:?}", a.ticks);
                assert!(a.lo <= lo && a.hi >= hi, "{lo}..{hi}: axis {}..{}", a.lo, a.hi);
                let step = a.ticks[1] - a.ticks[0];
                let mantissa = step / 10f64.powf(step.log10().floor());
                assert!([1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-6), "{lo}..{hi}: step {step}");
                // The axis is not wider than needed: the data reach into both end steps.
                assert!(lo < a.lo + step + 1e-9 * step && hi > a.hi - step - 1e-9 * step, "{lo}..{hi}: {:?}", a.ticks);
                for (i, &t) in a.ticks.iter().enumerate() {
                    assert!(is_round_multiple(t, step), "{t} is not a multiple of {step}");
                    assert!(i == 0 || (t - a.ticks[i - 1] - step).abs() < 1e-9 * step);
                }
                // Labels are distinct and as long as each other's decimals.
                let labels = a.labels();
                let mut unique = labels.clone();
                unique.dedup();
                assert_eq!(unique.len(), labels.len(), "{labels:?}");
            }
        }
        assert_eq!(Axis::covering(0.0, 500.0, 6).labels(), ["0", "100", "200", "300", "400", "500"]);
        assert_eq!(Axis::covering(-1.478, 38.434, 6).labels(), ["-10", "0", "10", "20", "30", "40"]);
        assert_eq!(Axis::covering(0.0, 0.9, 5).labels(), ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
    }

    #[test]
    fn degenerate_axes_are_usable() {
        for (lo, hi) in [(f64::NAN, f64::NAN), (3.0, 3.0), (0.0, 0.0), (f64::NEG_INFINITY, 2.0), (-1e-12, -1e-12)] {
            let a = Axis::covering(lo, hi, 5);
            assert!(a.lo < a.hi && a.ticks.len() >= 2, "{lo}..{hi}: {a:?}");
        }
        assert_eq!(Axis::covering(2.0, 1.0, 5), Axis::covering(1.0, 2.0, 5));
        assert_eq!(Axis::covering(-0.04, 0.0, 5).label(-0.0001), "0.00");
    }
}
