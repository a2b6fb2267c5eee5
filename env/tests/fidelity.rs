//! The crawl at large slopes: the exact (elastica) crawl against the small-slope one on the
//! paper's gaits, the exact crawl's static shapes against the elastica's own on a large arch,
//! the `auto` hand-over, determinism and snapshots, and the slope every step reports.

use inchworm::elastica::{solve_elastica, ElasticaOptions};
use inchworm::math::Rng;
use inchworm::rl::{Env, EnvConfig, TaskKind};
use inchworm::robot::Robot;
use inchworm::sim::{CrawlOptions, Crawler, Fidelity, Gait, AUTO_SLOPE_THRESHOLD, CRAWL_ELASTICA_SEGMENTS};

/// The large arch a PPO policy found on Gait-v0 (issue 16): peak 8 cm, slope 0.75 rad.
const LARGE_ARCH: [f64; 5] = [-950.0, -1500.0, -1430.0, -1290.0, -1380.0];

fn crawler(fidelity: Fidelity) -> Crawler {
    Crawler::new(Robot::default_robot(), CrawlOptions { fidelity, ..CrawlOptions::default() }, 0.0).unwrap()
}

/// The displacement of the last of `cycles` cycles of `gait` (m).
fn per_cycle(fidelity: Fidelity, gait: &Gait, cycles: usize) -> f64 {
    let mut c = crawler(fidelity);
    let mut last = 0.0;
    for _ in 0..cycles {
        last = c.run_cycle(gait, None, |_, _| {}).unwrap().displacement;
    }
    last
}

/// On the paper's gaits (slopes 0.16–0.18 rad) the two models crawl alike: measured
/// differences 0.1–0.3 µm per cycle of 1.1–2.5 mm (`cargo run --release -p inchworm --example
/// fidelity_curve`); the bound is a few times that, far below a micrometre.
#[test]
fn exact_crawl_reproduces_the_small_slope_displacement_on_the_papers_gaits() {
    for v in [PAPER_ARCH, [300.0, 232.0, -1160.0, 232.0, 300.0], [500.0, 500.0, -1500.0, 500.0, 500.0]] {
        let gait = Gait::forward(&v).unwrap();
        let (small, exact) = (per_cycle(Fidelity::SmallSlope, &gait, 3), per_cycle(Fidelity::Exact, &gait, 3));
        assert!(small > 1e-3, "{v:?}: {small} m per cycle");
        assert!((exact - small).abs() < 2e-6, "{v:?}: exact {exact} m vs small-slope {small} m per cycle");
        // Their arches cross the threshold: auto runs the small-slope model on the flatter
        // states and the exact one on the arches, and lands between the two.
        let auto = per_cycle(Fidelity::Auto, &gait, 3);
        assert!((auto - small).abs() < 2e-6 && (auto - exact).abs() < 2e-6, "{v:?}: auto {auto} m per cycle");
    }
}

/// On the large arch the exact crawl's shapes are the elastica's own (solved from scratch at
/// the same voltages and resolution, and micrometres from its default 300 elements), not the
/// small-slope ones, which are millimetres off there.
#[test]
fn exact_crawl_shapes_on_a_large_arch_are_the_elasticas() {
    let robot = Robot::default_robot();
    let mut c = crawler(Fidelity::Exact);
    let c_options = c.options().elastica;
    assert_eq!(c_options.segments, CRAWL_ELASTICA_SEGMENTS);
    let gait = Gait::forward(&LARGE_ARCH).unwrap();
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    c.run_cycle_shapes(&gait, None, |rec, shape| {
        let exact = shape.exact.as_ref().expect("every shape of the exact crawl is exact");
        assert_eq!(rec.fidelity, Fidelity::Exact);
        let problem = robot.problem(&rec.voltages).unwrap();
        let own = solve_elastica(&problem, &c_options, None).unwrap();
        let fine = solve_elastica(&problem, &ElasticaOptions::default(), None).unwrap();
        let (mut off, mut resolution) = (0.0f64, 0.0f64);
        for k in 0..=200 {
            let s = own.length() * k as f64 / 200.0;
            off = off.max((exact.height(s) - own.height(s)).abs()).max((exact.x_of(s) - own.x_of(s)).abs());
            resolution = resolution.max((own.height(s) - fine.height(s)).hypot(own.x_of(s) - fine.x_of(s)));
        }
        // The crawl's resolution against the elastica's default 300 elements (the same
        // today): micrometres at most, far below the small-slope error.
        assert!(resolution < 1e-5, "at {:?} V the crawl's resolution is {resolution} m off", rec.voltages);
        let small_off = (shape.small.peak().0 - own.peak().0).abs();
        if rec.max_slope > worst.0 {
            worst = (rec.max_slope, off, small_off);
        }
        assert!(off < 1e-6, "at {:?} V the crawl's exact shape is {off} m from the elastica's", rec.voltages);
        assert!((rec.max_slope - own.max_angle()).abs() < 1e-6);
    })
    .unwrap();
    assert!(worst.0 > 0.7, "the large arch reaches {} rad", worst.0);
    assert!(worst.2 > 1e-3, "the small-slope peak is {} m off there", worst.2);
}

