//! The geometrically exact (elastica) shape solver against closed forms, an independent
//! shooting integration, the PyElastica shapes of `reference.json`, and its own invariants
//! (reaction balance, mirror symmetry, mesh convergence, warm starts, bad inputs).
//!
//! Timing (ignored by default):
//! `CARGO_TARGET_DIR=/work/target-elastica cargo test --release -p inchworm --test elastica -- --ignored --nocapture`

use inchworm::beam::{Cell, ObstacleProfile, ShapeProblem, ShapeSolver, SolverOptions, Support, SupportKind};
use inchworm::elastica::{solve_elastica, ElasticaOptions, ElasticaShape};
use inchworm::error::Error;
use inchworm::robot::Robot;
use serde_json::Value;

const PAPER_ARCH: [f64; 5] = [300.0, 258.0, -1292.0, 258.0, 300.0];

fn reference() -> Value {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/reference.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

fn solve(v: &[f64], segments: usize) -> ElasticaShape {
    let robot = Robot::default_robot();
    let opts = ElasticaOptions { segments, ..ElasticaOptions::default() };
    solve_elastica(&robot.problem(v).unwrap(), &opts, None).unwrap()
}

fn free_rod(length: f64, curvature: f64, load: f64) -> ShapeProblem {
    ShapeProblem {
        length,
        cells: vec![Cell { start: 0.0, end: length, stiffness: 5e-3, curvature, load }],
        point_loads: vec![],
        supports: vec![],
        ground: None,
        roof: None,
    }
}

fn clamp_at_zero() -> Support {
    Support { s: 0.0, kind: SupportKind::Clamped, height: 0.0, slope: 0.0 }
}

#[test]
fn free_rod_without_gravity_is_a_circular_arc() {
    let (l, k) = (0.5, 6.0); // κL = 3 rad: far from small slopes
    let mut worst = [0.0f64; 2];
    for (i, segments) in [300, 600].into_iter().enumerate() {
        let opts = ElasticaOptions { segments, ..ElasticaOptions::default() };
        for supports in [vec![], vec![clamp_at_zero()]] {
            let mut p = free_rod(l, k, 0.0);
            p.supports = supports;
            let shape = solve_elastica(&p, &opts, None).unwrap();
            // Align the back end: position at the origin, tangent horizontal.
            let (x0, y0, t0) = (shape.x()[0], shape.y()[0], shape.theta()[0]);
            assert!(x0 == 0.0 && y0.abs() < 1e-15 && t0.abs() < 1e-12);
            let (c, s) = (t0.cos(), t0.sin());
            for (j, &sj) in shape.s().iter().enumerate() {
                // The intrinsic curvature is κ everywhere: tangent = κ s, to rounding.
                assert!((shape.theta()[j] - t0 - k * sj).abs() < 1e-12, "tangent at s = {sj}");
                let (dx, dy) = (shape.x()[j] - x0, shape.y()[j] - y0);
                let (xr, yr) = (c * dx + s * dy, -s * dx + c * dy);
                let err = (xr - (k * sj).sin() / k).hypot(yr - (1.0 - (k * sj).cos()) / k);
                worst[i] = worst[i].max(err);
            }
            let sm = 0.1234;
            assert!((shape.height(sm) - (1.0 - (k * sm).cos()) / k).abs() < 1e-5);
            assert!((shape.contraction() - (l - (k * l).sin() / k)).abs() < 1e-5);
            assert!(shape.reactions().iter().all(|r| r.force.abs() < 1e-12));
        }
    }
    // Straight segments of length h at the midpoint angles: positions are O((κh)²) off
    // the arc, quartering with each halving of h.
    println!("arc position error: {:.3e} m at 300 segments, {:.3e} m at 600", worst[0], worst[1]);
    assert!(worst[0] < 3e-6 && worst[1] < 0.3 * worst[0]);
}

/// Heavy clamped cantilever by shooting: θ' = κ + M/EI, M' = q (ℓ − s) cos θ, θ(0) = 0,
/// M(ℓ) = 0, RK4 with 20000 steps, secant on M(0).
fn shooting_cantilever(l: f64, ei: f64, k: f64, q: f64) -> (f64, f64) {
    let run = |m0: f64| -> (f64, f64, f64) {
        let n = 20000;
        let h = l / n as f64;
        let f = |s: f64, u: [f64; 4]| -> [f64; 4] { [k + u[1] / ei, q * (l - s) * u[0].cos(), u[0].cos(), u[0].sin()] };
        let mut u = [0.0, m0, 0.0, 0.0];
        for i in 0..n {
            let s = i as f64 * h;
            let add =
                |u: [f64; 4], d: [f64; 4], c: f64| [u[0] + c * d[0], u[1] + c * d[1], u[2] + c * d[2], u[3] + c * d[3]];
            let k1 = f(s, u);
            let k2 = f(s + h / 2.0, add(u, k1, h / 2.0));
            let k3 = f(s + h / 2.0, add(u, k2, h / 2.0));
            let k4 = f(s + h, add(u, k3, h));
            for c in 0..4 {
                u[c] += h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]);
            }
        }
        (u[1], u[2], u[3])
    };
    let (mut a, mut b) = (-q * l * l / 2.0, -q * l * l / 2.0 * 0.9);
    let (mut fa, mut fb) = (run(a).0, run(b).0);
    for _ in 0..30 {
        if fb == fa {
            break;
        }
        let c = b - fb * (b - a) / (fb - fa);
        a = b;
        fa = fb;
        b = c;
        fb = run(b).0;
    }
    let (_, x, y) = run(b);
    (x, y)
}

