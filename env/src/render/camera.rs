//! Camera frames of the rig: the robot, the floor, the roof and the calibration marks as a
//! side-view camera on the bench sees them, for testing a vision pipeline against a known
//! profile ([`render_camera_frame`]).
//!
//! Unlike [`super::raster`] (a plot: heights stretched, a scale bar), a camera frame is a
//! photograph: square pixels (one scale in x and y), no stretch, no annotations, and a
//! perspective of its own — the camera may be rotated about its axis and tilted (a
//! homography, [`CameraView::pixel`]). What it shows, back to front:
//! - a light backdrop (`#F0F0F0`),
//! - the floor, everything below height 0, mid grey (`#8C8C8C`),
//! - the roof, everything above the roof line, slate (`#4B5563`),
//! - the strip, the band between its underside and the underside plus its thickness (along
//!   the normal), orange (`#D9541C`): the one saturated red-orange thing in the frame,
//! - the calibration marks, green discs (`#1FA34A`) of a known radius at known world points.
//!
//! The colours are a choice a lab makes too (a backdrop, a painted strip, printed marks):
//! they let a pipeline find the strip and the marks by colour. Blur, sensor noise and uneven
//! lighting are left to the caller (they act on the pixels, not on the geometry). The same
//! scene and setup always give the same bytes.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use tiny_skia::{FillRule, Paint, PathBuilder, Pixmap, Transform};

const BACKDROP: [u8; 3] = [0xF0, 0xF0, 0xF0];
const FLOOR: [u8; 3] = [0x8C, 0x8C, 0x8C];
const ROOF: [u8; 3] = [0x4B, 0x55, 0x63];
const STRIP: [u8; 3] = [0xD9, 0x54, 0x1C];
const MARK: [u8; 3] = [0x1F, 0xA3, 0x4A];
/// Corners of a mark's disc polygon (its image under the homography is the ellipse drawn).
const MARK_CORNERS: usize = 64;
/// Largest image side (px).
const MAX_SIDE_PX: u32 = 8192;
/// The floor and the roof are drawn over this fraction of the window beyond each side.
const BEYOND: f64 = 0.25;

/// Where the camera looks and how (JSON keys as the field names; all optional).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraSetup {
    /// Image width (px).
    pub width_px: u32,
    /// Image height (px).
    pub height_px: u32,
    /// World x (m) at the left and right edges of the untilted frame.
    pub x_range_m: (f64, f64),
    /// World height (m) at the frame's vertical centre (square pixels fix the rest).
    pub y_centre_m: f64,
    /// Rotation of the camera about its axis (degrees, counter-clockwise in the image).
    pub rotation_deg: f64,
    /// Perspective tilt: the projective terms along the image's x and y (per image width);
    /// 0.1 makes the right edge about 10 % smaller than the left. Each within ±0.4.
    pub tilt: (f64, f64),
    /// Centres of the calibration marks (world m).
    pub marks_m: Vec<(f64, f64)>,
    /// Radius of every mark (m).
    pub mark_radius_m: f64,
}

impl Default for CameraSetup {
    /// 2048 × 512 px over x −0.06 … 0.66 m (0.35 mm a pixel), centred 2 cm up, untilted, four
    /// marks of 4 mm radius at the corners of a 67 × 10 cm rectangle around the work area.
    fn default() -> Self {
        CameraSetup {
            width_px: 2048,
            height_px: 512,
            x_range_m: (-0.06, 0.66),
            y_centre_m: 0.02,
            rotation_deg: 0.0,
            tilt: (0.0, 0.0),
            marks_m: vec![(-0.035, -0.04), (-0.035, 0.06), (0.635, -0.04), (0.635, 0.06)],
            mark_radius_m: 0.004,
        }
    }
}

