//! Frame-level tests: sizes, where things land, coverage and widths, robustness to bad
//! input, determinism, plus (ignored) demo pictures. Colours are compared within 2 levels per
//! channel: anti-aliasing may round a fully covered pixel's blend by one.

use super::*;
use crate::render::scene::Curve;
use std::f64::consts::PI;

const WHITE: [u8; 3] = [255, 255, 255];
const BLUE: [u8; 3] = [0x00, 0x72, 0xB2];
const ROOF: [u8; 3] = [0x4B, 0x55, 0x63];
const SAND: [u8; 3] = [0xEA, 0xE3, 0xD2];

fn at(frame: &[u8], view: &RasterView, col: usize, row: usize) -> [u8; 3] {
    let i = (row * view.width as usize + col) * 3;
    [frame[i], frame[i + 1], frame[i + 2]]
}

/// `a` and `b` differ by at most 2 in every channel.
fn near(a: [u8; 3], b: [u8; 3]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.abs_diff(y) <= 2)
}

/// Asserts that pixel `(col, row)` is `want` (within 2 levels).
#[track_caller]
fn assert_px(frame: &[u8], view: &RasterView, (col, row): (usize, usize), want: [u8; 3]) {
    let got = at(frame, view, col, row);
    assert!(near(got, want), "pixel ({col}, {row}) is {got:?}, want {want:?}");
}

fn render(scene: &Scene, options: &RasterOptions) -> (Vec<u8>, RasterView) {
    let mut frame = Vec::new();
    let view = render_rgb(scene, options, &mut frame);
    assert_eq!(frame.len(), view.len_bytes());
    assert_eq!(view.len_bytes(), view.width as usize * view.height as usize * 3);
    (frame, view)
}

/// A 400 × 200 frame showing x ∈ [0, 1] m and y ∈ [0, 2] cm exactly: 1 px = 2.5 mm of x and
/// 0.1 mm of height, so world y = 0.01 m is the line between rows 99 and 100.
fn plain() -> RasterOptions {
    RasterOptions {
        width: 400,
        height: 200,
        x_range: Some((0.0, 1.0)),
        y_range: Some((0.0, 0.02)),
        scale_bar: false,
        ..Default::default()
    }
}

fn demo_scene(peak: f64) -> Scene {
    let xs = |x0: f64| (0..=200).map(move |i| x0 + 0.0025 * i as f64);
    let arch = xs(0.0).map(|x| (x, peak * (PI * x / 0.5).sin()));
    let low = xs(0.25).map(|x| (x, 0.6 * peak * (PI * (x - 0.25) / 0.5).sin()));
    let roof = [(-0.05, 0.014), (0.3, 0.014), (0.3, 0.009), (0.8, 0.009)];
    Scene::new("demo")
        .with_styled_curve(Curve::new("arch", arch).filled())
        .with_styled_curve(Curve::new("later", low).dashed())
        .with_roof(roof)
        .with_safety_line(roof.map(|(x, y)| (x, y - 0.001)))
        .with_marker(0.0, 0.0, "rear foot")
        .with_marker(0.5, 0.0, "front foot")
}

#[test]
fn sizes_are_as_asked_and_clamped() {
    for (w, h) in [(400, 240), (1, 1), (1, 300), (300, 1), (64, 64), (3000, 1800)] {
        let (frame, view) = render(&demo_scene(0.014), &RasterOptions { width: w, height: h, ..Default::default() });
        assert_eq!((view.width, view.height), (w, h));
        assert_eq!(frame.len(), (w * h * 3) as usize);
    }
    let (frame, view) = render(&demo_scene(0.014), &RasterOptions { width: 0, height: 0, ..Default::default() });
    assert_eq!((view.width, view.height, frame.len()), (1, 1, 3));
    let huge =
        RasterView::new(&demo_scene(0.014), &RasterOptions { width: u32::MAX, height: 9000, ..Default::default() });
    assert_eq!((huge.width, huge.height), (MAX_SIDE_PX, MAX_SIDE_PX));
}

#[test]
fn nothing_drawn_is_background() {
    let empty = Scene::new("").with_ground(f64::NAN);
    let (frame, _) = render(&empty, &RasterOptions { scale_bar: false, ..Default::default() });
    assert!(frame.iter().all(|&b| b == 255));
    // The default empty scene has only the ground (and the scale bar on it).
    let (frame, view) = render(&Scene::new(""), &RasterOptions::default());
    assert_px(&frame, &view, (200, 5), WHITE);
    assert_px(&frame, &view, (200, 239), SAND);
    let row = view.py(0.0);
    assert!(row > 150.0 && row < 239.0, "{row}");
}

