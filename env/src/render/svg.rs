//! The SVG writer: a [`Scene`] drawn as a side profile, to scale horizontally (x in cm) with
//! the height axis (mm) stretched by a stated factor, because heights (0–2 cm) are tiny next
//! to lengths (0.5–2 m).
//!
//! The output is one self-contained SVG 1.1 document (white background, generic
//! `sans-serif` font, pure ASCII with other text as character references, no external
//! resources), usable as a file or inlined in an HTML page. [`render_svg`] never fails:
//! unusable points are skipped ([`super::scene::MAX_COORD_M`]), degenerate ranges are
//! widened, and options out of range fall back as documented on [`SvgOptions`]; call
//! [`SvgOptions::validate`] first to report bad options to a user instead.
//!
//! Why this writer is hand-written when the report's charts use plotters
//! ([`super::chart`]): this picture is a to-scale drawing, not a chart. Its y window follows
//! from the plot's pixel size and a stated round stretch factor, so the axes cannot widen to
//! round ends; its roof regions and far-away points are clipped exactly to the plot
//! ([`super::clip`], plus an SVG `clipPath`), which plotters does not do; coordinates keep
//! sub-pixel precision where plotters rounds to whole pixels; and marker labels and a
//! multi-row legend are placed around the data. The tick step is the same 1–2–5 rule, grown
//! until the labels fit the fixed window.
//!
//! ```
//! use inchworm::render::{scene::Scene, svg::{render_svg, SvgOptions}};
//! let scene = Scene::new("arch").with_curve("profile", (0..=20).map(|i| (i as f64 * 0.025, 0.001 * i as f64)));
//! let svg = render_svg(&scene, &SvgOptions::default());
//! assert!(svg.starts_with("<svg") && svg.contains("stretched &#215;"));
//! ```

use super::clip::{clip_polygon, clip_polyline, Rect, P};
use super::scene::{proper_range, runs, usable, usable_point, Curve, Scene, DEFAULT_CURVE_WIDTH_PX};
use crate::error::{Error, Result};
use markup::{esc, fit_text, text_w, Svg, N};
use std::fmt::Write as _;
use ticks::{axis_ticks, factor_label, nice_factor, widest, Ticks};

pub use ticks::nice_step;

mod markup;
mod ticks;

/// Default curve colours, in order: the Okabe–Ito colour-blind-friendly palette (its orange
/// is kept for the safety line and its yellow is too pale on white).
pub const PALETTE: [&str; 6] = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#56B4E9", "#000000"];

const SAFETY: &str = "#E69F00";
const ROOF_FILL: &str = "#4B5563";
const ROOF_EDGE: &str = "#1F2937";
const GROUND_FILL: &str = "#EAE3D2";
const GROUND_EDGE: &str = "#8A7A55";
const GRID: &str = "#E8E8E8";
const AXIS: &str = "#444444";
const TEXT: &str = "#222222";
const MUTED: &str = "#555555";

/// Accepted picture widths (px); others are clamped.
pub const WIDTH_LIMITS_PX: (u32, u32) = (320, 20_000);
/// Accepted picture heights (px); others are clamped.
pub const HEIGHT_LIMITS_PX: (u32, u32) = (200, 20_000);
/// Accepted height stretch factors; others are clamped.
pub const STRETCH_LIMITS: (f64, f64) = (1e-4, 1e6);

const PAD: f64 = 16.0;
const MIN_PLOT_H: f64 = 120.0;
/// Vertical offset from the plot's bottom edge to the first legend row's centre line.
const LEGEND_OFFSET: f64 = 58.0;