impl CameraSetup {
    /// Errors name the first setting out of range.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [("width_px", self.width_px), ("height_px", self.height_px)] {
            if !(8..=MAX_SIDE_PX).contains(&v) {
                return Err(Error::invalid(
                    format!("camera setup {name}"),
                    format!("{v} must lie in 8 … {MAX_SIDE_PX}"),
                ));
            }
        }
        let (x0, x1) = self.x_range_m;
        if !(x0.is_finite() && x1.is_finite() && x1 > x0) {
            return Err(Error::invalid(
                "camera setup x_range_m",
                format!("({x0}, {x1}) must be finite and increasing"),
            ));
        }
        for (name, v) in [("y_centre_m", self.y_centre_m), ("rotation_deg", self.rotation_deg)] {
            if !v.is_finite() {
                return Err(Error::invalid(format!("camera setup {name}"), format!("{v} is not finite")));
            }
        }
        let (tx, ty) = self.tilt;
        if !(tx.is_finite() && ty.is_finite() && tx.abs() <= 0.4 && ty.abs() <= 0.4) {
            return Err(Error::invalid("camera setup tilt", format!("({tx}, {ty}) must each lie within ±0.4")));
        }
        if !(self.mark_radius_m.is_finite() && self.mark_radius_m > 0.0) {
            return Err(Error::invalid(
                "camera setup mark_radius_m",
                format!("{} must be positive", self.mark_radius_m),
            ));
        }
        if let Some(i) = self.marks_m.iter().position(|m| !(m.0.is_finite() && m.1.is_finite())) {
            return Err(Error::invalid(format!("camera setup marks_m[{i}]"), "is not finite"));
        }
        Ok(())
    }

    /// The setup from JSON (missing keys take the defaults); errors name the bad key.
    pub fn from_json(text: &str) -> Result<CameraSetup> {
        let setup: CameraSetup =
            serde_json::from_str(text).map_err(|e| Error::invalid("camera setup (JSON)", e.to_string()))?;
        setup.validate()?;
        Ok(setup)
    }
}

/// The world-to-pixel map of a [`CameraSetup`]: square pixels, then the rotation and the
/// perspective tilt about the image centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraView {
    width: f64,
    height: f64,
    x0: f64,
    y_centre: f64,
    /// Pixels per metre of the untilted frame.
    scale: f64,
    cos: f64,
    sin: f64,
    tilt: (f64, f64),
}

impl CameraView {
    /// The view of a validated `setup`.
    pub fn new(setup: &CameraSetup) -> CameraView {
        let (x0, x1) = setup.x_range_m;
        let width = setup.width_px as f64;
        let angle = setup.rotation_deg.to_radians();
        CameraView {
            width,
            height: setup.height_px as f64,
            x0,
            y_centre: setup.y_centre_m,
            scale: width / (x1 - x0),
            cos: angle.cos(),
            sin: angle.sin(),
            tilt: setup.tilt,
        }
    }

    /// Pixels per metre before the tilt.
    pub fn pixels_per_m(&self) -> f64 {
        self.scale
    }

    /// The pixel (x right, y down, from the top-left corner of the image) of world point
    /// `(x, y)` (m).
    pub fn pixel(&self, (x, y): (f64, f64)) -> (f64, f64) {
        // Centred image coordinates in image widths, y down.
        let u = ((x - self.x0) * self.scale - 0.5 * self.width) / self.width;
        let v = (-(y - self.y_centre) * self.scale) / self.width;
        let (ru, rv) = (self.cos * u + self.sin * v, -self.sin * u + self.cos * v);
        let w = 1.0 + self.tilt.0 * ru + self.tilt.1 * rv;
        (0.5 * self.width + self.width * ru / w, 0.5 * self.height + self.width * rv / w)
    }
}

/// What is in front of the camera (world coordinates, m).
#[derive(Clone, Debug, PartialEq)]
pub struct CameraScene {
    /// The strip's underside, back end first (at least 2 points).
    pub underside: Vec<(f64, f64)>,
    /// The strip's thickness.
    pub thickness: f64,
    /// The roof line (its vertices, increasing x), if there is a roof.
    pub roof: Option<Vec<(f64, f64)>>,
}

