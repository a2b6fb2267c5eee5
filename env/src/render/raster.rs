//! The raster renderer: a [`Scene`] drawn into an RGB pixel buffer, for reinforcement-learning
//! frames and videos (Gymnasium's `render_mode="rgb_array"`: an `(H, W, 3)` `uint8` array,
//! row-major, top row first).
//!
//! The picture is the plot alone (no text, axes or legend): x to scale across the width, the
//! height stretched (see [`RasterOptions::y_stretch`]), and, back to front, a white
//! background, the ground band, the light tint below curves marked
//! [`fill_below`](super::scene::Curve::fill_below), the dark roof region, the dashed safety
//! line, the curves (anti-aliased), the markers and a thin scale bar in the bottom-left
//! corner. Colours and line widths follow [`super::svg`].
//!
//! Two parts stay hand-written: the polyline thinning (`simplify`, a dense 201-point profile
//! becomes a few dozen chords within 0.1 px, which makes tiny-skia's stroker 10–30 % cheaper; no
//! small crate does it) and the pixel-space clipping shared with the SVG writer. The old
//! hand-written coverage rasteriser was about 2× faster per frame (it knew the scene's
//! shapes); at about 0.5 ms a frame the library's rasteriser is no bottleneck.
//!
//! The view (which world window lands where) is this module's; the pixels are drawn by
//! [`tiny_skia`] (anti-aliased paths, strokes with round joins, dashes) into an RGBA pixmap
//! kept per thread between frames of the same size, then copied out as RGB. [`render_rgb`]
//! writes into a caller's buffer and never fails: unusable points are skipped
//! ([`super::scene::MAX_COORD_M`]), shapes far outside are clipped before they reach the
//! rasteriser, sizes and ranges out of bounds fall back as documented on [`RasterOptions`],
//! and the result is always a whole image. The same scene and options always give the same
//! bytes.
//!
//! ```
//! use inchworm::render::raster::{render_rgb, RasterOptions};
//! use inchworm::render::scene::Scene;
//! let arch = (0..=50).map(|i| i as f64 / 100.0).map(|x| (x, 0.014 * (std::f64::consts::PI * x / 0.5).sin()));
//! let scene = Scene::new("arch").with_curve("profile", arch).with_marker(0.0, 0.0, "");
//! let mut frame = Vec::new();
//! let view = render_rgb(&scene, &RasterOptions::default(), &mut frame);
//! assert_eq!(frame.len(), 400 * 240 * 3);
//! // Pin the view so later frames of an episode do not zoom as the robot moves.
//! let options = RasterOptions::default().locked_to(&view);
//! render_rgb(&scene, &options, &mut frame);
//! ```

use super::scene::{proper_range, usable, Scene};
use super::svg::STRETCH_LIMITS;
use std::cell::RefCell;
use tiny_skia::Pixmap;

mod color;
mod layers;
mod simplify;
#[cfg(test)]
mod tests;

/// Largest image side (px) drawn; larger requests are clamped to it, and 0 to 1.
pub const MAX_SIDE_PX: u32 = 8192;
/// The automatic view shows at least this much height (m) above the lowest thing drawn, so
/// a flat robot is not stretched into a tall one.
pub const MIN_AUTO_HEIGHT_M: f64 = 0.02;
/// The automatic view adds this fraction of the content's height above and below it.
const AUTO_MARGIN: f64 = 0.1;
/// With a fixed stretch, this fraction of the frame lies below the lowest thing drawn.
const FIXED_FLOOR: f64 = 0.1;