/// The paper's forward arch (MODEL.md), 0.18 rad.
const PAPER_ARCH: [f64; 5] = [300.0, 258.0, -1292.0, 258.0, 300.0];

/// The paper's arch scaled through the `auto` threshold: auto's displacement per cycle has no jump
/// where a phase starts crossing it (the hand-over move is anchored on the exact model at
/// both ends), and it follows the exact crawl above.
#[test]
fn auto_hands_over_continuously_at_the_threshold() {
    let robot = Robot::default_robot();
    let arch = |t: f64| -> Vec<f64> { PAPER_ARCH.iter().map(|v| v * t).collect() };
    // The scale at which the tallest state of the gait reaches the threshold (bisection).
    let slope = |t: f64| robot.solve_shape(&arch(t)).unwrap().max_slope();
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if slope(mid) < AUTO_SLOPE_THRESHOLD {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let grid: Vec<f64> = (-4..=4).map(|k| hi + 2e-3 * k as f64).collect();
    let run = |f: Fidelity| -> Vec<f64> {
        grid.iter().map(|&t| per_cycle(f, &Gait::forward(&arch(t)).unwrap(), 2)).collect()
    };
    let (small, auto, exact) = (run(Fidelity::SmallSlope), run(Fidelity::Auto), run(Fidelity::Exact));
    let steps = |d: &[f64]| d.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0f64, f64::max);
    // Below the crossing auto is the small-slope crawl.
    for k in 0..4 {
        assert_eq!(auto[k], small[k], "scale {}", grid[k]);
    }
    // The largest change between neighbouring scales is no larger than either model's own
    // (their smooth variation with the arch), plus the models' difference there.
    let model_gap = small.iter().zip(&exact).map(|(a, b)| (a - b).abs()).fold(0.0f64, f64::max);
    let bound = steps(&small).max(steps(&exact)) + model_gap;
    assert!(steps(&auto) <= bound, "auto jumps by {} m, the models vary by at most {bound} m", steps(&auto));
    assert!(model_gap < 2e-6, "at the threshold the models differ by {model_gap} m per cycle");
}