impl CameraScene {
    /// Errors name the first bad point or value.
    pub fn validate(&self) -> Result<()> {
        if self.underside.len() < 2 {
            return Err(Error::invalid(
                "camera scene underside",
                format!("has {} points, at least 2 needed", self.underside.len()),
            ));
        }
        if let Some(i) = self.underside.iter().position(|p| !(p.0.is_finite() && p.1.is_finite())) {
            return Err(Error::invalid(format!("camera scene underside point {i}"), "is not finite"));
        }
        if !(self.thickness.is_finite() && self.thickness > 0.0) {
            return Err(Error::invalid("camera scene thickness", format!("{} m must be positive", self.thickness)));
        }
        if let Some(roof) = &self.roof {
            if roof.len() < 2 || roof.iter().any(|p| !(p.0.is_finite() && p.1.is_finite())) {
                return Err(Error::invalid("camera scene roof", "needs at least 2 finite vertices"));
            }
        }
        Ok(())
    }

    /// The top surface: each underside point moved `thickness` along the local normal.
    fn top(&self) -> Vec<(f64, f64)> {
        let p = &self.underside;
        let n = p.len();
        (0..n)
            .map(|k| {
                let (a, b) = (p[k.saturating_sub(1)], p[(k + 1).min(n - 1)]);
                let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                let len = dx.hypot(dy);
                let (nx, ny) = if len > 0.0 { (-dy / len, dx / len) } else { (0.0, 1.0) };
                (p[k].0 + self.thickness * nx, p[k].1 + self.thickness * ny)
            })
            .collect()
    }
}

/// Draws `scene` as the camera of `setup` sees it into `out`: RGB, row-major, top row first,
/// `height_px * width_px * 3` bytes. Errors name a bad setting or scene entry.
pub fn render_camera_frame(scene: &CameraScene, setup: &CameraSetup, out: &mut Vec<u8>) -> Result<CameraView> {
    setup.validate()?;
    scene.validate()?;
    let view = CameraView::new(setup);
    let mut pixmap = Pixmap::new(setup.width_px, setup.height_px)
        .ok_or_else(|| Error::invalid("camera setup", "the image size cannot be drawn"))?;
    pixmap.fill(tiny_skia::Color::from_rgba8(BACKDROP[0], BACKDROP[1], BACKDROP[2], 255));
    let (x0, x1) = setup.x_range_m;
    let (lo, hi) = (x0 - BEYOND * (x1 - x0), x1 + BEYOND * (x1 - x0));
    let half_height = 0.5 * setup.height_px as f64 / view.scale;
    let (bottom, top) =
        (setup.y_centre_m - (1.0 + BEYOND) * half_height, setup.y_centre_m + (1.0 + BEYOND) * half_height);
    // The floor below height 0.
    fill_world(&mut pixmap, &view, &[(lo, 0.0), (hi, 0.0), (hi, bottom.min(-1e-3)), (lo, bottom.min(-1e-3))], FLOOR);
    if let Some(roof) = &scene.roof {
        let mut poly: Vec<(f64, f64)> = Vec::with_capacity(roof.len() + 4);
        poly.push((lo, roof[0].1));
        poly.extend(roof.iter().copied());
        poly.push((hi, roof[roof.len() - 1].1));
        let ceiling = top.max(roof.iter().map(|p| p.1).fold(f64::MIN, f64::max) + 1e-3);
        poly.extend([(hi, ceiling), (lo, ceiling)]);
        fill_world(&mut pixmap, &view, &poly, ROOF);
    }
    let mut strip = scene.underside.clone();
    strip.extend(scene.top().into_iter().rev());
    fill_world(&mut pixmap, &view, &strip, STRIP);
    for &(cx, cy) in &setup.marks_m {
        let r = setup.mark_radius_m;
        let disc: Vec<(f64, f64)> = (0..MARK_CORNERS)
            .map(|k| std::f64::consts::TAU * k as f64 / MARK_CORNERS as f64)
            .map(|a| (cx + r * a.cos(), cy + r * a.sin()))
            .collect();
        fill_world(&mut pixmap, &view, &disc, MARK);
    }
    out.clear();
    out.extend(pixmap.data().chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]));
    Ok(view)
}