#[test]
fn a_horizontal_curve_colours_its_rows() {
    let scene = Scene::new("").with_ground(f64::NAN).with_curve("flat", [(0.0, 0.01), (1.0, 0.01)]);
    let (frame, view) = render(&scene, &plain());
    assert_eq!(view.py(0.01), 100.0);
    for col in [10, 200, 390] {
        assert_px(&frame, &view, (col, 99), BLUE);
        assert_px(&frame, &view, (col, 100), BLUE);
        assert_px(&frame, &view, (col, 98), WHITE);
        assert_px(&frame, &view, (col, 101), WHITE);
    }
    // Half a pixel lower: three rows, the outer ones half covered.
    let scene = Scene::new("").with_ground(f64::NAN).with_curve("flat", [(0.0, 0.00995), (1.0, 0.00995)]);
    let (frame, view) = render(&scene, &plain());
    assert_px(&frame, &view, (200, 100), BLUE);
    for row in [99, 101] {
        let p = at(&frame, &view, 200, row);
        assert!(p[0] > 100 && p[0] < 160, "row {row}: {p:?}");
    }
}

#[test]
fn roof_is_dark_above_its_line_only_within_its_span() {
    let scene = Scene::new("").with_ground(f64::NAN).with_roof([(0.2, 0.012), (0.8, 0.012)]);
    let (frame, view) = render(&scene, &plain());
    assert_eq!(view.py(0.012), 80.0);
    for (col, row, want) in [(200, 0, ROOF), (200, 40, ROOF), (200, 77, ROOF), (200, 83, WHITE), (200, 150, WHITE)] {
        assert_px(&frame, &view, (col, row), want);
    }
    for col in [40, 75, 325, 399] {
        assert_px(&frame, &view, (col, 40), WHITE);
    }
}

#[test]
fn a_vertical_roof_step_is_respected() {
    let roof = [(0.0, 0.014), (0.5, 0.014), (0.5, 0.009), (1.0, 0.009)];
    let scene = Scene::new("").with_ground(f64::NAN).with_roof(roof);
    let (frame, view) = render(&scene, &plain());
    let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
    assert!(near(view.py(0.014), 60.0) && near(view.py(0.009), 110.0) && near(view.px(0.5), 200.0));
    for row in [65, 85, 105] {
        assert_px(&frame, &view, (196, row), WHITE);
        assert_px(&frame, &view, (203, row), ROOF);
    }
    assert_px(&frame, &view, (100, 55), ROOF);
    assert_px(&frame, &view, (300, 115), WHITE);
}

#[test]
fn safety_line_is_dashed_orange() {
    let scene = Scene::new("").with_ground(f64::NAN).with_safety_line([(0.0, 0.01), (1.0, 0.01)]);
    let (frame, view) = render(&scene, &plain());
    // 1.5 px wide around the line between rows 99 and 100: three quarters of each row.
    let orange = (0..400).filter(|&c| near(at(&frame, &view, c, 100), [0xEC, 0xB7, 0x40])).count();
    let white = (0..400).filter(|&c| at(&frame, &view, c, 100) == WHITE).count();
    assert!(orange > 200 && white > 60, "{orange} orange, {white} white");
}

#[test]
fn fills_markers_and_colours() {
    let curve = Curve::new("c", [(0.0, 0.01), (1.0, 0.01)]).with_color("#D55E00").filled();
    let scene = Scene::new("").with_styled_curve(curve).with_marker(0.5, 0.005, "m");
    let (frame, view) = render(&scene, &plain());
    assert_px(&frame, &view, (100, 99), [0xD5, 0x5E, 0x00]);
    let tint = at(&frame, &view, 100, 150);
    assert!(tint != WHITE && tint[0] > 240 && tint[2] < 240, "{tint:?}");
    assert_px(&frame, &view, (100, 50), WHITE);
    // The marker at (200, 150): white inside, a dark ring at radius 4.
    assert_px(&frame, &view, (200, 150), WHITE);
    assert_px(&frame, &view, (203, 151), [0x22, 0x22, 0x22]);
    // Unparsable colours are grey and do not take a palette slot.
    let scene = Scene::new("")
        .with_ground(f64::NAN)
        .with_styled_curve(Curve::new("a", [(0.0, 0.01), (1.0, 0.01)]).with_color("no such colour"))
        .with_curve("b", [(0.0, 0.005), (1.0, 0.005)]);
    let (frame, view) = render(&scene, &plain());
    assert_px(&frame, &view, (100, 99), [0x55, 0x55, 0x55]);
    assert_px(&frame, &view, (100, 149), BLUE);
}