/// Random actions on RoofCrawl with `fidelity = "auto"`: two environments of one seed agree bit
/// for bit, and a snapshot restores the rest of the run exactly.
#[test]
fn auto_is_bit_deterministic_and_snapshots_restore_it() {
    let config = EnvConfig::from_json(r#"{"fidelity": "auto", "substeps": 4}"#).unwrap();
    let run = |env: &mut Env, seed: u64, steps: usize| -> Vec<(Vec<f32>, u64, u64)> {
        let mut rng = Rng::seed_from_u64(seed);
        let mut obs = vec![0.0f32; env.observation_space().len()];
        (0..steps)
            .map(|_| {
                let action: Vec<f32> = (0..5).map(|_| rng.range(-1.0, 1.0) as f32).collect();
                let o = env.step(&action, &mut obs).unwrap();
                (obs.clone(), o.reward.to_bits(), o.max_slope.to_bits())
            })
            .collect()
    };
    let mut a = Env::new(TaskKind::RoofCrawl, &config).unwrap();
    let mut b = Env::new(TaskKind::RoofCrawl, &config).unwrap();
    let mut obs = vec![0.0f32; a.observation_space().len()];
    a.reset(Some(3), &mut obs).unwrap();
    b.reset(Some(3), &mut obs).unwrap();
    assert_eq!(run(&mut a, 9, 6), run(&mut b, 9, 6));
    let saved = a.snapshot().unwrap();
    assert!(saved.starts_with(b"IWSNAP06"));
    let later = run(&mut a, 10, 6);
    b.restore(&saved).unwrap();
    assert_eq!(run(&mut b, 10, 6), later, "restored from the snapshot");
    // A snapshot of the old format is refused by name.
    let mut old = saved.clone();
    old[..8].copy_from_slice(b"IWSNAP05");
    let e = b.restore(&old).unwrap_err().to_string();
    assert!(e.contains("IWSNAP"), "{e}");
}

/// A policy's steps report their largest slope and the model that produced it: the large
/// arch is flagged (small-slope by default, exact under auto) and random actions' steep steps
/// are exact under auto, small-slope below the threshold.
#[test]
fn large_slope_steps_are_flagged_in_the_step_outcome() {
    let limits = Robot::default_robot().limits;
    let action: Vec<f32> =
        LARGE_ARCH.iter().map(|&v| (if v < 0.0 { -v / limits.min } else { v / limits.max }) as f32).collect();
    let mut slopes = Vec::new();
    for (json, expected) in
        [(r#"{"fidelity": "small_slope"}"#, Fidelity::SmallSlope), (r#"{"fidelity": "auto"}"#, Fidelity::Exact)]
    {
        let mut env = Env::new(TaskKind::RoofCrawl, &EnvConfig::from_json(json).unwrap()).unwrap();
        let mut obs = vec![0.0f32; env.observation_space().len()];
        env.reset(Some(1), &mut obs).unwrap();
        let o = env.step(&action, &mut obs).unwrap();
        assert!(o.max_slope > 0.7, "{json}: {}", o.max_slope);
        assert_eq!(o.fidelity, expected, "{json}");
        slopes.push(o.max_slope);
    }
    assert!(slopes[1] > slopes[0], "the exact arch is steeper than the small-slope one: {slopes:?}");
    let mut env = Env::new(TaskKind::Gait, &EnvConfig::from_json(r#"{"fidelity": "auto"}"#).unwrap()).unwrap();
    let mut obs = vec![0.0f32; env.observation_space().len()];
    env.reset(Some(2), &mut obs).unwrap();
    let mut rng = Rng::seed_from_u64(5);
    let (mut steep, mut gentle) = (0, 0);
    for _ in 0..30 {
        let action: Vec<f32> = (0..5).map(|_| rng.range(-1.0, 1.0) as f32).collect();
        let o = env.step(&action, &mut obs).unwrap();
        if o.terminated {
            env.reset(None, &mut obs).unwrap();
        }
        assert!(o.max_slope.is_finite() && o.max_slope >= 0.0);
        if o.fidelity == Fidelity::Exact {
            steep += 1;
            assert!(o.max_slope >= AUTO_SLOPE_THRESHOLD * 0.9, "an exact step of {} rad", o.max_slope);
        } else {
            gentle += 1;
            assert!(o.max_slope < AUTO_SLOPE_THRESHOLD, "a small-slope step of {} rad", o.max_slope);
        }
    }
    assert!(steep > 0 && gentle > 0, "{steep} exact and {gentle} small-slope steps");
}

/// The option is checked with a message naming it, and does not apply to TargetShape.
#[test]
fn the_fidelity_option_is_checked() {
    let e = EnvConfig::from_json(r#"{"fidelity": "precise"}"#).unwrap_err().to_string();
    assert!(e.contains("fidelity"), "{e}");
    let e = Env::new(TaskKind::TargetShape, &EnvConfig::from_json(r#"{"fidelity": "exact"}"#).unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("fidelity"), "{e}");
}

/// `inchworm crawl --fidelity`: the exact crawl of the large arch reports its slope and how
/// many cycles were exact; a bad value is named.
#[test]
fn the_cli_crawls_at_the_chosen_fidelity() {
    let crawl = |fidelity: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_inchworm"))
            .args([
                "crawl",
                "--voltages",
                "-950,-1500,-1430,-1290,-1380",
                "--cycles",
                "1",
                "--json",
                "--fidelity",
                fidelity,
            ])
            .output()
            .unwrap()
    };
    let out = crawl("exact");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["fidelity"], "exact");
    assert_eq!(json["exact_cycles"], 1);
    assert!(json["max_slope_per_cycle_rad"][0].as_f64().unwrap() > 0.7);
    let out = crawl("precise");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--fidelity") && err.contains("precise"), "{err}");
}