/// Fills the world polygon `points` (m) in colour `c`, anti-aliased.
fn fill_world(pixmap: &mut Pixmap, view: &CameraView, points: &[(f64, f64)], c: [u8; 3]) {
    let mut pb = PathBuilder::new();
    for (i, &p) in points.iter().enumerate() {
        let (px, py) = view.pixel(p);
        if i == 0 {
            pb.move_to(px as f32, py as f32);
        } else {
            pb.line_to(px as f32, py as f32);
        }
    }
    pb.close();
    let Some(path) = pb.finish() else { return };
    let mut paint = Paint::default();
    paint.set_color_rgba8(c[0], c[1], c[2], 255);
    paint.anti_alias = true;
    pixmap.fill_path(&path, &paint, FillRule::Winding, Transform::identity(), None);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat_scene() -> CameraScene {
        CameraScene {
            underside: vec![(0.0, 0.0), (0.5, 0.0)],
            thickness: 0.002,
            roof: Some(vec![(0.0, 0.03), (0.6, 0.03)]),
        }
    }

    #[test]
    fn an_untilted_view_maps_with_one_scale_and_the_marks_land_green() {
        let setup = CameraSetup::default();
        let view = CameraView::new(&setup);
        let (a, b) = (view.pixel((0.0, 0.0)), view.pixel((0.1, 0.1)));
        assert!(((b.0 - a.0) - 0.1 * view.pixels_per_m()).abs() < 1e-9);
        assert!(((a.1 - b.1) - 0.1 * view.pixels_per_m()).abs() < 1e-9);
        let mut rgb = Vec::new();
        render_camera_frame(&flat_scene(), &setup, &mut rgb).unwrap();
        assert_eq!(rgb.len(), 2048 * 512 * 3);
        let at = |p: (f64, f64)| {
            let i = 3 * (p.1 as usize * 2048 + p.0 as usize);
            [rgb[i], rgb[i + 1], rgb[i + 2]]
        };
        assert_eq!(at(view.pixel(setup.marks_m[0])), MARK);
        assert_eq!(at(view.pixel((0.25, 0.03 + 0.01))), ROOF);
        assert_eq!(at(view.pixel((0.25, -0.01))), FLOOR);
        assert_eq!(at(view.pixel((0.25, 0.01))), BACKDROP);
        assert_eq!(at(view.pixel((0.25, 0.001))), STRIP);
    }

    #[test]
    fn a_tilt_keeps_lines_straight_and_shrinks_one_side() {
        let setup = CameraSetup { tilt: (0.2, 0.0), rotation_deg: 3.0, ..CameraSetup::default() };
        let view = CameraView::new(&setup);
        let (p, q, r) = (view.pixel((0.0, 0.0)), view.pixel((0.3, 0.0)), view.pixel((0.6, 0.0)));
        let cross = (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0);
        assert!(cross.abs() < 1e-6, "collinear points stay collinear ({cross})");
        let left = view.pixel((0.0, 0.01)).1 - view.pixel((0.0, 0.0)).1;
        let right = view.pixel((0.6, 0.01)).1 - view.pixel((0.6, 0.0)).1;
        assert!(right.abs() < left.abs());
    }

    #[test]
    fn bad_setups_and_scenes_are_named() {
        let bad = CameraSetup { tilt: (0.9, 0.0), ..CameraSetup::default() };
        assert!(bad.validate().unwrap_err().to_string().contains("tilt"));
        assert!(CameraSetup::from_json(r#"{"widht_px": 3}"#).unwrap_err().to_string().contains("widht_px"));
        let scene = CameraScene { thickness: -1.0, ..flat_scene() };
        let err = render_camera_frame(&scene, &CameraSetup::default(), &mut Vec::new()).unwrap_err();
        assert!(err.to_string().contains("thickness"));
    }
}
