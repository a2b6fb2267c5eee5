//! The scene drawn layer by layer with [`tiny_skia`], back to front: background, ground band,
//! tints below curves, roof, safety line, curves, markers and scale bar. Colours and widths
//! are those of the SVG renderer ([`crate::render::svg`]).
//!
//! Everything is clipped to the image (grown by the widest pen's reach) in pixel space
//! first ([`crate::render::clip`]), so a point a million pixels away neither costs dashes
//! nor bends a line; tiny-skia anti-aliases and composites the rest.

use super::color::Rgb;
use super::simplify::{simplify, TOLERANCE_PX};
use super::{RasterOptions, RasterView};
use crate::render::clip::{clip_polygon, clip_polyline, Rect as Clip, P};
use crate::render::scene::{runs, usable, usable_point, Curve, Scene, DEFAULT_CURVE_WIDTH_PX};
use crate::render::svg::{nice_step, PALETTE};
use tiny_skia::{FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash, Transform};

const BACKGROUND: Rgb = Rgb::hex(0xFFFFFF);
const GROUND_FILL: Rgb = Rgb::hex(0xEAE3D2);
const GROUND_EDGE: Rgb = Rgb::hex(0x8A7A55);
const ROOF_FILL: Rgb = Rgb::hex(0x4B5563);
const ROOF_EDGE: Rgb = Rgb::hex(0x1F2937);
const SAFETY: Rgb = Rgb::hex(0xE69F00);
const MARKER_FILL: Rgb = Rgb::hex(0xFFFFFF);
const MARKER_EDGE: Rgb = Rgb::hex(0x222222);
const SCALE_BAR: Rgb = Rgb::hex(0x444444);
/// A curve whose colour cannot be parsed is drawn in this grey.
const UNKNOWN_COLOR: Rgb = Rgb::hex(0x555555);
/// Opacity of the tint below a curve.
const TINT_ALPHA: f32 = 0.15;
/// Width (px) of the roof and ground edges and of the safety line.
const EDGE_PX: f64 = 1.5;
/// Marker radius (px) to the middle of its outline.
const MARKER_R: f64 = 4.0;
/// How far (px) beyond the image the closing points of filled regions lie, and how far
/// outside it shapes are clipped (more than the widest pen's half width).
const OUTSIDE_PX: f64 = 30.0;
/// The widest curve pen (px).
const MAX_WIDTH_PX: f64 = 50.0;

/// A line style: width (px) and an optional `(on, off)` dash pattern (px).
#[derive(Clone, Copy, Debug)]
struct Pen {
    width: f64,
    dash: Option<(f64, f64)>,
}

/// Each curve with its colour: its own if it parses, else the next palette colour, counted
/// over the curves without a colour as in the SVG renderer.
fn colored(curves: &[Curve]) -> impl Iterator<Item = (&Curve, Rgb)> {
    curves.iter().scan(0usize, |next, c| {
        let given = c.color.as_deref().map(str::trim).filter(|s| !s.is_empty());
        let color = match given {
            Some(text) => Rgb::parse(text).unwrap_or(UNKNOWN_COLOR),
            None => {
                *next += 1;
                Rgb::parse(PALETTE[(*next - 1) % PALETTE.len()]).unwrap_or(UNKNOWN_COLOR)
            }
        };
        Some((c, color))
    })
}

/// The pen of a curve: its width (non-positive or non-finite means the default) within
/// 1–50 px, and the SVG renderer's dash pattern if dashed.
fn curve_pen(c: &Curve) -> Pen {
    let width = if c.width_px.is_finite() && c.width_px > 0.0 {
        c.width_px.clamp(1.0, MAX_WIDTH_PX)
    } else {
        DEFAULT_CURVE_WIDTH_PX
    };
    let dash = (3.0 * width).max(6.0);
    Pen { width, dash: c.dashed.then_some((dash, 0.6 * dash)) }
}

/// An anti-aliased solid paint of `c` at opacity `alpha`.
fn paint(c: Rgb, alpha: f32) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(c.0[0], c.0[1], c.0[2], (alpha.clamp(0.0, 1.0) * 255.0).round() as u8);
    p.anti_alias = true;
    p
}

/// The drawing state of one frame: the pixmap and the clip rectangle (px).
struct Frame<'a> {
    pixmap: &'a mut Pixmap,
    clip: Clip,
}

impl Frame<'_> {
    /// Fills the polygon through `points` (px), clipped to the frame.
    fn fill(&mut self, points: Vec<P>, c: Rgb, alpha: f32) {
        let poly = clip_polygon(points, &self.clip);
        let mut pb = PathBuilder::new();
        for (i, p) in poly.iter().enumerate() {
            if i == 0 {
                pb.move_to(p.0 as f32, p.1 as f32);
            } else {
                pb.line_to(p.0 as f32, p.1 as f32);
            }
        }
        pb.close();
        if let Some(path) = pb.finish() {
            self.pixmap.fill_path(&path, &paint(c, alpha), FillRule::Winding, Transform::identity(), None);
        }
    }

    /// Strokes the polyline through `points` (px), clipped to the frame, with `pen`.
    fn stroke(&mut self, points: &[P], pen: &Pen, c: Rgb) {
        let mut pb = PathBuilder::new();
        for piece in clip_polyline(points, &self.clip) {
            pb.move_to(piece[0].0 as f32, piece[0].1 as f32);
            for p in &piece[1..] {
                pb.line_to(p.0 as f32, p.1 as f32);
            }
        }
        let Some(path) = pb.finish() else { return };
        let dash = pen.dash.and_then(|(on, off)| StrokeDash::new(vec![on as f32, off as f32], 0.0));
        // Round ends on solid lines; dashes end square (a round cap on every dash triples the
        // edges to sort). Joins between the chords of smooth profiles are mitred.
        let line_cap = if dash.is_some() { LineCap::Butt } else { LineCap::Round };
        let stroke =
            Stroke { width: pen.width as f32, line_cap, line_join: LineJoin::Miter, dash, ..Stroke::default() };
        self.pixmap.stroke_path(&path, &paint(c, 1.0), &stroke, Transform::identity(), None);
    }

    /// Fills the disc of radius `r` (px) around `at`, if it is near the image.
    fn disc(&mut self, at: P, r: f64, c: Rgb) {
        if !self.clip.contains(at) {
            return;
        }
        if let Some(path) = PathBuilder::from_circle(at.0 as f32, at.1 as f32, r as f32) {
            self.pixmap.fill_path(&path, &paint(c, 1.0), FillRule::Winding, Transform::identity(), None);
        }
    }

    /// Fills the axis-aligned rectangle `a`–`b` (px).
    fn rect(&mut self, a: P, b: P, c: Rgb) {
        let (x0, y0) = (a.0.max(self.clip.x0), a.1.max(self.clip.y0));
        let (x1, y1) = (b.0.min(self.clip.x1), b.1.min(self.clip.y1));
        if let Some(r) = Rect::from_ltrb(x0 as f32, y0 as f32, x1 as f32, y1 as f32) {
            self.pixmap.fill_rect(r, &paint(c, 1.0), Transform::identity(), None);
        }
    }
}