/// Size and height stretch of the picture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SvgOptions {
    /// Picture width (px), clamped to [`WIDTH_LIMITS_PX`].
    pub width_px: u32,
    /// Picture height (px), clamped to [`HEIGHT_LIMITS_PX`]; it grows when many notes or
    /// legend rows would leave the plot less than 120 px.
    pub height_px: u32,
    /// Vertical exaggeration: one metre of height is drawn this many times longer than one
    /// metre of x. `None` chooses a round factor (1, 1.2, 1.5, 2, 2.5, 3 … 9 × 10^k) so the
    /// content fills the plot; a non-finite or non-positive value also means `None`, others
    /// are clamped to [`STRETCH_LIMITS`]. The factor used is printed on the picture.
    pub y_stretch: Option<f64>,
}

impl Default for SvgOptions {
    fn default() -> SvgOptions {
        SvgOptions { width_px: 1000, height_px: 360, y_stretch: None }
    }
}

impl SvgOptions {
    /// Checks the options, naming the bad one; [`render_svg`] accepts anything and falls back.
    pub fn validate(&self) -> Result<()> {
        let sizes = [("SVG width", self.width_px, WIDTH_LIMITS_PX), ("SVG height", self.height_px, HEIGHT_LIMITS_PX)];
        for (what, v, (lo, hi)) in sizes {
            if !(lo..=hi).contains(&v) {
                return Err(Error::invalid(what, format!("{v} px is outside {lo}..={hi} px")));
            }
        }
        match self.y_stretch {
            Some(s) if !(STRETCH_LIMITS.0..=STRETCH_LIMITS.1).contains(&s) => Err(Error::invalid(
                "height stretch",
                format!("{s} is not a factor in {}..={}", STRETCH_LIMITS.0, STRETCH_LIMITS.1),
            )),
            _ => Ok(()),
        }
    }
}

/// Draws `scene` as an SVG document (see the module documentation).
pub fn render_svg(scene: &Scene, options: &SvgOptions) -> String {
    let layout = Layout::new(scene, options);
    let mut svg = Svg(String::with_capacity(16 * 1024));
    layout.write(scene, &mut svg);
    svg.0
}

fn clampf(v: f64, lo: f64, hi: f64) -> f64 {
    v.max(lo).min(hi)
}

/// The plot rectangle (px) and the world window (m) it shows.
#[derive(Clone, Copy, Debug)]
struct Frame {
    left: f64,
    top: f64,
    w: f64,
    h: f64,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Frame {
    fn px(&self, x: f64) -> f64 {
        self.left + (x - self.x0) / (self.x1 - self.x0) * self.w
    }
    fn py(&self, y: f64) -> f64 {
        self.top + self.h - (y - self.y0) / (self.y1 - self.y0) * self.h
    }
    fn map(&self, p: &P) -> P {
        (self.px(p.0), self.py(p.1))
    }
    fn rect(&self, grow: f64) -> Rect {
        Rect { x0: self.left - grow, y0: self.top - grow, x1: self.left + self.w + grow, y1: self.top + self.h + grow }
    }
}

/// What a legend entry stands for.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Entry {
    Curve(usize),
    Roof,
    Safety,
}

/// Where everything goes.
struct Layout {
    width: f64,
    height: f64,
    frame: Frame,
    stretch: f64,
    x_ticks: Ticks,
    y_ticks: Ticks,
    colors: Vec<String>,
    title: String,
    notes: Vec<String>,
    /// Legend entries with their label, left x and row.
    legend: Vec<(Entry, String, f64, usize)>,
}

