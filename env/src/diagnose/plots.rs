//! The diagnosis report's charts, drawn with plotters through [`crate::render::chart`]: measured
//! vs model profiles (dots and lines), a parity plot, residual heatmaps over shot × x with a
//! colour bar, and the MSE of the models against the noise floor. Every function returns one
//! self-contained SVG document (white background, no scripts), robust to NaN.
//!
//! Axes are round ([`Axis::covering`]: 1–2–5 steps, the first and the last tick framing the
//! data); legends sit in a row above the plot, so they never cover data.

use crate::error::Result;
use crate::render::chart::{self, document, fine, legend_row, stroke, text, Area, Axis, Drawn, LegendEntry, Mark};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// Measured points.
pub const MEASURED: RGBColor = RGBColor(0x22, 0x22, 0x22);
/// The base model.
pub const BASE: RGBColor = RGBColor(0x99, 0x99, 0x99);
/// The model with the chosen effects.
pub const AFTER: RGBColor = RGBColor(0x00, 0x72, 0xB2);
/// Reference lines (1:1, the noise floor).
pub const REFERENCE: RGBColor = RGBColor(0xCC, 0x33, 0x33);

/// Chart width (px).
const W: f64 = 420.0;
/// Chart height (px).
const H: f64 = 270.0;
/// Plot margins (px): title and legend above, tick labels and axis titles left and below.
const TOP: f64 = 48.0;
const RIGHT: f64 = 16.0;
const X_LABELS: f64 = 36.0;
const Y_LABELS: f64 = 50.0;
/// Ticks asked of an axis.
const TICKS: usize = 6;

/// One series of a [`chart`].
pub struct Series<'a> {
    /// Points `(x, y)`; non-finite ones are skipped (and break a line).
    pub points: &'a [(f64, f64)],
    /// Colour.
    pub color: RGBColor,
    /// Dots or a line.
    pub mark: Mark,
    /// Legend text (empty: left out of the legend).
    pub label: &'a str,
}

/// The texts of a chart.
pub struct Labels<'a> {
    /// Title, written above the plot.
    pub title: &'a str,
    /// The x axis title, with its unit.
    pub x: &'a str,
    /// The y axis title, with its unit.
    pub y: &'a str,
}

