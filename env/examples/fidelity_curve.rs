//! The small-slope crawl model against the geometrically exact elastica, as a function of
//! the shape's maximum slope: `fidelity_curve [shapes] [cycles] [picture.svg]`.
//!
//! Static shapes: uniformly random voltage sets within the command limits (seeded) and the
//! large-arch family `t · (−950, −1500, −1430, −1290, −1380) V`; for each, the small-slope
//! shape and the elastica (`large_deflection` with blend 1) on flat ground, compared as a
//! camera sees them: heights at equal horizontal distance from the back end (RMS and max
//! over 400 points of the shorter span), and the contraction `L − span`. Crawl: forward
//! gaits with the same arch voltages, run `cycles` cycles at `fidelity = "small_slope"` and
//! `"exact"`; the last cycle's displacement is compared. Rows are bins of the maximum slope
//! (the small-slope `max |w'|`, the quantity the `auto` fidelity decides on). With a third
//! argument, the same points as a picture (SVG, log scale): every shape's RMS and largest
//! height error and every compared gait's displacement difference against its slope, with the
//! `auto` threshold and the 0.1 mm tolerance (the README's `docs/fidelity_error.svg`).
use inchworm::elastica::{solve_elastica, ElasticaOptions};
use inchworm::math::Rng;
use inchworm::plant::Profile;
use inchworm::robot::Robot;
use inchworm::sim::{CrawlOptions, Crawler, Fidelity, Gait, AUTO_SLOPE_THRESHOLD};
use plotters::prelude::*;

/// Points of the height comparison.
const POINTS: usize = 400;
/// The slope bins (rad): lower edges.
const BINS: [f64; 12] = [0.0, 0.05, 0.1, 0.12, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.6, 0.7];

/// Height of a profile at horizontal distance `x` from the back end (its curve between
/// nodes, inverted by bisection on the monotone x(s)).
fn height_at_x(p: &dyn Profile, x: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, p.length());
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if p.point(mid).0 < x {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    p.height(0.5 * (lo + hi))
}

/// One compared shape.
struct Row {
    slope: f64,
    exact_slope: f64,
    rms: f64,
    max: f64,
    contraction: f64,
    /// Displacement per cycle (m) of the small-slope and the exact crawl, and the larger
    /// near-tie ambiguity of the two.
    crawl: Option<(f64, f64, f64)>,
}

/// A near-tie ambiguity above this (m, 0.1 mm; the paper's gait has 33 µm) leaves a gait out
/// of the displacement comparison.
const AMBIGUOUS: f64 = 1e-4;

fn compare(robot: &Robot, v: &[f64], cycles: usize) -> Option<Row> {
    let small = robot.solve_shape(v).ok()?;
    let exact = solve_elastica(&robot.problem(v).ok()?, &ElasticaOptions::default(), None).ok()?;
    let span = small.span().min(exact.span());
    let (mut sum, mut max) = (0.0f64, 0.0f64);
    for k in 0..POINTS {
        let x = span * k as f64 / (POINTS - 1) as f64;
        let d = height_at_x(&small, x) - height_at_x(&exact, x);
        sum += d * d;
        max = max.max(d.abs());
    }
    let crawl = (cycles > 0).then(|| {
        let per_cycle = |fidelity: Fidelity| -> Option<(f64, f64)> {
            let options = CrawlOptions { fidelity, ..CrawlOptions::default() };
            let mut c = Crawler::new(robot.clone(), options, 0.0).ok()?;
            let gait = Gait::forward(v).ok()?;
            let mut last = (0.0, 0.0);
            for _ in 0..cycles {
                let r = c.run_cycle(&gait, None, |_, _| {}).ok()?;
                last = (r.displacement, r.ambiguity);
            }
            Some(last)
        };
        (per_cycle(Fidelity::SmallSlope), per_cycle(Fidelity::Exact))
    });
    let crawl = match crawl {
        Some((Some(a), Some(b))) => Some((a.0, b.0, a.1.max(b.1))),
        _ => None,
    };
    Some(Row {
        slope: small.max_slope(),
        exact_slope: exact.max_angle(),
        rms: (sum / POINTS as f64).sqrt(),
        max,
        contraction: small.contraction() - exact.contraction(),
        crawl,
    })
}