impl Layout {
    fn new(scene: &Scene, options: &SvgOptions) -> Layout {
        let width = options.width_px.clamp(WIDTH_LIMITS_PX.0, WIDTH_LIMITS_PX.1) as f64;
        let height_req = options.height_px.clamp(HEIGHT_LIMITS_PX.0, HEIGHT_LIMITS_PX.1) as f64;
        let stretch_req = options.y_stretch.filter(|s| s.is_finite() && *s > 0.0);
        let stretch_req = stretch_req.map(|s| clampf(s, STRETCH_LIMITS.0, STRETCH_LIMITS.1));
        let room = width - 2.0 * PAD;
        let title = fit_text(&scene.title, room, 16.0 * 1.08);
        let notes: Vec<String> = scene.notes.iter().map(|n| fit_text(n, room, 12.0)).collect();
        let top = 24.0 + 18.0 * notes.len() as f64 + 16.0;

        let mut next = 0;
        let mut colors = Vec::with_capacity(scene.curves.len());
        for c in &scene.curves {
            let color = c.color.as_deref().map(str::trim).filter(|s| !s.is_empty()).map(str::to_string);
            colors.push(color.unwrap_or_else(|| {
                next += 1;
                PALETTE[(next - 1) % PALETTE.len()].to_string()
            }));
        }
        let labelled = scene.curves.iter().enumerate().filter(|(_, c)| !c.label.trim().is_empty());
        let mut entries: Vec<(Entry, &str)> = labelled.map(|(i, c)| (Entry::Curve(i), c.label.as_str())).collect();
        let drawable = |line: &Option<Vec<P>>| line.as_deref().is_some_and(|l| runs(l).any(|r| r.len() >= 2));
        if drawable(&scene.roof) {
            entries.push((Entry::Roof, "roof"));
        }
        if drawable(&scene.safety_line) {
            entries.push((Entry::Safety, "safety line (roof \u{2212} margin)"));
        }
        let mut legend = Vec::with_capacity(entries.len());
        let (mut x, mut row) = (PAD, 0);
        for (entry, label) in entries {
            let label = fit_text(label, (room - 30.0).min(12.0 * 0.56 * 48.0), 12.0);
            let w = 30.0 + text_w(&label, 12.0);
            if x > PAD && x + w > width - PAD {
                (x, row) = (PAD, row + 1);
            }
            legend.push((entry, label, x, row));
            x += w + 24.0;
        }
        let rows = legend.last().map_or(0, |l| l.3 + 1);
        let bottom = if rows > 0 { LEGEND_OFFSET + 18.0 * rows as f64 - 2.0 } else { 50.0 };
        let plot_h = (height_req - top - bottom).max(MIN_PLOT_H).round();
        let height = top + plot_h + bottom;

        let (x0, x1) = scene.view_x();
        let (lo, hi, margin) = scene.view_y(x0, x1);
        let (c0, c1) = (lo - margin, hi + margin);
        let pass = |left: f64, right: f64| {
            let w = (width - left - right).max(60.0);
            let xscale = w / (x1 - x0);
            let fit = clampf(nice_factor(plot_h / (c1 - c0) / xscale), STRETCH_LIMITS.0, STRETCH_LIMITS.1);
            let mut stretch = stretch_req.unwrap_or(fit);
            let mid = 0.5 * (c0 + c1);
            let mut half = 0.5 * plot_h / (stretch * xscale);
            if !proper_range(mid - half, mid + half) {
                half = (mid.abs() * 1e-6).max(1e-6);
                stretch = 0.5 * plot_h / half / xscale;
            }
            // A fixed stretch too large to show everything keeps the ground (the bottom) in view.
            let mid = if half < 0.5 * (c1 - c0) { lo - margin.min(0.3 * half) + half } else { mid };
            let frame = Frame { left, top, w, h: plot_h, x0, x1, y0: mid - half, y1: mid + half };
            let x_ticks = axis_ticks(x0 * 100.0, x1 * 100.0, w, 90.0, |l| widest(l, 12.0) + 16.0);
            let y_ticks = axis_ticks(frame.y0 * 1000.0, frame.y1 * 1000.0, plot_h, 45.0, |_| 18.0);
            let want_left = (36.0 + widest(&y_ticks.labels, 12.0)).max(48.0).min(width / 3.0).round();
            let want_right = (widest(&x_ticks.labels, 12.0) / 2.0 + 8.0).max(24.0).min(width / 4.0).round();
            (frame, stretch, x_ticks, y_ticks, (want_left, want_right))
        };
        let mut margins = (60.0, 24.0);
        let mut result = pass(margins.0, margins.1);
        for _ in 0..2 {
            if result.4 == margins {
                break;
            }
            margins = result.4;
            result = pass(margins.0, margins.1);
        }
        let (frame, stretch, x_ticks, y_ticks, _) = result;
        Layout { width, height, frame, stretch, x_ticks, y_ticks, colors, title, notes, legend }
    }

