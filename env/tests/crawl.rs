//! The crawl simulator: displacement per cycle of MODEL.md's gait, its mirror, sub-step
//! convergence, the paper's step-roof arches and exact roof clearance.

use inchworm::robot::Robot;
use inchworm::sim::shape_clearance;
use inchworm::sim::Gait;
use inchworm::sim::{CrawlOptions, Crawler};
use inchworm::sim::{Roof, RoofLoss};

const GAIT_V: [f64; 5] = [520.0, 520.0, -1500.0, 520.0, 520.0];

fn displacement(gait: &Gait, substeps: usize, cycles: usize) -> f64 {
    let mut c =
        Crawler::new(Robot::default_robot(), CrawlOptions { substeps, ..CrawlOptions::default() }, 0.0).unwrap();
    let mut last = 0.0;
    for _ in 0..cycles {
        last = c.run_cycle(gait, None, |_, _| {}).unwrap().displacement;
    }
    last
}

#[test]
fn forward_gait_moves_a_quarter_centimetre_per_cycle() {
    let d = displacement(&Gait::forward(&GAIT_V).unwrap(), 8, 2) * 100.0;
    // MODEL.md: ≈ 0.25 cm per cycle (reference.json: 0.251 = X(520,0,0,0,0) − X(520,520,−1500,520,0)).
    assert!((d - 0.25).abs() <= 0.01, "{d} cm/cycle");
    assert!((d - 0.251).abs() <= 0.01, "{d} cm/cycle");
}

#[test]
fn backward_gait_is_the_mirror() {
    let f = displacement(&Gait::forward(&GAIT_V).unwrap(), 8, 2);
    let b = displacement(&Gait::backward(&GAIT_V).unwrap(), 8, 2);
    assert!(b < 0.0);
    assert!((f + b).abs() < 1e-8, "forward {f} backward {b}");
}

#[test]
fn displacement_converges_with_substeps() {
    let g = Gait::forward(&GAIT_V).unwrap();
    let (d16, d32) = (displacement(&g, 16, 1), displacement(&g, 32, 1));
    assert!((d16 - d32).abs() < 1e-5, "{d16} vs {d32}");
    let d8 = displacement(&g, 8, 1);
    assert!((d8 - d32).abs() < 2e-5, "{d8} vs {d32}");
}

/// Displacements per cycle of forward gaits of random arch heights, from flat.
fn random_gait_displacements(substeps: usize, count: usize) -> Vec<f64> {
    let robot = Robot::default_robot();
    let limits = robot.limits;
    let mut rng = inchworm::math::Rng::seed_from_u64(11);
    let mut c = Crawler::new(robot, CrawlOptions { substeps, ..CrawlOptions::default() }, 0.0).unwrap();
    (0..count)
        .map(|_| {
            let v: Vec<f64> =
                (0..5).map(|k| rng.range(0.0, 1.0) * if k == 2 { limits.min } else { limits.max }).collect();
            c.reset(0.0, None).unwrap();
            c.run_cycle(&Gait::forward(&v).unwrap(), None, |_, _| {}).unwrap().displacement
        })
        .collect()
}

#[test]
fn switches_of_the_sticking_contact_are_resolved_at_any_substeps() {
    // Where the contact that sticks switches inside a sub-step, a fixed step blends two
    // motions and the displacement converges only linearly in the step (median error 13 µm
    // at 2 sub-steps per phase on these gaits, 0.6 mm mean stride). Bisecting such sub-steps
    // makes 2 sub-steps agree with 64 to a fraction of a micrometre on most gaits.
    let (coarse, fine) = (random_gait_displacements(2, 40), random_gait_displacements(64, 40));
    let mut errors: Vec<f64> = coarse.iter().zip(&fine).map(|(a, b)| (a - b).abs()).collect();
    errors.sort_by(f64::total_cmp);
    let (median, p90) = (errors[20], errors[36]);
    assert!(median < 2e-6, "median |d2 − d64| = {median:e} m");
    assert!(p90 < 1e-5, "90th percentile |d2 − d64| = {p90:e} m");
    let mean: f64 = fine.iter().map(|d| d.abs()).sum::<f64>() / fine.len() as f64;
    assert!(mean > 3e-4, "the gaits do move: {mean:e} m");
}

#[test]
fn the_first_cycle_equals_later_ones_from_flat() {
    let g = Gait::forward(&GAIT_V).unwrap();
    let mut c = Crawler::new(Robot::default_robot(), CrawlOptions::default(), 0.0).unwrap();
    let a = c.run_cycle(&g, None, |_, _| {}).unwrap().displacement;
    let b = c.run_cycle(&g, None, |_, _| {}).unwrap().displacement;
    assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    // The robot returns to flat, both ends having moved the same.
    assert!((c.front_x() - c.back_x() - 0.5).abs() < 1e-12);
}