/// Draws everything (see the module documentation) into `pixmap`, which has the view's size.
pub(super) fn draw(scene: &Scene, view: &RasterView, options: &RasterOptions, pixmap: &mut Pixmap) {
    let (w, h) = (view.width as f64, view.height as f64);
    pixmap.fill(tiny_skia::Color::from_rgba8(BACKGROUND.0[0], BACKGROUND.0[1], BACKGROUND.0[2], 255));
    let clip = Clip { x0: -OUTSIDE_PX, y0: -OUTSIDE_PX, x1: w + OUTSIDE_PX, y1: h + OUTSIDE_PX };
    let mut f = Frame { pixmap, clip };
    let map = |p: &(f64, f64)| (view.px(p.0), view.py(p.1));
    // Dense profiles are thinned to the chords that stay within a tenth of a pixel of them.
    let mapped = |run: &[(f64, f64)]| -> Vec<P> { simplify(run.iter().map(map), TOLERANCE_PX).collect() };

    let ground = Some(scene.ground_y).filter(|&g| usable(g)).map(|g| view.py(g)).filter(|g| g.is_finite());
    let ground = ground.map(|g| g.clamp(-0.5 * OUTSIDE_PX, h + 0.5 * OUTSIDE_PX));
    if let Some(g) = ground {
        f.rect((0.0, g), (w, h + OUTSIDE_PX), GROUND_FILL);
        f.rect((0.0, g - 0.5 * EDGE_PX), (w, g + 0.5 * EDGE_PX), GROUND_EDGE);
    }
    let base = ground.unwrap_or(h + 0.5 * OUTSIDE_PX);
    for (c, color) in colored(&scene.curves).filter(|(c, _)| c.fill_below) {
        for mut outline in runs(&c.points).filter(|r| r.len() >= 2).map(mapped) {
            let (first, last) = (outline[0].0, outline[outline.len() - 1].0);
            outline.extend([(last, base), (first, base)]);
            f.fill(outline, color, TINT_ALPHA);
        }
    }
    let edge = Pen { width: EDGE_PX, dash: None };
    for line in scene.roof.iter().flat_map(|r| runs(r)).filter(|r| r.len() >= 2).map(mapped) {
        let above = -0.5 * OUTSIDE_PX;
        let mut outline = line.clone();
        outline.extend([(line[line.len() - 1].0, above), (line[0].0, above)]);
        f.fill(outline, ROOF_FILL, 1.0);
        f.stroke(&line, &edge, ROOF_EDGE);
    }
    let safety = Pen { width: EDGE_PX, dash: Some((6.0, 4.0)) };
    for line in scene.safety_line.iter().flat_map(|r| runs(r)).map(mapped) {
        f.stroke(&line, &safety, SAFETY);
    }
    for (c, color) in colored(&scene.curves) {
        let pen = curve_pen(c);
        for line in runs(&c.points).map(mapped) {
            match line[..] {
                [p] => f.disc(p, 0.5 * pen.width + 1.5, color),
                _ => f.stroke(&line, &pen, color),
            }
        }
    }
    for m in scene.markers.iter().filter(|m| usable_point(&(m.x, m.y))) {
        let at = map(&(m.x, m.y));
        f.disc(at, MARKER_R + 0.5 * EDGE_PX, MARKER_EDGE);
        f.disc(at, MARKER_R - 0.5 * EDGE_PX, MARKER_FILL);
    }
    if options.scale_bar && view.width >= 160 && view.height >= 120 {
        scale_bar(&mut f, view);
    }
}

/// A bar of a round world length (1, 2 or 5 × 10^k m, 10–25 % of the width) with end ticks,
/// 8 px in from the left and 7 px up from the bottom, on whole pixels so it stays crisp.
fn scale_bar(f: &mut Frame, view: &RasterView) {
    let (w, h) = (view.width as f64, view.height as f64);
    let span = view.x_range.1 - view.x_range.0;
    let length = nice_step(0.1 * span) / span * w;
    if !(length.is_finite() && length >= 8.0) {
        return;
    }
    let (x0, x1, y) = (8.0, (8.0 + length).round(), h - 7.0);
    f.rect((x0, y - 1.0), (x1, y + 1.0), SCALE_BAR);
    for x in [x0, x1 - 1.0] {
        f.rect((x, y - 4.0), (x + 1.0, y + 3.0), SCALE_BAR);
    }
}