    fn write(&self, scene: &Scene, svg: &mut Svg) {
        let (w, h, f) = (self.width, self.height, &self.frame);
        let (wn, hn) = (N(w), N(h));
        let _ = writeln!(
            svg.0,
            r#"<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{wn}" height="{hn}" viewBox="0 0 {wn} {hn}" font-family="sans-serif">"#
        );
        svg.raw(&format!("<title>{}</title>", esc(&scene.title)));
        // Equal ids mean equal rectangles, so several pictures can share one HTML page.
        let id = format!("iw-plot-{}-{}-{}-{}", N(f.left), N(f.top), N(f.w), N(f.h)).replace('.', "_");
        svg.raw(&format!(r#"<defs><clipPath id="{id}">"#));
        svg.rect(f.left, f.top, f.w, f.h, "");
        svg.raw("</clipPath></defs>");
        svg.rect(0.0, 0.0, w, h, r##"fill="#FFFFFF""##);
        svg.raw(&format!(r#"<g stroke="{GRID}" stroke-width="1">"#));
        for &v in &self.x_ticks.values {
            svg.seg((f.px(v / 100.0), f.top), (f.px(v / 100.0), f.top + f.h), "");
        }
        for &v in &self.y_ticks.values {
            svg.seg((f.left, f.py(v / 1000.0)), (f.left + f.w, f.py(v / 1000.0)), "");
        }
        svg.raw("</g>");
        svg.raw(&format!(r#"<g clip-path="url(#{id})">"#));
        self.write_world(scene, svg);
        svg.raw("</g>");
        self.write_markers(scene, svg);
        self.write_axes(svg);
        self.write_header(svg);
        self.write_legend(scene, svg);
        svg.raw("</svg>");
    }

    /// Ground, shaded areas, roof, safety line and curves, all clipped to the plot.
    fn write_world(&self, scene: &Scene, svg: &mut Svg) {
        let f = &self.frame;
        let clip = f.rect(3.0);
        let map_run = |run: &[P]| -> Vec<P> { run.iter().map(|p| f.map(p)).collect() };
        let ground = usable(scene.ground_y).then(|| clampf(f.py(scene.ground_y), clip.y0, clip.y1));
        if let Some(gy) = ground {
            svg.rect(f.left, gy, f.w, clip.y1 - gy, &format!(r#"fill="{GROUND_FILL}""#));
            let edge = format!(r#"stroke="{GROUND_EDGE}" stroke-width="1.5""#);
            polyline(svg, &[(clip.x0, gy), (clip.x1, gy)], &clip, &edge);
        }
        let base = ground.unwrap_or(clip.y1);
        for (c, color) in scene.curves.iter().zip(&self.colors).filter(|(c, _)| c.fill_below) {
            for mut poly in runs(&c.points).filter(|r| r.len() >= 2).map(map_run) {
                let (first, last) = (poly[0].0, poly[poly.len() - 1].0);
                poly.extend([(last, base), (first, base)]);
                polygon(svg, poly, &clip, &format!(r#"fill="{}" fill-opacity="0.15""#, esc(color)));
            }
        }
        for line in scene.roof.iter().flat_map(|r| runs(r)).filter(|r| r.len() >= 2).map(map_run) {
            let above = clip.y0 - 10.0;
            let mut poly = line.clone();
            poly.extend([(line[line.len() - 1].0, above), (line[0].0, above)]);
            polygon(svg, poly, &clip, &format!(r#"fill="{ROOF_FILL}""#));
            polyline(svg, &line, &clip, &format!(r#"stroke="{ROOF_EDGE}" stroke-width="1.5""#));
        }
        let safety = format!(r#"stroke="{SAFETY}" stroke-width="1.5" stroke-dasharray="6 4""#);
        for line in scene.safety_line.iter().flat_map(|r| runs(r)).map(map_run) {
            polyline(svg, &line, &clip, &safety);
        }
        for (c, color) in scene.curves.iter().zip(&self.colors) {
            let style = curve_style(c, color);
            for line in runs(&c.points).map(map_run) {
                match line[..] {
                    [p] if clip.contains(p) => {
                        let r = 0.5 * stroke_width(c) + 1.5;
                        svg.el("circle", &[("cx", p.0), ("cy", p.1), ("r", r)], &format!(r#"fill="{}""#, esc(color)));
                    }
                    _ => polyline(svg, &line, &clip, &style),
                }
            }
        }
    }

    fn write_markers(&self, scene: &Scene, svg: &mut Svg) {
        let f = &self.frame;
        let (right, bottom) = (f.left + f.w, f.top + f.h);
        for m in scene.markers.iter().filter(|m| usable_point(&(m.x, m.y))) {
            let (x, y) = f.map(&(m.x, m.y));
            if !f.rect(0.5).contains((x, y)) {
                continue;
            }
            let style = format!(r##"fill="#FFFFFF" stroke="{TEXT}" stroke-width="1.5""##);
            svg.el("circle", &[("cx", x), ("cy", y), ("r", 4.0)], &style);
            let Some(label) = m.label.as_deref().filter(|l| !l.trim().is_empty()) else { continue };
            let label = fit_text(label, (f.w - 4.0).min(11.0 * 0.56 * 40.0), 11.0);
            let half = text_w(&label, 11.0) / 2.0;
            // Below the circle in the lower half (contact points sit on the ground), else above.
            let below = (y > f.top + f.h / 2.0 && y + 17.0 <= bottom) || y - 19.0 < f.top;
            let ty = if below { y + 16.0 } else { y - 8.0 };
            let tx = clampf(x, f.left + half + 2.0, (right - half - 2.0).max(f.left + half + 2.0));
            // A pale box keeps the label readable on the roof, the ground or a curve.
            let boxed =
                [("x", tx - half - 3.0), ("y", ty - 10.0), ("width", 2.0 * half + 6.0), ("height", 14.0), ("rx", 2.0)];
            svg.el("rect", &boxed, r##"fill="#FFFFFF" fill-opacity="0.85""##);
            svg.text((tx, ty), 11.0, TEXT, "middle", "", &label);
        }
    }

    fn write_axes(&self, svg: &mut Svg) {
        let f = &self.frame;
        let bottom = f.top + f.h;
        svg.rect(f.left, f.top, f.w, f.h, &format!(r#"fill="none" stroke="{AXIS}" stroke-width="1""#));
        let tick = format!(r#"stroke="{AXIS}" stroke-width="1""#);
        for (v, label) in self.x_ticks.values.iter().zip(&self.x_ticks.labels) {
            let x = f.px(v / 100.0);
            svg.seg((x, bottom), (x, bottom + 5.0), &tick);
            svg.text((x, bottom + 18.0), 12.0, TEXT, "middle", "", label);
        }
        for (v, label) in self.y_ticks.values.iter().zip(&self.y_ticks.labels) {
            let y = f.py(v / 1000.0);
            svg.seg((f.left - 5.0, y), (f.left, y), &tick);
            svg.text((f.left - 8.0, y + 4.0), 12.0, TEXT, "end", "", label);
        }
        svg.text((f.left + f.w / 2.0, bottom + 36.0), 13.0, TEXT, "middle", "", "x (cm)");
        // The rotated title must not run past the plot: shorter forms for short plots.
        let factor = factor_label(self.stretch);
        let forms = [format!("height (mm), stretched \u{D7}{factor}"), format!("height (mm) \u{D7}{factor}")];
        let fits = |t: &String| text_w(t, 13.0) <= f.h + 20.0;
        let title = forms.iter().find(|t| fits(t)).unwrap_or(&forms[1]);
        let size = if fits(title) { 13.0 } else { clampf(13.0 * (f.h + 20.0) / text_w(title, 13.0), 8.0, 13.0) };
        let cy = f.top + f.h / 2.0;
        let rotate = format!(r#" transform="rotate(-90 20 {})""#, N(cy));
        svg.text((20.0, cy), size, TEXT, "middle", &rotate, title);
    }

    fn write_header(&self, svg: &mut Svg) {
        svg.text((PAD, 24.0), 16.0, TEXT, "start", r#" font-weight="bold""#, &self.title);
        let caption = format!("x to scale, height \u{D7}{}", factor_label(self.stretch));
        let right = self.frame.left + self.frame.w;
        if PAD + text_w(&self.title, 16.0 * 1.08) + text_w(&caption, 12.0) + 24.0 <= right {
            svg.text((right, 24.0), 12.0, MUTED, "end", "", &caption);
        }
        for (i, note) in self.notes.iter().enumerate() {
            svg.text((PAD, 24.0 + 18.0 * (i + 1) as f64), 12.0, MUTED, "start", "", note);
        }
    }

    fn write_legend(&self, scene: &Scene, svg: &mut Svg) {
        let first_row = self.frame.top + self.frame.h + LEGEND_OFFSET;
        for (entry, label, x, row) in &self.legend {
            let (x0, x1, y) = (*x, *x + 24.0, first_row + 18.0 * *row as f64);
            match *entry {
                Entry::Curve(i) => {
                    let (Some(c), Some(color)) = (scene.curves.get(i), self.colors.get(i)) else { continue };
                    if c.fill_below {
                        svg.rect(x0, y, 24.0, 7.0, &format!(r#"fill="{}" fill-opacity="0.15""#, esc(color)));
                    }
                    svg.seg((x0, y), (x1, y), &curve_style(c, color));
                }
                Entry::Roof => svg.rect(x0, y - 5.0, 24.0, 10.0, &format!(r#"fill="{ROOF_FILL}""#)),
                Entry::Safety => svg.seg(
                    (x0, y),
                    (x1, y),
                    &format!(r#"stroke="{SAFETY}" stroke-width="1.5" stroke-dasharray="6 4""#),
                ),
            }
            svg.text((x1 + 6.0, y + 4.0), 12.0, TEXT, "start", "", label);
        }
    }
}

fn polyline(svg: &mut Svg, line: &[P], clip: &Rect, style: &str) {
    for piece in clip_polyline(line, clip) {
        svg.poly("polyline", &piece, &format!(r#"fill="none" {style} stroke-linejoin="round" stroke-linecap="round""#));
    }
}

fn polygon(svg: &mut Svg, poly: Vec<P>, clip: &Rect, style: &str) {
    let poly = clip_polygon(poly, clip);
    if poly.len() >= 3 {
        svg.poly("polygon", &poly, &format!(r#"{style} stroke="none""#));
    }
}

fn stroke_width(c: &Curve) -> f64 {
    if c.width_px.is_finite() && c.width_px > 0.0 {
        c.width_px.min(50.0)
    } else {
        DEFAULT_CURVE_WIDTH_PX
    }
}

fn curve_style(c: &Curve, color: &str) -> String {
    let w = stroke_width(c);
    let dash = (3.0 * w).max(6.0);
    let dash = if c.dashed { format!(r#" stroke-dasharray="{} {}""#, N(dash), N(dash * 0.6)) } else { String::new() };
    format!(r#"stroke="{}" stroke-width="{}"{dash}"#, esc(color), N(w))
}

#[cfg(test)]
mod tests;