/// Size and view of a raster frame.
///
/// For a stable view across the frames of an episode (no zooming as the robot arches or
/// moves), fix the x range and either the y range or the stretch, e.g. with
/// [`RasterOptions::locked_to`] on the view of the first frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RasterOptions {
    /// Image width (px), clamped to `1..=`[`MAX_SIDE_PX`].
    pub width: u32,
    /// Image height (px), clamped to `1..=`[`MAX_SIDE_PX`].
    pub height: u32,
    /// Vertical exaggeration: one metre of height is drawn this many times longer than one
    /// metre of x. `None` (or a non-finite or non-positive value) stretches the content's
    /// heights — from the lowest to at least [`MIN_AUTO_HEIGHT_M`] above it, plus 10 %
    /// margins — over the whole frame height. A fixed factor (clamped to
    /// [`STRETCH_LIMITS`]) keeps the lowest thing drawn (usually the ground) at a fixed
    /// place, 10 % of the frame up from its bottom. Ignored when a y range is given.
    pub y_stretch: Option<f64>,
    /// World x range (m) spanning the width exactly; `None` (or an empty, reversed or
    /// non-finite range) takes the scene's own [`Scene::x_range`] or fits its curves and
    /// markers with 3 % margins, as the SVG renderer does.
    pub x_range: Option<(f64, f64)>,
    /// World y range (m) spanning the height exactly (it overrides `y_stretch`); `None` (or
    /// an unusable range) takes the scene's [`Scene::y_range`] or follows `y_stretch`.
    pub y_range: Option<(f64, f64)>,
    /// Draw a scale bar (a round length, 10–25 % of the width) in the bottom-left corner; it
    /// is left out of images under 160 × 120 px.
    pub scale_bar: bool,
}

impl Default for RasterOptions {
    /// 400 × 240 px, automatic view, with a scale bar.
    fn default() -> RasterOptions {
        RasterOptions { width: 400, height: 240, y_stretch: None, x_range: None, y_range: None, scale_bar: true }
    }
}

impl RasterOptions {
    /// The same options with the world window pinned to the one `view` showed, so every
    /// later frame maps world points to the same pixels (at this size).
    pub fn locked_to(self, view: &RasterView) -> RasterOptions {
        RasterOptions { x_range: Some(view.x_range), y_range: Some(view.y_range), y_stretch: None, ..self }
    }
}

/// The image size and world window of a frame: where a world point lands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RasterView {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// World x (m) at the left and right edges of the image.
    pub x_range: (f64, f64),
    /// World y (m) at the bottom and top edges of the image.
    pub y_range: (f64, f64),
    /// The vertical exaggeration drawn: pixels per metre of height over pixels per metre of x.
    pub y_stretch: f64,
}

/// `Some(range)` if `range` is a proper range of usable numbers.
fn good_range(range: Option<(f64, f64)>) -> Option<(f64, f64)> {
    range.filter(|&(lo, hi)| usable(lo) && usable(hi) && proper_range(lo, hi))
}

impl RasterView {
    /// The view [`render_rgb`] draws `scene` with under `options`.
    pub fn new(scene: &Scene, options: &RasterOptions) -> RasterView {
        let width = options.width.clamp(1, MAX_SIDE_PX);
        let height = options.height.clamp(1, MAX_SIDE_PX);
        let (wf, hf) = (width as f64, height as f64);
        let (x0, x1) = good_range(options.x_range).unwrap_or_else(|| scene.view_x());
        let x_scale = wf / (x1 - x0);
        let stretch = options.y_stretch.filter(|s| s.is_finite() && *s > 0.0);
        let stretch = stretch.map(|s| s.clamp(STRETCH_LIMITS.0, STRETCH_LIMITS.1));
        // The content's lowest height and the automatic window, computed only when needed.
        let automatic = || {
            let (lo, hi, _) = scene.view_y(x0, x1);
            if good_range(scene.y_range).is_some() {
                (None, (lo, hi))
            } else {
                let hi = hi.max(lo + MIN_AUTO_HEIGHT_M);
                (Some(lo), (lo - AUTO_MARGIN * (hi - lo), hi + AUTO_MARGIN * (hi - lo)))
            }
        };
        let (y0, y1) = match (good_range(options.y_range), stretch) {
            (Some(range), _) => range,
            (None, None) => automatic().1,
            (None, Some(s)) => {
                let tall = hf / (s * x_scale);
                let (lowest, auto) = automatic();
                // The ground stays put; a scene's own y range stays centred.
                let bottom = lowest.map_or(0.5 * (auto.0 + auto.1 - tall), |lo| lo - FIXED_FLOOR * tall);
                // A stretch so small or large that the window is unusable falls back.
                good_range(Some((bottom, bottom + tall))).unwrap_or(auto)
            }
        };
        let (y0, y1) = good_range(Some((y0, y1))).unwrap_or_else(|| {
            let mid = Some(0.5 * (y0 + y1)).filter(|m| usable(*m)).unwrap_or(0.0);
            let half = (mid.abs() * 1e-6).max(1e-6);
            (mid - half, mid + half)
        });
        let y_stretch = hf / (y1 - y0) / x_scale;
        RasterView { width, height, x_range: (x0, x1), y_range: (y0, y1), y_stretch }
    }