#[test]
fn heavy_cantilever_matches_shooting_and_the_small_slope_limit() {
    let (l, ei) = (0.1, 5.0382e-3);
    let opts = ElasticaOptions::default();
    for (k, q) in [(1.9, 0.4708), (8.0, 3.0), (0.0, 2.0)] {
        let mut p = free_rod(l, k, q);
        p.cells[0].stiffness = ei;
        p.supports = vec![clamp_at_zero()];
        let shape = solve_elastica(&p, &opts, None).unwrap();
        let (x, y) = shooting_cantilever(l, ei, k, q);
        let tip = shape.height(l);
        assert!((tip - y).abs() < 1e-6 * l, "κ {k}, q {q}: tip {tip} vs shooting {y}");
        assert!((shape.x_of(l) - x).abs() < 1e-6 * l);
        let small = k * l * l / 2.0 - q * l.powi(4) / (8.0 * ei);
        println!(
            "cantilever κ {k} q {q}: elastica tip {tip:.9e}, shooting {y:.9e} (diff {:.1e}), small-slope {small:.6e}",
            tip - y
        );
        assert!((tip - small).abs() < 0.05 * small.abs().max(1e-6));
        assert!((shape.total_reaction() - q * l).abs() < 1e-10);
    }
}

#[test]
fn every_reference_case_matches_pyelastica() {
    let robot = Robot::default_robot();
    println!(
        "{:>28} | {:>9} {:>9} {:>9} | {:>9} {:>9} | {:>9} {:>9}",
        "volts", "rms mm", "max mm", "dpeak cm", "dcontr cm", "ss rms mm", "ss dpeak", "ss-ours"
    );
    for case in reference()["cases"].as_array().unwrap() {
        let v = floats(&case["volts"]);
        let e = &case["elastica"];
        let shape = solve_elastica(&robot.problem(&v).unwrap(), &ElasticaOptions::default(), None).unwrap();
        let (s, y) = (floats(&e["shape"]["s_m"]), floats(&e["shape"]["y_m"]));
        let ours: Vec<f64> = s.iter().map(|&si| shape.height(si)).collect();
        let rms = (ours.iter().zip(&y).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / y.len() as f64).sqrt();
        let max = ours.iter().zip(&y).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let dpeak = shape.peak().0 * 100.0 - e["peak_height_cm"].as_f64().unwrap();
        let dcontr = shape.contraction() * 100.0 - e["contraction_cm"].as_f64().unwrap();
        let ss = &case["small_slope"];
        let ys = floats(&ss["shape"]["y_m"]);
        let ss_rms = (ys.iter().zip(&y).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / y.len() as f64).sqrt();
        let ss_ours = (ys.iter().zip(&ours).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / y.len() as f64).sqrt();
        let ss_dpeak = ss["peak_height_cm"].as_f64().unwrap() - e["peak_height_cm"].as_f64().unwrap();
        println!(
            "{:>28} | {:>9.5} {:>9.5} {:>+9.5} | {:>+9.5} {:>9.5} | {:>+9.5} {:>9.5}  it {}",
            format!("{v:?}"),
            rms * 1e3,
            max * 1e3,
            dpeak,
            dcontr,
            ss_rms * 1e3,
            ss_dpeak,
            ss_ours * 1e3,
            shape.iterations()
        );
        assert!(rms <= 1e-4, "{v:?}: RMS {rms} m");
        assert!(dpeak.abs() <= 0.01, "{v:?}: peak off by {dpeak} cm");
        assert!((shape.total_reaction() - shape.total_load()).abs() <= 1e-6 * shape.total_load());
    }
}