#[test]
fn bad_numbers_are_skipped() {
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    let points =
        vec![(0.0, 0.01), (0.5, 0.01), (nan, 0.0), (inf, 1.0), (0.6, -inf), (0.6, 0.01), (1.0, 0.01), (1e300, 0.0)];
    let scene = Scene::new("")
        .with_ground(inf)
        .with_styled_curve(Curve::new("a", points.clone()).filled().dashed().with_width(nan))
        .with_styled_curve(Curve::new("b", points.clone()).with_width(-3.0))
        .with_curve("far", [(-1e12, -1e12), (1e12, 1e12), (1e12, -1e12), (0.3, 0.01)])
        .with_roof(points.clone())
        .with_safety_line(points)
        .with_marker(nan, 0.0, "")
        .with_marker(0.5, inf, "")
        .with_marker(1e12, 1e12, "");
    let options = [
        plain(),
        RasterOptions::default(),
        RasterOptions {
            y_stretch: Some(nan),
            x_range: Some((nan, 1.0)),
            y_range: Some((inf, 0.0)),
            ..Default::default()
        },
        RasterOptions { y_stretch: Some(1e300), x_range: Some((1.0, 0.0)), ..Default::default() },
        RasterOptions {
            y_stretch: Some(-1.0),
            x_range: Some((0.0, 1e-300)),
            y_range: Some((0.0, 0.0)),
            ..Default::default()
        },
        RasterOptions { y_stretch: Some(1e-300), width: 7, height: 3, ..Default::default() },
    ];
    for o in &options {
        let (frame, view) = render(&scene, o);
        let (x0, x1) = view.x_range;
        let (y0, y1) = view.y_range;
        assert!(x0 < x1 && y0 < y1 && view.y_stretch.is_finite() && view.y_stretch > 0.0, "{view:?}");
        assert!(frame.len() == view.len_bytes());
    }
    // The usable parts are still drawn: curve "b" (the second palette colour) on top.
    let (frame, view) = render(&scene, &plain());
    assert_px(&frame, &view, (100, 99), [0xD5, 0x5E, 0x00]);
    assert_px(&frame, &view, (100, 20), ROOF);
    let all_bad =
        Scene::new("").with_curve("x", [(nan, nan), (inf, -inf)]).with_roof([(nan, 0.0)]).with_marker(nan, nan, "");
    render(&all_bad, &RasterOptions::default());
}

#[test]
fn automatic_and_fixed_views() {
    // Automatic: at least 2 cm of height, with the ground near the bottom.
    let flat = Scene::new("").with_curve("flat", [(0.0, 0.0), (0.5, 0.001)]);
    let view = RasterView::new(&flat, &RasterOptions::default());
    assert!(view.y_range.1 - view.y_range.0 >= MIN_AUTO_HEIGHT_M);
    assert!(view.y_range.0 < 0.0 && view.y_range.0 > -0.005, "{view:?}");
    assert!(view.px(0.0) > 0.0 && view.px(0.0) < 20.0 && view.px(0.5) > 380.0 && view.px(0.5) < 400.0);
    // A fixed stretch and x range keep the view still while the robot arches.
    let fixed = RasterOptions { y_stretch: Some(8.0), x_range: Some((-0.05, 0.85)), ..Default::default() };
    let a = RasterView::new(&demo_scene(0.004), &fixed);
    let b = RasterView::new(&demo_scene(0.014), &fixed);
    assert_eq!(a, b);
    assert!((a.y_stretch - 8.0).abs() < 1e-9, "{a:?}");
    // Locking to a view reproduces it exactly.
    let first = RasterView::new(&demo_scene(0.014), &RasterOptions::default());
    let locked = RasterOptions::default().locked_to(&first);
    assert_eq!(RasterView::new(&demo_scene(0.002), &locked), first);
}