#[test]
fn a_repeated_cycle_taken_from_memory_equals_one_computed_again() {
    // The third cycle of a repeated gait reuses every shape and move of the second; a
    // simulator restored to the same state has the shapes but must anchor every move again.
    // Both must give the very same records, bit for bit.
    let g = Gait::forward(&[300.0, 258.0, -1292.0, 258.0, 300.0]).unwrap();
    let mut a = Crawler::new(Robot::default_robot(), CrawlOptions::default(), 0.0).unwrap();
    for _ in 0..2 {
        a.run_cycle(&g, None, |_, _| {}).unwrap();
    }
    let mut b = Crawler::new(Robot::default_robot(), CrawlOptions::default(), 0.0).unwrap();
    b.restore(&a.state()).unwrap();
    let records = |c: &mut Crawler| {
        let mut out = Vec::new();
        c.run_cycle(&g, None, |r, _| out.push((r.fraction, r.back_x, r.shift, r.anchored))).unwrap();
        out
    };
    let (ra, rb) = (records(&mut a), records(&mut b));
    assert!(ra.len() > 40, "the gait's sub-steps are bisected somewhere: {} records", ra.len());
    assert_eq!(ra, rb);
}

fn paper_step() -> Roof {
    Roof::from_file(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/roofs/paper_step.toml")))
        .unwrap()
}

fn clearance_at(v: &[f64], back_x: f64, roof: &Roof) -> inchworm::sim::Clearance {
    let robot = Robot::default_robot();
    let shape = robot.solve_shape(v).unwrap();
    shape_clearance(&shape, back_x, robot.thickness(), roof, &RoofLoss::default())
}

#[test]
fn paper_step_roof_arches_stay_under_their_safety_lines() {
    // The design paper's three arches, each where the paper's demonstration uses it: the
    // approach (the body not yet under the roof), the 1.4 cm part, the 0.9 cm part.
    let roof = paper_step();
    let arch1 = [300.0, 258.0, -1292.0, 258.0, 300.0];
    let arch2 = [300.0, 232.0, -1160.0, 232.0, 300.0];
    let arch3 = [300.0, 175.0, -800.0, 175.0, 300.0];
    let approach = clearance_at(&arch1, 0.0, &roof);
    assert!(!approach.collided);
    let high = clearance_at(&arch2, 0.6, &roof);
    assert!(!high.collided && high.delta_max < 0.0, "{high:?}");
    let low = clearance_at(&arch3, 1.0, &roof);
    assert!(!low.collided && low.delta_max < 0.0, "{low:?}");
    // Underside peaks 1.232 and 0.758 cm, top surface 0.036 cm higher: closest approaches
    // 0.032 and 0.006 cm to the 1.3 and 0.8 cm safety lines.
    assert!((-high.delta_max * 100.0 - 0.032).abs() < 0.002, "{}", -high.delta_max * 100.0);
    assert!((-low.delta_max * 100.0 - 0.006).abs() < 0.002, "{}", -low.delta_max * 100.0);
    // Under this model the paper's first arch would not fit under the high part.
    assert!(clearance_at(&arch1, 0.6, &roof).collided);
}

#[test]
fn clearance_is_exact_against_a_dense_outline() {
    let robot = Robot::default_robot();
    let loss = RoofLoss::default();
    let roofs = [
        paper_step(),
        Roof::slanted(0.2, 0.019, 1.4, 0.011).unwrap(),
        Roof::sinusoidal(0.1, 1.3, 0.0145, 0.002, 0.23, 0.4).unwrap(),
    ];
    for v in [[300.0, 232.0, -1160.0, 232.0, 300.0], [520.0, 520.0, -1500.0, 520.0, 0.0], [0.0, 0.0, 0.0, 0.0, -1500.0]]
    {
        let shape = robot.solve_shape(&v).unwrap();
        for roof in &roofs {
            for back_x in [0.2, 0.45, 0.61, 0.8] {
                let exact = shape_clearance(&shape, back_x, robot.thickness(), roof, &loss);
                let top: Vec<(f64, f64)> = (0..=20000)
                    .map(|k| {
                        let s = 0.5 * k as f64 / 20000.0;
                        (back_x + shape.x_of(s), shape.height(s) + robot.thickness())
                    })
                    .collect();
                let dense = loss.evaluate(roof, &top);
                assert!(
                    (exact.delta_max - dense.delta_max).abs() < 2e-8,
                    "{v:?} {} at {back_x}: exact {} dense {}",
                    roof.name(),
                    exact.delta_max,
                    dense.delta_max
                );
                assert_eq!(exact.collided, dense.collided);
            }
        }
    }
}

#[test]
fn a_collision_anywhere_in_the_cycle_is_reported() {
    let roof = Roof::step(-1.0, 0.0, 2.0, 0.012, 0.012).unwrap();
    let mut c =
        Crawler::new(Robot::default_robot(), CrawlOptions { substeps: 4, ..CrawlOptions::default() }, 0.0).unwrap();
    let loss = RoofLoss::default();
    let r = c.run_cycle(&Gait::forward(&GAIT_V).unwrap(), Some((&roof, &loss)), |_, _| {}).unwrap();
    assert!(r.collided && r.worst_delta.unwrap() > 0.0);
    // A low arch passes.
    let low = [200.0, 100.0, -500.0, 100.0, 200.0];
    let r = c.run_cycle(&Gait::forward(&low).unwrap(), Some((&roof, &loss)), |_, _| {}).unwrap();
    assert!(!r.collided && r.worst_loss.unwrap() > 0.0);
}