#[test]
fn reactions_balance_the_weight() {
    let robot = Robot::default_robot();
    for v in [PAPER_ARCH, [520.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, -1500.0], [0.0; 5]] {
        let shape = solve(&v, 300);
        let w = robot.weight();
        assert!((shape.total_reaction() - w).abs() <= 1e-6 * w, "{v:?}: {} vs {w}", shape.total_reaction());
        assert!(shape.reactions().iter().all(|r| r.force >= 0.0 && r.ground));
        for j in 0..shape.s().len() {
            assert!(shape.y()[j] >= -1e-11, "{v:?}: node {j} below ground");
        }
    }
}

#[test]
fn reversed_voltages_mirror_the_shape() {
    for v in [[520.0, 0.0, 0.0, 0.0, 0.0], [520.0, 520.0, -1500.0, 520.0, 0.0], [0.0, 0.0, 0.0, 0.0, -1500.0]] {
        let mut r = v;
        r.reverse();
        let (a, b) = (solve(&v, 300), solve(&r, 300));
        let l = a.length();
        for k in 0..=200 {
            let s = l * k as f64 / 200.0;
            let d = a.height(s) - b.height(l - s);
            assert!(d.abs() < 1e-9, "{v:?} at s = {s}: {d}");
        }
        assert!((a.contraction() - b.contraction()).abs() < 1e-10);
    }
}

#[test]
fn mesh_refinement_converges() {
    for v in [PAPER_ARCH, [520.0, 0.0, 0.0, 0.0, 0.0], [0.0, 520.0, -1500.0, 520.0, 0.0], [0.0, 0.0, 0.0, 0.0, -1500.0]]
    {
        let (a, b, c) = (solve(&v, 300), solve(&v, 600), solve(&v, 2400));
        let mut d_ab = 0.0f64;
        let mut d_bc = 0.0f64;
        for k in 0..=500 {
            let s = 0.5 * k as f64 / 500.0;
            d_ab = d_ab.max((a.height(s) - b.height(s)).abs());
            d_bc = d_bc.max((b.height(s) - c.height(s)).abs());
        }
        println!(
            "{v:?}: max |y300 − y600| = {:.3e} mm, |y600 − y2400| = {:.3e} mm; peak {:.6} {:.6} {:.6} cm",
            d_ab * 1e3,
            d_bc * 1e3,
            a.peak().0 * 100.0,
            b.peak().0 * 100.0,
            c.peak().0 * 100.0
        );
        assert!(d_ab < 1e-6, "{v:?}: N vs 2N differ by {d_ab} m");
        assert!((a.contraction() - b.contraction()).abs() < 1e-6);
    }
}