fn finite(p: &(f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

/// The extent `(lo, hi)` of the finite `values` (`(NaN, NaN)` if none).
fn extent(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.filter(|v| v.is_finite()).fold((f64::NAN, f64::NAN), |(a, b), v| (a.min(v), b.max(v)))
}

/// Title and legend row of a chart.
fn header(area: &Area, title: &str, legend: &[LegendEntry]) -> Drawn {
    let bold = ("sans-serif", 13.0 * chart::FINE * 1.24, FontStyle::Bold).into_font().color(&chart::TEXT);
    area.draw(&Text::new(title.to_string(), (fine(10.0), fine(17.0)), bold))?;
    legend_row(area, (10.0, 35.0), legend).map(|_| ())
}

/// A cartesian chart over `x` × `y` with grid, ticks and axis titles, in the standard frame.
fn axes<'a, 'b>(
    area: &'a Area<'b>,
    labels: &Labels,
    (x, y): (&Axis, &Axis),
    y_labels_px: f64,
    x_label: &dyn Fn(&f64) -> String,
    y_label: &dyn Fn(&f64) -> String,
) -> std::result::Result<ChartContext<'a, SVGBackend<'b>, Cartesian2d<Axis, Axis>>, DrawingAreaErrorKind<std::io::Error>>
{
    let mut c = ChartBuilder::on(area)
        .margin_top(fine(TOP))
        .margin_right(fine(RIGHT))
        .margin_left(fine(10.0))
        .x_label_area_size(fine(X_LABELS))
        .y_label_area_size(fine(y_labels_px))
        .build_cartesian_2d(x.coord(), y.coord())?;
    let ticks = ("sans-serif", 10.0 * chart::FINE * 1.24).into_font().color(&chart::MUTED);
    let titles = ("sans-serif", 11.0 * chart::FINE * 1.24).into_font().color(&chart::TEXT);
    let mut mesh = c.configure_mesh();
    if !labels.y.is_empty() {
        mesh.y_desc(labels.y);
    }
    mesh.x_label_formatter(x_label)
        .y_label_formatter(y_label)
        .label_style(ticks)
        .axis_desc_style(titles)
        .x_desc(labels.x)
        .bold_line_style(chart::GRID.stroke_width(stroke(1.0)))
        .light_line_style(TRANSPARENT)
        .axis_style(chart::AXIS.stroke_width(stroke(1.0)))
        .set_all_tick_mark_size(fine(4.0))
        .draw()?;
    Ok(c)
}

/// Draws `s` on `c`: dots, or a line broken at non-finite points.
fn draw_series<DB: DrawingBackend, CT: CoordTranslate<From = (f64, f64)>>(
    c: &mut ChartContext<DB, CT>,
    s: &Series,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let style = ShapeStyle { color: s.color.to_rgba(), filled: true, stroke_width: stroke(1.5) };
    match s.mark {
        Mark::Dots => {
            c.draw_series(s.points.iter().filter(|p| finite(p)).map(|&p| Circle::new(p, fine(1.6), style)))?;
        }
        Mark::Line | Mark::Dashed => {
            for run in s.points.split(|p| !finite(p)).filter(|r| r.len() >= 2) {
                if s.mark == Mark::Line {
                    c.draw_series(LineSeries::new(run.iter().copied(), style))?;
                } else {
                    c.draw_series(DashedLineSeries::new(run.iter().copied(), fine(5.0), fine(3.0), style))?;
                }
            }
        }
    }
    Ok(())
}

fn legend<'a>(series: &'a [Series<'a>]) -> Vec<LegendEntry<'a>> {
    series
        .iter()
        .filter(|s| !s.label.is_empty())
        .map(|s| LegendEntry { label: s.label, color: s.color, mark: s.mark })
        .collect()
}

/// A chart of `series` on round axes over their finite points.
pub fn chart(labels: &Labels, series: &[Series]) -> Result<String> {
    let (x0, x1) = extent(series.iter().flat_map(|s| s.points.iter().filter(|p| finite(p)).map(|p| p.0)));
    let (y0, y1) = extent(series.iter().flat_map(|s| s.points.iter().filter(|p| finite(p)).map(|p| p.1)));
    let (x, y) = (Axis::covering(x0, x1, TICKS), Axis::covering(y0, y1, TICKS - 1));
    document(W, H, labels.title, |area| {
        header(area, labels.title, &legend(series))?;
        let mut c = axes(area, labels, (&x, &y), Y_LABELS, &|v| x.label(*v), &|v| y.label(*v))?;
        series.iter().try_for_each(|s| draw_series(&mut c, s))
    })
}

/// A parity plot: `points` (predicted, measured) on one round axis for both, with the 1:1
/// line.
pub fn parity(labels: &Labels, points: &[(f64, f64)], color: RGBColor) -> Result<String> {
    let (lo, hi) = extent(points.iter().filter(|p| finite(p)).flat_map(|p| [p.0, p.1]));
    let a = Axis::covering(lo, hi, TICKS);
    let diagonal = [(a.lo, a.lo), (a.hi, a.hi)];
    let series = [
        Series { points, color, mark: Mark::Dots, label: "shot points" },
        Series { points: &diagonal, color: REFERENCE, mark: Mark::Dashed, label: "1:1" },
    ];
    document(W, H, labels.title, |area| {
        header(area, labels.title, &legend(&series))?;
        let mut c = axes(area, labels, (&a, &a), Y_LABELS, &|v| a.label(*v), &|v| a.label(*v))?;
        series.iter().try_for_each(|s| draw_series(&mut c, s))
    })
}

/// A residual heatmap: one row of binned values per shot.
pub struct Heatmap<'a> {
    /// Title.
    pub title: &'a str,
    /// Per shot (bottom row first), the values (mm) of equal x bins; NaN: no data.
    pub rows: &'a [Vec<f64>],
    /// The x range (mm) the bins cover.
    pub x_mm: (f64, f64),
    /// Values beyond ±`clip_mm` get the end colours.
    pub clip_mm: f64,
}

/// The diverging colour of `v` clipped at ±`clip`: from white at 0 to red at +`clip` and
/// blue at −`clip` (ColorBrewer's RdBu ends); grey for NaN.
fn diverging(v: f64, clip: f64) -> RGBColor {
    if !v.is_finite() {
        return RGBColor(0xD0, 0xD0, 0xD0);
    }
    let t = if clip > 0.0 { (v / clip).clamp(-1.0, 1.0) } else { 0.0 };
    let end: [u8; 3] = if t >= 0.0 { [0xB2, 0x18, 0x2B] } else { [0x21, 0x66, 0xAC] };
    let mix = |e: u8| (255.0 + (e as f64 - 255.0) * t.abs()).round() as u8;
    RGBColor(mix(end[0]), mix(end[1]), mix(end[2]))
}

/// Width (px) of the colour bar's strip, and of its part of the chart.
const BAR_STRIP: f64 = 12.0;
const BAR_PART: f64 = 78.0;

/// A heatmap of shot (y) × x with round axes and a colour bar in mm.
pub fn heatmap(h: &Heatmap) -> Result<String> {
    let shots = h.rows.len().max(1);
    let bins = h.rows.iter().map(Vec::len).max().unwrap_or(1).max(1);
    let x = within(h.x_mm.0, h.x_mm.1, TICKS);
    let y = within(0.5, shots as f64 + 0.5, TICKS - 1);
    let clip = if h.clip_mm.is_finite() && h.clip_mm > 0.0 { h.clip_mm } else { 1.0 };
    let scale = within(-clip, clip, 5);
    let labels = Labels { title: h.title, x: "x (mm)", y: "shot" };
    document(W, H, h.title, |area| {
        header(area, h.title, &[])?;
        let (left, right) = area.split_horizontally(fine(W - BAR_PART));
        let mut c = axes(&left, &labels, (&x, &y), Y_LABELS, &|v| x.label(*v), &|v| y.label(*v))?;
        let dx = (h.x_mm.1 - h.x_mm.0) / bins as f64;
        // A quarter pixel of overlap hides the seams between cells.
        let (w_px, h_px) = c.plotting_area().dim_in_pixel();
        let (ox, oy) =
            (0.25 * chart::FINE * (x.hi - x.lo) / w_px as f64, 0.25 * chart::FINE * (y.hi - y.lo) / h_px as f64);
        let cells = h.rows.iter().enumerate().flat_map(|(i, row)| {
            row.iter().enumerate().map(move |(j, &v)| {
                let (x0, s) = (h.x_mm.0 + j as f64 * dx, (i + 1) as f64);
                Rectangle::new([(x0, s - 0.5 - oy), (x0 + dx + ox, s + 0.5)], diverging(v, clip).filled())
            })
        });
        c.draw_series(cells)?;
        colour_bar(&right, &scale, clip)
    })
}

/// The colour bar of a heatmap: a strip from −`clip` to +`clip` with its axis.
fn colour_bar(area: &Area, scale: &Axis, clip: f64) -> Drawn {
    let mut c = ChartBuilder::on(area)
        .margin_top(fine(TOP))
        .margin_bottom(fine(X_LABELS))
        .margin_right(fine(BAR_PART - BAR_STRIP - 42.0))
        .right_y_label_area_size(fine(42.0))
        .build_cartesian_2d(0.0..1.0, scale.coord())?;
    let ticks = ("sans-serif", 10.0 * chart::FINE * 1.24).into_font().color(&chart::MUTED);
    c.configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .y_label_formatter(&|v| scale.label(*v))
        .label_style(ticks)
        .bold_line_style(TRANSPARENT)
        .light_line_style(TRANSPARENT)
        .axis_style(chart::AXIS.stroke_width(stroke(1.0)))
        .set_all_tick_mark_size(fine(3.0))
        .draw()?;
    const STEPS: usize = 64;
    let step = 2.0 * clip / STEPS as f64;
    c.draw_series((0..STEPS).map(|k| {
        let v0 = -clip + k as f64 * step;
        Rectangle::new([(0.0, v0), (1.0, v0 + 1.02 * step)], diverging(v0 + 0.5 * step, clip).filled())
    }))?;
    let unit = text(10.0, &chart::MUTED, (HPos::Center, VPos::Bottom));
    let (x, y) = (fine(0.5 * BAR_STRIP + 2.0), fine(TOP - 4.0));
    area.draw(&Text::new("mm".to_string(), (x, y), unit))
}

/// An axis exactly over `lo..hi` (heatmap cells fill it) with plotters' round ticks inside.
fn within(lo: f64, hi: f64, ticks: usize) -> Axis {
    let round = Axis::covering(lo, hi, ticks);
    let step = round.ticks.get(1).map_or(1.0, |t| t - round.ticks[0]);
    let inside: Vec<f64> =
        round.ticks.iter().copied().filter(|t| *t >= lo - 1e-9 * step && *t <= hi + 1e-9 * step).collect();
    Axis { lo, hi, ticks: inside, decimals: round.decimals }
}

/// One row of [`errors`].
pub struct Bar {
    /// The row's name.
    pub label: String,
    /// Its value (mm²).
    pub value: f64,
    /// Its colour.
    pub color: RGBColor,
}

/// `v` with three significant digits.
fn sig3(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let decimals = (2.0 - v.abs().log10().floor()).clamp(0.0, 12.0) as usize;
    format!("{v:.decimals$}")
}

/// The log-scale axis (in log10 units) over `lo..hi` (> 0): whole decades, with 2 and 5 in
/// between when it spans one or two decades.
fn decades(lo: f64, hi: f64) -> Axis {
    let (a, b) = (lo.log10().floor(), hi.log10().ceil().max(lo.log10().floor() + 1.0));
    let mut ticks = Vec::new();
    for d in a as i32..=b as i32 {
        ticks.push(d as f64);
        if b - a <= 2.0 && (d as f64) < b {
            ticks.extend([2f64, 5.0].map(|m| d as f64 + m.log10()));
        }
    }
    Axis { lo: a, hi: b, ticks, decimals: 0 }
}

/// A decade tick value `10^t` as text: `0.01`, `0.2`, `5`, `100`.
fn decade_label(t: f64) -> String {
    let v = 10f64.powf(t);
    let decimals = (-(t + 1e-9).floor()).max(0.0) as usize;
    format!("{v:.decimals$}")
}

/// Mean squared errors as dots on a log axis (one row each, first at the top, the value
/// written beside the dot) with the noise floor `floor` (mm²) as a dashed line.
pub fn errors(title: &str, bars: &[Bar], floor: f64) -> Result<String> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    let (lo, hi) = extent(bars.iter().map(|b| b.value).chain([floor]).filter(|&v| positive(v)));
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.01, 1.0) };
    let x = decades(lo, hi);
    let n = bars.len().max(1);
    let y = Axis { lo: -0.6, hi: n as f64 - 0.4, ticks: (0..n).map(|k| k as f64).collect(), decimals: 0 };
    let name = |v: &f64| {
        let k = n as i64 - 1 - v.round() as i64;
        bars.get(k.max(0) as usize).map_or(String::new(), |b| b.label.clone())
    };
    let floor_label = format!("noise floor {} mm\u{B2}", sig3(floor));
    let right_edge = fine(W - RIGHT);
    let mut entries: Vec<LegendEntry> = Vec::new();
    for b in bars {
        if !entries.iter().any(|e| e.color == b.color) {
            let label = if b.color == BASE { "base model" } else { "with effects" };
            entries.push(LegendEntry { label, color: b.color, mark: Mark::Dots });
        }
    }
    entries.push(LegendEntry { label: &floor_label, color: REFERENCE, mark: Mark::Dashed });
    let labels = Labels { title, x: "mean squared error (mm\u{B2}, log scale)", y: "" };
    document(W, H, title, |area| {
        header(area, title, &entries)?;
        let names = bars.iter().map(|b| chart::text_width(&b.label, 10.0)).fold(0.0, f64::max);
        let mut c = axes(area, &labels, (&x, &y), names + 14.0, &|v| decade_label(*v), &name)?;
        if positive(floor) {
            let style = ShapeStyle { color: REFERENCE.to_rgba(), filled: true, stroke_width: stroke(1.5) };
            let line = [(floor.log10(), y.lo), (floor.log10(), y.hi)];
            c.draw_series(DashedLineSeries::new(line, fine(5.0), fine(3.0), style))?;
        }
        for (k, b) in bars.iter().enumerate().filter(|(_, b)| positive(b.value)) {
            let at = (b.value.log10(), (n - 1 - k) as f64);
            c.draw_series([Circle::new(at, fine(4.0), b.color.filled())])?;
            // The value beside the dot, on a pale box (the floor line may pass under it); left
            // of the dot where the right would run out of the plot.
            let label = sig3(b.value);
            let (px, py) = c.backend_coord(&at);
            let box_w = fine(chart::text_width(&label, 10.0) + 4.0);
            let x0 = if px + fine(7.0) + box_w <= right_edge { px + fine(7.0) } else { px - fine(7.0) - box_w };
            let y0 = py - fine(7.0);
            area.draw(&Rectangle::new([(x0, y0), (x0 + box_w, y0 + fine(14.0))], WHITE.mix(0.85).filled()))?;
            let style = text(10.0, &chart::TEXT, (HPos::Left, VPos::Center));
            area.draw(&Text::new(label, (x0 + fine(2.0), py), style))?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The texts of the `<text>` elements of `svg`.
    fn texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| Some(t.split_once('>')?.1.split_once("</text>")?.0.trim().to_string()))
            .collect()
    }

    /// Parses `svg` with usvg and rasterises it with resvg; returns the non-white pixels.
    fn ink(svg: &str) -> usize {
        let tree = resvg::usvg::Tree::from_str(svg, &resvg::usvg::Options::default()).expect("valid SVG");
        let size = tree.size().to_int_size();
        let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).expect("pixmap");
        resvg::render(&tree, resvg::tiny_skia::Transform::default(), &mut pixmap.as_mut());
        pixmap.pixels().iter().filter(|p| p.alpha() > 0 && (p.red(), p.green(), p.blue()) != (255, 255, 255)).count()
    }

    fn numbers(svg: &str) -> Vec<f64> {
        texts(svg).iter().filter_map(|t| t.replace('\u{2212}', "-").parse().ok()).collect()
    }

    #[test]
    fn profile_chart_has_round_ticks_over_the_data() {
        // A shot as the report draws it: x 0–485 mm, heights −1.5–38 mm, with a NaN.
        let measured: Vec<(f64, f64)> =
            (0..=97).map(|i| (5.0 * i as f64, 38.0 * (i as f64 * 0.0324).sin() - 1.5)).collect();
        let mut model = measured.clone();
        model[40].1 = f64::NAN;
        let svg = chart(
            &Labels { title: "shot 1", x: "x (mm)", y: "height (mm)" },
            &[
                Series { points: &measured, color: MEASURED, mark: Mark::Dots, label: "measured" },
                Series { points: &model, color: AFTER, mark: Mark::Line, label: "model" },
            ],
        )
        .unwrap();
        assert!(ink(&svg) > 2000);
        let ticks = numbers(&svg);
        for want in [0.0, 100.0, 200.0, 300.0, 400.0, 500.0, -10.0, 10.0, 40.0] {
            assert!(ticks.contains(&want), "no tick {want} in {ticks:?}");
        }
        assert!(ticks.iter().all(|t| t % 10.0 == 0.0), "unround tick in {ticks:?}");
        assert!(!svg.contains("NaN") && texts(&svg).iter().any(|t| t == "measured"));
    }

    #[test]
    fn heatmap_and_errors_have_axes_and_no_colliding_labels() {
        let rows: Vec<Vec<f64>> = (0..60)
            .map(|s| (0..50).map(|b| if b == 3 { f64::NAN } else { 0.02 * (s + b) as f64 - 1.0 }).collect())
            .collect();
        let svg = heatmap(&Heatmap { title: "residual", rows: &rows, x_mm: (0.0, 487.0), clip_mm: 0.9 }).unwrap();
        assert!(ink(&svg) > 20_000);
        let t = texts(&svg);
        assert!(
            ["shot", "x (mm)", "mm", "0", "400", "20", "60", "0.5"].iter().all(|w| t.iter().any(|x| x == w)),
            "{t:?}"
        );
        let bars: Vec<Bar> = [("base", 8.98), ("after", 0.0912), ("base, held-out", 2.95), ("after, held-out", 0.0906)]
            .iter()
            .map(|&(l, v)| Bar { label: l.into(), value: v, color: if l.starts_with("base") { BASE } else { AFTER } })
            .collect();
        let svg = errors("MSE", &bars, 0.0895).unwrap();
        assert!(ink(&svg) > 2000);
        let t = texts(&svg);
        // Decade ticks, every row named, every value written, the floor named once in the legend.
        for want in ["0.01", "0.1", "1", "10", "after, held-out", "8.98", "0.0912", "noise floor 0.0895 mm\u{B2}"] {
            assert!(t.iter().any(|x| x == want), "no {want:?} in {t:?}");
        }
        assert_eq!(t.iter().filter(|x| x.contains("noise floor")).count(), 1);
    }
}
