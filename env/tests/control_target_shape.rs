//! The target-shape controller: it recovers the paper's five inchworm-phase shapes and random
//! reachable ones to the model's noise-free optimum (checked against an independent solve),
//! the gradient solver beats Bayesian optimisation's loss, and bad targets and bounds are
//! named.

use inchworm::control::BayesOptions;
use inchworm::control::GaussNewtonOptions;
use inchworm::control::{Bounds, Method, ShapeModel, Target, TargetShapeController};
use inchworm::diagnose::s_at_x;
use inchworm::math::Rng;
use inchworm::rl::{paper_targets, PAPER_VOLTAGES};
use inchworm::robot::Robot;

/// 41 camera samples over the span of the shape of `volts`, and the target there.
fn target_of(robot: &Robot, volts: &[f64]) -> Target {
    let span = robot.solve_shape(volts).unwrap().span();
    let xs: Vec<f64> = (0..41).map(|i| span * i as f64 / 40.0).collect();
    Target::of_voltages(&mut ShapeModel::new(robot).unwrap(), volts, &xs).unwrap()
}

/// The mean squared error (m²) of the shape of `volts`, solved from scratch, to `target`.
fn independent_mse(robot: &Robot, volts: &[f64], target: &Target) -> f64 {
    let shape = robot.solve_shape(volts).unwrap();
    let h: Vec<f64> = target.x().iter().map(|&x| shape.height(s_at_x(&shape, x))).collect();
    target.mse(&h)
}

#[test]
fn the_gradient_controller_recovers_the_paper_phases_and_random_reachable_shapes() {
    let robot = Robot::default_robot();
    let mut controller =
        TargetShapeController::new(&robot, Method::Gradient(GaussNewtonOptions::default()), None).unwrap();
    let mut rng = Rng::seed_from_u64(5);
    let mut cases: Vec<Vec<f64>> = paper_targets(&PAPER_VOLTAGES).iter().map(|v| v.to_vec()).collect();
    for _ in 0..6 {
        cases.push((0..5).map(|_| rng.range(-1500.0, 500.0)).collect());
    }
    for v in &cases {
        let target = target_of(&robot, v);
        let solution = controller.solve(&target).unwrap();
        // The model's optimum is the target itself: an RMS error of 1 µm at most.
        assert!(solution.mse <= 1e-12, "{v:?}: {solution:?}");
        assert!(independent_mse(&robot, &solution.volts, &target) <= 1e-12, "{v:?}: {solution:?}");
        assert!(solution.evaluations <= 60, "{v:?}: {solution:?}");
        assert!(robot.outside_limits(&solution.volts).is_empty());
    }
}

#[test]
fn a_noisy_target_is_matched_down_to_its_noise_and_a_dense_check_finds_nothing_better() {
    let robot = Robot::default_robot();
    let clean = target_of(&robot, &[0.0, 258.0, -1292.0, 258.0, 300.0]);
    let mut rng = Rng::seed_from_u64(8);
    let noise = 1e-4;
    let noisy: Vec<f64> = clean.y().iter().map(|y| y + noise * rng.normal()).collect();
    let target = Target::new(&robot, clean.x(), &noisy).unwrap();
    let mut controller =
        TargetShapeController::new(&robot, Method::Gradient(GaussNewtonOptions::default()), None).unwrap();
    let solution = controller.solve(&target).unwrap();
    // Five voltages fitted to 41 noisy samples leave about (41 − 5)/41 of the noise variance.
    assert!(solution.mse < 1.2 * noise * noise && solution.mse > 0.5 * noise * noise, "{solution:?}");
    assert!(solution.evaluations < 100, "{solution:?}");
    let mut model = ShapeModel::new(&robot).unwrap();
    let mut heights = Vec::new();
    for _ in 0..3000 {
        let v: Vec<f64> = (0..5).map(|_| rng.range(-1500.0, 500.0)).collect();
        model.heights(&v, target.x(), &mut heights).unwrap();
        assert!(target.mse(&heights) >= solution.mse, "{v:?} beats {solution:?}");
    }
}

