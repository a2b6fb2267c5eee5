//! Document-level tests: every picture parses as SVG, states its stretch and never writes NaN,
//! whatever the scene; text is escaped; coordinates land where they should.

use super::*;
use crate::render::scene::Curve;

/// The document parsed by a real SVG parser (usvg, resvg's front end): well-formed XML, known
/// entities, valid attributes.
fn check_xml(doc: &str) -> std::result::Result<(), String> {
    resvg::usvg::Tree::from_str(doc, &resvg::usvg::Options::default()).map(|_| ()).map_err(|e| e.to_string())
}

fn assert_sound(svg: &str) {
    check_xml(svg).unwrap_or_else(|e| panic!("{e}\n{svg}"));
    assert!(!svg.contains("NaN") && !svg.to_lowercase().contains("inf"), "{svg}");
    let states_stretch = svg.contains(">height (mm), stretched &#215;") || svg.contains(">height (mm) &#215;");
    assert!(states_stretch && svg.contains("viewBox=\"0 0 "), "{svg}");
    assert!(svg.is_ascii());
}

fn demo() -> Scene {
    let xs = |x0: f64| (0..=100).map(move |i| x0 + 0.005 * i as f64);
    let arch = xs(0.0).map(|x| (x, 0.014 * (std::f64::consts::PI * x / 0.5).sin()));
    let low = xs(0.3).map(|x| (x, 0.0075 * (std::f64::consts::PI * (x - 0.3) / 0.5).sin()));
    let roof = [(0.05, 0.014), (0.55, 0.014), (0.55, 0.009), (1.0, 0.009)];
    Scene::new("Inchworm under a step roof (demonstration)")
        .with_styled_curve(Curve::new("arched, t = 0 s (peak 14.0 mm)", arch).filled())
        .with_styled_curve(Curve::new("shifted & lower, t = 4 s (peak 7.5 mm)", low).dashed())
        .with_roof(roof)
        .with_safety_line(roof.map(|(x, y)| (x, y - 0.001)))
        .with_marker(0.0, 0.0, "rear foot")
        .with_marker(0.5, 0.0, "front foot")
        .with_marker(0.25, 0.014, "roof contact")
        .with_marker(0.3, 0.0, "")
        .with_marker(0.8, 0.0, "")
        .with_note("Robot 0.5 m long, 5 actuators; roof steps down 14 \u{2192} 9 mm at x = 55 cm, safety margin 1 mm.")
        .with_note("Contact points are marked with circles.")
}

#[test]
fn demo_is_sound_and_states_its_stretch() {
    let svg = render_svg(&demo(), &SvgOptions::default());
    assert_sound(&svg);
    assert!(svg.contains("x (cm)") && svg.contains("height &#215;"));
    assert!(svg.contains(PALETTE[0]) && svg.contains(PALETTE[1]) && svg.contains(SAFETY));
    let fixed = render_svg(&demo(), &SvgOptions { y_stretch: Some(10.0), ..SvgOptions::default() });
    assert_sound(&fixed);
    assert!(fixed.contains("stretched &#215;10<"));
    // The automatic factor is round and lets everything fit.
    let layout = Layout::new(&demo(), &SvgOptions::default());
    assert_eq!(nice_factor(layout.stretch), layout.stretch);
    let f = layout.frame;
    assert!(f.y0 < -0.0001 && f.y1 > 0.0141 && f.x0 < 0.0 && f.x1 > 0.8, "{f:?}");
    assert!((f.h / (f.y1 - f.y0)) / (f.w / (f.x1 - f.x0)) - layout.stretch < 1e-9);
}