#[test]
fn warm_start_gives_the_same_answer_in_fewer_iterations() {
    let robot = Robot::default_robot();
    let opts = ElasticaOptions::default();
    let solve_from =
        |v: &[f64], warm: Option<&ElasticaShape>| solve_elastica(&robot.problem(v).unwrap(), &opts, warm).unwrap();
    // A cold solve starts from the small-slope solution; where slopes are large that is
    // farther from the answer than a nearby elastica shape (1 V away: the step of a
    // finite-difference Jacobian in a fit).
    let big = [1000.0, 1000.0, -3000.0, 1000.0, 1000.0];
    let cold = solve_from(&big, None);
    let warm = solve_from(&big, Some(&solve_from(&[1000.0, 1000.0, -3001.0, 1000.0, 1000.0], None)));
    println!("×2 arch: cold {} iterations, warm from 1 V away {}", cold.iterations(), warm.iterations());
    assert!(!cold.was_warm() && warm.was_warm());
    assert!(warm.iterations() < cold.iterations());
    for j in 0..cold.s().len() {
        assert!((cold.y()[j] - warm.y()[j]).abs() < 1e-10, "node {j}");
    }
    // The paper arch from starts 1 V and ~10 V away, and from a solution on another mesh.
    let cold = solve_from(&PAPER_ARCH, None);
    let one = solve_from(&[300.0, 258.0, -1291.0, 258.0, 300.0], None);
    let ten = solve_from(&[310.0, 250.0, -1280.0, 262.0, 295.0], None);
    let coarse = solve_elastica(
        &robot.problem(&[310.0, 250.0, -1280.0, 262.0, 295.0]).unwrap(),
        &ElasticaOptions { segments: 200, ..opts },
        None,
    )
    .unwrap();
    for (name, start) in [("1 V", &one), ("10 V", &ten), ("10 V, other mesh", &coarse)] {
        let warm = solve_from(&PAPER_ARCH, Some(start));
        assert!(warm.was_warm());
        println!("paper arch warm from {name}: {} iterations (cold: {})", warm.iterations(), cold.iterations());
        for j in 0..cold.s().len() {
            assert!((cold.y()[j] - warm.y()[j]).abs() < 1e-10, "{name}: node {j}");
        }
        assert_eq!(cold.contacts().len(), warm.contacts().len());
        assert!(warm.iterations() <= cold.iterations() + 2);
    }
}

#[test]
fn large_slopes_lower_the_arch_below_the_small_slope_prediction() {
    // (500, 500, −1500, 500, 500) × 2: the middle actuator's free curvature is 10.9 1/m,
    // slopes reach ~0.5 rad.
    let v = [1000.0, 1000.0, -3000.0, 1000.0, 1000.0];
    let robot = Robot::default_robot();
    let el = solve(&v, 300);
    let fine = solve(&v, 600);
    let mut solver = ShapeSolver::new(SolverOptions::default()).unwrap();
    let ss = solver.solve(&robot.problem(&v).unwrap()).unwrap();
    let (pe, pe_s) = el.peak();
    let (ps, _) = ss.peak();
    assert!(pe.is_finite() && el.y().iter().all(|y| y.is_finite()));
    assert!((pe - fine.peak().0).abs() < 1e-6, "not mesh-converged");
    // Circular-arc argument: for the same curvature the exact rod rises by ∫ sin θ ds where
    // the small-slope beam rises by ∫ θ ds; from the contact point to the crown that loses
    // ∫ (θ − sin θ) ds ≈ ∫ θ³/6 ds (an arc of length ℓ and curvature κ: (1 − cos(κℓ/2))/κ
    // against κℓ²/8). The elastica arch must be lower by about that much.
    let c0 = el.contacts()[0].1;
    let n = 2000;
    let loss: f64 = (0..n)
        .map(|i| {
            let s = c0 + (pe_s - c0) * (i as f64 + 0.5) / n as f64;
            let t = el.angle(s);
            (t - t.sin()) * (pe_s - c0) / n as f64
        })
        .sum();
    println!(
        "×2 arch: elastica peak {:.4} cm at {:.2} cm, small-slope {:.4} cm: lower by {:.4} cm (sin θ vs θ estimate \
         {:.4} cm); contraction elastica {:.4} cm, small-slope {:.4} cm; max angle {:.3} rad; contacts {:?}",
        pe * 100.0,
        pe_s * 100.0,
        ps * 100.0,
        (ps - pe) * 100.0,
        loss * 100.0,
        el.contraction() * 100.0,
        ss.contraction() * 100.0,
        el.max_angle(),
        el.contacts()
    );
    assert!(el.max_angle() > 0.4, "not a large-slope case");
    assert!(ps - pe > 0.5 * loss && ps - pe < 2.0 * loss, "elastica arch not lower by ~∫(θ − sin θ)");
    // For the same rise the small-slope beam reads its slope as sin θ (x' = √(1 − w'²)), a
    // steeper tangent than the exact rod's: it foreshortens more.
    assert!(el.contraction() < ss.contraction());
}