#[test]
fn output_is_deterministic_and_reuses_the_buffer() {
    let scene = demo_scene(0.014);
    let options = RasterOptions::default();
    let (first, _) = render(&scene, &options);
    let mut frame = vec![7u8; 123];
    render_rgb(&scene, &RasterOptions { width: 31, height: 17, ..options }, &mut frame);
    render_rgb(&scene, &options, &mut frame);
    assert_eq!(frame, first);
    let ptr = frame.as_ptr();
    for _ in 0..3 {
        render_rgb(&scene, &options, &mut frame);
    }
    assert_eq!(frame.as_ptr(), ptr);
    assert_eq!(frame, first);
}

/// Total coverage (in pixels) of black drawn on white, over the whole frame.
fn ink(frame: &[u8]) -> f64 {
    frame.chunks_exact(3).map(|p| (255 - p[0]) as f64 / 255.0).sum()
}

/// A 64 × 48 frame with 1 px = 1 mm in x and y, world y up from the bottom edge.
fn small() -> RasterOptions {
    let (w, h) = (64.0, 48.0);
    RasterOptions {
        width: 64,
        height: 48,
        x_range: Some((0.0, w * 1e-3)),
        y_range: Some((0.0, h * 1e-3)),
        scale_bar: false,
        ..Default::default()
    }
}

/// World points (m) of pixel points (px) in [`small`].
fn world(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    points.iter().map(|&(x, y)| (x * 1e-3, (48.0 - y) * 1e-3)).collect()
}

#[test]
fn roof_coverage_is_its_area() {
    // A roof region above a line at 10.5 px from the top, over 10.25..50.75 px: the dark area
    // is the rectangle, partial pixels counted by their covered fraction.
    let line = world(&[(10.25, 10.5), (50.75, 10.5)]);
    let scene = Scene::new("").with_ground(f64::NAN).with_roof(line);
    let (frame, _) = render(&scene, &small());
    let dark = 255.0 - ROOF[0] as f64;
    let covered: f64 = frame.chunks_exact(3).map(|p| (255 - p[0]) as f64 / dark).sum();
    // The roof's edge line (1.5 px, darker) adds a little.
    let area = 40.5 * 10.5;
    assert!(covered > area - 1.0 && covered < area + 40.5 * 1.5, "{covered} vs {area}");
    // A sloping roof far outside the picture costs nothing and covers all of it.
    let far = Scene::new("").with_ground(f64::NAN).with_roof([(-1e9, -1e6), (1e9, -1e6)]);
    let (frame, view) = render(&far, &small());
    assert!((0..64).all(|c| near(at(&frame, &view, c, 24), ROOF)));
}

#[test]
fn curves_have_their_width_and_dashes_leave_gaps() {
    let black = |c: Curve| c.with_color("#000000");
    // A 40 px horizontal line of width 2: 80 px² plus two round caps (π px²).
    let scene = Scene::new("")
        .with_ground(f64::NAN)
        .with_styled_curve(black(Curve::new("", world(&[(12.0, 24.0), (52.0, 24.0)]))));
    let got = ink(&render(&scene, &small()).0);
    assert!((got - (80.0 + PI)).abs() < 2.0, "{got}");
    // Width 4 doubles it; there and back again is painted once.
    let wide = Scene::new("")
        .with_ground(f64::NAN)
        .with_styled_curve(black(Curve::new("", world(&[(12.0, 24.0), (52.0, 24.0)])).with_width(4.0)));
    let got = ink(&render(&wide, &small()).0);
    assert!((got - (160.0 + 4.0 * PI)).abs() < 3.0, "{got}");
    let back = world(&[(5.0, 5.0), (45.0, 35.0), (5.0, 5.0)]);
    let one = ink(&render(
        &Scene::new("").with_ground(f64::NAN).with_styled_curve(black(Curve::new("", back[..2].to_vec()))),
        &small(),
    )
    .0);
    let twice =
        ink(&render(&Scene::new("").with_ground(f64::NAN).with_styled_curve(black(Curve::new("", back))), &small()).0);
    // (The turn back adds its bevel, under 2 px²; painting the overlap twice would darken
    // both anti-aliased edges along 50 px, about 10 px².)
    assert!((one - twice).abs() < 2.5, "{one} vs {twice}");
    // Dashes (6 on, 3.6 off at width 2) cover about 5/8 of the line.
    let dashed = Scene::new("")
        .with_ground(f64::NAN)
        .with_styled_curve(black(Curve::new("", world(&[(2.0, 24.0), (62.0, 24.0)])).dashed()));
    let got = ink(&render(&dashed, &small()).0);
    assert!(got > 60.0 && got < 100.0, "{got}");
}