#[test]
fn where_the_voltages_are_identifiable_they_are_recovered() {
    // Every actuator of the paper's full arch is lifted: the shape fixes all five voltages.
    let robot = Robot::default_robot();
    let mut controller =
        TargetShapeController::new(&robot, Method::Gradient(GaussNewtonOptions::default()), None).unwrap();
    let v = [300.0, 258.0, -1292.0, 258.0, 300.0];
    let solution = controller.solve(&target_of(&robot, &v)).unwrap();
    for (a, b) in solution.volts.iter().zip(v) {
        assert!((a - b).abs() < 1.0, "{:?}", solution.volts);
    }
}

#[test]
fn the_gradient_controller_is_at_least_as_good_as_bayesian_optimisation() {
    let robot = Robot::default_robot();
    let target = target_of(&robot, &[300.0, 258.0, -1292.0, 258.0, 0.0]);
    let mut gradient =
        TargetShapeController::new(&robot, Method::Gradient(GaussNewtonOptions::default()), None).unwrap();
    let bo = BayesOptions { evaluations: 40, initial: 10, candidates: 500, seed: 3 };
    let mut bayes = TargetShapeController::new(&robot, Method::Bayes(bo), None).unwrap();
    let g = gradient.solve(&target).unwrap();
    let b = bayes.solve(&target).unwrap();
    assert_eq!(b.evaluations, 40);
    assert!(g.mse <= b.mse && g.evaluations < b.evaluations, "{g:?} vs {b:?}");
    // BO does learn: far better than the flat robot (the target's own mean square).
    let flat = target.y().iter().map(|y| y * y).sum::<f64>() / target.y().len() as f64;
    assert!(b.mse < 0.05 * flat, "{b:?} vs flat {flat}");
}

#[test]
fn bounds_are_respected_and_a_fixed_voltage_stays_fixed() {
    let robot = Robot::default_robot();
    // The arch's V3 is capped at −1000 V: the best shape within the box uses that bound.
    let bounds =
        Bounds::new(&robot, &[-1500.0, -1500.0, -1000.0, -1500.0, 300.0], &[500.0, 500.0, 500.0, 500.0, 300.0])
            .unwrap();
    let mut controller =
        TargetShapeController::new(&robot, Method::Gradient(GaussNewtonOptions::default()), Some(bounds)).unwrap();
    let solution = controller.solve(&target_of(&robot, &[300.0, 258.0, -1292.0, 258.0, 300.0])).unwrap();
    assert_eq!(solution.volts[4], 300.0);
    assert!(solution.volts[2] >= -1000.0 && solution.volts[2] < -999.0, "{:?}", solution.volts);
    assert!(solution.mse > 1e-9, "the target is out of reach: {solution:?}");
}

#[test]
fn bad_targets_and_bounds_are_named() {
    let robot = Robot::default_robot();
    let x = [0.0, 0.1, 0.2];
    let e = Target::new(&robot, &x, &[0.0, f64::NAN, 0.0]).unwrap_err().to_string();
    assert!(e.contains("y[1]") && e.contains("finite"), "{e}");
    let e = Target::new(&robot, &x, &[0.0, 0.0]).unwrap_err().to_string();
    assert!(e.contains("3 x positions but 2 heights"), "{e}");
    let e = Target::new(&robot, &[0.0, 0.7], &[0.0, 0.0]).unwrap_err().to_string();
    assert!(e.contains("x[1]") && e.contains("back end"), "{e}");
    let e = Target::new(&robot, &[0.0, 0.1], &[0.0, 1.2]).unwrap_err().to_string();
    assert!(e.contains("y[1]") && e.contains("metres"), "{e}");
    assert!(Target::new(&robot, &[0.1], &[0.0]).unwrap_err().to_string().contains("at least 2"));
    let e = Bounds::new(&robot, &[0.0; 5], &[-100.0, 0.0, 0.0, 0.0, 0.0]).unwrap_err().to_string();
    assert!(e.contains("V1") && e.contains("above upper"), "{e}");
    let e = Bounds::new(&robot, &[-2000.0; 5], &[0.0; 5]).unwrap_err().to_string();
    assert!(e.contains("command limits"), "{e}");
    let wrong = Bounds::from_ranges(&[0.0; 4], &[1.0; 4]).unwrap();
    let e = TargetShapeController::new(&robot, Method::Gradient(GaussNewtonOptions::default()), Some(wrong))
        .unwrap_err()
        .to_string();
    assert!(e.contains("4 actuators"), "{e}");
    let e = TargetShapeController::new(
        &robot,
        Method::Bayes(BayesOptions { evaluations: 1, ..BayesOptions::default() }),
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("budget"), "{e}");
}