#[test]
fn bad_inputs_are_clear_errors() {
    let robot = Robot::default_robot();
    let opts = ElasticaOptions::default();
    let good = robot.problem(&PAPER_ARCH).unwrap();
    let mut p = good.clone();
    p.cells[2].curvature = f64::NAN;
    let e = solve_elastica(&p, &opts, None).unwrap_err();
    assert!(matches!(e, Error::InvalidInput { .. }) && e.to_string().contains("curvature"), "{e}");
    let mut p = good.clone();
    p.cells.clear();
    assert!(matches!(solve_elastica(&p, &opts, None), Err(Error::InvalidInput { .. })));
    let mut p = good.clone();
    p.roof = Some(ObstacleProfile::flat(0.012).unwrap());
    let e = solve_elastica(&p, &opts, None).unwrap_err();
    assert!(matches!(e, Error::InvalidInput { .. }) && e.to_string().contains("roof"), "{e}");
    let mut p = good.clone();
    p.ground = None;
    assert!(matches!(solve_elastica(&p, &opts, None), Err(Error::NoEquilibrium(_))));
    for bad in [
        ElasticaOptions { segments: 1, ..opts },
        ElasticaOptions { tolerance: f64::NAN, ..opts },
        ElasticaOptions { max_iterations: 0, ..opts },
    ] {
        assert!(matches!(solve_elastica(&good, &bad, None), Err(Error::InvalidInput { .. })));
    }
    let few = ElasticaOptions { max_iterations: 1, ..opts };
    assert!(matches!(solve_elastica(&good, &few, None), Err(Error::NonConvergence(_))));
    // A single pin without ground: the rod could spin about it.
    let mut p = good.clone();
    p.ground = None;
    p.supports = vec![Support { s: 0.25, kind: SupportKind::Pinned, height: 0.0, slope: 0.0 }];
    match solve_elastica(&p, &opts, None) {
        Err(Error::NoEquilibrium(_)) | Err(Error::NonConvergence(_)) => {}
        other => panic!("a single pin should not hold a heavy rod: {:?}", other.map(|s| s.peak())),
    }
}

#[test]
fn sloped_ground_is_evaluated_at_the_horizontal_distance() {
    // A gentle ramp g(x) = 0.02 x: a straight rod lies on it with y(s) = g(x(s)).
    let robot = Robot::default_robot();
    let mut p = robot.problem(&[0.0; 5]).unwrap();
    p.ground = Some(ObstacleProfile::from_hermite(vec![0.0, 0.5], vec![0.0, 0.01], vec![0.02, 0.02]).unwrap());
    let shape = solve_elastica(&p, &ElasticaOptions::default(), None).unwrap();
    for j in 0..shape.s().len() {
        assert!((shape.y()[j] - 0.02 * shape.x()[j]).abs() < 1e-9, "node {j}");
    }
    assert!((shape.theta()[150] - 0.02f64.atan()).abs() < 1e-6);
    assert_eq!(shape.contacts().len(), 1);
}