fn main() {
    let shapes: usize = std::env::args().nth(1).map(|a| a.parse().expect("shapes: a number")).unwrap_or(200);
    let cycles: usize = std::env::args().nth(2).map(|a| a.parse().expect("cycles: a number")).unwrap_or(3);
    let robot = Robot::default_robot();
    let limits = robot.limits;
    let mut rng = Rng::seed_from_u64(16);
    let mut sets: Vec<Vec<f64>> = (1..=20)
        .map(|k| [-950.0, -1500.0, -1430.0, -1290.0, -1380.0].iter().map(|v| v * k as f64 / 20.0).collect())
        .collect();
    sets.extend((0..shapes).map(|_| (0..5).map(|_| limits.from_unit(rng.range(-1.0, 1.0))).collect()));
    let rows: Vec<Row> = sets.iter().filter_map(|v| compare(&robot, v, cycles)).collect();
    println!("{} of {} shapes solved by both models; crawl over {cycles} cycles", rows.len(), sets.len());
    println!(
        "| max slope (rad) | shapes | exact max angle (median) | shape RMS error: median / max (mm) | max error: median / max (mm) | contraction diff.: max (mm) | gaits with near-tie ambiguity ≤ 0.1 mm | their displacement per cycle diff.: median / max (mm) |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for (i, &lo) in BINS.iter().enumerate() {
        let hi = BINS.get(i + 1).copied().unwrap_or(f64::INFINITY);
        let bin: Vec<&Row> = rows.iter().filter(|r| r.slope >= lo && r.slope < hi).collect();
        if bin.is_empty() {
            continue;
        }
        let median = |mut xs: Vec<f64>| -> f64 {
            xs.sort_by(f64::total_cmp);
            xs[xs.len() / 2]
        };
        let top = |xs: &[f64]| xs.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let rms: Vec<f64> = bin.iter().map(|r| r.rms * 1e3).collect();
        let max: Vec<f64> = bin.iter().map(|r| r.max * 1e3).collect();
        let con: Vec<f64> = bin.iter().map(|r| r.contraction * 1e3).collect();
        let crawl: Vec<f64> = bin
            .iter()
            .filter_map(|r| r.crawl.filter(|c| c.2 <= AMBIGUOUS).map(|(a, b, _)| (a - b).abs() * 1e3))
            .collect();
        let exact: Vec<f64> = bin.iter().map(|r| r.exact_slope).collect();
        let range = if hi.is_finite() { format!("{lo:.2}–{hi:.2}") } else { format!("≥ {lo:.2}") };
        let crawl_cell = if crawl.is_empty() {
            "-".to_string()
        } else {
            format!("{:.4} / {:.4}", median(crawl.clone()), top(&crawl))
        };
        println!(
            "| {range} | {} | {:.2} | {:.4} / {:.4} | {:.4} / {:.4} | {:.4} | {} | {crawl_cell} |",
            bin.len(),
            median(exact),
            median(rms.clone()),
            top(&rms),
            median(max.clone()),
            top(&max),
            top(&con),
            crawl.len(),
        );
    }
    if let Some(path) = std::env::args().nth(3) {
        let svg = picture(&rows).expect("the picture draws");
        std::fs::write(&path, svg).unwrap_or_else(|e| panic!("writing {path}: {e}"));
        println!("picture: {path}");
    }
    if std::env::var_os("FIDELITY_ROWS").is_some() {
        for r in &rows {
            println!("row {:.4} {:.4} {:.6} {:.6}", r.slope, r.exact_slope, r.rms * 1e3, r.max * 1e3);
        }
    }
}

/// Errors below this (mm) are drawn at it (the log axis' floor).
const FLOOR_MM: f64 = 1e-5;

/// A labelled, coloured set of points of the picture.
type PointSeries<'a> = (&'a str, RGBColor, Vec<(f64, f64)>);

/// The error points against the slope as an SVG document (log scale).
fn picture(rows: &[Row]) -> Result<String, String> {
    let mut svg = String::new();
    {
        let area = SVGBackend::with_string(&mut svg, (720, 440)).into_drawing_area();
        area.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&area)
            .caption("small-slope model vs geometrically exact elastica", ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0f64..0.9f64, (FLOOR_MM..20.0f64).log_scale())
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("maximum slope of the small-slope shape (rad)")
            .y_desc("error (mm)")
            .y_label_formatter(&|v| format!("{v:e}"))
            .light_line_style(RGBColor(0xEE, 0xEE, 0xEE))
            .draw()
            .map_err(|e| e.to_string())?;
        let clip = |mm: f64| mm.max(FLOOR_MM);
        let series: [PointSeries; 3] = [
            (
                "shape: largest height error",
                RGBColor(0xE6, 0x9F, 0x00),
                rows.iter().map(|r| (r.slope, clip(r.max * 1e3))).collect(),
            ),
            (
                "shape: RMS height error",
                RGBColor(0x00, 0x72, 0xB2),
                rows.iter().map(|r| (r.slope, clip(r.rms * 1e3))).collect(),
            ),
            (
                "gait: displacement per cycle difference (no near-tie)",
                RGBColor(0x00, 0x9E, 0x73),
                rows.iter()
                    .filter_map(|r| {
                        r.crawl.filter(|c| c.2 <= AMBIGUOUS).map(|(a, b, _)| (r.slope, clip((a - b).abs() * 1e3)))
                    })
                    .collect(),
            ),
        ];
        for (label, color, points) in series {
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(|e| e.to_string())?
                .label(label)
                .legend(move |(x, y)| Circle::new((x, y), 4, color.filled()));
        }
        let red = RGBColor(0xCC, 0x33, 0x33);
        chart
            .draw_series(LineSeries::new([(0.0, 0.1), (0.9, 0.1)], red.stroke_width(1)))
            .map_err(|e| e.to_string())?
            .label("tolerance 0.1 mm")
            .legend(move |(x, y)| PathElement::new([(x - 8, y), (x + 8, y)], red));
        let grey = RGBColor(0x55, 0x55, 0x55);
        let threshold = AUTO_SLOPE_THRESHOLD;
        chart
            .draw_series(LineSeries::new([(threshold, FLOOR_MM), (threshold, 20.0)], grey.stroke_width(1)))
            .map_err(|e| e.to_string())?
            .label(format!("auto threshold {threshold} rad"))
            .legend(move |(x, y)| PathElement::new([(x - 8, y), (x + 8, y)], grey));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(0xCC, 0xCC, 0xCC))
            .draw()
            .map_err(|e| e.to_string())?;
        area.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
