//! The solver returns a valid shape for any voltages in (and beyond) the command range, cold
//! and warm-started along ramps, as the simulator and the environments use it.

use inchworm::beam::{Shape, ShapeSolver, SolverOptions};
use inchworm::math::Rng;
use inchworm::robot::Robot;

fn check(shape: &Shape, robot: &Robot) {
    assert!(shape.peak().0.is_finite() && shape.contraction().is_finite());
    assert!(shape.lowest().0 > -1e-7, "penetrates the ground by {}", -shape.lowest().0);
    let total: f64 = shape.contacts().iter().map(|c| c.force).sum();
    assert!((total - robot.weight()).abs() < 1e-8 * robot.weight());
}

#[test]
fn random_voltages_cold_and_warm() {
    let robot = Robot::default_robot();
    let mut rng = Rng::seed_from_u64(2026);
    let mut solver = ShapeSolver::new(SolverOptions::default()).unwrap();
    let mut approximate = 0;
    let n = 400;
    for _ in 0..n {
        let v: Vec<f64> = (0..5).map(|_| rng.range(-1800.0, 700.0)).collect();
        let shape = solver.solve(&robot.problem(&v).unwrap()).unwrap_or_else(|e| panic!("{v:?}: {e}"));
        check(&shape, &robot);
        approximate += shape.stats().approximate as usize;
    }
    let mut shape = Shape::default();
    let mut prev = vec![0.0; 5];
    for _ in 0..60 {
        let next: Vec<f64> = (0..5).map(|_| rng.range(-1500.0, 500.0)).collect();
        for k in 1..=8 {
            let a = k as f64 / 8.0;
            let v: Vec<f64> = prev.iter().zip(&next).map(|(p, q)| p + a * (q - p)).collect();
            solver.solve_into(&robot.problem(&v).unwrap(), &mut shape).unwrap_or_else(|e| panic!("{v:?}: {e}"));
            check(&shape, &robot);
            approximate += shape.stats().approximate as usize;
        }
        prev = next;
    }
    assert!(approximate * 100 <= 2 * (n + 480), "{approximate} approximate solves");
}

/// Configurations that once sent the exact search round in circles (and so to the
/// approximate fine-mesh fallback): a point contact curving into the ground by less than the
/// height tolerance, whose true zone is shorter than the merge gap; and two points with the
/// beam sagging between them, which must become one zone.
#[test]
fn former_dead_ends_solve_exactly() {
    let robot = Robot::default_robot();
    let cases: [[f64; 5]; 3] = [
        [0.0, 0.0, 0.0, 0.0, 78.47744641410924],
        [0.0, 62.440263828199335, -316.18289150526516, 67.49430731689603, 296.2596220583042],
        [293.80626820682477, 62.490277629925764, -314.20214661534754, 66.13104180817118, 0.0],
    ];
    for v in cases {
        let mut solver = ShapeSolver::new(SolverOptions::default()).unwrap();
        let shape = solver.solve(&robot.problem(&v).unwrap()).unwrap();
        check(&shape, &robot);
        assert!(!shape.stats().approximate, "{v:?} fell back to the approximate solve");
    }
}

/// The simulator under a policy that perturbs the paper's arch by ±5 % every cycle: every
/// sub-step is solved exactly (warm, along the voltage path, or cold), none approximately.
#[test]
fn perturbed_arch_cycles_stay_exact() {
    use inchworm::sim::Gait;
    use inchworm::sim::{CrawlOptions, Crawler};
    let robot = Robot::default_robot();
    let mut rng = Rng::seed_from_u64(7);
    let mut crawler = Crawler::new(robot.clone(), CrawlOptions::default(), 0.0).unwrap();
    let mut approximate = 0;
    for _ in 0..40 {
        let v: Vec<f64> =
            [300.0, 258.0, -1292.0, 258.0, 300.0].iter().map(|x: &f64| x * (1.0 + rng.range(-0.05, 0.05))).collect();
        let report = crawler
            .run_cycle(&Gait::forward(&v).unwrap(), None, |_, s| {
                check(s, &robot);
                approximate += s.stats().approximate as usize;
            })
            .unwrap();
        assert!(report.displacement > 0.0);
    }
    assert_eq!(approximate, 0);
}