/// A small deterministic generator for the sweeps (no dependency on the crate's RNG).
fn lcg(state: &mut u64) -> f64 {
    *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn random_voltages_converge_cold_and_along_warm_ramps() {
    let robot = Robot::default_robot();
    let opts = ElasticaOptions::default();
    let mut rng = 7u64;
    let mut worst_iterations = 0;
    let mut previous: Option<ElasticaShape> = None;
    for k in 0..200 {
        let v: Vec<f64> = (0..5).map(|_| -1500.0 + 2000.0 * lcg(&mut rng)).collect();
        let p = robot.problem(&v).unwrap();
        let cold = solve_elastica(&p, &opts, None).unwrap_or_else(|e| panic!("{v:?}: {e}"));
        let w = robot.weight();
        assert!((cold.total_reaction() - w).abs() <= 1e-6 * w, "{v:?}");
        assert!(cold.y().iter().chain(cold.x()).chain(cold.theta()).all(|a| a.is_finite()));
        assert!(cold.y().iter().all(|&y| y >= -1e-10), "{v:?} below the ground");
        assert!(cold.reactions().iter().all(|r| r.force >= -1e-12), "{v:?} pulls on the ground");
        worst_iterations = worst_iterations.max(cold.iterations());
        // Warm from the previous random shape (far away): same answer.
        if let Some(prev) = &previous {
            let warm = solve_elastica(&p, &opts, Some(prev)).unwrap_or_else(|e| panic!("{v:?} warm: {e}"));
            let d = warm.y().iter().zip(cold.y()).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            // Two starts may settle on the two neighbouring representations of one tangent
            // point that the handover hysteresis (5 % of a segment) allows: ≤ 1 µm apart,
            // 1 % of the 0.1 mm accuracy the effect is held to.
            assert!(d < 1e-6, "{k} {v:?}: warm differs by {d}");
        }
        previous = Some(cold);
    }
    println!("200 random voltage vectors: at most {worst_iterations} iterations cold");
    // A gait-like ramp in 20 warm sub-steps, flat to (520, 520, −1500, 520, 520).
    let mut shape = solve_elastica(&robot.problem(&[0.0; 5]).unwrap(), &opts, None).unwrap();
    for i in 1..=20 {
        let a = i as f64 / 20.0;
        let v = [520.0 * a, 520.0 * a, -1500.0 * a, 520.0 * a, 520.0 * a];
        let cold = solve_elastica(&robot.problem(&v).unwrap(), &opts, None).unwrap();
        shape = solve_elastica(&robot.problem(&v).unwrap(), &opts, Some(&shape)).unwrap();
        let d = shape.y().iter().zip(cold.y()).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        println!("ramp step {i}: warm {} iterations, cold {}", shape.iterations(), cold.iterations());
        assert!(d < 1e-6, "ramp step {i}: warm differs from cold by {d} m");
        // A warm start whose contact set is far from the small-slope one (the flat strip at
        // step 1, a zone turning into a tangent point) hands over to the small-slope start;
        // either way a ramp step takes a few iterations.
        assert!(shape.iterations() <= 8, "ramp step {i}: {} iterations", shape.iterations());
    }
    assert!((shape.peak().0 * 100.0 - 1.7525).abs() < 0.01);
}

#[test]
fn extreme_curvature_is_finite_or_a_clear_error() {
    let robot = Robot::default_robot();
    for v in [[3000.0; 5], [-6000.0; 5], [5000.0, -8000.0, 5000.0, -8000.0, 5000.0], [1e6, 0.0, 0.0, 0.0, 0.0]] {
        match solve_elastica(&robot.problem(&v).unwrap(), &ElasticaOptions::default(), None) {
            Ok(s) => {
                assert!(s.y().iter().chain(s.x()).all(|a| a.is_finite()), "{v:?}");
                assert!((s.total_reaction() - robot.weight()).abs() < 1e-6 * robot.weight());
            }
            Err(e) => assert!(matches!(e, Error::NonConvergence(_) | Error::NoEquilibrium(_)), "{v:?}: {e}"),
        }
    }
}

#[test]
fn point_loads_supports_and_bumpy_ground() {
    let robot = Robot::default_robot();
    let opts = ElasticaOptions::default();
    // A 5 g payload on the crown lowers the arch; the ground carries it too.
    let mut p = robot.problem(&PAPER_ARCH).unwrap();
    let bare = solve_elastica(&p, &opts, None).unwrap();
    p.point_loads.push(inchworm::beam::PointLoad { s: 0.25, force_down: 0.049, couple_ccw: 0.0 });
    let loaded = solve_elastica(&p, &opts, None).unwrap();
    assert!(loaded.peak().0 < bare.peak().0 - 1e-4);
    assert!((loaded.total_reaction() - (robot.weight() + 0.049)).abs() < 1e-9);
    // The back end pinned 5 mm up: the support takes part of the weight.
    let mut p = robot.problem(&PAPER_ARCH).unwrap();
    p.supports.push(Support { s: 0.0, kind: SupportKind::Pinned, height: 0.005, slope: 0.0 });
    let pinned = solve_elastica(&p, &opts, None).unwrap();
    assert!((pinned.height(0.0) - 0.005).abs() < 1e-12);
    assert!((pinned.total_reaction() - robot.weight()).abs() < 1e-9);
    let support = pinned.reactions().iter().find(|r| !r.ground).unwrap();
    assert!(support.force > 0.0 && support.force < robot.weight());
    // A wavy floor g(x) = 1 mm · sin(2πx / 0.2 m), evaluated at the horizontal distance.
    let knots: Vec<f64> = (0..=60).map(|i| i as f64 * 0.01).collect();
    let values: Vec<f64> = knots.iter().map(|x| 0.001 * (2.0 * std::f64::consts::PI * x / 0.2).sin()).collect();
    let mut p = robot.problem(&[0.0; 5]).unwrap();
    p.ground = Some(ObstacleProfile::from_samples(knots, values).unwrap());
    let wavy = solve_elastica(&p, &opts, None).unwrap();
    let g = p.ground.as_ref().unwrap();
    for j in 0..wavy.s().len() {
        assert!(wavy.y()[j] >= g.eval(wavy.x()[j]).0 - 1e-10, "node {j} below the floor");
    }
    assert!((wavy.total_reaction() - robot.weight()).abs() < 1e-9);
    assert!(wavy.contacts().len() >= 2, "{:?}", wavy.contacts());
}

/// A contact zone shorter than an element (here about 0.5 mm, elements 1.7 mm) has no exact
/// representation on the mesh; the active set used to cycle between a two-node zone, a
/// one-node zone and a tangent point and never converge. It now settles, balanced; one node
/// of the frozen zone pulls with a few percent of the weight, a local artefact of the node
/// forces that leaves the shape within 10 µm of a finer mesh.
#[test]
fn a_contact_zone_shorter_than_an_element_converges() {
    let robot = Robot::default_robot();
    let v = [411.3139670704333, -73.09642476147471, 355.6720513066778, 117.55254977594872, -24.933067663152883];
    let shape = solve_elastica(&robot.problem(&v).unwrap(), &ElasticaOptions::default(), None).unwrap();
    let w = robot.weight();
    assert!((shape.total_reaction() - w).abs() <= 1e-6 * w);
    let worst_pull = shape.reactions().iter().fold(0.0f64, |m, r| m.min(r.force));
    assert!(worst_pull >= -0.03 * w, "pull {worst_pull} N against weight {w} N");
    // The shape is still that of the finer mesh, which resolves the zone better, to well within
    // the reference accuracy (0.1 mm): the pull is a local artefact of the node forces.
    let fine = solve_elastica(
        &robot.problem(&v).unwrap(),
        &ElasticaOptions { segments: 900, ..ElasticaOptions::default() },
        None,
    )
    .unwrap();
    let d = shape.s().iter().fold(0.0f64, |m, &s| m.max((shape.height(s) - fine.height(s)).abs()));
    assert!(d < 1e-5, "coarse vs fine mesh: {d} m");
}