#[test]
fn degenerate_scenes_still_make_sound_pictures() {
    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300];
    let scenes = vec![
        Scene::new(""),
        Scene::new("one point").with_curve("p", [(0.25, 0.01)]),
        Scene::new("flat").with_curve("f", [(0.0, 0.0), (0.5, 0.0)]).with_marker(0.1, 0.0, "m"),
        Scene::new("bad").with_curve("b", bad.map(|v| (v, v))).with_roof(bad.map(|v| (0.0, v))).with_ground(f64::NAN),
        Scene::new("gaps").with_styled_curve(Curve::new("g", [(0.0, 0.0), (f64::NAN, 0.0), (0.3, 0.01)]).filled()),
        Scene::new("huge").with_curve("h", [(-1e12, -1e12), (1e12, 1e12)]).with_marker(1e12, 0.0, "far"),
        Scene::new("tiny").with_curve("t", [(0.0, 0.0), (1e-10, 1e-12)]),
        Scene::new("ranges")
            .with_curve("r", [(0.0, 0.0), (1.0, 1.0)])
            .with_x_range(0.4, 0.4000001)
            .with_y_range(2.0, 1.0),
        Scene::new("far window").with_curve("r", [(0.0, 0.0), (1.0, 0.01)]).with_x_range(5.0, 6.0),
        Scene::new("steep").with_curve("s", [(0.0, 0.0), (1e-6, 1e6)]).with_ground(1e9),
        Scene::new("no colour")
            .with_styled_curve(Curve::new("", [(0.0, 0.0), (1.0, 0.0)]).with_color(" ").with_width(f64::NAN)),
    ];
    let options = [
        SvgOptions::default(),
        SvgOptions { width_px: 0, height_px: u32::MAX, y_stretch: Some(f64::NAN) },
        SvgOptions { width_px: 400, height_px: 200, y_stretch: Some(1e300) },
        SvgOptions { y_stretch: Some(-3.0), ..SvgOptions::default() },
    ];
    for scene in &scenes {
        for o in &options {
            assert_sound(&render_svg(scene, o));
        }
    }
    // Many notes and legend entries make the picture taller instead of crushing the plot.
    let mut crowded = Scene::new("crowded");
    for i in 0..30 {
        crowded =
            crowded.with_note(format!("note {i}")).with_curve(format!("curve number {i}"), [(0.0, 0.0), (0.5, 0.01)]);
    }
    let layout = Layout::new(&crowded, &SvgOptions::default());
    assert!(layout.frame.h >= MIN_PLOT_H && layout.height > 360.0);
    assert_sound(&render_svg(&crowded, &SvgOptions::default()));
}

#[test]
fn text_is_escaped() {
    let nasty = "a<b & \"c\" 'd' >\u{1} \u{3bc}m";
    let scene = Scene::new(nasty)
        .with_styled_curve(Curve::new(nasty, [(0.0, 0.0), (0.5, 0.01)]).with_color("\"><script>"))
        .with_marker(0.1, 0.0, nasty)
        .with_note(nasty);
    let svg = render_svg(&scene, &SvgOptions::default());
    assert_sound(&svg);
    assert!(svg.contains("a&lt;b &amp; &quot;c&quot; &#39;d&#39; &gt;  &#956;m"), "{svg}");
    assert!(!svg.contains("<script>") && !svg.contains("<b"));
}

#[test]
fn coordinates_map_to_the_plot_edges() {
    let scene = Scene::new("map")
        .with_styled_curve(Curve::new("c", [(0.1, 0.0), (0.3, 0.02)]).with_color("#123456"))
        .with_x_range(0.1, 0.3)
        .with_y_range(0.0, 0.02);
    let layout = Layout::new(&scene, &SvgOptions::default());
    let f = layout.frame;
    assert_eq!((f.px(0.1), f.px(0.3)), (f.left, f.left + f.w));
    assert!(f.py(f.y0) == f.top + f.h && (f.py(f.y1) - f.top).abs() < 1e-9);
    let svg = render_svg(&scene, &SvgOptions::default());
    let line = svg.lines().find(|l| l.contains("#123456") && l.starts_with("<polyline")).unwrap();
    let first = line.split('"').nth(1).unwrap().split(' ').next().unwrap();
    let (x, y): (f64, f64) = {
        let mut it = first.split(',').map(|v| v.parse().unwrap());
        (it.next().unwrap(), it.next().unwrap())
    };
    assert!((x - f.left).abs() < 0.006, "{x} vs {}", f.left);
    assert!((y - f.py(0.0)).abs() < 0.006);
    let clip = format!(r#"<rect x="{}" y="{}""#, N(f.left), N(f.top));
    assert!(svg.contains(&clip), "{clip}");
}

#[test]
fn bad_options_are_named() {
    assert!(SvgOptions::default().validate().is_ok());
    let e = SvgOptions { width_px: 10, ..SvgOptions::default() }.validate().unwrap_err().to_string();
    assert!(e.contains("SVG width"), "{e}");
    let e = SvgOptions { y_stretch: Some(f64::NAN), ..SvgOptions::default() }.validate().unwrap_err().to_string();
    assert!(e.contains("height stretch"), "{e}");
}