    /// Pixel x (from the left edge) of world x (m).
    pub fn px(&self, x: f64) -> f64 {
        (x - self.x_range.0) / (self.x_range.1 - self.x_range.0) * self.width as f64
    }

    /// Pixel y (down from the top edge) of world y (m).
    pub fn py(&self, y: f64) -> f64 {
        (self.y_range.1 - y) / (self.y_range.1 - self.y_range.0) * self.height as f64
    }

    /// Bytes of the frame: `width * height * 3`.
    pub fn len_bytes(&self) -> usize {
        self.width as usize * self.height as usize * 3
    }
}

thread_local! {
    /// Each thread's pixmap, kept between frames of the same size.
    static PIXMAP: RefCell<Option<Pixmap>> = const { RefCell::new(None) };
}

/// Draws `scene` into `out` (see the module documentation), resized to
/// `height * width * 3` bytes: RGB, row-major, top row first. Returns the view drawn.
pub fn render_rgb(scene: &Scene, options: &RasterOptions, out: &mut Vec<u8>) -> RasterView {
    let view = RasterView::new(scene, options);
    out.resize(view.len_bytes(), 0);
    let mut draw = |slot: &mut Option<Pixmap>| {
        let fits = slot.as_ref().is_some_and(|p| (p.width(), p.height()) == (view.width, view.height));
        if !fits {
            // Sides are clamped to 1..=MAX_SIDE_PX, which tiny-skia accepts.
            *slot = Pixmap::new(view.width, view.height);
        }
        let Some(pixmap) = slot.as_mut() else { return false };
        layers::draw(scene, &view, options, pixmap);
        rgba_to_rgb(pixmap.data(), out);
        // Do not keep a huge pixmap alive for small frames.
        if view.len_bytes() > 1 << 24 {
            *slot = None;
        }
        true
    };
    let drawn = PIXMAP.try_with(|p| p.try_borrow_mut().map(|mut p| draw(&mut p)).unwrap_or(false)).unwrap_or(false);
    if !drawn && !draw(&mut None) {
        out.fill(255);
    }
    view
}

/// Copies the RGB of the `rgba` pixels into `rgb` (the background is opaque, so premultiplied
/// RGBA is plain RGBA): four pixels at a time, which the compiler turns into shuffles.
fn rgba_to_rgb(rgba: &[u8], rgb: &mut [u8]) {
    let mut src = rgba.chunks_exact(16);
    let mut dst = rgb.chunks_exact_mut(12);
    for (d, s) in (&mut dst).zip(&mut src) {
        for k in 0..4 {
            d[3 * k..3 * k + 3].copy_from_slice(&s[4 * k..4 * k + 3]);
        }
    }
    for (d, s) in dst.into_remainder().chunks_exact_mut(3).zip(src.remainder().chunks_exact(4)) {
        d.copy_from_slice(&s[..3]);
    }
}
